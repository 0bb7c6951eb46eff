"""docs/design.md's tables and generated sentences follow their files
(tools/doc_tables_design.py, and the Reacher probe's table of doc_tables_docs.py): a
number changed in a file names exactly its table."""

import json
import shutil

from test_doc_tables import ROOT, _copy, _doc_tables, _edit_json, _load

DESIGN = ("design-reward-input-norm", "design-feature-stats", "design-reacher-confirm-cosine",
          "design-target-heads", "design-target-bench", "design-vmap-branches",
          "design-social-nav-returns")


def test_design_tables_are_registered_and_in_design_md_once():
    dt, mod = _doc_tables(), _load("doc_tables_design")
    assert set(mod.TABLES) == set(DESIGN) and set(mod.TABLES) <= set(dt.TABLES)
    named = [n for n, _ in dt.regions((ROOT / "docs/design.md").read_text())]
    assert sorted(n for n in named if n in mod.TABLES) == sorted(DESIGN)
    assert dt.stale(ROOT, mod.DOCS) == []


def _replace(path, old: str, new: str, key: str = "stdout"):
    """Replace ``old`` (once) in the ``key`` text of a recorded output."""
    def change(rec):
        assert rec[key].count(old) == 1, old
        rec[key] = rec[key].replace(old, new)
    _edit_json(path, change)


def test_a_changed_file_names_its_design_table(tmp_path):
    dt = _doc_tables()
    root = _copy(tmp_path, dt)
    bench, res, arc = (root / "benchmarks" / "results", root / "experiments" / "results",
                       root / "experiments" / "archive")

    def stale_docs():
        return [s for s in dt.stale(root) if not s.startswith("experiments/")]

    def check(path, change, table):
        change(path)
        assert stale_docs() == [f"docs/design.md: {table}"]
        shutil.copy(ROOT / path.relative_to(root), path)
        assert stale_docs() == []

    check(bench / "reward_check-reacher-raw-cpu.json",
          lambda p: _replace(p, "acc 0.653", "acc 0.654"), "design-reward-input-norm")
    check(bench / "feature_stats-walker2d-cpu.json",
          lambda p: _replace(p, "-1.929", "-1.939"), "design-feature-stats")
    check(res / "reacher-confirm-cpu" / "summary.json",
          lambda p: _edit_json(p, lambda rows: next(
              r for r in rows if r["method"] == "predilect").update(grad_cosine_last10=0.3)),
          "design-reacher-confirm-cosine")
    (part,) = (arc / "query-efficiency" / "rl-target-s0" / "parts").glob("q25-*/summary.json")
    check(part, lambda p: _edit_json(p, lambda rows: next(
        r for r in rows if r["method"] == "baseline").update(reward_saturation_last10=0.1)),
        "design-target-heads")
    check(arc / "query-efficiency" / "bench" / "target-reward-bench" / "summary.json",
          lambda p: _edit_json(p, lambda rows: next(
              r for r in rows if r["method"] == "baseline" and r["queries"] == 100).update(
              saturation=0.1)), "design-target-bench")
    check(bench / "vmap_branches-social_nav-cpu.json",
          lambda p: _edit_json(p, lambda rec: rec["tables"][0][1].update(
              {"s per update": "0.5"})), "design-vmap-branches")
    check(res / "social_nav-h2-confirm" / "summary.json",
          lambda p: _edit_json(p, lambda rows: rows[0].update(reward_accuracy_last10=0.9)),
          "design-social-nav-returns")
    check(bench / "reward_check-social_nav-mix-1000-cpu.json",
          lambda p: _replace(p, "acc 0.872", "acc 0.873"), "design-social-nav-returns")
    check(res / "selection-reacher-cpu" / "summary.json",
          lambda p: _edit_json(p, lambda rows: rows[0].update(grad_cosine_last10=0.9)),
          "design-selection-reacher")


def test_the_reward_check_parser_reads_the_last_epoch():
    mod = _load("doc_tables_design")
    c = mod.reward_check(ROOT, "reacher-raw")
    out = json.loads((ROOT / "benchmarks/results/reward_check-reacher-raw-cpu.json")
                     .read_text())["stdout"]
    last = [line for line in out.splitlines() if line.startswith("epoch")][-1].split()
    assert (c["train"], c["test"], c["corr"]) == (last[3], last[5], last[7])
    assert c["feature"] == "fingertip_distance" and len(c["std"]) == 11
