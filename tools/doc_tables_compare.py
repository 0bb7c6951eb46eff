"""The README's quote of its first command, generated from the recorded output
(experiments/results/compare/output.txt; loaded by tools/doc_tables.py, which writes and
checks it): the two closing lines, as a code block; and the tables of how often a compare of
each budget and seed count tells the methods apart (compare/power/power.json, and one row per
sweep of compare/power-300/, each from its power.json and sweep.json)."""

from __future__ import annotations

import json
from pathlib import Path

COMPARE = Path("experiments/results/compare")
DOCS = ("README.md", str(COMPARE / "power" / "README.md"),
        str(COMPARE / "power-300" / "README.md"))
POWER_300 = (("steps-102k", "power.json"), ("steps-68k", "power.json"),
             ("steps-51k", "power.json"), ("steps-51k", "power-1-2-4.json"),
             ("steps-51k-sessions-2500", "power.json"), ("steps-51k-error-0", "power.json"))


def compare_output(root: Path) -> str:
    """The output's two closing lines, then the run's wall time from time.txt."""
    lines = [x for x in (root / COMPARE / "output.txt").read_text().splitlines() if x.strip()]
    wall = [x.split("): ")[-1] for x in (root / COMPARE / "time.txt").read_text().splitlines()
            if x.strip().startswith("Elapsed (wall clock)")]
    return ("```\n" + "\n".join(lines[-2:]) + "\n```\n\n"
            f"Wall time, from the command to its last line: {wall[0]} (m:ss, `/usr/bin/time`).")


def compare_power(root: Path) -> str:
    rows = json.loads((root / COMPARE / "power" / "power.json").read_text())
    seeds = sorted({r["seeds"] for r in rows})
    out = ["| PREDILECT's budget N | " + " | ".join(f"{k} seeds" for k in seeds) + " |",
           "|---|" + "---|" * len(seeds)]
    for n in sorted({r["queries"] for r in rows}):
        cell = {r["seeds"]: r for r in rows if r["queries"] == n}
        out.append(f"| {n} | " + " | ".join(
            f"{cell[k]['excludes_1']:.2f} ({cell[k]['blocks']} blocks, median "
            f"{cell[k]['median_multiplier']:.2f}x)" if k in cell else "-" for k in seeds) + " |")
    return "\n".join(out)


def _setting(folder: Path) -> str:
    """A power sweep's run length and what else it set, from its sweep.json."""
    meta = json.loads((folder / "sweep.json").read_text())
    args, seeds = meta["args"], sorted({g["seed"] for g in meta["grid"]})
    out = [f"{meta['steps_per_run']:,} env steps"]
    if args.get("session_interval") is not None:
        out.append(f"a session every {args['session_interval']:,}")
    if args.get("error_rate") not in (None, 0.1):
        out.append(f"teacher error rate {args['error_rate']}")
    return ", ".join(out) + f" (seeds {seeds[0]}-{seeds[-1]})"


def compare_power_300(root: Path) -> str:
    """Per sweep: the share of disjoint K-seed blocks whose interval excludes 1 (and how many
    blocks), then the share of 200 random K-seed subsets; PREDILECT at 10 queries."""
    rows = [(name, json.loads((root / COMPARE / "power-300" / name / file).read_text()))
            for name, file in POWER_300]
    seeds = sorted({r["seeds"] for _, rs in rows for r in rs})
    out = ["| sweep | baseline at | " + " | ".join(f"{k} seeds" for k in seeds) + " |",
           "|---|---|" + "---|" * len(seeds)]
    for name, rs in rows:
        cell = {r["seeds"]: r for r in rs if r["queries"] == 10}
        budgets = ", ".join(map(str, next(iter(cell.values()))["budgets"]))
        out.append(f"| {_setting(root / COMPARE / 'power-300' / name)} | {budgets} | " + " | ".join(
            f"{cell[k]['excludes_1']:.2f} ({cell[k]['blocks']}) / "
            f"{cell[k]['subsets_excludes_1']:.2f}" if k in cell else "-" for k in seeds) + " |")
    return "\n".join(out)


TABLES = {"compare-output": compare_output, "compare-power": compare_power,
          "compare-power-300": compare_power_300}
