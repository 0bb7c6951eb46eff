"""The benchmark scripts run end to end on a tiny grid and print their table (what they
measure is only meaningful on a GPU: docs/benchmarks.md)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def run_benchmark(script: str, *argv: str) -> subprocess.CompletedProcess:
    """``python benchmarks/SCRIPT ARGV...`` from the repository root; fails on a non-zero exit
    with the end of its stderr."""
    p = subprocess.run([sys.executable, f"benchmarks/{script}", *argv], cwd=ROOT,
                       capture_output=True, text=True, timeout=600,
                       env={**os.environ, "JAX_COMPILATION_CACHE_DIR": str(ROOT / ".cache/jax")})
    assert p.returncode == 0, p.stderr[-3000:]
    return p


@pytest.mark.slow
def test_paper_grid_prints_its_table_and_writes_its_rows(tmp_path):
    out = tmp_path / "grid.json"
    p = run_benchmark("paper_grid.py", "--env", "target", "--steps", "1024", "--seeds", "1",
                      "--chunk", "2", "--update-ratio", "2", "--json", str(out))
    written = json.loads(out.read_text())
    (row,) = written["rows"]
    assert row["runs"] == 10 and row["env_steps"] == 10 * row["steps_per_run"]
    assert row["env_steps_per_s"] == pytest.approx(row["env_steps"] / row["wall_s"])
    assert row["raw_batch"] == 10 * 16 and row["raw_env_steps_per_s"] > 0
    assert row["grid_vs_raw"] == pytest.approx(row["env_steps_per_s"] / row["raw_env_steps_per_s"])
    timing = written["update_timing"]
    assert written["predilect_vs_baseline_update"] == pytest.approx(
        timing["predilect_s_per_update"] / timing["baseline_s_per_update"])
    table = p.stdout.strip().splitlines()
    assert table[-4].startswith("| runs | physics") and table[-2].startswith("| 10 | jax")
    assert table[-1].startswith("PREDILECT update / baseline update at 10 runs")


@pytest.mark.slow
def test_reward_steps_benchmark_prints_both_ways_and_they_agree():
    p = run_benchmark("reward_steps.py", "--env", "target", "--preset", "smoke", "--budgets",
                      "5,30", "--runs", "2")
    rows = [line for line in p.stdout.splitlines() if line.startswith("| 5 |")
            or line.startswith("| 30 |")]
    assert len(rows) == 2
    for row in rows:
        diff = float(row.strip("|").split("|")[-1])
        assert diff < 1e-4  # bucketed and full-batch steps train the same parameters


@pytest.mark.slow
def test_update_profile_benchmark_times_every_part():
    p = run_benchmark("update_profile.py", "--env", "target", "--preset", "smoke", "--runs",
                      "2", "--reps", "1")
    times = {}
    for line in p.stdout.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if line.startswith("| ") and len(cells) == 3 and cells[1][:1].isdigit():
            times[cells[0]] = float(cells[1])
    assert {"update (no session)", "PPO update", "rollout", "evaluate", "feedback session",
            "reward training", "10 updates, measured every 1",
            "10 updates, measured every 10"} <= set(times), times
    assert all(t > 0 for t in times.values())
    assert "at every 10th" in p.stdout and "env steps/s" in p.stdout


def test_record_keeps_the_raw_output_and_its_tables(tmp_path):
    out = tmp_path / "r.json"
    code = ("print('device: cpu'); print('| env | steps/s |'); print('|---|---|'); "
            "print('| target | 1,234 |'); print('| social_nav | 5 |'); print('done')")
    p = run_benchmark("record.py", str(out), "--", sys.executable, "-c", code)
    assert "| target | 1,234 |" in p.stdout  # passed through
    rec = json.loads(out.read_text())
    assert rec["exit_status"] == 0 and rec["command"].endswith(code)
    assert rec["tables"] == [[{"env": "target", "steps/s": "1,234"},
                              {"env": "social_nav", "steps/s": "5"}]]
    assert rec["stdout"].startswith("device: cpu") and rec["git_commit"]
    bad = subprocess.run([sys.executable, "benchmarks/record.py", str(out), "--",
                          sys.executable, "-c", "import sys; sys.exit(3)"], cwd=ROOT,
                         capture_output=True, text=True)
    assert bad.returncode == 3 and json.loads(out.read_text())["exit_status"] == 3


@pytest.mark.slow
def test_vmap_branches_benchmark_times_both_ways_with_one_result():
    p = run_benchmark("vmap_branches.py", "--env", "target", "--preset", "smoke", "--updates", "4")
    assert "| plain vmap |" in p.stdout and "| named axis |" in p.stdout
    assert "states and metrics are bitwise equal: yes" in p.stdout, p.stdout
