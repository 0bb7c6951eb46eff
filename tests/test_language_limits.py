"""Language rules that never hang and never raise: the length cap at every entry, the worst
text shapes at the cap within a fixed time, random unicode through the offline rules, and a
cache that never uses an entry it cannot trust (docs/reliability.md)."""

import json
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from predilect_jax.cli import main as cli
from predilect_jax.language.backends import OfflineBackend, OpenAIBackend
from predilect_jax.language.cache import CachedBackend
from predilect_jax.language.evaluate import evaluate
from predilect_jax.language.limits import MAX_TEXT_CHARS
from predilect_jax.language.offline import explain_offline
from predilect_jax.language.parse import SENTIMENTS, VALUES
from predilect_jax.language.tasks import task_language

SOCIAL = task_language("social_nav")
TASKS = [task_language(e) for e in ("social_nav", "reacher", "halfcheetah")]
HUGE = "it was slow and bumped into people, " * 3000  # about 100 KB

# Repetitions that make rules and regexes work hardest: many clauses, many statements of one
# feature, negations, qualifiers, and the classic backtracking shapes (runs of one letter before
# a mismatch, nested brackets and quotes, no spaces at all).
SHAPES = {"sentence": "it was too slow and bumped into people, but it reached the goal fast. ",
          "words": "slow ", "commas": "slow, ", "punctuation": "!?.,;:-()\"' ", "letters": "a",
          "letters-then-mismatch": "aaaaaaaaaaaaaaaaaaaaaaaa!", "spaces": " ",
          "negations": "never not no ", "qualifiers": "very ", "quotes": "'\"",
          "brackets": "((((]]", "hyphens": "-a", "digits": "123 ", "emoji": "\U0001f642 slow ",
          "one-long-word": "slowquickfastbumpedgoal", "other": "the other one was slow, this one ",
          "at-first": "at first it was slow, then fast. "}


def at_cap(shape: str) -> str:
    return (shape * (MAX_TEXT_CHARS // len(shape) + 1))[:MAX_TEXT_CHARS]


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS, ids=lambda t: t.task)
def test_the_worst_shapes_at_the_cap_each_finish_within_a_fixed_time(task):
    """At most 1.2 s per text on the 2-core CPU (docs/reliability.md); 20 s is a hang."""
    explain_offline("warm up", task)
    for name, shape in SHAPES.items():
        t0 = time.perf_counter()
        triples = explain_offline(at_cap(shape), task)[0]
        took = time.perf_counter() - t0
        assert took < 20, (task.task, name, took)
        assert all(t.feature in task.names for t in triples)


def test_a_text_over_the_cap_is_refused_at_every_entry_without_reading_it(tmp_path, capsys):
    assert cli.main(["explain", "--env", "social_nav", HUGE]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"at most {MAX_TEXT_CHARS:,}" in err, err
    assert f"{len(HUGE):,} characters" in err
    for backend in (OfflineBackend(), OpenAIBackend(base_url="http://127.0.0.1:9/v1",
                                                    model="m", retries=0)):
        t0 = time.perf_counter()
        triples, diag = backend.explain(HUGE, SOCIAL)
        assert triples == [] and f"at most {MAX_TEXT_CHARS:,}" in diag["error"]
        assert time.perf_counter() - t0 < 1  # neither the rules nor a server saw it
        assert "attempts" not in diag
    lab = [{"feature": "speed", "sentiment": "negative", "value": "low"}]
    data = tmp_path / "eval.jsonl"
    data.write_text("\n".join(json.dumps({"id": i, "task": "social_nav", "text": t,
                                          "labels": lab})
                              for i, t in (("a", "it was slow"), ("b", HUGE))) + "\n")
    assert cli.main(["llm-eval", "--data", str(data), "--json"]) == 1  # a skip, not allowed
    out = capsys.readouterr()
    assert f"{data}:2: skipped: field 'text': text of {len(HUGE):,} characters" in out.err
    scores = json.loads(out.out)
    assert scores["items"] == 2 and scores["lines"] == 1 and scores["skipped"] == 1


def test_the_cap_is_the_study_forms():
    from predilect_jax.feedback.store import MAX_TEXT

    assert MAX_TEXT == MAX_TEXT_CHARS


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=400))
def test_offline_rules_never_raise_on_random_unicode(text):
    for task in TASKS:
        triples, _ = explain_offline(text, task)
        for t in triples:
            assert t.feature in task.names and t.sentiment in SENTIMENTS and t.value in VALUES


WORDS = ["slow", "fast", "not", "never", "very", "the", "other", "one", "it", "was", "people",
         "goal", "bumped", "at first", "but", "and", "ahead", "\u00e9", "\U0001f642", "quickly"]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.one_of(st.sampled_from(WORDS), st.sampled_from(list(".,;:!?'\"()- \n")),
                          st.text(max_size=3)), max_size=80))
def test_offline_rules_never_raise_on_random_mixes_of_cue_words_and_punctuation(parts):
    text = " ".join(parts)
    for task in TASKS:
        explain_offline(text, task)


# --- the answer cache ---------------------------------------------------------------------

def _cached_once(tmp_path):
    cached = CachedBackend(OfflineBackend(), tmp_path / "cache")
    first = cached.explain("it was slow", SOCIAL)
    (entry,) = (tmp_path / "cache").glob("*.json")
    return cached, first, entry


def _damage_truncate(entry):
    entry.write_bytes(entry.read_bytes()[: len(entry.read_bytes()) // 2])


def _damage_byte(entry):  # still JSON: one triple's value flipped
    data = json.loads(entry.read_text())
    data["triples"][0]["value"] = "high" if data["triples"][0]["value"] == "low" else "low"
    entry.write_text(json.dumps(data))


def _damage_other_text(entry):
    data = json.loads(entry.read_text())
    data["text"] = "it was fast"
    entry.write_text(json.dumps(data))


def _damage_binary(entry):
    entry.write_bytes(b"\xff\xfe\x00garbage")


@pytest.mark.parametrize("damage", [_damage_truncate, _damage_byte, _damage_other_text,
                                    _damage_binary], ids=lambda f: f.__name__[8:])
def test_a_damaged_cache_entry_is_set_aside_named_and_never_used(tmp_path, damage):
    _, (good, _), entry = _cached_once(tmp_path)
    assert good  # "slow" gives a speed triple
    damage(entry)
    broken = entry.read_bytes()
    cached = CachedBackend(OfflineBackend(), tmp_path / "cache")
    triples, diag = cached.explain("it was slow", SOCIAL)
    assert triples == good and diag["cache"] == "miss"  # asked again, not read
    assert str(entry) in diag["cache_set_aside"] and len(cached.set_aside) == 1
    (kept,) = (tmp_path / "cache" / "set_aside").glob("*.json")
    assert kept.read_bytes() == broken  # kept as it was, for inspection
    again = CachedBackend(OfflineBackend(), tmp_path / "cache").explain("it was slow", SOCIAL)
    assert again[1]["cache"] == "hit" and again[0] == good  # the fresh entry is whole


def test_an_entry_written_before_digests_is_still_used(tmp_path):
    _, (good, _), entry = _cached_once(tmp_path)
    data = json.loads(entry.read_text())
    del data["sha256"]
    entry.write_text(json.dumps(data))
    triples, diag = CachedBackend(OfflineBackend(), tmp_path / "cache").explain("it was slow",
                                                                                 SOCIAL)
    assert diag["cache"] == "hit" and triples == good


def test_llm_eval_names_the_cache_entries_it_set_aside(tmp_path, capsys):
    cache = tmp_path / "cache"
    lab = [{"feature": "speed", "sentiment": "negative", "value": "low"}]
    data = tmp_path / "eval.jsonl"
    data.write_text(json.dumps({"id": "a", "task": "social_nav", "text": "it was slow",
                                "labels": lab}) + "\n")
    assert cli.main(["llm-eval", "--data", str(data), "--cache", str(cache)]) == 0
    (entry,) = cache.glob("*.json")
    _damage_truncate(entry)
    capsys.readouterr()
    assert cli.main(["llm-eval", "--data", str(data), "--cache", str(cache)]) == 0
    err = capsys.readouterr().err
    assert f"cache: {entry}: not JSON" in err and "moved to" in err, err


def test_the_cache_can_still_be_imported_from_backends():
    from predilect_jax.language import backends

    assert backends.CachedBackend is CachedBackend
