"""Per-group means of ``metrics.csv`` columns over phases of training, as a markdown table.

    python experiments/phase_means.py SWEEP_DIR --columns reward_accuracy,reward_correlation \
        --phases 0:0.1,0.1:0.5,0.9:1

For every group of the sweep (method and budget, seeds pooled) and every column, each run's
mean over the updates in each phase (fractions of the run's updates; NaN rows, such as
accuracy before the first session, are skipped), then the mean over the group's runs (a run
with no value in a phase is left out of that phase's mean). Cells
read ``first / second / ...`` in phase order. Needs the sweep's ``runs/`` folder.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from predilect_jax.runs.results import read_metrics


def parse_phases(text: str) -> list[tuple[float, float]]:
    phases = []
    for part in text.split(","):
        try:
            lo, hi = (float(x) for x in part.split(":"))
        except ValueError:
            raise SystemExit(f"error: --phases part {part!r} is not LO:HI (fractions, e.g. 0:0.1)")
        if not 0.0 <= lo < hi <= 1.0:
            raise SystemExit(f"error: --phases part {part!r} needs 0 <= LO < HI <= 1")
        phases.append((lo, hi))
    return phases


def run_phase_means(rows: list[dict[str, str]], column: str,
                    phases: list[tuple[float, float]]) -> list[float]:
    """One run's mean of ``column`` over each phase (NaN where the phase has no value)."""
    values = np.array([float(r[column]) if r.get(column, "") != "" else np.nan for r in rows])
    n = len(values)
    out = []
    for lo, hi in phases:
        part = values[int(round(lo * n)):max(int(round(hi * n)), int(round(lo * n)) + 1)]
        out.append(float(np.nanmean(part)) if np.isfinite(part).any() else np.nan)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep_dir", type=Path)
    ap.add_argument("--columns", required=True, help="metrics.csv columns, comma-separated")
    ap.add_argument("--phases", default="0:0.1,0.1:0.5,0.9:1",
                    help="fractions of the run, LO:HI comma-separated (default: %(default)s)")
    ap.add_argument("--digits", type=int, default=2)
    args = ap.parse_args(argv)
    runs = sorted((args.sweep_dir / "runs").glob("*/metrics.csv"))
    if not runs:
        raise SystemExit(f"error: no runs/*/metrics.csv under {args.sweep_dir}")
    columns = [c for c in args.columns.split(",") if c]
    phases = parse_phases(args.phases)
    groups: dict[str, list[list[list[float]]]] = defaultdict(list)
    for path in runs:
        rows = read_metrics(path)
        missing = [c for c in columns if rows and c not in rows[0]]
        if missing:
            raise SystemExit(f"error: {path} has no column {missing[0]!r}; it has "
                             f"{', '.join(rows[0])}")
        # baseline-q100-s3 -> baseline-q100; predilect-q200-s3-alpha=1.0 -> predilect-q200-alpha=1.0
        group = re.sub(r"-s\d+(?=-|$)", "", path.parent.name, count=1)
        groups[group].append([run_phase_means(rows, c, phases) for c in columns])
    print("| group | runs | " + " | ".join(columns) + " |")
    print("|---|---|" + "---|" * len(columns))
    for group, per_run in groups.items():
        mean = np.nanmean(np.array(per_run), axis=0)  # [columns, phases]
        cells = [" / ".join(f"{v:.{args.digits}f}" for v in col) for col in mean]
        print(f"| {group} | {len(per_run)} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
