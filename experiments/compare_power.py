"""How often would `predilect compare` tell PREDILECT from the baseline? Its defaults chosen
from a many-seed sweep, not from one lucky run.

`predilect compare --queries N --seeds K` runs PREDILECT at N queries and the baseline at N,
2N and 4N over K seeds and prints the multiplier with its paired-bootstrap interval. One
sweep of many seeds (PREDILECT at each candidate N, the baseline at every N, 2N, 4N) holds
many disjoint K-seed blocks, each a compare a user could have run; this script scores every
candidate (N, K) by the share of its blocks whose interval's lower end is above 1, their
median multiplier, and the share whose two 95% return intervals are apart (the compare line's
verdict):

    python experiments/compare_power.py FOLDER [--seeds 5,8,10] [--json OUT]

FOLDER is a sweep (or a results folder with its summary.json) with methods
``predilect:N`` for each candidate N and ``baseline`` at N, 2N, 4N. A candidate whose budgets
the folder lacks is skipped, with a line saying so.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from predilect_jax.analysis.multiplier import multiplier_with_ci, sweep_finals  # noqa: E402
from predilect_jax.runs.summary import ci95  # noqa: E402


def blocks(seeds: list[int], k: int) -> list[list[int]]:
    """The seeds cut into consecutive disjoint blocks of ``k`` (a shorter rest dropped)."""
    return [seeds[i:i + k] for i in range(0, len(seeds) - k + 1, k)]


def score(finals: dict, n: int, k: int, boot: int = 1000) -> dict | None:
    """The candidate ``(n, k)`` over the folder's blocks of ``k`` seeds; None when a budget
    is missing."""
    budgets = [n, 2 * n, 4 * n]
    keys = [("predilect", n)] + [("baseline", q) for q in budgets]
    if any(key not in finals for key in keys):
        return None
    common = sorted(set.intersection(*(set(finals[key]) for key in keys)))
    rows = []
    for block in blocks(common, k):
        pred = np.asarray([finals[("predilect", n)][s] for s in block])
        base = np.asarray([[finals[("baseline", q)][s] for s in block] for q in budgets])
        m = multiplier_with_ci(budgets, base, pred, n, boot=boot)
        apart = abs(pred.mean() - base[0].mean()) > ci95(pred) + ci95(base[0])
        rows.append((m["multiplier"], m["multiplier_ci95"][0], bool(apart)))
    if not rows:
        return None
    mult, low, apart = map(np.asarray, zip(*rows))
    return {"queries": n, "seeds": k, "blocks": len(rows),
            "excludes_1": float((low > 1.0).mean()), "median_multiplier": float(np.median(mult)),
            "median_low": float(np.median(low)), "returns_apart": float(apart.mean())}


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder")
    ap.add_argument("--seeds", default="5,8,10", help="block sizes K (default: 5,8,10)")
    ap.add_argument("--json", default=None, help="write the rows to this file")
    args = ap.parse_args(argv)
    try:
        ks = [int(x) for x in args.seeds.split(",")]
    except ValueError:
        print(f"--seeds {args.seeds!r}: give block sizes as integers, e.g. 5,8,10", file=sys.stderr)
        return 2
    env, raw = sweep_finals(Path(args.folder))
    finals = {(m.split(":")[0], q): v for (m, q), v in raw.items()}
    cands = sorted(q for (m, q) in finals if m == "predilect")
    out = []
    print(f"{env}: share of K-seed compares whose multiplier interval excludes 1")
    print(f"{'N':>4} {'K':>3} {'blocks':>6} {'excl. 1':>8} {'median x':>9} {'median low':>10} "
          f"{'returns apart':>13}")
    for n in cands:
        for k in ks:
            r = score(finals, n, k)
            if r is None:
                print(f"{n:>4} {k:>3}  skipped: the folder lacks the baseline at {n}, {2 * n} "
                      f"or {4 * n}, or has fewer than {k} seeds")
                continue
            out.append({"env": env, **r})
            print(f"{n:>4} {k:>3} {r['blocks']:>6} {r['excludes_1']:>8.2f} "
                  f"{r['median_multiplier']:>9.2f} {r['median_low']:>10.2f} "
                  f"{r['returns_apart']:>13.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
