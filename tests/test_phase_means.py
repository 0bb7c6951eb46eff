"""experiments/phase_means.py: per-group phase means of metrics.csv columns."""

import importlib.util
from pathlib import Path

import pytest

_PATH = Path(__file__).resolve().parents[1] / "experiments" / "phase_means.py"
_spec = importlib.util.spec_from_file_location("phase_means", _PATH)
phase_means = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(phase_means)


def _write_run(root: Path, name: str, values: list[str]) -> None:
    run = root / "runs" / name
    run.mkdir(parents=True)
    lines = ["update,reward_accuracy"] + [f"{i},{v}" for i, v in enumerate(values)]
    (run / "metrics.csv").write_text("\n".join(lines) + "\n")


def test_phases_skip_missing_values_and_pool_seeds(tmp_path, capsys):
    # 10 updates; accuracy blank until the first session, as in a real run
    _write_run(tmp_path, "predilect-q200-s0", ["", "", "0.5", "0.5", "0.5", "0.5", "0.5", "0.5", "0.9", "0.7"])
    _write_run(tmp_path, "predilect-q200-s1", ["", "0.1", "0.3", "0.3", "0.3", "0.3", "0.3", "0.3", "0.5", "0.5"])
    _write_run(tmp_path, "baseline-q200-s0", ["0.2"] * 10)
    assert phase_means.main([str(tmp_path), "--columns", "reward_accuracy",
                             "--phases", "0:0.2,0.8:1"]) == 0
    rows = {line.split("|")[1].strip(): line.split("|")[2:4]
            for line in capsys.readouterr().out.splitlines()[2:]}
    # seed 0's first phase has no value (NaN, skipped); seed 1's is 0.1
    # last phase: seed 0 (0.9 + 0.7) / 2 = 0.8, seed 1 0.5 -> 0.65
    assert rows["predilect-q200"][0].strip() == "2"
    assert rows["predilect-q200"][1].strip() == "0.10 / 0.65"
    assert rows["baseline-q200"][1].strip() == "0.20 / 0.20"


@pytest.mark.parametrize("bad", ["0.5", "0.5:0.2", "0:1.5", "a:b"])
def test_bad_phase_is_a_one_line_error(bad):
    with pytest.raises(SystemExit, match=f"--phases part '{bad}'"):
        phase_means.parse_phases(bad)


def test_unknown_column_names_the_ones_there(tmp_path):
    _write_run(tmp_path, "baseline-q100-s0", ["0.5"])
    with pytest.raises(SystemExit, match="no column 'reward_corr'.*update, reward_accuracy"):
        phase_means.main([str(tmp_path), "--columns", "reward_corr"])


def test_runs_with_grid_settings_group_by_settings_not_by_a_dash_s(tmp_path, capsys):
    """'bounded-scaled' holds '-s': the seed is the '-s<digits>' part only."""
    for seed in (0, 1):
        d = tmp_path / "runs" / f"predilect-q200-s{seed}-highlight_form=bounded-scaled"
        d.mkdir(parents=True)
        (d / "metrics.csv").write_text("update,x\n0,1\n1,3\n")
    phase_means.main([str(tmp_path), "--columns", "x", "--phases", "0:1"])
    out = capsys.readouterr().out
    assert "| predilect-q200-highlight_form=bounded-scaled | 2 | 2.00 |" in out, out
