"""docs/language.md's score tables and generated sentences are the recorded llm-eval outputs'
(experiments/results/language-eval/, made by tools/doc_tables_language.py; its prose
holds no other figure, tests/test_prose_numbers.py): a number changed in a recorded file or in
the doc fails here; the newest recording is the current rules' output where their code is the
recorded commit's."""

import json
import shutil
from pathlib import Path

import pytest

from test_doc_tables import _load

ROOT = Path(__file__).parents[1]
DOC = "docs/language.md"
RESULTS = ROOT / "experiments" / "results" / "language-eval"


# The recorded files that feed more than one generated block: a scoring that is one round's
# "after" and the next round's "before", or a held-out scoring the opening sentences quote too.
# Every other file feeds exactly one.
SHARED = {
    "dev-h-a735bd8": {"language-round6-files", "language-round7-files"},
    "dev-i-a735bd8": {"language-round6-files", "language-round7-files"},
    "dev-j-a735bd8": {"language-round6-files", "language-round7-files"},
    "dev-i-5c08cab": {"language-round7-files", "language-round8-files"},
    "dev-j-5c08cab": {"language-round7-files", "language-round8-files"},
    "dev-n-a735bd8": {"language-round6-files", "language-round8-files"},
    "heldout-3-a735bd8": {"language-summary", "language-round6-heldout"},
    "heldout-4-5c08cab": {"language-summary", "language-round7-heldout"},
    "heldout-5-e19c653": {"language-summary", "language-round8-heldout"},
    "heldout-6-5bbd230": {"language-summary", "language-round9-heldout"},
    "heldout-6-31214b0": {"language-summary", "language-round9-heldout"},
    "heldout-7-5bbd230": {"language-summary", "language-round9-heldout",
                          "language-round9-reading"},
    "heldout-7-31214b0": {"language-summary", "language-round9-heldout",
                          "language-round9-reading"},
    "heldout-7-part-u-0112b55": {"language-summary", "language-round9-parts"},
}
# "score as before the round" (the ninth round's prose): these files score as the eighth
# round's rules did, measure by measure: (shipped rules' file, eighth round's file).
SAME = (("labelled-31214b0", "labelled-5bbd230"), ("fresh-31214b0", "fresh-5bbd230"),
        ("blind-test-31214b0", "blind-test-5bbd230"))
FOUR = ("feature_accuracy", "feature_false_positive_rate", "sentiment_accuracy",
        "magnitude_accuracy")


def _stale(dt, root) -> set[str]:
    return {b.split(": ", 1)[1] for b in dt.stale(root, (DOC,))}


def _edit(path, change):
    text = path.read_text()
    rec = json.loads(text)
    change(rec)
    path.write_text(json.dumps(rec))
    return text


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


def test_the_files_said_to_score_as_before_do():
    for a, b in SAME:
        sa, sb = (json.loads((RESULTS / f"{n}.json").read_text()) for n in (a, b))
        assert [sa[m] for m in FOUR] == [sb[m] for m in FOUR], (a, b)


def test_a_changed_recorded_number_makes_exactly_its_tables_stale(tmp_path):
    dt = _load("doc_tables")
    root = _copy(tmp_path)
    folder = root / "experiments" / "results" / "language-eval"
    seen = set()
    for path in sorted(folder.glob("*.json")):
        text = _edit(path, lambda r: r.update(feature_accuracy=r["feature_accuracy"] - 0.001))
        bad = _stale(dt, root)
        # every file is quoted: by one block, or by the ones SHARED names
        if path.stem in SHARED:
            assert bad == SHARED[path.stem], (path.name, bad)
        else:
            assert len(bad) == 1, (path.name, bad)
        seen |= bad
        path.write_text(text)
    assert dt.stale(root, (DOC,)) == []

    def one(name, change):
        """The blocks that ``change`` to ``name``'s recorded file makes stale."""
        path = folder / f"{name}.json"
        text = _edit(path, change)
        bad = _stale(dt, root)
        path.write_text(text)
        seen.update(bad)
        return bad

    def task(t, m):
        return lambda r: r["per_task"][t].update({m: r["per_task"][t][m] + 0.01})
    # a task's row reads that file's per_task entry only
    assert one("blind-test-189b72a", task("walker2d", "sentiment_accuracy")) == {
        "language-blind-tasks"}
    assert one("heldout-7-0112b55", task("reacher", "magnitude_accuracy")) == {
        "language-round9-tasks"}
    assert one("heldout-1-5-31214b0", task("social_nav", "sentiment_accuracy")) == {
        "language-round9-files"}
    assert one("heldout-7-31214b0", task("social_nav", "feature_accuracy")) == {
        "language-summary"}
    # the sampling error reads the gold features' count
    assert one("heldout-7-31214b0", lambda r: r["counts"].update(gold_features=100)) == {
        "language-round9-reading"}
    assert seen == set(_load("doc_tables_language").TABLES)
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
    # a figure of a generated sentence, changed, is caught the same way
    i = text.index("<!-- generated: language-summary")
    k = text.index("% of the features", i)
    changed = text[:k - 1] + str((int(text[k - 1]) + 1) % 10) + text[k:]
    doc.write_text(changed)
    assert dt.stale(root, (DOC,)) == [f"{DOC}: language-summary"]
    assert dt.render(changed, root) == text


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
