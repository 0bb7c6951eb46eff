"""The training commands of ``predilect``: train, sweep, compare, plot, merge, feedback."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from predilect_jax.cli.argtypes import UsageError, _check_out, check_option
from predilect_jax.cli.parser import build_parser
from predilect_jax.cli.run_options import run_settings, setting_flag
from predilect_jax.config import presets
from predilect_jax.config.fields import config_fields


def _setup_jax_cache() -> Path:
    """Persistent compilation cache (repeat runs skip most compilation); its folder."""
    cache = os.environ.get("JAX_COMPILATION_CACHE_DIR")
    if not cache:
        cache = str(Path.cwd() / ".cache" / "jax")
    import jax

    jax.config.update("jax_compilation_cache_dir", cache)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return Path(cache)


def _check_common(args) -> None:
    from predilect_jax.core import teacher

    check_option(args.env)  # one of ours or one's own (docs/your-own-env.md)
    if args.preset not in presets.PRESETS:
        raise UsageError(
            f"--preset {args.preset!r} is unknown; allowed: {', '.join(presets.PRESETS)}"
        )
    if args.explainer_noise not in teacher.EXPLAINER_NOISE:
        raise UsageError(f"--explainer-noise {args.explainer_noise!r} is unknown; allowed: "
                         f"{', '.join(teacher.EXPLAINER_NOISE)}")


def _check_warp() -> None:
    """``--physics warp`` needs warp-lang and a GPU (MuJoCo Warp's kernels also run on a CPU,
    slowly, which the tests use through ``envs.make``; training there is refused)."""
    import jax
    from envs.base import require_warp

    require_warp()
    if jax.default_backend() != "gpu":
        raise UsageError(f"--physics warp needs a GPU: jax's default backend here is "
                         f"{jax.default_backend()!r}; use --physics jax")


def run_config(args, method: str, queries: int | None):
    """The TrainConfig the options describe (``TrainConfig.from_settings`` of every setting
    given; ConfigError becomes UsageError)."""
    from predilect_jax.config import ConfigError, TrainConfig
    from envs.config import require_mjx_field

    _check_out(args.out)
    settings = run_settings(args)
    try:
        for path, value in settings.items():  # env settings: the message names the flag
            if path.startswith("env."):
                require_mjx_field(args.env, path.removeprefix("env."),
                                  f"{setting_flag(path)} {value}")
        if settings.get("env.physics") == "warp":
            _check_warp()
        cfg = TrainConfig.from_settings(args.env, args.preset, settings, method=method,
                                        queries=queries)
        from predilect_jax.core.external_envs import check_env

        check_env(cfg.env, dict(cfg.env_overrides))  # one traced step of an env of one's own
        return cfg
    except ConfigError as e:
        raise UsageError(str(e)) from None


def cmd_train(args) -> int:
    """One method, ``--seeds`` seeds: a sweep of one (method, budget), so its folder is a sweep
    folder that ``plot`` draws and ``sweep --resume`` continues."""
    from predilect_jax.config import METHODS

    _check_common(args)
    if args.method not in METHODS:
        raise UsageError(f"--method {args.method!r} is unknown; allowed: {', '.join(METHODS)}")
    if args.queries is None:
        args.queries = min(400, run_config(args, "baseline", None).pref.max_queries)
    args.methods, args.queries = [args.method], [args.queries]
    args.grid, args.resume, args.distributed, args.max_batch = None, None, False, None
    args.name = f"{args.env}-{args.method}"
    out = _sweep(args)
    (row,) = out["summary"]
    mean = row["final_return_mean"]
    print(f"mean final true return {'-' if mean is None else f'{mean:.2f}'} over "
          f"{row['seeds']} seed(s); results in {out['folder']}")
    return 0 if out["complete"] else 3


def _sweep_args() -> tuple[str, ...]:
    """The options a sweep records in sweep.json ("args") and reads back on resume: every run
    setting (by its option's dest), the generated config flags and the sweep's own options."""
    from predilect_jax.cli.run_options import RUN_SETTINGS

    build_parser()  # declares the run settings
    return ("env", "env_kwargs", "preset", "seeds", "seed", "methods", "queries", "checkpoint_every",
            "max_batch", "grid", *RUN_SETTINGS, *(f.dest for f in config_fields()))


def _recorded_args(folder: str, record: dict) -> argparse.Namespace:
    """A sweep's options as sweep.json recorded them, read back through the sweep parser so a
    damaged or hand-edited value gets the same one-line error as on the command line."""
    sweep = build_parser()._subparsers._group_actions[0].choices["sweep"]
    flags = {a.dest: a for a in sweep._actions if a.option_strings}
    argv = []
    for k in _sweep_args():
        v = record.get(k)
        if v is None or k not in flags:
            continue
        flag = flags[k].option_strings[0]
        if isinstance(flags[k], argparse.BooleanOptionalAction):
            if not isinstance(v, bool):
                raise UsageError(f"--resume {folder!r}: sweep.json records {k} = {v!r}; "
                                 "expected true or false")
            argv.append(flag if v else f"--no-{flag[2:]}")
        elif k == "grid":
            if not isinstance(v, list) or not all(isinstance(g, str) for g in v):
                raise UsageError(f"--resume {folder!r}: sweep.json records grid = {v!r}; "
                                 "expected a list of NAME=v1,v2 strings")
            for g in v:
                argv += [flag, g]
        elif isinstance(v, list):
            argv += [flag, ",".join(map(str, v))]
        elif isinstance(v, (dict, bool)):
            raise UsageError(f"--resume {folder!r}: sweep.json records {k} = {v!r}, not a "
                             f"value {flag} takes")
        else:
            argv += [flag, str(v)]
    try:
        return sweep.parse_args(argv)
    except UsageError as e:
        raise UsageError(f"--resume {folder!r}: sweep.json records a bad option: {e}") from None


def cmd_sweep(args) -> int:
    return 0 if _sweep(args)["complete"] else 3


def unspent_budget_note(cfg, methods) -> str | None:
    """One line when fewer feedback sessions fall inside the run than the budget is split
    over (the rest of every budget is never asked), else None."""
    from predilect_jax.config import method as method_row

    held = len(cfg.session_schedule())
    learns = any(method_row(m.split(":")[0]).learns_reward for m in methods)
    if not learns or held >= cfg.pref.num_sessions:
        return None
    return (f"note: only {held} of the {cfg.pref.num_sessions} feedback sessions fall inside "
            f"{cfg.num_chunks * cfg.steps_per_chunk:,} env steps (one every "
            f"{cfg.pref.session_interval:,}); each budget is spent only up to "
            f"{held}/{cfg.pref.num_sessions} of it. Lower --session-interval or raise --steps "
            "to spend it all")


def _sweep(args) -> dict:
    import dataclasses
    import json

    if args.resume:
        folder = Path(args.resume)
        from predilect_jax.config import ConfigError
        from predilect_jax.runs.summary import read_meta

        try:
            meta = read_meta(folder)
        except ConfigError as e:
            raise UsageError(f"--resume {args.resume!r}: {e}") from None
        if "merged_from" in meta:
            raise UsageError(f"--resume {args.resume!r}: a merged folder has no checkpoints; "
                             "resume its parts (listed in its sweep.json) and merge again")
        if "args" not in meta:
            raise UsageError(f"--resume {args.resume!r}: its sweep.json records no sweep "
                             "options ('args'); it was not started by predilect sweep")
        recorded = _recorded_args(args.resume, meta["args"])
        for k in _sweep_args():  # options added later keep their defaults for older folders
            if k in meta["args"]:
                setattr(args, k, getattr(recorded, k))
    _check_common(args)
    from predilect_jax.runs import results
    from predilect_jax.config import ConfigError
    from predilect_jax.runs.grid import (build_grid, check_methods, check_settings, parse_grid,
                                    pinned_budgets)
    from predilect_jax.runs.sweep import Sweep
    from predilect_jax.core.train import TrainConfig

    try:
        check_methods(args.methods)
        grid = parse_grid(args.grid)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    if args.queries is None:
        cap = run_config(args, "baseline", None).pref.max_queries
        args.queries = [100, 200, 400] if cap >= 400 else sorted({max(1, cap // 4),
                                                                   max(1, cap // 2), cap})
    cfg = run_config(args, "baseline", max(args.queries + pinned_budgets(args.methods)))
    try:
        specs = build_grid(args.methods, args.queries, args.seeds, cfg.pref.max_queries,
                           args.seed, grid)
        check_settings(cfg, specs)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    train_json = results.json_form(cfg)
    note = unspent_budget_note(cfg, args.methods)
    if note and not args.quiet:
        print(note, file=sys.stderr)
    if args.resume:
        try:  # options added since the sweep started are compared at their defaults
            recorded_cfg = TrainConfig.from_json(meta["train"])
        except ConfigError as e:
            raise UsageError(f"--resume {args.resume!r}: {e}") from None
        cfg = cfg.measured_as(recorded_cfg)
        train_json, recorded = results.json_form(cfg), results.json_form(recorded_cfg)
        if train_json != recorded:
            raise UsageError(f"--resume {args.resume!r}: the config this code builds from the "
                             "sweep's options differs from the one recorded in sweep.json "
                             "(the code changed); resume with the version that started it")
    if args.tensorboard:  # before any work: a missing package is one line
        from predilect_jax.runs.metrics_log import tensorboard_writer_class

        try:
            tensorboard_writer_class()
        except ConfigError as e:
            raise UsageError(str(e)) from None
    if args.distributed:
        import jax
        jax.distributed.initialize()
    cache = _setup_jax_cache()
    from predilect_jax.cli.display import SweepDisplay, compile_key, compiling_line, record_compile

    if not args.resume:
        folder = results.new_run_dir(args.out, args.name or f"{args.env}-sweep")
        meta = {"args": {k: getattr(args, k) for k in _sweep_args()}, "train": train_json,
                "env": args.env, "grid": [dataclasses.asdict(s) for s in specs],
                "steps_per_run": cfg.num_chunks * cfg.steps_per_chunk,
                "sessions_in_run": len(cfg.session_schedule()),
                "environment": results.environment_info()}
        results.write_json(folder / "sweep.json", meta)
    try:
        results.lock_folder(folder)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    # every check has passed: a bad input stays one line, and this comes before compiling
    key = compile_key(train_json, len(specs))
    print(compiling_line(args.command, cache, key), file=sys.stderr, flush=True)
    display = SweepDisplay(quiet=args.quiet, folder=folder)
    sweep = Sweep(cfg, specs, folder, meta, checkpoint_every=args.checkpoint_every,
                  max_batch=args.max_batch, progress=display, time_limit=args.time_limit,
                  tensorboard=args.tensorboard)
    with display:
        out = sweep.run()
    record_compile(cache, key, sweep.compile_seconds)
    display.end(out, time.time() - getattr(args, "started", time.time()),
                plot=not getattr(args, "no_plot", True))
    if args.tensorboard and not args.quiet:
        print(f"TensorBoard: tensorboard --logdir {folder / 'runs'}")
    return {**out, "folder": folder}


def cmd_plot(args) -> int:
    folder = Path(args.sweep_dir)
    from predilect_jax.analysis import plots
    from predilect_jax.config import ConfigError
    from predilect_jax.runs.summary import read_meta

    try:
        read_meta(folder)
    except ConfigError as e:
        raise UsageError(str(e)) from None

    if args.out:
        _check_out(args.out)
    try:
        written = plots.plot_sweep(folder, Path(args.out) if args.out else folder / "plots",
                                   smooth=args.smooth, metric=args.metric)
    except KeyError as e:
        raise UsageError(str(e.args[0])) from None
    except ConfigError as e:
        raise UsageError(str(e)) from None
    for p in written:
        print(p)
    return 0


def cmd_merge(args) -> int:
    from predilect_jax.config import ConfigError
    from predilect_jax.runs.summary import merge

    try:
        rows = merge(Path(args.out), [Path(p) for p in args.parts])
    except ConfigError as e:
        raise UsageError(str(e)) from None
    n = sum(r["seeds"] for r in rows)
    print(f"{n} runs from {len(args.parts)} folders merged into {args.out}; "
          f"summary in {Path(args.out) / 'summary.md'}")
    return 0


def cmd_reward_bench(args) -> int:
    """The offline reward-learning bench of one env (``reward_bench_run``)."""
    import json
    import shlex

    from predilect_jax.config import ConfigError
    from predilect_jax.analysis.reward_bench import VARIANTS

    _check_common(args)
    if args.variants is None:
        from predilect_jax.analysis.reward_bench import default_variants

        args.variants = default_variants(run_config(args, "baseline", None))
    bad = [v for v in args.variants if v not in VARIANTS]
    if bad:
        raise UsageError(f"--variants: unknown variant {bad[0]!r}; allowed: {', '.join(VARIANTS)}")
    if any(b <= 0 for b in args.budgets):
        raise UsageError(f"--budgets {','.join(map(str, args.budgets))}: every budget must be > 0")
    if any(not 0.0 <= f <= 1.0 for f in args.pool_fractions):
        raise UsageError(f"--pool-fractions {','.join(map(str, args.pool_fractions))}: each must "
                         "be in [0, 1]")
    cfg = run_config(args, "baseline", None)  # budgets are checked against max_queries
    _setup_jax_cache()
    from predilect_jax.analysis.reward_bench_run import run_bench

    say = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    command = "predilect " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    try:
        out = run_bench(cfg, args.variants, sorted(set(args.budgets)), args.seeds, args.seed,
                        Path(args.out), Path(args.pools), 0, args.pool_fractions,
                        args.pool_capacity, args.test_pairs, command, say)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    if args.json:
        print(json.dumps(out["summary"], indent=1))
    else:
        print((out["folder"] / "summary.md").read_text())
    return 0


def cmd_feedback(args) -> int:
    from predilect_jax.cli.feedback_commands import run

    return run(args, UsageError)


