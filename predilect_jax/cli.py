"""The ``predilect`` command line."""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

from predilect_jax.config import LEARNED_METHODS, METHOD_TABLE, TRUE_REWARD


class UsageError(Exception):
    """Bad command-line input; printed as a single ``error:`` line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise UsageError(message)


def _setup_jax_cache() -> None:
    """Persistent compilation cache (repeat runs skip most compilation)."""
    cache = os.environ.get("JAX_COMPILATION_CACHE_DIR")
    if not cache:
        cache = str(Path.cwd() / ".cache" / "jax")
    import jax

    jax.config.update("jax_compilation_cache_dir", cache)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


_MAX_STEPS = 2**31 - 1  # env steps are counted in int32 on the device


def _positive_int(name, hi: int | None = None):
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be a positive integer")
        if v <= 0:
            raise argparse.ArgumentTypeError(f"{name} = {v}: must be a positive integer")
        if hi is not None and v > hi:
            raise argparse.ArgumentTypeError(f"{name} = {v}: must be an integer in [1, {hi}]")
        return v

    return parse


def _float(name, lo=float("-inf"), hi=float("inf"), lo_open=False):
    """An argparse type: a finite number in [lo, hi] (or (lo, hi] with ``lo_open``)."""
    def parse(text):
        left = "(" if lo_open else "["
        allowed = f"must be a finite number in {left}{lo:g}, {hi:g}]"
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: {allowed}") from None
        if not (math.isfinite(v) and (lo < v if lo_open else lo <= v) and v <= hi):
            raise argparse.ArgumentTypeError(f"{name} = {text}: {allowed}")
        return v

    return parse


def _check_out(path: str, option: str = "--out") -> None:
    """An output folder given on the command line must be a folder or not exist yet."""
    if Path(path).exists() and not Path(path).is_dir():
        raise UsageError(f"{option} {path!r}: exists and is not a folder")


def _check_out_file(path: str, option: str = "--out") -> None:
    """An output file given on the command line: not a folder, in a folder that exists."""
    if Path(path).is_dir():
        raise UsageError(f"{option} {path!r}: is a folder; give a file name")
    parent = Path(path).parent
    if not parent.is_dir():
        raise UsageError(f"{option} {path!r}: the folder {str(parent)!r} does not exist")


def _csv(kind, name):
    def parse(text):
        items = [x.strip() for x in text.split(",") if x.strip()]
        if not items:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: give a comma-separated list")
        if kind is int:
            try:
                values = [int(x) for x in items]
            except ValueError:
                raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be integers, e.g. 100,200")
            bad = [v for v in values if not 1 <= v <= 1_000_000]
            if bad:
                raise argparse.ArgumentTypeError(f"{name} = {text!r}: {bad[0]} is not in "
                                                 "[1, 1000000]")
            return values
        return items

    return parse


def _add_run_options(t, multi: bool, preset: str | None = None, seeds: int | None = None,
                     env: str = "reacher") -> None:
    """Options shared by ``train``, ``sweep`` and ``compare``."""
    preset = preset or ("paper" if multi else "smoke")
    t.add_argument("--env", default=env, help=f"environment name (default: {env})")
    t.add_argument("--preset", default=preset,
                   help=f"paper | paper-literal | smoke (default: {preset})")
    t.add_argument("--steps", type=_positive_int("--steps", _MAX_STEPS), default=None,
                   help="env steps per run (default: the preset's)")
    t.add_argument("--error-rate", type=_float("--error-rate", 0.0, 1.0), default=0.1,
                   help="simulated teacher's error rate, in [0, 1] (default: 0.1)")
    t.add_argument("--explainer-noise", default="none",
                   help="simulated explainer noise: none | llm (the paper's Table 4 rates)")
    t.add_argument("--alpha-plus", type=_float("--alpha-plus", 0.0), default=None, help="weight of L+ (predilect, llm-only)")
    t.add_argument("--alpha-minus", type=_float("--alpha-minus", 0.0), default=None, help="weight of L- (predilect, llm-only)")
    t.add_argument("--highlight-lambda", type=_float("--highlight-lambda", 0.0, 1.0, lo_open=True),
                   default=None, help="highlight window discount")
    t.add_argument("--highlight-form", default=None,
                   help="form of L+ and L-: paper (eq. 7 as printed), bounded (window against "
                        "its segment, softplus), bounded-scaled (the same on the preference "
                        "term's logit scale); docs/design.md")
    t.add_argument("--explainer", default=None,
                   help="simulated explainer: threshold (the paper's), comparative (what "
                        "separates the two segments), oracle (windows on the true reward)")
    t.add_argument("--highlight-length", type=_positive_int("--highlight-length", 1_000_000),
                   default=None,
                   help="highlight window length L (steps)")
    t.add_argument("--seeds", type=_positive_int("--seeds", 10_000),
                   default=seeds or (5 if multi else 1),
                   help="number of seeds, run together as one vmapped program")
    t.add_argument("--seed", type=int, default=0, help="first seed")
    t.add_argument("--num-envs", type=_positive_int("--num-envs", 1 << 20), default=None,
                   help="parallel envs per run (default: the preset's)")
    t.add_argument("--chunk", type=_positive_int("--chunk", 1 << 20), default=None,
                   help="PPO updates per compiled chunk (progress is drawn between chunks)")
    t.add_argument("--explain-features", type=_csv(str, "--explain-features"), default=None,
                   help="env features the simulated explainer may mention, comma-separated, "
                        "'paper' for the paper's or 'all' (default: all)")
    t.add_argument("--max-queries", type=_positive_int("--max-queries", 1_000_000),
                   default=None,
                   help="size of the query buffer, the largest allowed budget (default: the "
                        "preset's)")
    t.add_argument("--session-interval", type=_positive_int("--session-interval", _MAX_STEPS),
                   default=None,
                   help="env steps between feedback sessions (default: the preset's, 20k: "
                        "the paper's; the budget is spread over 10 sessions)")
    t.add_argument("--ensemble", type=_positive_int("--ensemble", 64), default=None,
                   help="reward-model ensemble members (default: the preset's, 1); an "
                        "ensemble lets `feedback queries --select disagreement` pick pairs")
    t.add_argument("--actor-out-scale", type=_float("--actor-out-scale", 0.0, lo_open=True),
                   default=None, metavar="S",
                   help="scale of the policy output layer's initial weights (default 1: "
                        "flax's init; 0.01 starts with action means near 0, like SB3)")
    # the choices are config.REWARD_INPUTS, spelled out so that building the parser imports no jax
    t.add_argument("--reward-input", choices=("obs-action", "obs"), default=None,
                   help="what the reward model sees (default: obs-action, the paper's)")
    t.add_argument("--reward-obs-norm", action=argparse.BooleanOptionalAction, default=None,
                   help="standardise the reward model's observations by the mean and std of "
                        "the labelled segments, renewed at every session (default: on; "
                        "--no-reward-obs-norm feeds them raw)")
    t.add_argument("--ls-iterations", type=_positive_int("--ls-iterations", 1000), default=None,
                   metavar="N",
                   help="MJX envs: cap the solver's line search at N iterations (default: the "
                        "model's own, 50); 4 steps a vmapped HalfCheetah grid 2.5x faster on a "
                        "GPU with the same physics to 1e-4 (docs/benchmarks.md)")
    t.add_argument("--out", default="runs", help="parent folder of the run folder")
    t.add_argument("--quiet", action="store_true", help="no progress display")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="predilect", description="PREDILECT preference-based RL in JAX.")
    p.add_argument("--debug", action="store_true",
                   help="show the full traceback of an error (also: anywhere on the line, or "
                        "PREDILECT_DEBUG=1)")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    t = sub.add_parser("train", help="train one experiment (several seeds vmapped)")
    _add_run_options(t, multi=False)
    t.add_argument("--method", default=TRUE_REWARD, help="training method: " + "; ".join(
        f"{m.name}: {m.about}" for m in METHOD_TABLE.values()) + f" (default: {TRUE_REWARD})")
    t.add_argument("--checkpoint-every", type=_positive_int("--checkpoint-every", 1_000_000),
                   default=5, help="chunks between checkpoints (default: 5); continue a stopped "
                                   "run with `predilect sweep --resume RUN_FOLDER`")
    t.add_argument("--time-limit", type=_float("--time-limit", 0.0, lo_open=True), default=None,
                   metavar="SECONDS",
                   help="stop cleanly (checkpoint written) before this much wall time; exit "
                        "status 3")
    t.add_argument("--queries", type=_positive_int("--queries", 1_000_000), default=None,
                   help="query budget per run for learned-reward methods (default: 400, "
                        "or the preset's max_queries if smaller)")

    w = sub.add_parser("sweep", help="methods x budgets x seeds as one compiled program")
    _add_run_options(w, multi=True)
    w.add_argument("--methods", type=_csv(str, "--methods"),
                   default=[*LEARNED_METHODS, TRUE_REWARD],
                   help="comma-separated; METHOD runs every budget of --queries, "
                        "METHOD:QUERIES only that one, e.g. predilect:200,baseline:400 "
                        "(default: baseline,predilect,llm-only,ppo-true)")
    w.add_argument("--queries", type=_csv(int, "--queries"), default=None,
                   help="comma-separated budgets (default: 100,200,400, or a quarter, half "
                        "and all of the preset's max_queries if that is smaller)")
    w.add_argument("--grid", action="append", default=None, metavar="NAME=v1,v2,...",
                   help="cross the runs with every value of a dynamic setting (repeatable; "
                        "one compilation for the whole grid): alpha, alpha_plus, alpha_minus, "
                        "lambda, highlight_form, explainer, explainer_noise, error_rate, "
                        "features (paper: the paper's explained features, all: every env "
                        "feature, or names joined by +, e.g. human_distance+speed)")
    w.add_argument("--checkpoint-every", type=_positive_int("--checkpoint-every", 1_000_000),
                   default=5,
                   help="chunks between checkpoints (default: 5; always at the end)")
    w.add_argument("--max-batch", type=_positive_int("--max-batch", 1_000_000), default=None,
                   help="at most this many runs per compiled batch (default: as memory allows)")
    w.add_argument("--resume", default=None, metavar="SWEEP_DIR",
                   help="continue the sweep in SWEEP_DIR from its last good checkpoint")
    w.add_argument("--time-limit", type=_float("--time-limit", 0.0, lo_open=True), default=None,
                   metavar="SECONDS",
                   help="stop cleanly (checkpoint written) before this much wall time has "
                        "passed; exit status 3; continue with --resume")
    w.add_argument("--name", default=None, help="sweep folder name prefix (default: ENV-sweep)")
    w.add_argument("--distributed", action="store_true",
                   help="call jax.distributed.initialize() first (multi-host runs)")

    c = sub.add_parser("compare", help="PREDILECT against the preference-only baseline at one "
                                       "budget, side by side (by default on the target task: "
                                       "about two minutes on a 2-core CPU)")
    _add_run_options(c, multi=True, preset="paper", seeds=3, env="target")
    c.add_argument("--queries", type=_positive_int("--queries", 1_000_000), default=100,
                   help="query budget of both methods (default: 100)")
    c.add_argument("--ppo-true", action="store_true",
                   help="also run PPO on the true reward (the ceiling)")

    from predilect_jax.feedback.cli import add_commands

    add_commands(sub, _positive_int)

    ex = sub.add_parser("explain", help="turn an explanation into (feature, sentiment, value) "
                                       "triples, printed as JSON")
    ex.add_argument("text", help="the explanation, e.g. \"it avoided the humans but was slow\"")
    ex.add_argument("--env", default="social_nav", help="task (env name; default: social_nav)")
    ex.add_argument("--backend", default="offline", help="offline | openai (default: offline)")
    ex.add_argument("--cache", default=None, metavar="DIR",
                    help="store and replay answers in DIR (keyed by prompt, model, settings)")
    ex.add_argument("--features", type=_csv(str, "--features"), default=None,
                    metavar="NAME,NAME",
                    help="the task's features to ask about, under your own names (e.g. "
                         "'x-axis velocity,action magnitude'); triples come back under them "
                         "(default: all, by the project's names)")
    ex.add_argument("--vocab", default=None, metavar="FILE",
                    help="a TOML or JSON file of words for the tasks' features, or a new task's "
                         "features (docs/language.md)")

    ev = sub.add_parser("llm-eval", help="score a language backend on labelled explanations")
    ev.add_argument("--data", required=True, help="JSONL file of labelled explanations")
    ev.add_argument("--backend", default="offline", help="offline | openai (default: offline)")
    ev.add_argument("--out", default=None, help="write predictions here (JSONL)")
    ev.add_argument("--cache", default=None, metavar="DIR", help="answer cache folder")
    ev.add_argument("--json", action="store_true", help="print the scores as JSON")
    ev.add_argument("--allow-skips", action="store_true",
                    help="exit 0 even when lines were skipped (they still count as found "
                         "nothing; by default any skipped line makes the exit status 1)")
    ev.add_argument("--vocab", default=None, metavar="FILE",
                    help="a TOML or JSON file of words for the tasks' features, or a new task's "
                         "features (docs/language.md)")

    mg = sub.add_parser("merge", help="join sweep folders that ran parts of one grid")
    mg.add_argument("out", help="the new merged sweep folder (must not exist, or be empty)")
    mg.add_argument("parts", nargs="+", metavar="SWEEP_DIR",
                    help="finished sweep folders of one config with disjoint runs, e.g. "
                         "--seed 0 --seeds 5 and --seed 5 --seeds 5")
    pl = sub.add_parser("plot", help="learning curves and return vs queries of a sweep")
    pl.add_argument("sweep_dir", help="a folder made by predilect sweep (may still be running)")
    pl.add_argument("--out", default=None, help="folder for the figures (default: SWEEP_DIR/plots)")
    pl.add_argument("--metric", default="episode_return",
                    help="metrics.csv column to draw (default: episode_return, the true return; "
                         "e.g. social_gain, reward_accuracy)")
    pl.add_argument("--smooth", type=_positive_int("--smooth", 1_000_000), default=None,
                    help="moving-average window in updates (default: 2%% of the run)")
    return p


def _check_common(args) -> None:
    import envs
    from predilect_jax import presets, teacher

    if args.env not in envs.names():
        raise UsageError(f"--env {args.env!r} is unknown; allowed: {', '.join(envs.names())}")
    if args.preset not in presets.PRESETS:
        raise UsageError(
            f"--preset {args.preset!r} is unknown; allowed: {', '.join(presets.PRESETS)}"
        )
    if args.explainer_noise not in teacher.EXPLAINER_NOISE:
        raise UsageError(f"--explainer-noise {args.explainer_noise!r} is unknown; allowed: "
                         f"{', '.join(teacher.EXPLAINER_NOISE)}")


def build_config(args, method: str, default_queries: int | None):
    """The TrainConfig the options describe (validated; ConfigError becomes UsageError)."""
    import dataclasses

    import envs
    from predilect_jax import presets
    from predilect_jax.config import ConfigError
    from predilect_jax.train import TrainConfig

    _check_out(args.out)
    try:
        cfg = TrainConfig.from_preset(args.env, args.preset, method=method,
                                      error_rate=args.error_rate,
                                      explainer_noise=args.explainer_noise)
        pref = cfg.pref
        if args.max_queries:
            pref = dataclasses.replace(pref, max_queries=args.max_queries)
        if default_queries and default_queries > pref.max_queries:
            raise ConfigError(f"queries = {default_queries}: must be in [1, max_queries = "
                              f"{pref.max_queries}] (raise it with --max-queries)")
        if args.highlight_length:
            pref = dataclasses.replace(pref, highlight_length=args.highlight_length)
        if args.ensemble:
            pref = dataclasses.replace(pref, ensemble=args.ensemble)
        if args.session_interval:
            pref = dataclasses.replace(pref, session_interval=args.session_interval)
        if args.reward_input:
            pref = dataclasses.replace(pref, reward_input=args.reward_input)
        if args.reward_obs_norm is not None:
            pref = dataclasses.replace(pref, reward_obs_norm=args.reward_obs_norm)
        cfg = dataclasses.replace(cfg, pref=pref,
                                  queries=default_queries or min(400, pref.max_queries))
        for opt, field in (("alpha_plus", "alpha_plus"), ("alpha_minus", "alpha_minus"),
                           ("highlight_lambda", "highlight_lambda"),
                           ("highlight_form", "highlight_form"), ("explainer", "explainer_mode")):
            if getattr(args, opt) is not None:
                cfg = dataclasses.replace(cfg, **{field: getattr(args, opt)})
        if args.explain_features:
            cfg = dataclasses.replace(cfg, explain_features=presets.explain_features(
                args.env, args.explain_features))
            cfg.explainer_mask()
        if args.steps:
            cfg = dataclasses.replace(cfg, total_steps=args.steps)
        if args.num_envs:
            cfg = dataclasses.replace(cfg, ppo=dataclasses.replace(cfg.ppo, num_envs=args.num_envs))
        if args.actor_out_scale is not None:
            cfg = dataclasses.replace(cfg, ppo=dataclasses.replace(
                cfg.ppo, actor_out_scale=args.actor_out_scale))
        if args.ls_iterations is not None:
            envs.require_mjx(args.env, f"--ls-iterations {args.ls_iterations}")
            cfg = cfg.with_env(ls_iterations=args.ls_iterations)
        if args.chunk:
            cfg = dataclasses.replace(cfg, updates_per_chunk=args.chunk)
        else:  # about 20 progress points per run
            per_update = cfg.ppo.batch_size
            cfg = dataclasses.replace(
                cfg, updates_per_chunk=max(1, cfg.total_steps // (20 * per_update))
            )
        cfg.validate()
    except ConfigError as e:
        raise UsageError(str(e)) from None
    return cfg


def cmd_train(args) -> int:
    """One method, ``--seeds`` seeds: a sweep of one (method, budget), so its folder is a sweep
    folder that ``plot`` draws and ``sweep --resume`` continues."""
    from predilect_jax.config import METHODS

    _check_common(args)
    if args.method not in METHODS:
        raise UsageError(f"--method {args.method!r} is unknown; allowed: {', '.join(METHODS)}")
    if args.queries is None:
        args.queries = min(400, build_config(args, "baseline", None).pref.max_queries)
    args.methods, args.queries = [args.method], [args.queries]
    args.grid, args.resume, args.distributed, args.max_batch = None, None, False, None
    args.name = f"{args.env}-{args.method}"
    out = _sweep(args)
    (row,) = out["summary"]
    mean = row["final_return_mean"]
    print(f"mean final true return {'-' if mean is None else f'{mean:.2f}'} over "
          f"{row['seeds']} seed(s); results in {out['folder']}")
    return 0 if out["complete"] else 3


_SWEEP_ARGS = ("env", "preset", "steps", "error_rate", "explainer_noise", "alpha_plus",
               "alpha_minus", "highlight_lambda", "highlight_length", "seeds", "seed",
               "num_envs", "chunk", "methods", "queries", "checkpoint_every", "max_batch",
               "max_queries", "explain_features", "ensemble", "session_interval",
               "reward_input", "reward_obs_norm", "actor_out_scale", "ls_iterations", "grid",
               "highlight_form", "explainer")


def _recorded_args(folder: str, record: dict) -> argparse.Namespace:
    """A sweep's options as sweep.json recorded them, read back through the sweep parser so a
    damaged or hand-edited value gets the same one-line error as on the command line."""
    sweep = build_parser()._subparsers._group_actions[0].choices["sweep"]
    flags = {a.dest: a for a in sweep._actions if a.option_strings}
    argv = []
    for k in _SWEEP_ARGS:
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


def cmd_compare(args) -> int:
    """A sweep of baseline and predilect at one budget (plus ppo-true on request), then the
    two final returns side by side."""
    _check_common(args)
    args.queries = [args.queries]
    args.methods = ["baseline", "predilect"] + ([TRUE_REWARD] if args.ppo_true else [])
    args.grid, args.resume, args.time_limit, args.distributed = None, None, None, False
    args.checkpoint_every, args.max_batch = 5, None
    args.name = f"{args.env}-compare"
    out = _sweep(args)
    rows = {r["method"]: r for r in out["summary"]}
    print(compare_line(rows["predilect"], rows["baseline"]))
    return 0 if out["complete"] else 3


def compare_line(pred: dict, base: dict) -> str:
    """One line: PREDILECT's and the baseline's final true return (summary rows) and their
    difference; the intervals are the rows' 95% CIs over seeds (none with one seed)."""
    d = pred["final_return_mean"] - base["final_return_mean"]
    ci_p, ci_b = pred["final_return_ci95"], base["final_return_ci95"]
    if ci_p is None or ci_b is None:
        verdict = "one seed, no intervals"
    elif abs(d) > ci_p + ci_b:
        verdict = f"PREDILECT {'higher' if d > 0 else 'lower'}, the 95% intervals apart"
    else:
        verdict = "the 95% intervals overlap"
    pm = lambda ci: "" if ci is None else f" ± {ci:.2f}"  # noqa: E731
    return (f"PREDILECT {pred['final_return_mean']:.2f}{pm(ci_p)} vs baseline "
            f"{base['final_return_mean']:.2f}{pm(ci_b)} ({pred['queries']} queries, "
            f"{pred['seeds']} seeds): difference {d:+.2f}, {verdict}")


def _sweep(args) -> dict:
    import dataclasses
    import json

    if args.resume:
        folder = Path(args.resume)
        from predilect_jax.config import ConfigError
        from predilect_jax.summary import read_meta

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
        for k in _SWEEP_ARGS:  # options added later keep their defaults for older folders
            if k in meta["args"]:
                setattr(args, k, getattr(recorded, k))
    _check_common(args)
    from predilect_jax import results
    from predilect_jax.config import ConfigError
    from predilect_jax.grid import (build_grid, check_methods, check_settings, parse_grid,
                                    pinned_budgets)
    from predilect_jax.sweep import Sweep
    from predilect_jax.train import TrainConfig

    try:
        check_methods(args.methods)
        grid = parse_grid(args.grid)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    if args.queries is None:
        cap = build_config(args, "baseline", None).pref.max_queries
        args.queries = [100, 200, 400] if cap >= 400 else sorted({max(1, cap // 4),
                                                                   max(1, cap // 2), cap})
    cfg = build_config(args, "baseline", max(args.queries + pinned_budgets(args.methods)))
    try:
        specs = build_grid(args.methods, args.queries, args.seeds, cfg.pref.max_queries,
                           args.seed, grid)
        check_settings(cfg, specs)
    except ConfigError as e:
        raise UsageError(str(e)) from None
    train_json = results.json_form(cfg)
    if args.resume:
        try:  # options added since the sweep started are compared at their defaults
            recorded = results.json_form(TrainConfig.from_json(meta["train"]))
        except ConfigError as e:
            raise UsageError(f"--resume {args.resume!r}: {e}") from None
        if train_json != recorded:
            raise UsageError(f"--resume {args.resume!r}: the config this code builds from the "
                             "sweep's options differs from the one recorded in sweep.json "
                             "(the code changed); resume with the version that started it")
    if args.distributed:
        import jax

        jax.distributed.initialize()
    _setup_jax_cache()
    from predilect_jax.display import SweepDisplay

    if not args.resume:
        folder = results.new_run_dir(args.out, args.name or f"{args.env}-sweep")
        meta = {"args": {k: getattr(args, k) for k in _SWEEP_ARGS}, "train": train_json,
                "env": args.env, "grid": [dataclasses.asdict(s) for s in specs],
                "steps_per_run": cfg.num_chunks * cfg.steps_per_chunk,
                "environment": results.environment_info()}
        results.write_json(folder / "sweep.json", meta)
    display = SweepDisplay(quiet=args.quiet, folder=folder)
    sweep = Sweep(cfg, specs, folder, meta, checkpoint_every=args.checkpoint_every,
                  max_batch=args.max_batch, progress=display, time_limit=args.time_limit)
    with display:
        out = sweep.run()
    display.final(out["summary"], out["timing"])
    return {**out, "folder": folder}


def _use_vocab(path: str | None) -> None:
    from predilect_jax.language.vocab import VocabError, load_vocab, use_vocab

    try:
        use_vocab(load_vocab(path) if path else None, source=path or "vocab")
    except VocabError as e:
        raise UsageError(str(e)) from None


def _backend(args):
    from predilect_jax.language.backends import BACKENDS, make_backend

    if args.backend not in BACKENDS:
        raise UsageError(f"--backend {args.backend!r} is unknown; allowed: {', '.join(BACKENDS)}")
    if args.cache:
        _check_out(args.cache, "--cache")
    return make_backend(args.backend, cache_dir=args.cache)


def cmd_explain(args) -> int:
    import json

    import envs
    from predilect_jax.language.registry import task_language

    if args.env not in envs.names():
        raise UsageError(f"--env {args.env!r} is unknown; allowed: {', '.join(envs.names())}")
    try:
        task = task_language(args.env).with_features(args.features, None)
    except KeyError as e:
        raise UsageError(f"--features: {e.args[0]}" if args.features else str(e.args[0])) from None
    triples, diag = _backend(args).explain(args.text, task)
    print(json.dumps({"task": args.env, "text": args.text,
                      "triples": [t.as_dict() for t in triples], "diagnostics": diag}, indent=2))
    return 0


def cmd_llm_eval(args) -> int:
    import json

    from predilect_jax.language.evaluate import evaluate

    path = Path(args.data)
    if not path.is_file():
        raise UsageError(f"--data {args.data!r}: no such file")
    if args.out:
        _check_out_file(args.out)
    backend = _backend(args)
    with open(path, encoding="utf-8", errors="replace") as f:
        scores, preds, errors = evaluate(f, backend)
    for e in errors:
        print(f"{path}:{e['line']}: skipped: {e['reason']}", file=sys.stderr)
    if args.out:
        with open(args.out, "w") as f:
            for p in preds:
                f.write(json.dumps(p) + "\n")
    if args.json:
        print(json.dumps({**scores, "skipped_lines": errors}, indent=2))
    else:
        print(_eval_headline(scores, args.backend))
        pct = lambda v: "-" if v is None else f"{100 * v:.2f}%"  # noqa: E731
        print("| task | items | feature accuracy | feature false positives | sentiment accuracy "
              "| magnitude accuracy | exact-triple recall | exact items |")
        print("|---|---|---|---|---|---|---|---|")
        rows = [("all", scores)] + (list(scores["per_task"].items())
                                    if len(scores["per_task"]) > 1 else [])
        for name, s in rows:
            print(f"| {name} | {s['items']} | {pct(s['feature_accuracy'])} | "
                  f"{pct(s['feature_false_positive_rate'])} | "
                  f"{pct(s['sentiment_accuracy'])} | {pct(s['magnitude_accuracy'])} | "
                  f"{pct(s['exact_triple_recall'])} | {pct(s['exact_item_accuracy'])} |")
    if not scores["items"]:
        return 1
    return 1 if scores["skipped"] and not args.allow_skips else 0


def _eval_headline(scores: dict, backend: str) -> str:
    """``M items: N scored, K skipped (reasons)``: what the scores below count."""
    line = (f"{scores['items']} items, backend {backend}: {scores['lines']} scored, "
            f"{scores['skipped']} skipped")
    if scores["skipped"]:
        kinds = list(scores["skip_reasons"].items())
        shown = "; ".join(f"{n} x {k}" for k, n in kinds[:3])
        more = f"; {len(kinds) - 3} more kinds" if len(kinds) > 3 else ""
        line += f" ({shown}{more}), counted as found nothing"
    if scores["backend_errors"]:
        line += f"; {scores['backend_errors']} backend errors, counted as found nothing"
    return line


def cmd_plot(args) -> int:
    folder = Path(args.sweep_dir)
    from predilect_jax import plots
    from predilect_jax.config import ConfigError
    from predilect_jax.summary import read_meta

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
    from predilect_jax.summary import merge

    try:
        rows = merge(Path(args.out), [Path(p) for p in args.parts])
    except ConfigError as e:
        raise UsageError(str(e)) from None
    n = sum(r["seeds"] for r in rows)
    print(f"{n} runs from {len(args.parts)} folders merged into {args.out}; "
          f"summary in {Path(args.out) / 'summary.md'}")
    return 0


def cmd_feedback(args) -> int:
    from predilect_jax.feedback.cli import run

    return run(args, UsageError)


def _one_line(e: BaseException) -> tuple[str, int]:
    """(message, exit status) of an error that reached the top: 2 for bad input (a value, a
    file, a folder), 1 for anything else, which names its type and points to --debug."""
    from predilect_jax.checkpoint import CheckpointError
    from predilect_jax.config import ConfigError

    if isinstance(e, (ConfigError, CheckpointError)):
        text, status = str(e), 2
    elif isinstance(e, OSError) and e.filename is not None:
        text, status = f"{e.filename}: {e.strerror or e}", 2
    else:
        text, status = (f"{type(e).__name__}: {e} (unexpected; rerun with --debug for the "
                        "traceback)"), 1
    text = " ".join(text.split())
    return (text if len(text) <= 600 else text[:597] + "..."), status


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv or os.environ.get("PREDILECT_DEBUG", "") not in ("", "0")
    argv = [a for a in argv if a != "--debug"]
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        if hasattr(args, "vocab"):  # also clears one an earlier in-process call loaded
            _use_vocab(args.vocab)
        return {"train": cmd_train, "sweep": cmd_sweep, "compare": cmd_compare,
                "plot": cmd_plot, "merge": cmd_merge, "explain": cmd_explain,
                "llm-eval": cmd_llm_eval, "feedback": cmd_feedback}[args.command](args)
    except UsageError as e:
        print(f"predilect: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("predilect: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`, which stopped reading
        sys.stderr.close()
        return 0
    except Exception as e:  # noqa: BLE001 - the one place every other error becomes a line
        if debug:
            raise
        text, status = _one_line(e)
        print(f"predilect: error: {text}", file=sys.stderr)
        return status


if __name__ == "__main__":
    sys.exit(main())
