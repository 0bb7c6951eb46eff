"""metrics_log: the same rows and columns in metrics.csv, metrics.jsonl and TensorBoard event
files; truncation on resume; a missing tensorboardX is one clear error."""

import csv
import json
import struct
import sys

import numpy as np
import pytest

from predilect_jax.config import ConfigError
from predilect_jax.runs.metrics_log import RunMetrics


def chunk(first: float, updates: int = 3, runs: int = 2, **extra) -> dict[str, np.ndarray]:
    """A chunk's metrics, ``[runs, updates]`` each; run r's return is first + 10 r + update."""
    ret = first + 10 * np.arange(runs)[:, None] + np.arange(updates)[None]
    ret[1, 1] = np.nan  # no episode ended in that update
    return {"episode_return": ret, "ce_loss": np.full((runs, updates), 0.25), **extra}


def read(log: RunMetrics):
    rows = list(csv.DictReader(log.csv.open()))
    lines = [json.loads(x) for x in log.jsonl.read_text().splitlines()]
    return rows, lines


def events(folder) -> list:
    """Every event of the TFRecord event files under ``folder``, file by file in name order."""
    from tensorboardX.proto import event_pb2

    out = []
    for path in sorted(folder.glob("events.out.tfevents.*")):
        data, i = path.read_bytes(), 0
        while i < len(data):
            (n,) = struct.unpack("<Q", data[i:i + 8])
            e = event_pb2.Event()
            e.ParseFromString(data[i + 12:i + 12 + n])
            out.append(e)
            i += 12 + n + 4
    return out


def scalars(folder) -> dict[tuple[str, int], float]:
    return {(v.tag, e.step): v.simple_value for e in events(folder) for v in e.summary.value}


def test_csv_and_jsonl_hold_the_same_rows_and_columns(tmp_path):
    log = RunMetrics(tmp_path / "run")
    log.append(chunk(0.0), r=1, first_update=0)
    log.append(chunk(3.0), r=1, first_update=3)
    rows, lines = read(log)
    assert [list(r) for r in rows] == [list(x) for x in lines]
    assert list(rows[0]) == ["update", "ce_loss", "episode_return"]
    assert [x["update"] for x in lines] == list(range(6))
    assert [x["episode_return"] for x in lines] == [10.0, None, 12.0, 13.0, None, 15.0]
    assert [r["episode_return"] for r in rows] == ["10", "", "12", "13", "", "15"]
    assert all(x["ce_loss"] == 0.25 for x in lines)


def test_truncate_keeps_the_rows_before_the_checkpoint_in_both_files(tmp_path):
    log = RunMetrics(tmp_path / "run")
    log.append(chunk(0.0), r=0, first_update=0)
    log.append(chunk(3.0), r=0, first_update=3)
    log.truncate(4)
    rows, lines = read(log)
    assert [int(r["update"]) for r in rows] == [0, 1, 2, 3]
    assert [x["update"] for x in lines] == [0, 1, 2, 3]
    log.truncate(0)
    assert not log.csv.exists() and not log.jsonl.exists()


def test_a_new_metric_widens_both_files_and_is_told(tmp_path):
    told = []
    log = RunMetrics(tmp_path / "run", on_widen=told.append)
    log.append(chunk(0.0), r=0, first_update=0)
    log.append(chunk(3.0, reward_mean=np.ones((2, 3))), r=0, first_update=3)
    rows, lines = read(log)
    assert told == [["reward_mean"]]
    assert list(rows[0])[-1] == "reward_mean" and rows[0]["reward_mean"] == ""
    assert rows[3]["reward_mean"] == "1" and lines[3]["reward_mean"] == 1.0
    assert "reward_mean" not in lines[0]  # rows written before the column existed


def test_tensorboard_events_hold_the_csv_scalars(tmp_path):
    log = RunMetrics(tmp_path / "run", tensorboard=True)
    log.append(chunk(0.0), r=1, first_update=0)
    log.append(chunk(3.0), r=1, first_update=3)
    log.close()
    got = scalars(tmp_path / "run" / "tensorboard")
    rows, _ = read(log)
    want = {(k, int(r["update"])): float(v) for r in rows for k, v in r.items()
            if k != "update" and v != ""}
    assert got == pytest.approx(want) and len(want) == 10  # 6 ce_loss + 4 returns (2 blank)


def test_a_resumed_run_purges_the_events_after_its_checkpoint(tmp_path):
    log = RunMetrics(tmp_path / "run", tensorboard=True)
    log.append(chunk(0.0), r=0, first_update=0)
    log.append(chunk(3.0), r=0, first_update=3)
    log.close()
    again = RunMetrics(tmp_path / "run", tensorboard=True)  # as a resume after update 4 does
    again.truncate(4)
    again.append(chunk(100.0, updates=2), r=0, first_update=4)
    again.close()
    evs = events(tmp_path / "run" / "tensorboard")
    starts = [e.step for e in evs if e.HasField("session_log") and e.session_log.status == 1]
    assert 4 in starts  # TensorBoard drops the earlier file's events from step 4 on
    later = [e for e in evs[[i for i, e in enumerate(evs) if e.HasField("session_log")
                             and e.step == 4][0]:] if e.summary.value]
    assert {(v.tag, e.step): v.simple_value for e in later for v in e.summary.value}[
        ("episode_return", 4)] == 100.0


def test_without_tensorboardx_the_error_says_how_to_install_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "tensorboardX", None)
    log = RunMetrics(tmp_path / "run", tensorboard=True)
    with pytest.raises(ConfigError, match="pip install tensorboardX"):
        log.append(chunk(0.0), r=0, first_update=0)


def test_tensorboard_flag_without_the_package_is_one_line(tmp_path, monkeypatch, capsys):
    from predilect_jax.cli.main import main

    monkeypatch.setitem(sys.modules, "tensorboardX", None)
    assert main(["train", "--env", "target", "--tensorboard", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--tensorboard needs the tensorboardX package" in err[0]
    assert list(tmp_path.iterdir()) == []  # refused before any folder was made


@pytest.mark.slow
def test_a_sweep_with_tensorboard_writes_every_runs_scalars(tmp_path):
    from predilect_jax.cli.main import main

    assert main(["sweep", "--env", "target", "--preset", "smoke", "--methods",
                 "baseline,ppo-true", "--queries", "10", "--seeds", "1", "--steps", "1024",
                 "--chunk", "2", "--quiet", "--tensorboard", "--out", str(tmp_path)]) == 0
    (folder,) = tmp_path.iterdir()
    runs = sorted((folder / "runs").iterdir())
    assert len(runs) == 2
    for run in runs:
        rows = list(csv.DictReader((run / "metrics.csv").open()))
        want = {(k, int(r["update"])): float(v) for r in rows for k, v in r.items()
                if k != "update" and v != ""}
        assert want and scalars(run / "tensorboard") == pytest.approx(want)
