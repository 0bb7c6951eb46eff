"""The ``predilect`` argument parser: every command's options. The option types are in
``argtypes``, a run's options (each a setting of its config) in ``run_options``; the commands
themselves are in ``commands``, ``run_commands``, ``language_commands`` and
``feedback_commands``, and ``main`` is the entry point that dispatches to them."""

from __future__ import annotations

import argparse

from predilect_jax.cli.argtypes import UsageError, _csv, _float, _int, _positive_int
from predilect_jax.config import LEARNED_METHODS, METHOD_TABLE, TRUE_REWARD
from predilect_jax.config import env_names
from predilect_jax.cli.run_options import _add_run_options


# target's compare: half its preset's run (sessions every 5,000 steps still all fall in it);
# as often apart as the preset's full run, at half the time (experiments/results/compare/
# power-300/: 200 seeds of each)
COMPARE_STEPS = 50_000


def package_version() -> str:
    """The installed package's version (pyproject.toml's), or "unknown" outside an install."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("predilect-jax")
    except PackageNotFoundError:
        return "unknown (not installed)"


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise UsageError(message)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="predilect", description="PREDILECT preference-based RL in JAX.")
    p.add_argument("--version", action="version", version=f"predilect {package_version()}")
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
                        "feature, or names joined by +, e.g. human_distance+speed); the "
                        "few-label techniques reward_norm (0/1), label_noise (eps), bootstrap "
                        "(0/1), recent_segments (N, 0: all), explore (beta)")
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

    c = sub.add_parser("compare", help="PREDILECT against the preference-only baseline, side "
                                       "by side, and how many baseline queries one PREDILECT "
                                       "query is worth (by default on the target task)")
    _add_run_options(c, multi=True, preset="paper", seeds=30, env="target")
    next(a for a in c._actions if a.dest == "steps").help = (
        f"env steps per run (default: {COMPARE_STEPS:,} on target with the paper preset, half "
        "its run; the preset's otherwise)")
    c.add_argument("--queries", type=_positive_int("--queries", 1_000_000), default=10,
                   help="PREDILECT's query budget N (default: 10; on target, compares at 10 "
                        "queries tell PREDILECT from the baseline more often than at 15 or 25: "
                        "experiments/results/compare/power/)")
    c.add_argument("--baseline-at", type=_csv(int, "--baseline-at"), default=[1, 2],
                   metavar="MULTIPLES",
                   help="the baseline's budgets as multiples of N, from 1 (default: 1,2; "
                        "1,2,4 also measures a multiplier above 2)")
    c.add_argument("--ppo-true", action="store_true",
                   help="also run PPO on the true reward (the ceiling)")
    c.add_argument("--multiplier", action=argparse.BooleanOptionalAction, default=True,
                   help="also run the baseline at the larger budgets of --baseline-at and "
                        "print how many baseline queries one PREDILECT query is worth, with a "
                        "paired bootstrap interval (default: on; --no-multiplier runs the "
                        "budget alone)")

    rb = sub.add_parser("reward-bench", help="offline reward-learning bench: reward models "
                                             "trained on fixed segment pools, scored on "
                                             "held-out pairs (no RL)")
    _add_run_options(rb, multi=True, preset="paper", seeds=10, env="target", plots=False)
    rb.add_argument("--budgets", type=_csv(int, "--budgets"), default=[5, 10, 25, 50, 100, 200, 400],
                    help="comma-separated query budgets (default: 5,10,25,50,100,200,400)")
    rb.add_argument("--variants", type=_csv(str, "--variants"), default=None,
                    help="baseline, predilect (the defaults), paper-literal (the paper's "
                         "highlights), oracle (windows on the true reward), llm-only "
                         "(default: the first four; without paper-literal where the reward "
                         "head is linear, which its highlight form cannot use)")
    rb.add_argument("--pools", default="runs/pools", metavar="DIR",
                    help="cache of segment pools (made once per config; default: runs/pools)")
    rb.add_argument("--pool-fractions", type=_csv(float, "--pool-fractions"),
                    default=[0.0, 0.02, 0.05, 0.1, 0.25, 1.0],
                    help="points of PPO's training on the true reward (fractions of --steps) "
                         "whose policies fill the pool, beside uniform random actions")
    rb.add_argument("--pool-capacity", type=_positive_int("--pool-capacity", 4096), default=16,
                    help="segments per env and level (half the envs train, half are held out)")
    rb.add_argument("--test-pairs", type=_positive_int("--test-pairs", 1_000_000), default=2000,
                    help="held-out pairs scored per run (default: 2000)")
    rb.add_argument("--json", action="store_true", help="print the summary rows as JSON")

    from predilect_jax.cli.feedback_commands import add_commands

    add_commands(sub, _positive_int)

    ex = sub.add_parser("explain", help="turn an explanation into (feature, sentiment, value) "
                                       "triples, printed as JSON")
    ex.add_argument("text", help="the explanation, e.g. \"it avoided the humans but was slow\"")
    ex.add_argument("--env", default="social_nav",
                    help=f"task: {', '.join(env_names())} (default: social_nav)")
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
    e = sub.add_parser("evaluate", help="roll out finished (or stopped) runs again: true and "
                                        "learned return, features; videos")
    e.add_argument("folder", help="a sweep or train folder, or a folder written by export")
    e.add_argument("--run", type=_csv(str, "--run"), default=None, metavar="NAME[,NAME]",
                   help="runs to evaluate, by their names in the folder (e.g. "
                        "predilect-q200-s3; default: every run)")
    e.add_argument("--episodes", type=_positive_int("--episodes", 100_000), default=16,
                   help="episodes per run, in fresh envs, vmapped (default: 16)")
    e.add_argument("--seed", type=_int("--seed"), default=0,
                   help="evaluation seed: every run sees the same initial states (default: 0)")
    e.add_argument("--deterministic", action=argparse.BooleanOptionalAction, default=False,
                   help="act with the policy's mean (default: --no-deterministic, sampled "
                        "actions, as training measured its returns)")
    e.add_argument("--json", default=None, metavar="FILE",
                   help="also write the rows (per run and per group of seeds) as JSON")
    e.add_argument("--video", default=None, metavar="FILE",
                   help="render one episode of each selected run (.mp4, .webm, .gif or "
                        ".webp), run name, step, true and learned reward on each frame")
    e.add_argument("--side-by-side", action="store_true",
                   help="with --video and two runs: both in one frame, side by side")
    e.add_argument("--fps", type=_positive_int("--fps", 240), default=20,
                   help="video frames per second (default: 20)")
    e.add_argument("--quiet", action="store_true", help="no table (with --json)")

    x = sub.add_parser("export", help="write a run's policy and reward model (flax "
                                      "serialization and a JSON config) to a folder")
    x.add_argument("folder", help="a sweep or train folder")
    x.add_argument("--run", default=None, metavar="NAME",
                   help="the run to export (needed when the folder has more than one)")
    x.add_argument("--out", required=True, metavar="DIR",
                   help="new (or empty) folder to write; predilect_jax.load(DIR) reads it")
    return p
