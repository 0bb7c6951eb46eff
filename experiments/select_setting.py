"""Applies the selection rule of ``experiments/results/selection/README.md`` to selection
folders (``experiments/selection.py``, one per env) and prints the chosen setting.

    python experiments/select_setting.py SEL_DIR_ENV1 SEL_DIR_ENV2 [--shell]

Prints a table of PREDILECT-200's mean final return and rank per env and setting, then the
chosen setting; ``--shell`` prints only ``FORM=... EXPLAINER=... FEATURES=...``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from scipy.stats import rankdata

# simpler first: the tie-break order of the rule
SIMPLER = {"explainer": ("threshold", "comparative"),
           "highlight_form": ("paper", "bounded", "bounded-scaled"),
           "features": ("paper", "all")}
KEYS = ("highlight_form", "explainer", "features")


def candidates(rows: list[dict]) -> dict[tuple, float]:
    """Mean final return of the selectable PREDILECT-200 settings of one summary."""
    out = {}
    for r in rows:
        if r["method"] != "predilect" or r["queries"] != 200 or r.get("explainer") == "oracle":
            continue
        if r["final_return_mean"] is None:
            raise SystemExit(f"{r}: no final return (unfinished run?)")
        out[tuple(r[k] for k in KEYS)] = r["final_return_mean"]
    return out


def choose(per_env: dict[str, dict[tuple, float]]) -> tuple[tuple, dict]:
    settings = sorted(set.intersection(*(set(c) for c in per_env.values())))
    ranks = {}
    for env, c in per_env.items():
        r = rankdata([-c[s] for s in settings], method="average")
        ranks[env] = dict(zip(settings, r))
    mean_rank = {s: sum(ranks[e][s] for e in per_env) / len(per_env) for s in settings}

    def simplicity(s):
        return tuple(SIMPLER[k].index(v) for k, v in zip(("explainer", "highlight_form",
                                                           "features"), (s[1], s[0], s[2])))

    best = min(settings, key=lambda s: (mean_rank[s], simplicity(s)))
    return best, {"ranks": ranks, "mean_rank": mean_rank}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--shell", action="store_true")
    a = ap.parse_args(argv)
    per_env = {}
    for f in map(Path, a.folders):
        meta = json.loads((f / "sweep.json").read_text())
        per_env[meta["env"]] = candidates(json.loads((f / "summary.json").read_text()))
    best, info = choose(per_env)
    if a.shell:
        print(f"FORM={best[0]} EXPLAINER={best[1]} FEATURES={best[2]}")
        return 0
    envs = list(per_env)
    print("| highlight form | explainer | features | "
          + " | ".join(f"{e} return (rank)" for e in envs) + " | mean rank |")
    print("|---|---|---|" + "---|" * len(envs) + "---|")
    for s in sorted(info["mean_rank"], key=info["mean_rank"].get):
        cells = " | ".join(f"{per_env[e][s]:.1f} ({info['ranks'][e][s]:g})" for e in envs)
        print(f"| {s[0]} | {s[1]} | {s[2]} | {cells} | {info['mean_rank'][s]:.1f} |")
    print(f"\nchosen: highlight_form={best[0]}, explainer={best[1]}, features={best[2]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
