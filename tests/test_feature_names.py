"""Features asked for by any reasonable name: resolution, renaming, and every path a name comes
in by (a data set, `predilect explain --features`, a labeller's CSV, the Python API)."""

import json

import pytest

from predilect_jax.cli import main as cli
from predilect_jax.feedback import queries as queries_lib
from predilect_jax.feedback import study
from predilect_jax.feedback.store import AnswerStore
from predilect_jax.language.backends import make_backend
from predilect_jax.language.evaluate import evaluate
from predilect_jax.language.tasks import task_language


@pytest.mark.parametrize("task, name, feature", [
    ("halfcheetah", "speed", "speed"),
    ("halfcheetah", "x-axis velocity", "speed"),  # the paper's name (Sec. 5)
    ("halfcheetah", "Velocity (forward)", "speed"),  # other order, punctuation, case
    ("halfcheetah", "L2 norm of the action", "control effort"),
    ("reacher", "distance between the fingers and the goal", "distance to target"),  # paper
    ("reacher", "fingertip-target distance", "distance to target"),
    ("reacher", "actuator effort", "control effort"),
    ("walker2d", "height of the torso above the ground", "torso height"),
    ("walker2d", "Torso_Height", "torso height"),
    ("social_nav", "how far the robot stays from people", "distance to human"),
    ("social_nav", "dist_to_goal", "distance to goal"),
    ("social_nav", "Distances to humans", "distance to human"),
])
def test_names_resolve_to_the_feature_they_mean(task, name, feature):
    assert task_language(task).resolve(name).name == feature


@pytest.mark.parametrize("task, name, expected", [
    ("social_nav", "distance", "ambiguous in social_nav (it could be 'distance to goal' or "
                               "'distance to human')"),
    ("halfcheetah", "torso height", "matches none of halfcheetah's features"),
    ("reacher", "colour", "matches none of reacher's features"),
    ("reacher", "  ", "not a name"),
])
def test_a_name_that_fits_nothing_or_two_features_is_one_clear_error(task, name, expected):
    with pytest.raises(KeyError) as e:
        task_language(task).resolve(name)
    msg = e.value.args[0]
    assert expected in msg and repr(name) in msg and "\n" not in msg
    # the error lists every feature with the names it accepts
    for f in task_language(task).features:
        assert repr(f.name) in msg and f.synonyms[0] in msg


def test_with_features_renames_and_answers_come_back_under_the_callers_names():
    task = task_language("halfcheetah").with_features(["x-axis velocity", "wasted energy"], None)
    assert task.names == ["x-axis velocity", "wasted energy"]
    assert [f.feature for f in task.features] == ["x_velocity", "control_effort"]
    triples, _ = make_backend("offline").explain("it ran fast but flailed its legs", task)
    assert {(t.feature, t.sentiment, t.value) for t in triples} == {
        ("x-axis velocity", "positive", "high"), ("wasted energy", "negative", "high")}
    with pytest.raises(KeyError, match="both name halfcheetah's 'speed'"):
        task_language("halfcheetah").with_features(["speed", "forward velocity"], None)


def _line(i, **kw):
    base = {"id": str(i), "task": "halfcheetah", "text": "it was really fast",
            "labels": [{"feature": "forward velocity", "sentiment": "positive",
                        "value": "high"}]}
    return json.dumps({**base, **kw})


def test_a_data_set_with_its_own_feature_names_is_scored_in_full():
    lines = [_line(1, features=["forward velocity", "action magnitude"]),
             _line(2),  # no feature list: the label's name stands in for the feature
             _line(3, features=["forward velocity", "colour"])]
    scores, preds, errors = evaluate(lines, make_backend("offline"))
    assert scores["items"] == 3 and scores["lines"] == 2 and scores["skipped"] == 1
    assert errors[0]["line"] == 3 and "'colour' matches none" in errors[0]["reason"]
    assert [p["triples"] for p in preds] == [
        [{"feature": "forward velocity", "sentiment": "positive", "value": "high"}]] * 2
    assert scores["feature_accuracy"] == pytest.approx(2 / 3)  # the skipped item's miss counts


def test_explain_features_option(capsys):
    assert cli.main(["explain", "--env", "reacher", "--features",
                     "distance between the fingers and the goal", "it reached the target"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["triples"] == [{"feature": "distance between the fingers and the goal",
                               "sentiment": "positive", "value": "low"}]
    assert cli.main(["explain", "--env", "reacher", "--features", "colour", "it reached it"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("predilect: error: --features: feature 'colour' matches none")


def test_a_labellers_csv_may_name_features_its_own_way(tmp_path):
    qdir = tmp_path / "q"
    queries_lib.export(qdir, num_pairs=2, segment_length=10, seed=1, scale=10, videos=False)
    db = tmp_path / "a.db"
    store = AnswerStore(db, ["q000", "q001"])
    store.enroll(["p1"])
    store.answer("p1", "q000", "A", "it kept away from the people")
    store.answer("p1", "q001", "B", "it went straight for the star")
    store.close()
    labels = tmp_path / "labels.csv"
    labels.write_text("participant,query_id,feature,sentiment,value\n"
                      "p1,q000,pedestrian distance,positive,high\n"
                      "p1,q001,Distance (goal),positive,low\n")
    rep = study.report(db, qdir, labels, make_backend("offline"))
    assert rep["llm"]["items"] == 2 and rep["llm"]["feature_accuracy"] == 1.0
    labels.write_text("participant,query_id,feature,sentiment,value\n"
                      "p1,q000,colour,positive,high\n")
    with pytest.raises(Exception, match="'colour' matches none of social_nav's features"):
        study.report(db, qdir, labels, make_backend("offline"))


def test_every_tasks_language_names_real_env_features_in_their_direction():
    import envs
    from predilect_jax.language.tasks import TASKS

    assert set(TASKS) == set(envs.names())
    for name, lang in TASKS.items():
        env = envs.make(name)
        for f in lang.features:
            assert f.feature in env.feature_names, (name, f.feature)
            i = env.feature_names.index(f.feature)
            assert f.direction == env.feature_directions[i], (name, f.feature)
