"""The README's quote of its first command, generated from the recorded output
(experiments/results/compare/output.txt; loaded by tools/doc_tables.py, which writes and
checks it): the two closing lines, as a code block; and the table of how often a compare of
each budget and seed count tells the methods apart (compare/power/power.json)."""

from __future__ import annotations

import json
from pathlib import Path

COMPARE = Path("experiments/results/compare")
DOCS = ("README.md", str(COMPARE / "power" / "README.md"))


def compare_output(root: Path) -> str:
    lines = [x for x in (root / COMPARE / "output.txt").read_text().splitlines() if x.strip()]
    return "```\n" + "\n".join(lines[-2:]) + "\n```"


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


TABLES = {"compare-output": compare_output, "compare-power": compare_power}
