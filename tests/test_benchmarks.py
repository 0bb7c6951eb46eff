"""The benchmark scripts run end to end on a tiny grid and print their table (what they
measure is only meaningful on a GPU: docs/benchmarks.md)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_paper_grid_prints_its_table_and_writes_its_rows(tmp_path):
    out = tmp_path / "grid.json"
    p = subprocess.run([sys.executable, "benchmarks/paper_grid.py", "--env", "target",
                        "--steps", "1024", "--seeds", "1", "--chunk", "2", "--json", str(out)],
                       cwd=ROOT, capture_output=True, text=True, timeout=600,
                       env={**os.environ, "JAX_COMPILATION_CACHE_DIR": str(ROOT / ".cache/jax")})
    assert p.returncode == 0, p.stderr[-3000:]
    (row,) = json.loads(out.read_text())["rows"]
    assert row["what"] == "grid, 10 runs" and row["env_steps"] == 10 * row["steps_per_run"]
    assert row["env_steps_per_second"] == pytest.approx(row["env_steps"] / row["wall_seconds"])
    table = p.stdout.strip().splitlines()
    assert table[-3].startswith("| what | physics") and table[-1].startswith("| grid, 10 runs")
