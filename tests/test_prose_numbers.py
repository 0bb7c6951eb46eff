"""Every measured figure in the README's and docs/'s prose comes from a committed file: it
sits inside a generated block (``tools/doc_tables.py`` writes those from the result
files) or is a constant on the allow-list below (a version, a rule's declared threshold, a
number from the paper). A figure is a decimal, a percentage, a ratio (``2.5x``), a duration
or a throughput; counts and settings written as integers ("20 seeds", "400 queries") are
not figures. Code blocks, inline code and link targets are not prose.

Every page (``CHECKED``: the README and each page under docs/) holds no other figure."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHECKED = ("README.md", "docs/results.md", "docs/training.md", "docs/sweeps.md",
           "docs/evaluate.md", "docs/social-nav.md", "docs/your-own-env.md",
           "docs/language.md", "docs/benchmarks.md", "docs/reliability.md", "docs/feedback.md",
           "docs/design.md")

# Constants a page may state in prose, with why each is not a measurement.
ALLOWED = {
    "3.12": "the Python version the pins need",
    "95%": "the level of every interval",
    "0.8": "the ceiling table's declared bar (experiments/results/ceiling/README.md)",
    "0.7": "the ceiling table's declared bar for the interval's low end",
    "1.5": "the query-efficiency criterion's declared multiplier",
    "0.95": "the saturation threshold |r| > 0.95 of the metrics (config)",
    "10%": "the paper grid's teacher error rate (the paper's setting)",
}

GENERATED = re.compile(r"<!-- generated: .*?<!-- end generated -->", re.S)
FENCED = re.compile(r"```.*?```", re.S)
INLINE = re.compile(r"`[^`]*`")  # may span a line break
TARGET = re.compile(r"\]\([^)]*\)")
FIGURE = re.compile(
    r"(?<![\w.\-/])[-+]?\d[\d,]*(?:\.\d+)?(?:[-\u2013]\d[\d,]*(?:\.\d+)?)?"  # a range too
    r"(?:x\b|\s?(?:%|s\b|ms\b|min\b|minutes\b|hours?\b"
    r"|steps/s|GFLOP/s))"
    r"|(?<![\w.\-/])[-+]?\d+\.\d+(?![\w.])")


def prose_figures(text: str) -> list[tuple[int, str]]:
    """(line number, figure) of every figure in ``text``'s prose that is not allowed."""
    def blank(m):  # keep the line count
        return "\n" * m.group(0).count("\n")
    for pattern in (GENERATED, FENCED):
        text = pattern.sub(blank, text)
    text = TARGET.sub("]", INLINE.sub(blank, text))
    out = []
    for i, line in enumerate(text.split("\n"), 1):
        if line.startswith("#"):
            continue
        for m in FIGURE.finditer(line):
            fig = m.group(0).strip()
            if fig.lstrip("+-") not in ALLOWED and fig not in ALLOWED:
                out.append((i, fig))
    return out


def test_the_checked_pages_state_no_figure_outside_a_generated_block():
    bad = [f"{doc}:{i}: {fig}" for doc in CHECKED
           for i, fig in prose_figures((ROOT / doc).read_text())]
    assert not bad, "figures in prose (generate them or remove them):\n" + "\n".join(bad)


def test_every_page_is_checked():
    pages = {"README.md"} | {str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md")}
    assert pages == set(CHECKED)


def test_a_figure_is_caught_in_prose_and_not_in_a_generated_block_or_code():
    doc = ("PREDILECT reached 9.40 in 5 min, 2.5x faster, 97.5% of features.\n"
           "<!-- generated: t (tools/doc_tables.py) -->\n| 9.40 | 3.1 s |\n"
           "<!-- end generated -->\n`--ppo.learning-rate 3e-4 0.5` and\n```\nx = 1.25\n```\n"
           "20 seeds at 400 queries, 95% intervals, Python 3.12.\n")
    assert prose_figures(doc) == [(1, "9.40"), (1, "5 min"), (1, "2.5x"), (1, "97.5%")]
    assert prose_figures("a gain of 2-6x at 8\u201326% of runs, 10-50 queries\n") == [
        (1, "2-6x"), (1, "8\u201326%")]
