"""Whole runs from Python: ``predilect_jax.sweep`` and ``predilect_jax.train``.

Each call is the command line's: its arguments become the options of ``predilect sweep`` /
``predilect train`` (a ``TrainConfig`` becomes the settings that differ from its preset), parsed
by the same parser and run by the same host loop, so the folder is the CLI's to the byte of
``sweep.json``: ``predilect sweep --resume FOLDER`` continues it, ``predilect plot`` draws it,
``predilect_jax.load`` reads its runs. Bad input is the CLI's one-line error, raised as
``ConfigError``. docs/your-own-env.md runs it on an env of one's own.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any

from predilect_jax.config import ConfigError, TrainConfig


def _top_fields() -> list[str]:
    """The top-level ``TrainConfig`` fields that the options of a run set (``RUN_SETTINGS``'
    paths without a dot)."""
    from predilect_jax.cli.parser import build_parser
    from predilect_jax.cli.run_options import RUN_SETTINGS

    build_parser()  # declares the run settings
    return [p for p in RUN_SETTINGS.values() if "." not in p]


@dataclasses.dataclass(frozen=True)
class Result:
    """What a run or sweep left: ``folder`` (a sweep folder), ``summary`` (one row per
    (method, budget): ``final_return_mean``, ``final_return_ci95``, ``seeds``, ...; as in
    ``summary.json``) and ``complete`` (False: stopped early, e.g. by ``time_limit``; resume
    it with ``predilect sweep --resume FOLDER``)."""

    folder: Path
    summary: list[dict]
    complete: bool


def settings_of(config: TrainConfig, preset: str) -> dict[str, Any]:
    """The settings (``TrainConfig.from_settings`` paths) that turn ``preset`` for
    ``config.env`` into ``config``; ConfigError for what no option sets (``thresholds``: declare
    them on the env)."""
    if config.thresholds is not None:
        raise ConfigError("thresholds: no sweep option sets them; declare them on the env "
                          "(thresholds= of register_env, or its class)")
    base = TrainConfig.from_preset(config.env, preset)
    out: dict[str, Any] = {}
    for name in _top_fields():
        if getattr(config, name) != getattr(base, name) or name == "updates_per_chunk":
            out[name] = getattr(config, name)
    for part in ("ppo", "pref"):
        mine, theirs = getattr(config, part), getattr(base, part)
        for f in dataclasses.fields(mine):
            if getattr(mine, f.name) != getattr(theirs, f.name):
                out[f"{part}.{f.name}"] = getattr(mine, f.name)
    env, env_base = dict(config.env_overrides), dict(base.env_overrides)
    dropped = sorted(set(env_base) - set(env))
    if dropped:
        raise ConfigError(f"env_overrides: the preset's {dropped[0]!r} is dropped; no option "
                          "removes a preset's env setting (set it to a value instead)")
    out.update({f"env.{k}": v for k, v in env.items() if env_base.get(k, object()) != v})
    return out


def _text(value: Any) -> str:
    if isinstance(value, (tuple, list)):
        return ",".join(map(str, value))
    return str(value)


def _argv(settings: dict[str, Any]) -> list[str]:
    """Command-line options of ``settings`` (paths as ``TrainConfig.from_settings`` takes)."""
    from predilect_jax.config.fields import config_fields
    from predilect_jax.cli.parser import build_parser
    from predilect_jax.cli.run_options import RUN_SETTINGS

    build_parser()  # declares the run settings
    flag_of = {p: "--" + d.replace("_", "-") for d, p in RUN_SETTINGS.items()}
    bools = {f.dest for f in config_fields() if f.kind is bool} | {"pref.reward_obs_norm"}
    argv, env_kwargs = [], []
    for path, value in settings.items():
        if path.startswith("env.") and path not in flag_of:
            env_kwargs.append(f"{path[4:]}={_text(value)}")
            continue
        flag = flag_of.get(path)
        if flag is None:
            section, _, name = path.partition(".")
            if section not in ("ppo", "pref") or not name:
                raise ConfigError(f"{path!r} is not a setting a run takes; allowed: "
                                  f"{', '.join(sorted({*flag_of, 'ppo.FIELD', 'pref.FIELD'}))}")
            flag = f"--{section}.{name.replace('_', '-')}"
        if path in bools:
            argv.append(flag if value else f"--no-{flag[2:]}")
        elif path == "explain_features" and value is None:
            argv += [flag, "all"]
        else:
            argv += [flag, _text(value)]
    return argv + (["--env-kwargs", ",".join(env_kwargs)] if env_kwargs else [])


def _parse(command: str, argv: list[str]):
    from predilect_jax.cli.argtypes import UsageError
    from predilect_jax.cli.parser import build_parser

    try:
        args = build_parser().parse_args([command, *argv])
    except UsageError as e:
        raise ConfigError(str(e)) from None
    args.started = time.time()
    return args


def _common(config_or_settings, env, preset, seeds, seed, out, quiet, plot) -> list[str]:
    if isinstance(config_or_settings, TrainConfig):
        env = config_or_settings.env
        settings = settings_of(config_or_settings, preset)
    else:
        settings = dict(config_or_settings or {})
        env = settings.pop("env", env)
        preset = settings.pop("preset", preset)
    if env is None:
        raise ConfigError("env: name the env (env= or a settings key 'env'), e.g. "
                          "'pkg.module:ClassName' or a registered name")
    argv = ["--env", env, "--preset", preset, "--seeds", str(seeds), "--seed", str(seed),
            "--out", str(out), *_argv(settings)]
    return argv + (["--quiet"] if quiet else []) + ([] if plot else ["--no-plot"])


def _run(args) -> Result:
    from predilect_jax.cli import commands
    from predilect_jax.cli.argtypes import UsageError

    try:
        res = commands._sweep(args)
    except UsageError as e:
        raise ConfigError(str(e)) from None
    return Result(Path(res["folder"]), list(res["summary"]), bool(res["complete"]))


def sweep(config_or_settings: TrainConfig | dict[str, Any] | None = None, *, env: str | None = None,
          methods=("ppo-true", "baseline", "predilect"), queries=None, seeds: int = 5,
          seed: int = 0, preset: str = "paper", out: str | Path = "runs", grid=None,
          name: str | None = None, checkpoint_every: int | None = None,
          time_limit: float | None = None, resume: str | Path | None = None,
          quiet: bool = False, plot: bool = True) -> Result:
    """``predilect sweep``: every method at every budget (``queries``, a list), ``seeds``
    seeds each, into a new folder under ``out``.

    ``config_or_settings``: a ``TrainConfig`` (its env; what differs from ``preset`` becomes
    options) or settings by path as ``TrainConfig.from_settings`` takes them, e.g.
    ``{"env": "mypkg.envs:Slider", "preset": "smoke", "total_steps": 4096, "ppo.num_envs": 8,
    "env.episode_length": 50}``. ``grid``: ``--grid`` axes (``["NAME=v1,v2"]``).
    ``resume``: a sweep folder to continue instead (as ``predilect sweep --resume``; an env
    registered by ``register_env`` must be registered again first).
    Returns the folder, its summary rows and whether it completed."""
    if resume is not None:
        return _run(_parse("sweep", ["--resume", str(resume)] + (["--quiet"] if quiet else [])
                           + ([] if plot else ["--no-plot"])))
    argv = _common(config_or_settings, env, preset, seeds, seed, out, quiet, plot)
    argv += ["--methods", _text(methods)]
    if queries is not None:
        argv += ["--queries", _text(queries if isinstance(queries, (list, tuple)) else [queries])]
    for g in grid or ():
        argv += ["--grid", g]
    for flag, v in (("--name", name), ("--checkpoint-every", checkpoint_every),
                    ("--time-limit", time_limit)):
        if v is not None:
            argv += [flag, str(v)]
    return _run(_parse("sweep", argv))


def train(config_or_settings: TrainConfig | dict[str, Any] | None = None, *,
          env: str | None = None, method: str = "predilect", queries: int | None = None,
          seeds: int = 1, seed: int = 0, preset: str = "smoke", out: str | Path = "runs",
          quiet: bool = False, plot: bool = True) -> Result:
    """``predilect train``: one method at one budget (default: 400 or the preset's
    ``max_queries``), ``seeds`` seeds, as a sweep folder of one (method, budget)."""
    from predilect_jax.cli import commands

    argv = _common(config_or_settings, env, preset, seeds, seed, out, quiet, plot)
    argv += ["--method", method] + (["--queries", str(queries)] if queries is not None else [])
    args = _parse("train", argv)
    from predilect_jax.cli.argtypes import UsageError

    try:  # what cmd_train does before its sweep of one
        commands._check_common(args)
        if args.queries is None:
            args.queries = min(400, commands.run_config(args, "baseline", None).pref.max_queries)
    except UsageError as e:
        raise ConfigError(str(e)) from None
    args.methods, args.queries = [args.method], [args.queries]
    args.grid, args.resume, args.distributed, args.max_batch = None, None, False, None
    args.name = f"{args.env}-{args.method}"
    return _run(args)
