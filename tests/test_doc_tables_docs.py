"""The README's and docs/'s sweep, timing and benchmark-text tables follow their files
(tools/doc_tables_docs.py): a number changed in a file names exactly its table."""

import json
import shutil

from test_doc_tables import ROOT, _copy, _doc_tables, _edit_json


def test_docs_tables_are_registered():
    dt = _doc_tables()
    for name in ("readme-paper-grids", "design-selection-reacher", "reliability-feedback-load",
                 "bench-update-profile-cpu", "bench-paper-sweeps-5seeds",
                 "bench-paper-grid-reacher", "bench-paper-grids-100", "feedback-study-sim",
                 "design-social-nav-tuning"):
        assert name in dt.TABLES


def test_a_changed_file_names_its_table(tmp_path):
    """Of the README's and docs/'s tables, exactly the one built on the changed file goes stale
    (a results folder's own README may show the same file too)."""
    dt = _doc_tables()
    root = _copy(tmp_path, dt)
    res = root / "experiments" / "results"

    def stale_docs(root):
        return [s for s in dt.stale(root) if not s.startswith("experiments/")]

    def bump(rows):
        next(r for r in rows if r["method"] == "predilect" and r["queries"] == 200)[
            "final_return_mean"] -= 1.0
    summary = res / "reacher-paper-norm" / "summary.json"
    _edit_json(summary, bump)
    assert stale_docs(root) == ["docs/results.md: readme-paper-grids"]
    shutil.copy(ROOT / "experiments/results/reacher-paper-norm/summary.json", summary)

    timing = root / "experiments/archive/reacher-paper/timing.json"
    _edit_json(timing, lambda t: t["batch-000"]["parts"][1].update(wall_seconds=100.0))
    assert stale_docs(root) == ["docs/benchmarks.md: bench-paper-grid-reacher"]
    shutil.copy(ROOT / "experiments/archive/reacher-paper/timing.json", timing)

    sweep = res / "halfcheetah-paper" / "sweep.json"
    _edit_json(sweep, lambda s: s["train"].update(env_overrides=[]))
    assert stale_docs(root) == ["docs/benchmarks.md: bench-paper-grids-100"]
    shutil.copy(ROOT / "experiments/results/halfcheetah-paper/sweep.json", sweep)

    profile = root / "benchmarks" / "results" / "update_profile-social_nav-cpu.txt"
    profile.write_text(profile.read_text().replace("| 75.9 | 6% |", "| 79.5 | 6% |"))
    assert stale_docs(root) == ["docs/benchmarks.md: bench-update-profile-cpu"]
    shutil.copy(ROOT / "benchmarks/results/update_profile-social_nav-cpu.txt", profile)

    (held,) = (res / "feedback-study-sim").glob("study-baseline-*/heldout.json")
    _edit_json(held, lambda h: next(iter(h["runs"].values())).update(accuracy=0.99))
    assert stale_docs(root) == ["docs/feedback.md: feedback-study-sim"]
    shutil.copy(ROOT / held.relative_to(root), held)

    load = root / "benchmarks" / "results" / "feedback_load-cpu.json"
    _edit_json(load, lambda r: r.update(lost=1))
    assert stale_docs(root) == ["docs/reliability.md: reliability-feedback-load"]
    shutil.copy(ROOT / "benchmarks/results/feedback_load-cpu.json", load)
    assert stale_docs(root) == []


def test_the_selection_table_shows_every_setting_of_its_folder():
    """Every run group of the Reacher probe is in design.md's table exactly once: none is left
    out and none shown twice (the returns column, cell by cell, against summary.json)."""
    dt = _doc_tables()
    table = dt.TABLES["design-selection-reacher"](ROOT)
    rows = json.loads((ROOT / "experiments/results/selection-reacher-cpu/summary.json")
                      .read_text())
    shown = [x for line in table.splitlines()[2:]
             for x in line.split(" | ")[1].split(" / ")]
    assert sorted(shown) == sorted(f"{r['final_return_mean']:.1f}" for r in rows)
