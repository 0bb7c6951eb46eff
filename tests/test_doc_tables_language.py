"""docs/language.md's score tables are the recorded llm-eval outputs'
(experiments/results/language-eval/, made by tools/doc_tables_language.py), and so are
the figures its prose quotes (PROSE below): a number changed in a recorded file or in the doc
fails here; the newest recording is the current rules' output where their code is the recorded
commit's."""

import json
import re
import shutil
from pathlib import Path

import pytest

from test_doc_tables import _load

ROOT = Path(__file__).parents[1]
DOC = "docs/language.md"
RESULTS = ROOT / "experiments" / "results" / "language-eval"


# The figures docs/language.md's prose quotes: (the text as the doc has it, the recorded file,
# the task of its per_task entry or None for the whole file). The text's four numbers are the
# file's feature accuracy, false positives, sentiment and magnitude in percent, each rounded to
# the decimals it is written with.
PROSE = (
    # the blind test split per task after the tuning
    ("halfcheetah 89.5 / 2.9 / 97.1 / 97.1", "blind-test-189b72a", "halfcheetah"),
    ("reacher 82.1 / 5.9 / 96.9 / 96.9", "blind-test-189b72a", "reacher"),
    ("social_nav 84.4 / 2.6 / 92.1 / 92.1", "blind-test-189b72a", "social_nav"),
    ("walker2d 85.4 / 2.8 / 91.4 / 91.4", "blind-test-189b72a", "walker2d"),
    # the fifth round: dev-k and dev-l before (4dbfdd5, their first scoring) and after
    ("`dev-k` 83.6 / 5.6 / 87.3 / 91.2", "dev-k-4dbfdd5", None),
    ("`dev-l` 95.4 / 5.3 / 73.6 / 77.1", "dev-l-4dbfdd5", None),
    ("`dev-k` 97.5 / 4.8 / 84.9 / 89.1", "dev-k-d56e036", None),
    ("`dev-l` 96.0 / 5.2 / 77.9 / 82.8", "dev-l-d56e036", None),
    # the seventh round: first scorings (a735bd8) and after (5c08cab)
    ("`dev-t` 94.5 / 3.7 / 97.1 / 98.1", "dev-t-a735bd8", None),
    ("`dev-u` 96.2 / 1.0 / 93.1 / 92.2", "dev-u-a735bd8", None),
    ("`dev-v` 91.3 / 3.1 / 92.6 / 94.7", "dev-v-a735bd8", None),
    ("`dev-t` 99.1 / 2.7 / 98.2 / 99.1", "dev-t-5c08cab", None),
    ("`dev-u` 99.1 / 0.9 / 96.2 / 95.2", "dev-u-5c08cab", None),
    ("`dev-v` 100.0 / 2.8 / 98.1 / 100.0", "dev-v-5c08cab", None),
    ("`dev-h` 96.6 / 5.0 / 85.1 / 87.7", "dev-h-5c08cab", None),
    ("`dev-i` 95.9 / 2.7 / 93.7 / 97.2", "dev-i-5c08cab", None),
    ("`dev-j` 97.6 / 3.1 / 93.5 / 96.7", "dev-j-5c08cab", None),
    # the eighth round: first scorings (f4d0be7) and after (e19c653)
    ("`dev-w` 94.8 / 6.0 / 88.1 / 87.2", "dev-w-f4d0be7", None),
    ("`dev-x` 94.7 / 5.3 / 86.9 / 90.7", "dev-x-f4d0be7", None),
    ("`dev-y` 94.8 / 0.9 / 96.4 / 98.2", "dev-y-f4d0be7", None),
    ("`dev-w` 97.4 / 5.1 / 91.1 / 92.0", "dev-w-e19c653", None),
    ("`dev-x` 97.3 / 5.2 / 91.8 / 94.5", "dev-x-e19c653", None),
    ("`dev-y` 95.7 / 0.9 / 97.3 / 98.2", "dev-y-e19c653", None),
    ("`dev-i` 96.6 / 2.7 / 94.4 / 97.9", "dev-i-e19c653", None),
    ("`dev-j` 97.6 / 3.1 / 94.3 / 96.7", "dev-j-e19c653", None),
    ("`dev-n` 99.1 / 2.7 / 96.3 / 97.2", "dev-n-e19c653", None),
    # the ninth round: the five former held-out sets and every blind/ file, after and before
    ("feature 97.61%, false positives 2.22%, sentiment 94.92%, magnitude 95.88%",
     "heldout-1-5-31214b0", None),
    ("(social navigation 97.3 / 2.9 / 91.1 / 93.4)", "heldout-1-5-31214b0", "social_nav"),
    ("scored 93.99 / 3.59 / 92.74 / 93.85", "heldout-1-5-5bbd230", None),
    ("(2,020 items): 98.33 / 2.31 / 95.06 / 96.14", "blind-all-31214b0", None),
    ("(eighth round: 98.05 / 2.88 / 94.77 / 95.85)", "blind-all-5bbd230", None),
    ("`labelled` 98.22 / 1.78 / 98.80 / 99.40", "labelled-31214b0", None),
    ("`fresh` 100.00 / 4.17 / 100.00 / 100.00", "fresh-31214b0", None),
    ("blind test 98.16 / 1.23 / 99.38 / 99.38, all as before the round", "blind-test-31214b0",
     None),
    # heldout-6 and heldout-7 per file, second scoring (0112b55)
    ("P (public online) 98.1 / 1.9 / 97.1 / 98.1", "heldout-6-part-p-0112b55", None),
    ("Q (lab study) 98.2 / 3.4 / 97.3 / 97.3", "heldout-6-part-q-0112b55", None),
    ("R (people beside machines) 96.4 / 1.8 / 95.3 / 95.3", "heldout-6-part-r-0112b55", None),
    ("S (second language) 96.4 / 1.9 / 93.4 / 94.3", "heldout-6-part-s-0112b55", None),
    ("T (gamers, coaches, pet owners) 98.2 / 5.3 / 93.5 / 96.3", "heldout-6-part-t-0112b55",
     None),
    ("U (technical professionals) 93.2 / 4.6 / 90.3 / 91.1", "heldout-7-part-u-0112b55", None),
    ("V (crowd workers) 97.2 / 1.9 / 99.0 / 98.1", "heldout-7-part-v-0112b55", None),
    ("W (researchers) 96.7 / 4.1 / 94.0 / 95.7", "heldout-7-part-w-0112b55", None),
    ("X (museum visitors) 93.4 / 2.9 / 96.0 / 98.0", "heldout-7-part-x-0112b55", None),
    ("Y (adults online) 98.2 / 0.9 / 95.3 / 96.3", "heldout-7-part-y-0112b55", None),
)
# "all as before the round": these files score as the eighth round's rules did, measure by
# measure: (shipped rules' file, eighth round's file).
SAME = (("labelled-31214b0", "labelled-5bbd230"), ("fresh-31214b0", "fresh-5bbd230"),
        ("blind-test-31214b0", "blind-test-5bbd230"))
FOUR = ("feature_accuracy", "feature_false_positive_rate", "sentiment_accuracy",
        "magnitude_accuracy")


def _prose_errors(root):
    """What of PROSE and SAME the doc and the recorded files under ``root`` disagree on."""
    doc = " ".join((root / DOC).read_text().split())
    folder = root / "experiments" / "results" / "language-eval"
    errors = []
    for text, name, task in PROSE:
        if text not in doc:
            errors.append(f"not in {DOC}: {text!r}")
        s = json.loads((folder / f"{name}.json").read_text())
        s = s["per_task"][task] if task else s
        written = re.findall(r"\d+\.\d+", text)
        assert len(written) == 4, text
        recorded = [f"{100 * s[m]:.{len(w.split('.')[1])}f}" for w, m in zip(written, FOUR)]
        if recorded != written:
            errors.append(f"{name} {task or ''}: {' / '.join(recorded)}, the doc: {text!r}")
    for a, b in SAME:
        sa, sb = (json.loads((folder / f"{n}.json").read_text()) for n in (a, b))
        if [sa[m] for m in FOUR] != [sb[m] for m in FOUR]:
            errors.append(f"{a} and {b} differ")
    return errors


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


def test_the_prose_figures_are_their_files():
    assert _prose_errors(ROOT) == []
    names = {f"{name}.json" for _, name, _ in PROSE} | {f"{n}.json" for p in SAME for n in p}
    assert names <= {p.name for p in RESULTS.glob("*.json")}


def test_a_changed_recorded_number_makes_exactly_its_table_stale(tmp_path):
    dt = _load("doc_tables")
    root = _copy(tmp_path)
    folder = root / "experiments" / "results" / "language-eval"
    prose = {name for _, name, task in PROSE if task is None} | {n for p in SAME for n in p}
    seen = set()
    for path in sorted(folder.glob("*.json")):
        text = path.read_text()
        rec = json.loads(text)
        rec["feature_accuracy"] -= 0.001
        path.write_text(json.dumps(rec))
        bad = dt.stale(root, (DOC,))
        # every file is quoted, by one table or by the prose
        if path.stem in prose:
            assert len(bad) <= 1 and _prose_errors(root), (path.name, bad)
        else:
            assert len(bad) == 1, (path.name, bad)
        seen.update(bad)
        path.write_text(text)
    assert _prose_errors(root) == []
    # a task's figure in the prose reads that file's per_task entry
    path = folder / "blind-test-189b72a.json"
    text = path.read_text()
    rec = json.loads(text)
    rec["per_task"]["walker2d"]["sentiment_accuracy"] += 0.01
    path.write_text(json.dumps(rec))
    assert dt.stale(root, (DOC,)) == [] and len(_prose_errors(root)) == 1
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
    # a figure in the prose, changed, is no longer the doc's text (nor its file's number)
    doc.write_text(text.replace("`dev-k` 83.6 / 5.6", "`dev-k` 83.7 / 5.6"))
    assert len(_prose_errors(root)) == 1
    doc.write_text(text)
    assert _prose_errors(root) == []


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
