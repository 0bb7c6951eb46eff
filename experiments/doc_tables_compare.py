"""The README's quote of its first command, generated from the recorded output
(experiments/results/compare/output.txt; loaded by experiments/doc_tables.py, which writes and
checks it): the two closing lines, as a code block."""

from __future__ import annotations

from pathlib import Path

COMPARE = Path("experiments/results/compare")
DOCS = ("README.md",)


def compare_output(root: Path) -> str:
    lines = [x for x in (root / COMPARE / "output.txt").read_text().splitlines() if x.strip()]
    return "```\n" + "\n".join(lines[-2:]) + "\n```"


TABLES = {"compare-output": compare_output}
