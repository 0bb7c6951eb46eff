"""The ``predilect`` command line: the parser and the entry point. The option types are in
``argtypes``, a run's options (each a setting of its config) in ``run_options``; the commands
are in ``commands`` (training, sweeps, plots) and ``language.commands`` (explain, llm-eval);
``feedback.cli`` has the labelling study's."""

from __future__ import annotations

import argparse
import os
import sys

from predilect_jax.argtypes import (  # noqa: F401 - the option types, used here and re-exported
    UsageError, _check_out, _check_out_file, _csv, _float, _int, _positive_int, _sizes)
from predilect_jax.config import LEARNED_METHODS, METHOD_TABLE, TRUE_REWARD
from predilect_jax.run_options import (  # noqa: F401 - re-exported for the commands
    RUN_SETTINGS, _add_run_options, run_settings, setting_flag)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise UsageError(message)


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

    c = sub.add_parser("compare", help="PREDILECT against the preference-only baseline, side "
                                       "by side, and how many baseline queries one PREDILECT "
                                       "query is worth (by default on the target task)")
    _add_run_options(c, multi=True, preset="paper", seeds=5, env="target")
    c.add_argument("--queries", type=_positive_int("--queries", 1_000_000), default=25,
                   help="PREDILECT's query budget N (default: 25, where the query-efficiency "
                        "curves of target part; experiments/results/query-efficiency/)")
    c.add_argument("--ppo-true", action="store_true",
                   help="also run PPO on the true reward (the ceiling)")
    c.add_argument("--multiplier", action=argparse.BooleanOptionalAction, default=True,
                   help="also run the baseline at 2 and 4 times the budget and print how "
                        "many baseline queries one PREDILECT query is worth, with a paired "
                        "bootstrap interval (default: on; --no-multiplier runs the budget "
                        "alone)")

    rb = sub.add_parser("reward-bench", help="offline reward-learning bench: reward models "
                                             "trained on fixed segment pools, scored on "
                                             "held-out pairs (no RL)")
    _add_run_options(rb, multi=True, preset="paper", seeds=10, env="target")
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


def command(name: str):
    """The function that runs command ``name`` (imported on demand: ``--help`` stays fast)."""
    from predilect_jax import commands
    from predilect_jax.language import commands as language

    return {"train": commands.cmd_train, "sweep": commands.cmd_sweep,
            "compare": commands.cmd_compare, "plot": commands.cmd_plot,
            "merge": commands.cmd_merge, "reward-bench": commands.cmd_reward_bench,
            "explain": language.cmd_explain,
            "llm-eval": language.cmd_llm_eval, "feedback": commands.cmd_feedback}[name]


def _one_line(e: BaseException) -> tuple[str, int]:
    """(message, exit status) of an error that reached the top: 2 for bad input (a value, a
    file, a folder), 1 for anything else, which names its type and points to --debug."""
    from predilect_jax.checkpoint import CheckpointError
    from predilect_jax.config import ConfigError
    from predilect_jax.faults import DiskFullError, is_disk_full

    if isinstance(e, (ConfigError, CheckpointError)):
        text, status = str(e), 2
    elif isinstance(e, DiskFullError):
        text, status = str(e), 1
    elif is_disk_full(e):  # a write outside the sweep's own (a summary, a plot, a store)
        where = getattr(e, "filename", None) or "a write"
        text, status = (f"{where}: no space left on device; free some space and run the "
                        "command again"), 1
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
            from predilect_jax.language.commands import use_vocab_file

            use_vocab_file(args.vocab)
        return command(args.command)(args)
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




if __name__ == "__main__":  # run as the module itself, so its errors are the ones caught
    from predilect_jax.cli import main as _main

    sys.exit(_main())
