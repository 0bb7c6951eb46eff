"""How often would `predilect compare` tell PREDILECT from the baseline? Its defaults chosen
from many-seed sweeps, not from one lucky run.

`predilect compare --queries N --seeds K` runs PREDILECT at N queries and the baseline at N
and 2N over K seeds and prints the multiplier with its paired-bootstrap interval. One sweep of
many seeds (PREDILECT at each candidate N, the baseline at its multiples of N) holds many
disjoint K-seed blocks, each a compare a user could have run; this script scores every
candidate (N, K) by the share of its blocks whose interval's lower end is above 1, their
median multiplier, and the share whose two 95% return intervals are apart (the compare line's
verdict); with ``--subsets R``, also by the share of R random K-seed subsets:

    python experiments/compare_power.py FOLDER [--seeds 5,8,10] [--budgets 1,2]
        [--subsets R] [--json OUT]

FOLDER is a sweep (or a results folder with its summary.json) with methods
``predilect:N`` for each candidate N and ``baseline`` at N times each of ``--budgets``. A
candidate whose budgets the folder lacks is skipped, with a line saying so.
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


def _multiplier(finals: dict, n: int, budgets: list[int], seeds, boot: int):
    pred = np.asarray([finals[("predilect", n)][s] for s in seeds])
    base = np.asarray([[finals[("baseline", q)][s] for s in seeds] for q in budgets])
    m = multiplier_with_ci(budgets, base, pred, n, boot=boot)
    apart = abs(pred.mean() - base[0].mean()) > ci95(pred) + ci95(base[0])
    return m["multiplier"], m["multiplier_ci95"][0], bool(apart)


def score(finals: dict, n: int, k: int, boot: int = 1000, factors: tuple[int, ...] = (1, 2, 4),
          subsets: int = 0, seed: int = 0) -> dict | None:
    """The candidate ``(n, k)`` over the folder's blocks of ``k`` seeds, the baseline at
    ``n`` times each of ``factors``; None when a budget is missing. ``subsets`` > 0 also
    scores that many random ``k``-seed subsets (drawn without replacement, generator
    ``seed``): more compares than the disjoint blocks give, though not independent ones."""
    budgets = [f * n for f in factors]
    keys = [("predilect", n)] + [("baseline", q) for q in budgets]
    if any(key not in finals for key in keys):
        return None
    common = sorted(set.intersection(*(set(finals[key]) for key in keys)))
    rows = [_multiplier(finals, n, budgets, block, boot) for block in blocks(common, k)]
    if not rows:
        return None
    mult, low, apart = map(np.asarray, zip(*rows))
    out = {"queries": n, "seeds": k, "budgets": budgets, "blocks": len(rows),
           "excludes_1": float((low > 1.0).mean()), "median_multiplier": float(np.median(mult)),
           "median_low": float(np.median(low)), "returns_apart": float(apart.mean())}
    if subsets:
        rng = np.random.default_rng(seed)
        lows = [_multiplier(finals, n, budgets, rng.choice(common, k, replace=False), boot)[1]
                for _ in range(subsets)]
        out.update(subsets=subsets, subsets_excludes_1=float((np.asarray(lows) > 1.0).mean()))
    return out


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder")
    ap.add_argument("--seeds", default="5,8,10", help="block sizes K (default: 5,8,10)")
    ap.add_argument("--budgets", default="1,2",
                    help="the baseline's budgets as multiples of N (default: 1,2, as compare)")
    ap.add_argument("--subsets", type=int, default=0,
                    help="also score this many random K-seed subsets (default: 0, none)")
    ap.add_argument("--json", default=None, help="write the rows to this file")
    args = ap.parse_args(argv)
    try:
        ks = [int(x) for x in args.seeds.split(",")]
    except ValueError:
        print(f"--seeds {args.seeds!r}: give block sizes as integers, e.g. 5,8,10", file=sys.stderr)
        return 2
    try:
        factors = tuple(int(x) for x in args.budgets.split(","))
        if not factors or factors[0] != 1 or any(f < 1 for f in factors):
            raise ValueError
    except ValueError:
        print(f"--budgets {args.budgets!r}: give multiples of N starting with 1, e.g. 1,2,4",
              file=sys.stderr)
        return 2
    env, raw = sweep_finals(Path(args.folder))
    finals = {(m.split(":")[0], q): v for (m, q), v in raw.items()}
    cands = sorted(q for (m, q) in finals if m == "predilect")
    out = []
    print(f"{env}: share of K-seed compares whose multiplier interval excludes 1")
    print(f"{'N':>4} {'K':>3} {'blocks':>6} {'excl. 1':>8} {'median x':>9} {'median low':>10} "
          f"{'returns apart':>13}" + (f" {'subsets excl. 1':>15}" if args.subsets else ""))
    for n in cands:
        for k in ks:
            r = score(finals, n, k, factors=factors, subsets=args.subsets)
            if r is None:
                print(f"{n:>4} {k:>3}  skipped: the folder lacks the baseline at one of "
                      f"{', '.join(str(f * n) for f in factors)}, or has fewer than {k} seeds")
                continue
            out.append({"env": env, **r})
            print(f"{n:>4} {k:>3} {r['blocks']:>6} {r['excludes_1']:>8.2f} "
                  f"{r['median_multiplier']:>9.2f} {r['median_low']:>10.2f} "
                  f"{r['returns_apart']:>13.2f}"
                  + (f" {r['subsets_excludes_1']:>15.2f}" if args.subsets else ""))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
