"""The ``predilect`` command line: the parser, its option types and the entry point. The
commands are in ``commands`` (training, sweeps, plots) and ``language.commands`` (explain,
llm-eval); ``feedback.cli`` has the labelling study's."""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from predilect_jax.config import LEARNED_METHODS, METHOD_TABLE, TRUE_REWARD


class UsageError(Exception):
    """Bad command-line input; printed as a single ``error:`` line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise UsageError(message)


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


def _int(name):
    """An argparse type: an integer (the config's own check says which range is allowed)."""
    def parse(text):
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be an integer")
    return parse


def _sizes(name):
    """An argparse type: layer sizes, e.g. ``256,256``."""
    def parse(text):
        try:
            sizes = tuple(int(x) for x in text.split(",") if x.strip())
        except ValueError:
            sizes = ()
        if not sizes or min(sizes) <= 0 or max(sizes) > 1 << 16:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: layer sizes, positive "
                                             "integers up to 65536, e.g. 256,256")
        return sizes
    return parse


def _add_config_flags(t) -> None:
    """Every field of PPOConfig and PrefConfig as ``--ppo.FIELD`` / ``--pref.FIELD``, its help
    from the field's docstring; each overrides the preset (a short flag such as --num-envs,
    given too, wins)."""
    from predilect_jax.config.fields import config_fields

    g = t.add_argument_group("every PPO and preference-learning setting (default: the preset's)")
    for f in config_fields():
        kw = dict(dest=f.dest, default=None, help=f"{f.doc} (code default: {f.default!r})"
                  .replace("%", "%%"))
        if f.kind is bool:
            g.add_argument(f.flag, action=argparse.BooleanOptionalAction, **kw)
        else:
            kind = {int: _int, float: _float, tuple: _sizes}.get(f.kind)
            g.add_argument(f.flag, type=kind(f.flag) if kind else str,
                           metavar=f.kind.__name__.upper() if f.kind is not tuple else "SIZES",
                           **kw)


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
    _add_config_flags(t)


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


def command(name: str):
    """The function that runs command ``name`` (imported on demand: ``--help`` stays fast)."""
    from predilect_jax import commands
    from predilect_jax.language import commands as language

    return {"train": commands.cmd_train, "sweep": commands.cmd_sweep,
            "compare": commands.cmd_compare, "plot": commands.cmd_plot,
            "merge": commands.cmd_merge, "explain": language.cmd_explain,
            "llm-eval": language.cmd_llm_eval, "feedback": commands.cmd_feedback}[name]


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
