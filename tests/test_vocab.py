"""Vocabulary files (--vocab): words added to a task's features, a new task declared, every
bad file one clear line, and answers cached per vocabulary."""

import json

import pytest

from predilect_jax.cli import main as cli
from predilect_jax.language.backends import make_backend
from predilect_jax.language.cache import CachedBackend
from predilect_jax.language.tasks import task_language
from predilect_jax.language.vocab import VocabError, load_vocab, use_vocab

MORE_WORDS = """
[halfcheetah.features."control effort"]
synonyms = ["thrust"]
aliases = ["action l2"]
high = ["bonkers*"]
low = ["serene"]
"""

NEW_TASK = """
[drone]
context = "You are a drone that must land on a pad."
[drone.features."distance to pad"]
feature = "pad_distance"
direction = -1
synonyms = ["pad distance"]
high = ["missed the pad"]
low = ["landed on the pad"]
"""


@pytest.fixture(autouse=True)
def no_vocab():
    use_vocab(None)
    yield
    use_vocab(None)


def _write(tmp_path, text, name="v.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_added_words_reach_the_offline_rules_and_name_resolution(tmp_path):
    explain = make_backend("offline").explain
    text = "the legs looked bonkers"
    assert explain(text, task_language("halfcheetah"))[0] == []
    use_vocab(load_vocab(_write(tmp_path, MORE_WORDS)))
    task = task_language("halfcheetah")
    (t,), _ = explain(text, task)
    assert (t.feature, t.sentiment, t.value) == ("control effort", "negative", "high")
    assert task.resolve("action L2").name == "control effort"
    assert "effort" in task.feature("control effort").synonyms  # nothing is removed
    use_vocab(None)
    assert explain(text, task_language("halfcheetah"))[0] == []


def test_a_new_task_needs_no_env_and_scores_with_llm_eval(tmp_path, capsys):
    vocab = _write(tmp_path, NEW_TASK)
    data = tmp_path / "d.jsonl"
    data.write_text(json.dumps({"id": "1", "task": "drone", "text": "it landed on the pad",
                                "labels": [{"feature": "pad distance", "sentiment": "positive",
                                            "value": "low"}]}) + "\n")
    assert cli.main(["llm-eval", "--data", str(data)]) == 1  # unknown task without the file
    assert "unknown task 'drone'" in capsys.readouterr().err
    assert cli.main(["llm-eval", "--data", str(data), "--vocab", str(vocab), "--json"]) == 0
    scores = json.loads(capsys.readouterr().out)
    assert scores["items"] == 1 and scores["exact_triple_recall"] == 1.0


def test_json_files_work_too(tmp_path, capsys):
    p = _write(tmp_path, json.dumps({"halfcheetah": {"features": {"speed": {
        "high": ["skedaddl*"]}}}}), "v.json")
    assert cli.main(["explain", "--env", "halfcheetah", "it skedaddled"]) == 0
    assert json.loads(capsys.readouterr().out)["triples"] == []
    assert cli.main(["explain", "--env", "halfcheetah", "--vocab", str(p), "it skedaddled"]) == 0
    assert json.loads(capsys.readouterr().out)["triples"] == [
        {"feature": "speed", "sentiment": "positive", "value": "high"}]


@pytest.mark.parametrize("text, expected", [
    ("[halfcheetah", "unreadable (TOMLDecodeError"),
    ("x = 1", "[x]: a table with context and/or features, not int"),
    ("[halfcheetah]\ncolour = 'red'", "[halfcheetah]: unknown key 'colour'; allowed: context, "
                                      "features"),
    ("[halfcheetah.features.speed]\nhigh = 'fast'", "features.'speed'.high: a list of non-empty"),
    ("[halfcheetah.features.speed]\nhigh = ['Fast']", "phrases are lower case; got 'Fast'"),
    ("[halfcheetah.features.speed]\nwords = ['x']", "unknown key 'words'; allowed: synonyms"),
    ("[halfcheetah.features.speed]\ndirection = 2", "direction = 2: allowed: 1, 0, -1"),
    ("[halfcheetah.features.grip]\nhigh = ['tight']", "'grip'] is a new feature (the task "
                                                      "has: speed, control effort); it needs "
                                                      "feature and direction"),
    ("[drone.features.height]\nfeature = 'z'\ndirection = 1", "[drone] is a new task; it needs "
                                                              "a context"),
])
def test_a_bad_vocabulary_file_is_one_line_naming_the_place(tmp_path, capsys, text, expected):
    p = _write(tmp_path, text)
    assert cli.main(["explain", "--env", "halfcheetah", "--vocab", str(p), "fast"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and expected in err and str(p) in err


def test_a_missing_or_wrongly_named_file(tmp_path):
    with pytest.raises(VocabError, match="no such file"):
        load_vocab(tmp_path / "none.toml")
    with pytest.raises(VocabError, match="ends in .toml or .json"):
        load_vocab(_write(tmp_path, MORE_WORDS, "v.txt"))


def test_offline_answers_are_cached_per_vocabulary(tmp_path):
    cached = CachedBackend(make_backend("offline"), tmp_path / "cache")
    text = "the legs looked bonkers"
    assert cached.explain(text, task_language("halfcheetah"))[0] == []
    use_vocab(load_vocab(_write(tmp_path, MORE_WORDS)))
    got, diag = cached.explain(text, task_language("halfcheetah"))
    assert diag["cache"] == "miss" and [t.feature for t in got] == ["control effort"]
