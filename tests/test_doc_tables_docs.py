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
                 "design-social-nav-tuning", "bench-reacher-sharing", "bench-ls-cap-returns",
                 "bench-ls-cap-cpu", "bench-ppo-true-cap", "feedback-study-sim-run",
                 "feedback-study-sim-reading", "bench-gpu-vmap-runs", "bench-gpu-env-throughput",
                 "bench-gpu-ls-cap-env"):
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
    assert stale_docs(root) == ["docs/feedback.md: feedback-study-sim",
                                "docs/feedback.md: feedback-study-sim-reading"]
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


def test_the_benchmark_and_study_sentences_follow_their_files(tmp_path):
    """The generated sentences and small tables of docs/benchmarks.md and docs/feedback.md: a
    number changed in a file makes exactly the blocks built on it stale."""
    dt = _doc_tables()
    root = _copy(tmp_path, dt)
    res = root / "experiments" / "results"
    raw = root / "benchmarks" / "results"

    def stale_docs(root):
        return sorted(s for s in dt.stale(root) if not s.startswith("experiments/"))

    timing = root / "experiments/archive/reacher-paper-5seeds/timing.json"
    _edit_json(timing, lambda t: t["batch-000"].update(wall_seconds=100.0))
    assert stale_docs(root) == ["docs/benchmarks.md: bench-paper-sweeps-5seeds",
                                "docs/benchmarks.md: bench-reacher-sharing"]
    shutil.copy(ROOT / "experiments/archive/reacher-paper-5seeds/timing.json", timing)

    check = raw / "ls_cap_check-walker2d-cpu.json"
    _edit_json(check, lambda r: r.update(stdout=r["stdout"].replace("return 84.863",
                                                                    "return 80.863")))
    assert stale_docs(root) == ["docs/benchmarks.md: bench-ls-cap-returns"]
    shutil.copy(ROOT / "benchmarks/results/ls_cap_check-walker2d-cpu.json", check)

    for name in ("env_throughput-halfcheetah-ls-cpu", "vmap_runs-halfcheetah-ls-cpu"):
        path = raw / f"{name}.json"
        _edit_json(path, lambda r: r["tables"][0][1].update(
            {k: "999" for k in r["tables"][0][1] if k.startswith("env steps/s")}))
        assert stale_docs(root) == ["docs/benchmarks.md: bench-ls-cap-cpu"], name
        shutil.copy(ROOT / f"benchmarks/results/{name}.json", path)

    for name, table in (("vmap_runs-halfcheetah-1-32-gpu", "bench-gpu-vmap-runs"),
                        ("env_throughput-social_nav-gpu", "bench-gpu-env-throughput"),
                        ("env_throughput-halfcheetah-ls-gpu", "bench-gpu-ls-cap-env")):
        path = raw / f"{name}.json"
        _edit_json(path, lambda r: r["tables"][0][1].update(
            {k: "999" for k in r["tables"][0][1] if k.startswith("env steps/s")}))
        assert stale_docs(root) == [f"docs/benchmarks.md: {table}"], name
        shutil.copy(ROOT / f"benchmarks/results/{name}.json", path)

    summary = res / "halfcheetah-paper" / "summary.json"
    _edit_json(summary, lambda rows: next(r for r in rows if r["method"] == "ppo-true").update(
        final_return_ci95=1.0))
    assert stale_docs(root) == ["docs/benchmarks.md: bench-ppo-true-cap"]
    shutil.copy(ROOT / "experiments/results/halfcheetah-paper/summary.json", summary)

    report = res / "feedback-study-sim" / "report.md"
    report.write_text(report.read_text().replace("| 72.5% |", "| 70.0% |"))
    assert stale_docs(root) == ["docs/feedback.md: feedback-study-sim-run"]
    shutil.copy(ROOT / "experiments/results/feedback-study-sim/report.md", report)

    (study,) = (res / "feedback-study-sim").glob("study-predilect-*/timing.json")
    _edit_json(study, lambda t: t["batch-000"].update(wall_seconds=10.0))
    assert stale_docs(root) == ["docs/feedback.md: feedback-study-sim-run"]
    shutil.copy(ROOT / study.relative_to(root), study)

    (held,) = (res / "feedback-study-sim").glob("study-predilect-*/heldout.json")
    _edit_json(held, lambda h: [r.update(return_correlation=0.9) for r in h["runs"].values()])
    assert stale_docs(root) == ["docs/feedback.md: feedback-study-sim",
                                "docs/feedback.md: feedback-study-sim-reading"]
    shutil.copy(ROOT / held.relative_to(root), held)

    ppo = res / "social_nav-ppo-true" / "summary.json"
    _edit_json(ppo, lambda rows: rows[0].update(final_return_mean=2.5))
    assert "docs/feedback.md: feedback-study-sim-reading" in stale_docs(root)
    shutil.copy(ROOT / "experiments/results/social_nav-ppo-true/summary.json", ppo)
    assert stale_docs(root) == []


def test_the_study_reading_says_which_method_is_ahead(tmp_path):
    """The sentence's verdict on the explanations follows the held-out scores, not the page."""
    dt = _doc_tables()
    root = _copy(tmp_path, dt)
    (held,) = (root / "experiments/results/feedback-study-sim").glob(
        "study-predilect-*/heldout.json")
    assert "do not help" in dt.TABLES["feedback-study-sim-reading"](root)
    _edit_json(held, lambda h: [r.update(accuracy=0.8, return_correlation=0.9)
                                for r in h["runs"].values()])
    text = dt.TABLES["feedback-study-sim-reading"](root)
    assert "the explanations help here" in text and "0.80 with the explanations" in text
