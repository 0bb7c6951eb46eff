"""docs/language.md's score tables are the recorded llm-eval outputs'
(experiments/results/language-eval/, made by experiments/doc_tables_language.py): a number
changed in a recorded file or in the doc fails here; the newest recording is the current rules'
output where their code is the recorded commit's."""

import importlib.util
import json
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
DOC = "docs/language.md"
RESULTS = ROOT / "experiments" / "results" / "language-eval"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "experiments" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _copy(tmp_path):
    (tmp_path / "docs").mkdir()
    shutil.copy(ROOT / DOC, tmp_path / DOC)
    shutil.copytree(RESULTS, tmp_path / "experiments" / "results" / "language-eval")
    return tmp_path


def test_every_table_is_in_the_doc_once_and_agrees_with_its_files():
    dt, lang = _load("doc_tables"), _load("doc_tables_language")
    assert lang.DOCS == (DOC,) and DOC in dt.DOCS
    named = [n for n, _ in dt.regions((ROOT / DOC).read_text())]
    assert sorted(named) == sorted(lang.TABLES)
    assert dt.stale(ROOT, (DOC,)) == []


def test_a_changed_recorded_number_makes_exactly_its_table_stale(tmp_path):
    dt = _load("doc_tables")
    root = _copy(tmp_path)
    folder = root / "experiments" / "results" / "language-eval"
    seen = set()
    for path in sorted(folder.glob("*.json")):
        text = path.read_text()
        rec = json.loads(text)
        rec["feature_accuracy"] -= 0.001
        path.write_text(json.dumps(rec))
        bad = dt.stale(root, (DOC,))
        assert len(bad) == 1, (path.name, bad)  # every file is quoted, by one table
        seen.update(bad)
        path.write_text(text)
    # the per-task table reads per_task only
    path = folder / "heldout-7-0112b55.json"
    text = path.read_text()
    rec = json.loads(text)
    rec["per_task"]["reacher"]["magnitude_accuracy"] += 0.01
    path.write_text(json.dumps(rec))
    assert dt.stale(root, (DOC,)) == [f"{DOC}: language-round9-tasks"]
    path.write_text(text)
    assert seen | {f"{DOC}: language-round9-tasks"} == {f"{DOC}: {n}" for n in
                                                         _load("doc_tables_language").TABLES}
    assert dt.stale(root, (DOC,)) == []


def test_a_changed_number_in_the_doc_is_caught(tmp_path):
    dt = _load("doc_tables")
    root = _copy(tmp_path)
    doc = root / DOC
    text = doc.read_text()
    i = text.index("<!-- generated: language-round3-heldout")
    j = text.index("| part-b (researchers) | 80 | ", i)
    k = text.index("%", j)
    changed = text[:k - 1] + str((int(text[k - 1]) + 1) % 10) + text[k:]
    doc.write_text(changed)
    assert dt.stale(root, (DOC,)) == [f"{DOC}: language-round3-heldout"]
    assert dt.render(changed, root) == text  # regenerating mends it


def _newest():
    """(recorded file, data files joined) of the newest data set recorded."""
    sets = [f"experiments/language/heldout-7/part-{p}.jsonl" for p in "uvwxy"]
    return RESULTS / "heldout-7-31214b0.json", [ROOT / s for s in sets]


@pytest.mark.slow
def test_the_current_rules_reproduce_the_newest_recording():
    """The code has changed since the newest recording's commit (the 2,000-character cap,
    modules moved) but no score has: the working tree's rules give that file exactly. A rules
    change that moves a score fails here; it needs a new recording and table in
    docs/language.md (experiments/language_eval_outputs.sh)."""
    recorded, data = _newest()
    from predilect_jax.language.backends import make_backend
    from predilect_jax.language.evaluate import evaluate

    lines = [line for path in data for line in path.read_text().splitlines(keepends=True)]
    scores, _, errors = evaluate(lines, make_backend("offline"))
    assert {**scores, "skipped_lines": errors} == json.loads(recorded.read_text())
