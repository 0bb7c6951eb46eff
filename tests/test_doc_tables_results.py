"""The tables of experiments/results/*/README.md are their folders' committed result files
(tools/doc_tables_results.py and doc_tables_results_qe.py, written and checked by
tools/doc_tables.py): a number changed on either side fails here."""

import json
import shutil
from pathlib import Path

from test_doc_tables import _copy, _edit_json, _load

ROOT = Path(__file__).parents[1]
RES = Path("experiments") / "results"
QE = RES / "query-efficiency"
ARC = Path("experiments") / "archive"


def _row(rows, **key):
    (row,) = [r for r in rows if all(r.get(k) == v for k, v in key.items())]
    return row


def test_every_results_table_is_in_its_readme_once_and_agrees():
    dt = _load("doc_tables")
    for name in ("doc_tables_results", "doc_tables_results_qe"):
        mod = _load(name)
        assert set(mod.DOCS) <= set(dt.DOCS) and set(mod.TABLES) <= set(dt.TABLES)
        named = [n for doc in mod.DOCS for n, _ in dt.regions((ROOT / doc).read_text())]
        assert sorted(named) == sorted(mod.TABLES)  # each table in one of its docs, once
        assert dt.stale(ROOT, mod.DOCS) == []


def test_a_changed_sweep_summary_or_table_is_caught(tmp_path):
    dt = _load("doc_tables")
    root = _copy(tmp_path, dt)
    confirm = root / RES / "reacher-confirm-cpu" / "summary.json"
    _edit_json(confirm, lambda rows: _row(rows, method="baseline", queries=200).update(
        final_return_mean=-19.2))
    assert dt.stale(root) == ["experiments/results/reacher-confirm-cpu/README.md: "
                              "reacher-confirm-cpu"]
    shutil.copy(ROOT / RES / "reacher-confirm-cpu" / "summary.json", confirm)
    # reacher-paper's groups are also the raw-input column of reacher-paper-norm's table
    paper = root / ARC / "reacher-paper" / "summary.json"
    _edit_json(paper, lambda rows: _row(rows, method="predilect", queries=200).update(
        final_return_ci95=9.0))
    assert dt.stale(root) == ["experiments/archive/reacher-paper/README.md: reacher-paper",
                              "experiments/results/reacher-paper-norm/README.md: "
                              "reacher-paper-norm"]
    shutil.copy(ROOT / ARC / "reacher-paper" / "summary.json", paper)
    readme = root / RES / "reacher-confirm-cpu" / "README.md"
    text = readme.read_text()
    assert "| PREDILECT, 200 queries | -19.7 | +- 5.6 |" in text
    readme.write_text(text.replace("| PREDILECT, 200 queries | -19.7 |",
                                   "| PREDILECT, 200 queries | -19.8 |"))
    assert dt.stale(root) == ["experiments/results/reacher-confirm-cpu/README.md: "
                              "reacher-confirm-cpu"]
    assert dt.render(readme.read_text(), root) == text  # regenerating mends it
    readme.write_text(text)
    assert dt.stale(root) == []


def test_a_changed_query_efficiency_file_or_table_is_caught(tmp_path):
    dt = _load("doc_tables")
    root = _copy(tmp_path, dt)
    doc = "experiments/results/query-efficiency/README.md"
    # one seed of a part's per-seed finals: the count of seeds where PREDILECT ends higher
    (part,) = (root / ARC / "query-efficiency" / "rl-target-s20" / "parts").glob(
        "q50-*/summary.json")
    original = part.read_text()

    def lower_one_seed(rows):
        pred, base = (_row(rows, method=m) for m in ("predilect", "baseline"))
        i = next(k for k, (a, b) in enumerate(zip(pred["final_return_per_seed"],
                                                   base["final_return_per_seed"])) if a > b)
        pred["final_return_per_seed"][i] = base["final_return_per_seed"][i] - 1.0
    _edit_json(part, lower_one_seed)
    assert dt.stale(root) == [f"{doc}: qe-rl-target-s20"]
    part.write_text(original)
    bench = root / QE / "bench-gpu" / "social_nav-reward-bench" / "multipliers.json"
    _edit_json(bench, lambda rows: _row(rows, method="predilect", score="pearson",
                                        queries=50).update(multiplier=1.2))
    assert dt.stale(root) == [f"{doc}: qe-bench-social_nav"]
    shutil.copy(ROOT / QE / "bench-gpu" / "social_nav-reward-bench" / "multipliers.json", bench)
    readme = root / doc
    text = readme.read_text()
    i = text.index("<!-- generated: qe-rl-social_nav-s20")
    j = text.index("| PREDILECT ends higher | 12 of 20 |", i)
    readme.write_text(text[:j] + text[j:].replace("| 12 of 20 |", "| 13 of 20 |", 1))
    assert dt.stale(root) == [f"{doc}: qe-rl-social_nav-s20"]
    assert dt.render(readme.read_text(), root) == text
    readme.write_text(text)
    spearman = root / QE / "bench-linear" / "target-reward-bench" / "summary.json"
    _edit_json(spearman, lambda rows: _row(rows, method="baseline", queries=25).update(
        spearman=0.0))
    assert dt.stale(root) == [f"{doc}: qe-head-spearman"]


def test_the_reward_variants_table_is_the_scripts_output(tmp_path):
    dt = _load("doc_tables")
    root = _copy(tmp_path, dt)
    out = root / RES / "reacher-reward-variants-cpu" / "output.txt"
    out.write_text(out.read_text().replace("| zero | -56.7 (", "| zero | -56.8 ("))
    assert dt.stale(root) == ["experiments/results/reacher-reward-variants-cpu/README.md: "
                              "reacher-reward-variants-cpu"]


def test_bold_marks_the_best_settings():
    res = _load("doc_tables_results")
    table = res.TABLES["selection-reacher-cpu"](ROOT)
    bold = [line.split(" | ")[0:4] for line in table.splitlines() if "**" in line]
    assert bold == [["| baseline, 200 queries", "-", "-", "-"],
                    ["| PREDILECT-200", "bounded-scaled", "comparative", "all"]]
    qe = _load("doc_tables_results_qe")
    row = {"multiplier": 1.4, "multiplier_ci95": [1.23, 1.63], "bound": "inside"}
    assert qe._mult(row, bold=True) == "1.40 [1.23, 1.63]"  # below 1.5: not the criterion
    big = {**row, "multiplier": 1.81}
    assert qe._mult(big, bold=True) == "**1.81 [1.23, 1.63]**"
    assert qe._mult(big) == "1.81 [1.23, 1.63]"
    assert qe._mult({**big, "bound": "above"}, bold=True) == "**>= 1.81 [1.23, 1.63]**"
    assert qe._mult({**big, "multiplier_ci95": [1.0, 1.63]}, bold=True) == "1.81 [1.00, 1.63]"
    dt = _load("doc_tables")  # one rule for the README's tables and these
    for r in (row, big, {**big, "bound": "above"}, {**big, "multiplier_ci95": [1.0, 1.63]}):
        assert qe._mult(r, bold=True) == dt.mult(r)
