"""The worked examples of envs of one's own (examples/): each script trains the baseline and
PREDILECT at smoke size, and the CLI runs and resumes the same env by its spec."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(args, tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT),
           "JAX_COMPILATION_CACHE_DIR": str(ROOT / ".cache" / "jax")}
    return subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=600)


def _rows(out: str) -> dict[str, float]:
    rows = {}
    for line in out.splitlines():
        if "queries: final true return" in line:
            method = line.split()[0]
            rows[method] = float(line.split("final true return ")[1].split()[0])
    return rows


@pytest.mark.slow
def test_the_slider_trains_from_its_script_and_the_cli_resumes_it(tmp_path):
    got = _run(["examples/train_slider.py", "--smoke", "--out", str(tmp_path)], tmp_path)
    assert got.returncode == 0, got.stderr[-2000:]
    rows = _rows(got.stdout)
    assert set(rows) == {"baseline", "predilect"} and all(r < 0 for r in rows.values())
    folder = Path(got.stdout.strip().splitlines()[-1].removeprefix("results in "))
    meta = json.loads((folder / "sweep.json").read_text())
    assert meta["env"] == "examples.slider:Slider"
    cli = _run(["-m", "predilect_jax.cli", "sweep", "--resume", str(folder), "--quiet",
                "--no-plot"], tmp_path)
    assert cli.returncode == 0 and "resuming after chunk" in cli.stderr, cli.stderr[-2000:]
    explain = _run(["-m", "predilect_jax.cli", "explain", "--env", "examples.slider:Slider",
                    "it overshot the mark and was jerky"], tmp_path)
    triples = json.loads(explain.stdout)["triples"]
    assert {(t["feature"], t["value"]) for t in triples} == {("distance to mark", "high"),
                                                            ("control effort", "high")}


@pytest.mark.slow
def test_braxs_pendulum_trains_from_its_script(tmp_path):
    got = _run(["examples/train_pendulum.py", "--smoke", "--out", str(tmp_path)], tmp_path)
    assert got.returncode == 0, got.stderr[-2000:]
    rows = _rows(got.stdout)
    # brax's reward: 1 per step while the pole is up, so a return is positive
    assert set(rows) == {"baseline", "predilect"} and all(r > 0 for r in rows.values())


@pytest.mark.slow
def test_the_docs_example_runs(tmp_path):
    text = (ROOT / "docs" / "your-own-env.md").read_text()
    block = text.split("<!-- example: tests/test_examples.py runs this block -->\n```python\n")[1]
    code = block.split("```")[0].replace('out="runs"', f"out={str(tmp_path)!r}")
    assert f"out={str(tmp_path)!r}" in code
    got = _run(["-c", code], tmp_path)
    assert got.returncode == 0, got.stderr[-2000:]
    lines = got.stdout.strip().splitlines()
    rows = [ln.split() for ln in lines if ln.split()[0] in ("baseline", "predilect")]
    assert [r[:2] for r in rows] == [["baseline", "10"], ["predilect", "10"]]
    assert all(float(r[2]) < 0 for r in rows)  # the slider's reward is a cost
    assert Path(lines[-1]).parent == tmp_path and (Path(lines[-1]) / "sweep.json").is_file()
