"""``predilect compare``: PREDILECT against the preference-only baseline at one budget, side by
side, and how many baseline queries one PREDILECT query is worth."""

from __future__ import annotations

import sys

from predilect_jax.cli.argtypes import UsageError
from predilect_jax.cli.commands import _check_common, _sweep, run_config
from predilect_jax.cli.parser import COMPARE_STEPS
from predilect_jax.config import TRUE_REWARD


def cmd_compare(args) -> int:
    """A sweep of predilect at one budget N and the baseline at N times each of
    ``--baseline-at`` (at N alone with ``--no-multiplier``), plus ppo-true on request; then the
    two final returns at N side by side and PREDILECT's effective query multiplier with its
    interval. On target with the paper preset a run is ``COMPARE_STEPS`` env steps unless
    ``--steps`` says."""
    _check_common(args)
    n, at = args.queries, args.baseline_at
    if at[0] != 1 or any(b <= a for a, b in zip(at, at[1:])):
        raise UsageError(f"--baseline-at {','.join(map(str, at))}: give rising multiples of "
                         "N starting with 1, e.g. 1,2 or 1,2,4")
    if args.env == "target" and args.preset == "paper" and args.steps is None:
        args.steps = COMPARE_STEPS
    cap = run_config(args, "baseline", None).pref.max_queries
    wide = [q for q in ([a * n for a in at] if args.multiplier else [n]) if q <= cap] or [n]
    if args.multiplier and len(wide) < len(at):
        print(f"note: the baseline runs at {', '.join(map(str, wide))} queries only "
              f"(max_queries = {cap}; raise it with --max-queries for all of --baseline-at)",
              file=sys.stderr)
    args.queries = wide
    args.methods = [f"predilect:{n}", "baseline"] + ([TRUE_REWARD] if args.ppo_true else [])
    args.grid, args.resume, args.time_limit, args.distributed = None, None, None, False
    args.checkpoint_every, args.max_batch = 5, None
    args.name = f"{args.env}-compare"
    out = _sweep(args)
    rows = {(r["method"], r["queries"]): r for r in out["summary"]}
    print(compare_line(rows[("predilect", n)], rows[("baseline", n)]))
    if args.multiplier and out["complete"] and len(wide) > 1:
        from predilect_jax.analysis.multiplier import describe, sweep_multipliers

        for m in sweep_multipliers(out["folder"]):
            print(describe(m))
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
