"""An env of one's own (docs/your-own-env.md), defined outside the package (tests/own_env.py):
from ``--env pkg.module:Class``, an installed entry point and ``register_env``; every bad
input one line; its features read by the language layer."""

import json

import pytest

import predilect_jax
from predilect_jax.cli import main as cli
from predilect_jax.config import ConfigError, TrainConfig
from predilect_jax.config import ENVS, env_names

SMALL = ["--preset", "smoke", "--steps", "512", "--env-kwargs", "episode_length=16,gain=0.5",
         "--method", "predilect", "--queries", "8", "--quiet", "--no-plot"]


@pytest.fixture(autouse=True)
def _registry():
    """Whatever a test registers leaves with it (other tests iterate over the envs)."""
    before = dict(ENVS)
    yield
    for name in set(ENVS) - set(before):
        del ENVS[name]


def _dist(root, name, entry):
    """An installed package of metadata only, as pip leaves it: NAME.dist-info on sys.path."""
    d = root / f"{name}-0.1.dist-info"
    d.mkdir()
    (d / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    (d / "entry_points.txt").write_text(f"[predilect_jax.envs]\n{entry}\n")


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("predilect: error: "), err
    return err[0]


def _folder(out):
    (folder,) = out.iterdir()
    return folder


@pytest.mark.slow
def test_a_spec_trains_from_the_cli_and_resumes(tmp_path, capsys):
    assert cli.main(["train", "--env", "own_env:Push", *SMALL, "--out", str(tmp_path)]) == 0
    folder = _folder(tmp_path)
    meta = json.loads((folder / "sweep.json").read_text())
    assert meta["env"] == "own_env:Push" and meta["args"]["env_kwargs"] == "episode_length=16,gain=0.5"
    assert dict(map(tuple, meta["train"]["env_overrides"])) == {"episode_length": 16, "gain": 0.5}
    assert f"results in {folder}" in capsys.readouterr().out
    assert cli.main(["sweep", "--resume", str(folder), "--quiet", "--no-plot"]) == 0
    assert "resuming after chunk 4 of 4" in capsys.readouterr().err  # nothing left to train


@pytest.mark.slow
def test_an_entry_point_is_listed_in_help_and_trains(tmp_path, monkeypatch, capsys):
    site = tmp_path / "site"
    site.mkdir()
    _dist(site, "pushbot", "pushbot = own_env:Push")
    monkeypatch.syspath_prepend(str(site))
    assert "pushbot" in env_names()
    with pytest.raises(SystemExit):
        cli.main(["train", "--help"])
    assert "pushbot" in capsys.readouterr().out
    out = tmp_path / "runs"
    assert cli.main(["train", "--env", "pushbot", *SMALL, "--out", str(out)]) == 0
    meta = json.loads((_folder(out) / "sweep.json").read_text())
    assert meta["env"] == "pushbot" and ENVS["pushbot"].features == ("push_force", "distance")


@pytest.mark.slow
def test_register_env_trains_from_python_into_a_cli_folder(tmp_path):
    from own_env import Bare, PushConfig

    predilect_jax.register_env("my_push", Bare, features=["push_force", "distance"],
                               directions={"push_force": "lower", "distance": -1},
                               config=PushConfig)
    result = predilect_jax.train({"env": "my_push", "preset": "smoke", "total_steps": 512,
                                  "env.episode_length": 16, "env.gain": 0.5},
                                 method="predilect", queries=8, out=tmp_path / "py",
                                 quiet=True, plot=False)
    assert result.complete and result.folder.parent == tmp_path / "py"
    (row,) = result.summary
    assert row["method"] == "predilect" and row["queries"] == 8 and row["seeds"] == 1
    # the CLI's folder: the same recorded options and config as `predilect train` writes
    assert cli.main(["train", "--env", "my_push", *SMALL, "--out", str(tmp_path / "cli")]) == 0
    py = json.loads((result.folder / "sweep.json").read_text())
    sh = json.loads((_folder(tmp_path / "cli") / "sweep.json").read_text())
    assert py["train"] == sh["train"] and py["grid"] == sh["grid"]
    assert {k: v for k, v in py["args"].items() if k != "env_kwargs"} == {
        k: v for k, v in sh["args"].items() if k != "env_kwargs"}
    # and the CLI resumes it
    assert cli.main(["sweep", "--resume", str(result.folder), "--quiet", "--no-plot"]) == 0


def test_a_train_config_becomes_the_settings_that_rebuild_it():
    from predilect_jax.api import settings_of

    cfg = TrainConfig.from_settings("own_env:Push", "smoke", {
        "total_steps": 4096, "ppo.num_envs": 4, "pref.reward_obs_norm": False,
        "explain_features": ["distance"], "env.gain": 2.0, "alpha_plus": 0.3})
    settings = settings_of(cfg, "paper")
    back = TrainConfig.from_settings("own_env:Push", "paper", settings)
    assert back == cfg
    assert settings["env.gain"] == 2.0 and settings["ppo.num_envs"] == 4


BAD_MODULE = "import a_dependency_nobody_installed\n"


@pytest.mark.parametrize("env, message", [
    ("broken_own_env:Env", "module 'broken_own_env' does not import (ModuleNotFoundError: No "
                           "module named 'a_dependency_nobody_installed')"),
    ("own_env:NotAnEnv", "NotAnEnv is not an env: it has no reset, step, observation_size, "
                         "action_size"),
    ("own_env:ThreeFeatures", "step returns state.info['features'] of shape (3,), but 2 "
                              "features are declared (push_force, distance)"),
    ("own_env:BadDirection", "direction 2 of feature 'push_force'; allowed: 1 or 'higher'"),
    ("own_env:NotJittable", "step does not trace under jit (TracerBoolConversionError"),
    ("own_env:Missing", "module 'own_env' has no 'Missing'"),
])
def test_each_bad_env_is_one_line(env, message, tmp_path, monkeypatch, capsys):
    (tmp_path / "broken_own_env.py").write_text(BAD_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "runs"
    assert cli.main(["train", "--env", env, *SMALL, "--out", str(out)]) == 2
    line = _one_line(capsys)
    assert message in line and repr(env) in line, line
    assert not out.exists() or not any(out.iterdir())


def test_debug_shows_the_tracer_error_traceback(tmp_path, capsys):
    assert cli.main(["train", "--env", "own_env:NotJittable", *SMALL, "--out", str(tmp_path),
                     "--debug"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" in err and "TracerBoolConversionError" in err
    assert err.strip().splitlines()[-1].startswith("predilect: error: env 'own_env:NotJittable'")


def test_names_that_clash_with_a_built_in_env_are_refused(tmp_path, monkeypatch, capsys):
    from own_env import Push

    with pytest.raises(ConfigError, match="name 'reacher' clashes with the built-in env") as e:
        predilect_jax.register_env("reacher", Push)
    assert "\n" not in str(e.value)
    assert ENVS["reacher"].module == "envs.reacher"
    _dist(tmp_path, "rogue", "reacher = own_env:Push")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert cli.main(["train", "--env", "reacher", "--out", str(tmp_path / "runs")]) == 2
    assert "the entry point reacher = own_env:Push of package rogue clashes with the " \
           "built-in env 'reacher'" in _one_line(capsys)


@pytest.mark.parametrize("kwargs, message", [
    ("gain", "'gain' is not key=value"),
    ("episode_length=16,friction=2", "env 'own_env:Push' has no setting 'friction'; allowed: "
                                     "episode_length, gain"),
    ("gain=strong", "gain = 'strong': must be a number"),
    ("episode_length=1.5", "episode_length = '1.5': must be an integer"),
])
def test_bad_env_kwargs_are_one_line(kwargs, message, tmp_path, capsys):
    args = ["train", "--env", "own_env:Push", "--env-kwargs", kwargs, "--out", str(tmp_path)]
    assert cli.main(args) == 2
    assert message in _one_line(capsys)


def test_register_env_checks_its_declarations():
    from own_env import Bare, Push, PushConfig

    with pytest.raises(ConfigError, match=r"of shape \(2,\), but 1 features are declared"):
        predilect_jax.register_env("p1", Bare, features=["a"], directions=[1], config=PushConfig)
    with pytest.raises(ConfigError, match="direction 'up' of feature 'distance'; allowed"):
        predilect_jax.register_env("p2", Push, directions=["lower", "up"])
    with pytest.raises(ConfigError, match="declares no config_class"):
        predilect_jax.register_env("p3", Bare, features=["a", "b"], directions=[1, 1])
    with pytest.raises(ConfigError, match="words for 'force', not a feature"):
        predilect_jax.register_env("p4", Push, words={"force": {"high": ["hard"]}})
    assert not {"p1", "p2", "p3", "p4"} & set(ENVS)


def test_explain_answers_for_the_envs_own_features(capsys):
    assert cli.main(["explain", "--env", "own_env:Push", "it pushed too hard"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["triples"] == [{"feature": "push force", "sentiment": "negative", "value": "high"}]
    assert cli.main(["explain", "--env", "own_env:Push", "it was gentle"]) == 0
    assert json.loads(capsys.readouterr().out)["triples"] == [
        {"feature": "push force", "sentiment": "positive", "value": "low"}]
    assert cli.main(["explain", "--env", "own_env:Nope", "it was gentle"]) == 2
    assert "module 'own_env' has no 'Nope'" in _one_line(capsys)


def test_the_prompt_names_an_own_envs_units_and_words_and_leaves_ours_as_they_were():
    from predilect_jax.language.prompt import build_prompt
    from predilect_jax.language.tasks import task_language

    own = build_prompt("it pushed too hard", task_language("own_env:Push"))
    assert "[push force, distance]" in own and "push a block" in own
    assert "About push force: in N; also called push, push_force, force; high means pushed " \
           "too hard, shoved; low means gentle, softly." in own
    assert "About" not in build_prompt("it was fast", task_language("halfcheetah"))


def test_a_feature_without_words_is_read_by_its_name_and_head_word():
    from predilect_jax.language.declared import language_of

    task = language_of("t", ("gripper_force", "x_velocity", "y_velocity"), (-1, 1, 0), {}, None,
                       "Arm")
    f, x, y = task.features
    assert (f.name, f.synonyms) == ("gripper force", ("gripper_force", "force"))
    assert x.synonyms == ("x_velocity",) and y.synonyms == ("y_velocity",)  # "velocity": both


def test_an_own_renderer_draws_query_clips_and_videos():
    import numpy as np

    import envs
    from predilect_jax.feedback.render import frames
    from predilect_jax.analysis.video import check_renderable

    env = envs.make("examples.slider:Slider")
    states = {"x": np.array([0.0, 0.5]), "v": np.zeros(2), "mark": np.array([0.3, 0.3])}
    pics = frames("examples.slider:Slider", env, states, scale=4)
    assert pics.shape == (2, 40, 64, 3) and pics.dtype == np.uint8
    assert not np.array_equal(pics[0], pics[1])  # the cart moved
    check_renderable("examples.slider:Slider")
    with pytest.raises(ConfigError, match="has no renderer"):
        check_renderable("own_env:Push")



def _doc_rows():
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "your-own-env.md").read_text()
    table = text.split("| kind of sentence | example | read as | right |")[1].split("\n\n")[0]
    return [[c.strip() for c in line.strip("|").split("|")]
            for line in table.strip().splitlines()[1:]]


def test_the_docs_table_of_a_feature_nobody_wrote_words_for_is_what_the_rules_do():
    from predilect_jax.language.declared import language_of
    from predilect_jax.language.offline import explain_offline

    task = language_of("arm", ("gripper_force", "cup_height"), (-1, 1), {}, None, "Arm")
    rows = _doc_rows()
    assert len(rows) >= 8 and {r[3].split()[0] for r in rows} >= {"yes", "no"}
    for kind, example, read_as, right in rows:
        triples = explain_offline(example, task)[0]
        got = "; ".join(f"{t.feature} {t.sentiment} {t.value}" for t in triples) or "nothing"
        assert got == read_as, (kind, example, got)
        if got == "nothing":
            assert right == "no", (kind, example)
