"""Hostile and damaged input to the CLI: one line naming what is wrong, a non-zero exit, no
traceback, and nothing the user had is removed."""

import json
import shutil
from pathlib import Path

import pytest

from predilect_jax.cli import main as cli
from predilect_jax.cli import commands
from predilect_jax.cli.main import main
from predilect_jax.runs.summary import read_run


@pytest.fixture(scope="module")
def finished_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweeps")
    rc = main(["sweep", "--env", "target", "--preset", "smoke", "--steps", "1024",
               "--methods", "baseline", "--queries", "10", "--seeds", "1",
               "--checkpoint-every", "1", "--out", str(out), "--quiet"])
    assert rc == 0
    (folder,) = out.iterdir()
    return folder


@pytest.fixture
def sweep_copy(finished_sweep, tmp_path):
    dst = tmp_path / "copy"
    shutil.copytree(finished_sweep, dst)
    return dst


def _error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert err, "nothing on stderr"
    assert "Traceback" not in "\n".join(err)
    assert err[-1].startswith("predilect: error: ")
    return err[-1]


def _edit_args(folder: Path, **changes) -> None:
    meta = json.loads((folder / "sweep.json").read_text())
    meta["args"].update(changes)
    (folder / "sweep.json").write_text(json.dumps(meta))


@pytest.mark.parametrize("content, expected", [
    ("{}", "no 'train' field"),
    ('{"env": "target", ', "unreadable"),
    ("[1, 2]", "holds a list"),
    ("[" * 100000, "unreadable (RecursionError"),
])
@pytest.mark.slow
def test_damaged_sweep_json_is_one_line_for_resume_and_plot(sweep_copy, capsys, content,
                                                              expected):
    (sweep_copy / "sweep.json").write_text(content)
    for argv in (["sweep", "--resume", str(sweep_copy)], ["plot", str(sweep_copy)]):
        assert main(argv) == 2
        line = _error_line(capsys)
        assert expected in line and "sweep.json" in line


@pytest.mark.parametrize("content, expected", [
    ("{}", "no 'train' field"),
    ('{"env": "target", ', "unreadable"),
    ("[1, 2]", "holds a list"),
    ("[" * 100000, "unreadable (RecursionError"),
])
def test_damaged_sweep_json_in_a_bare_folder_is_one_line(tmp_path, capsys, content, expected):
    """The damaged sweep.json above without a sweep run first (the fast tier's variant):
    sweep.json is read before anything else, and the folder is left as it was."""
    (tmp_path / "sweep.json").write_text(content)
    for argv in (["sweep", "--resume", str(tmp_path)], ["plot", str(tmp_path)]):
        assert main(argv) == 2
        line = _error_line(capsys)
        assert expected in line and "sweep.json" in line
    assert [q.name for q in tmp_path.iterdir()] == ["sweep.json"]
    assert (tmp_path / "sweep.json").read_text() == content


@pytest.mark.slow
def test_resume_needs_the_recorded_options(sweep_copy, capsys):
    meta = json.loads((sweep_copy / "sweep.json").read_text())
    del meta["args"]
    (sweep_copy / "sweep.json").write_text(json.dumps(meta))
    assert main(["sweep", "--resume", str(sweep_copy)]) == 2
    assert "records no sweep options ('args')" in _error_line(capsys)


@pytest.mark.slow
def test_sweep_json_with_a_bad_grid_entry_names_it(sweep_copy, capsys):
    meta = json.loads((sweep_copy / "sweep.json").read_text())
    meta["grid"][0] = {"method": "baseline", "seed": "zero"}
    (sweep_copy / "sweep.json").write_text(json.dumps(meta))
    assert main(["plot", str(sweep_copy)]) == 2
    assert "grid entry 0 is not a run" in _error_line(capsys)


@pytest.mark.parametrize("changes, expected", [
    ({"seeds": "x"}, "--seeds = 'x': must be a positive integer"),
    ({"queries": "abc"}, "--queries = 'abc'"),
    ({"steps": -4}, "--steps = -4"),
    ({"methods": 5}, "unknown method '5'"),
    ({"reward_obs_norm": "yes"}, "reward_obs_norm = 'yes'"),
    ({"grid": "alpha=1"}, "grid = 'alpha=1'"),
    ({"error_rate": {"a": 1}}, "error_rate = {'a': 1}"),
])
@pytest.mark.slow
def test_recorded_options_are_read_back_through_the_parser(sweep_copy, capsys, changes,
                                                             expected):
    _edit_args(sweep_copy, **changes)
    assert main(["sweep", "--resume", str(sweep_copy), "--quiet"]) == 2
    assert expected in _error_line(capsys)


@pytest.mark.slow
def test_resume_of_an_intact_finished_sweep_still_works(sweep_copy, capsys):
    assert main(["sweep", "--resume", str(sweep_copy), "--quiet"]) == 0


def _unfinished(folder: Path) -> list[Path]:
    (folder / "timing.json").unlink()
    return sorted((folder / "checkpoints" / "batch-000" / "manifests").glob("*.json"))


@pytest.mark.slow
def test_resume_with_only_empty_manifests_is_one_line_and_keeps_the_files(sweep_copy, capsys):
    manifests = _unfinished(sweep_copy)
    assert manifests
    for m in manifests:
        m.write_text("{}")
    steps_before = sorted(p.name for p in (sweep_copy / "checkpoints" / "batch-000" / "steps")
                          .iterdir())
    assert main(["sweep", "--resume", str(sweep_copy), "--quiet"]) == 2
    line = _error_line(capsys)
    assert "no usable checkpoint" in line and "lists no files" in line
    assert sorted(p.name for p in (sweep_copy / "checkpoints" / "batch-000" / "steps")
                  .iterdir()) == steps_before
    assert all(m.read_text() == "{}" for m in manifests)


@pytest.mark.slow
def test_resume_with_every_checkpoint_corrupt_is_one_line(sweep_copy, capsys):
    _unfinished(sweep_copy)
    data = [f for f in (sweep_copy / "checkpoints").rglob("*")
            if f.is_file() and f.parent.name == "d"]
    assert data
    for f in data:
        f.write_bytes(f.read_bytes()[:10])
    assert main(["sweep", "--resume", str(sweep_copy), "--quiet"]) == 2
    line = _error_line(capsys)
    assert "no usable checkpoint" in line and "corrupt or truncated" in line


@pytest.mark.slow
def test_plot_on_garbled_metrics_names_the_file_and_line(sweep_copy, capsys):
    (metrics,) = (sweep_copy / "runs").glob("*/metrics.csv")
    header = metrics.read_text().splitlines()[0]
    width = len(header.split(","))
    metrics.write_text(header + "\n" + ",".join(["1"] * width) + "\n"
                       + ",".join(["zz"] * width) + "\n")
    assert main(["plot", str(sweep_copy)]) == 2
    line = _error_line(capsys)
    assert f"{metrics}:3" in line and "'zz' is not a number" in line
    metrics.write_text(header + "\n1,2\n")
    assert main(["plot", str(sweep_copy)]) == 2
    assert "2 cells under a header of" in _error_line(capsys)


def test_read_run_leaves_out_a_row_still_being_written(tmp_path):
    p = tmp_path / "metrics.csv"
    p.write_text("episode_return,env_steps\n1.5,256\n2.5,")
    assert {k: v.tolist() for k, v in read_run(p).items()} == {"episode_return": [1.5],
                                                               "env_steps": [256.0]}
    p.write_text("episode_return,env_steps\n1.5,256\n2.5,512\n")
    assert read_run(p)["env_steps"].tolist() == [256.0, 512.0]


def test_llm_eval_checks_its_paths_before_scoring(tmp_path, capsys):
    data = tmp_path / "d.jsonl"
    data.write_text(json.dumps({"id": "1", "task": "halfcheetah", "text": "it was fast"}) + "\n")
    assert main(["llm-eval", "--data", str(data), "--out", str(tmp_path / "no" / "p.jsonl")]) == 2
    assert "does not exist" in _error_line(capsys)
    assert main(["llm-eval", "--data", str(data), "--out", str(tmp_path)]) == 2
    assert "is a folder" in _error_line(capsys)
    (tmp_path / "cachefile").write_text("mine")
    for argv in (["llm-eval", "--data", str(data)], ["explain", "fast", "--env", "halfcheetah"]):
        assert main(argv + ["--cache", str(tmp_path / "cachefile")]) == 2
        assert "--cache" in _error_line(capsys)
    assert (tmp_path / "cachefile").read_text() == "mine"


def test_llm_eval_skips_a_deeply_nested_line_with_its_reason(tmp_path, capsys):
    data = tmp_path / "d.jsonl"
    data.write_text("[" * 100000 + "\n")
    assert main(["llm-eval", "--data", str(data)]) == 1  # no line could be scored
    err = capsys.readouterr().err
    assert f"{data}:1: skipped:" in err and "nested too deeply" in err


def test_an_unexpected_error_is_one_line_and_debug_shows_the_traceback(monkeypatch, capsys):
    def boom(args):
        raise ZeroDivisionError("division by zero\nsecond line")

    monkeypatch.setattr(commands, "cmd_plot", boom)
    assert main(["plot", "anything"]) == 1
    line = _error_line(capsys)
    assert "ZeroDivisionError: division by zero second line" in line and "--debug" in line
    with pytest.raises(ZeroDivisionError):
        main(["plot", "anything", "--debug"])
    monkeypatch.setenv("PREDILECT_DEBUG", "1")
    with pytest.raises(ZeroDivisionError):
        main(["plot", "anything"])


def test_an_os_error_names_the_file(monkeypatch, capsys):
    def denied(args):
        raise PermissionError(13, "Permission denied", "/some/file")

    monkeypatch.setattr(commands, "cmd_plot", denied)
    assert main(["plot", "anything"]) == 2
    assert _error_line(capsys) == "predilect: error: /some/file: Permission denied"


@pytest.mark.parametrize("argv, expected", [
    (["train", "--max-queries", "99999999999"], "--max-queries = 99999999999: must be an "
                                                "integer in [1, 1000000]"),
    (["train", "--seeds", "100000000"], "--seeds = 100000000: must be an integer in [1, 10000]"),
    (["train", "--ensemble", "1000000"], "--ensemble = 1000000: must be an integer in [1, 64]"),
    (["train", "--steps", str(2**31)], "must be an integer in [1, 2147483647]"),
    (["sweep", "--queries", "100,0"], "--queries = '100,0': 0 is not in [1, 1000000]"),
    (["sweep", "--queries", "100,10000000"], "10000000 is not in [1, 1000000]"),
])
def test_integer_options_have_bounds_checked_before_any_work(argv, expected, capsys):
    assert main(argv + ["--out", "/nonexistent/never-created"]) == 2
    assert expected in _error_line(capsys)
    assert not Path("/nonexistent/never-created").exists()


@pytest.mark.slow
def test_every_config_field_is_a_flag_recorded_and_resumed(tmp_path, capsys):
    from predilect_jax.config.fields import config_fields

    parser = cli.build_parser()
    train = parser._subparsers._group_actions[0].choices["train"]
    known = {s for a in train._actions for s in a.option_strings}
    assert {f.flag for f in config_fields()} <= known
    assert main(["train", "--env", "target", "--steps", "2048", "--out", str(tmp_path), "--quiet",
                 "--ppo.learning-rate", "0.001", "--pref.reward-hidden", "32,32",
                 "--no-pref.reward-obs-norm"]) == 0
    (run,) = tmp_path.iterdir()
    meta = json.loads((run / "sweep.json").read_text())
    assert meta["train"]["ppo"]["learning_rate"] == 0.001
    assert meta["train"]["pref"]["reward_hidden"] == [32, 32]
    assert meta["train"]["pref"]["reward_obs_norm"] is False
    capsys.readouterr()
    assert main(["sweep", "--resume", str(run), "--quiet"]) == 0  # same config rebuilt


@pytest.mark.parametrize("argv, expected", [
    (["--ppo.num-envs", "0"], "ppo.num_envs = 0: must be > 0"),
    (["--ppo.activation", "foo"], "ppo.activation = 'foo'; allowed: relu, tanh, elu, swish"),
    (["--pref.max-gap", "-1"], "pref.max_gap = -1: must be >= 0"),
    (["--pref.reward-hidden", "0"], "--pref.reward-hidden = '0': layer sizes"),
    (["--ppo.gamma", "nan"], "--ppo.gamma = nan: must be a finite number"),
])
def test_a_bad_config_flag_is_one_line(argv, expected, capsys, tmp_path):
    assert main(["train", "--env", "target", "--out", str(tmp_path)] + argv) == 2
    assert expected in _error_line(capsys)


def test_env_kwargs_set_a_builtin_envs_own_settings_and_mjx_only_ones_stay_refused(capsys):
    from predilect_jax.config import TrainConfig

    cfg = TrainConfig.from_settings("target", "smoke", {"env.episode_length": "20"})
    assert dict(cfg.env_overrides)["episode_length"] == 20
    cfg = TrainConfig.from_settings("social_nav", "smoke", {"env.episode_length": "30"})
    assert dict(cfg.env_overrides)["episode_length"] == 30
    for kwargs, words in (("no_such=1", "has no setting 'no_such'; allowed: episode_length"),
                          ("episode_length=abc", "must be an integer"),
                          ("physics=warp", "target is not an MJX env")):
        assert cli.main(["train", "--env", "target", "--preset", "smoke", "--env-kwargs",
                         kwargs]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err, err


def test_compare_defaults_30_seeds_half_runs_on_target_and_the_baseline_at_n_and_2n(
        monkeypatch, capsys):
    from predilect_jax.cli import compare
    from predilect_jax.cli.parser import COMPARE_STEPS

    seen = []
    monkeypatch.setattr(compare, "_sweep", lambda args: seen.append(args) or {
        "summary": [], "complete": False, "folder": "x"})
    for argv, steps, queries in ((["compare"], COMPARE_STEPS, [10, 20]),
                                 (["compare", "--steps", "20480"], 20480, [10, 20]),
                                 (["compare", "--baseline-at", "1,2,4", "--queries", "5"],
                                  COMPARE_STEPS, [5, 10, 20]),
                                 (["compare", "--env", "social_nav"], None, [10, 20]),
                                 (["compare", "--preset", "smoke"], None, [10, 20])):
        cli.main(argv)  # the stub sweep's empty summary ends it: only its options matter here
        args = seen.pop()
        assert (args.seeds, args.steps, args.queries) == (30, steps, queries), argv
    capsys.readouterr()
    for bad in ("2,4", "1,1", "1,4,2"):
        assert cli.main(["compare", "--baseline-at", bad]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"--baseline-at {bad}" in err, err
