"""Language layer: the paper's examples, parser tolerance and strictness (with fuzzing), offline
rules, the OpenAI-compatible backend against a local mock server, the cache, and the CLI."""

import http.server
import json
import threading
import time
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from predilect_jax.cli import main as cli
from predilect_jax.language.backends import OfflineBackend, OpenAIBackend
from predilect_jax.language.cache import CachedBackend
from predilect_jax.language.parse import SENTIMENTS, VALUES, Triple, format_triples, parse
from predilect_jax.language.prompt import build_prompt
from predilect_jax.language.tasks import task_language

ROOT = Path(__file__).resolve().parents[1]
SOCIAL = task_language("social_nav")


def triples(*ts):
    return [Triple(*t) for t in ts]


# --- prompt and registry ---------------------------------------------------------------------

def test_prompt_is_the_papers_with_the_task_features():
    p = build_prompt("was less close to hitting a human/wall", SOCIAL)
    assert p.startswith("You are a robot navigating a corridor with humans walking around")
    assert "[distance to goal, distance to human, speed]" in p
    assert "'was less close to hitting a human/wall'" in p
    assert "[feature:insert feature, sentiment:insert positive or negative, value: insert high or low]" in p


def test_every_env_declares_language_features_for_its_feature_tensor():
    import envs

    for name in envs.names():
        lang = task_language(name)
        cls = getattr(__import__(envs.module_name(name), fromlist=["x"]),
                      envs.env_facts(name).cls)
        for f in lang.features:
            i = list(cls.feature_names).index(f.feature)
            assert f.direction == cls.feature_directions[i], (name, f.name)


# --- parser ----------------------------------------------------------------------------------

@pytest.mark.parametrize("text", [
    "[feature: distance to human, sentiment: positive, value: high]",
    "[Feature: Distance To Human, Sentiment: POSITIVE, Value: High]",
    "**feature**: `distance to humans`, **sentiment**: positive, **value**: high",
    '{"feature": "distance to human", "sentiment": "positive", "value": "high"}',
    "feature = 'distance-to-human' ; sentiment = positive ; magnitude = high",
    "- feature: human distance, sentiment: positive, value: high.",
    "Sure! Here you go:\n1. [feature:distance to human,sentiment:positive,value:high]\nThanks",
])
def test_parser_tolerates_layout(text):
    r = parse(text, SOCIAL)
    assert r.triples == triples(("distance to human", "positive", "high")), r


def test_parser_reads_the_papers_output_and_its_own_format():
    out = ("[feature: distance to human, sentiment: positive, value: high]\n"
           "[feature: speed, sentiment: positive, value: low]")
    t = parse(out, SOCIAL).triples
    assert t == triples(("distance to human", "positive", "high"), ("speed", "positive", "low"))
    assert parse(format_triples(t), SOCIAL).triples == t


@pytest.mark.parametrize("text,reason", [
    ("[feature: wall distance, sentiment: positive, value: high]", "unknown feature 'wall distance'"),
    ("[feature: speed, sentiment: neutral, value: high]", "sentiment 'neutral'"),
    ("[feature: speed, sentiment: positive, value: medium]", "value 'medium'"),
    ("[feature: speed, value: high]", "no sentiment"),
    ("[feature: speed, sentiment: negative]", "no value"),
    ("[feature: speed, sentiment: positive, value: high] [feature: speed, sentiment: negative, "
     "value: low]", "given twice"),
])
def test_parser_rejects_with_a_reason(text, reason):
    r = parse(text, SOCIAL)
    assert any(reason in x["reason"] for x in r.rejected), r.rejected
    assert len(r.triples) <= 1


@settings(max_examples=300, deadline=None)
@given(st.text())
def test_parser_never_raises_and_accepts_only_valid_items(text):
    r = parse(text, SOCIAL)
    for t in r.triples:
        assert t.feature in SOCIAL.names and t.sentiment in SENTIMENTS and t.value in VALUES


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["distance to goal", "distance to human", "speed",
                                            "teleport", "Speed", "speeds"]),
                          st.sampled_from(["positive", "negative", "meh", "POSITIVE"]),
                          st.sampled_from(["high", "low", "huge", "Low"]),
                          st.sampled_from(["\n", " ", "; ", " and then "])), max_size=5))
def test_parser_on_generated_outputs(items):
    text = "".join(f"[feature: {f}, sentiment: {s}, value: {v}]{sep}" for f, s, v, sep in items)
    r = parse(text, SOCIAL)
    expected, seen = [], set()
    for f, s, v, _ in items:
        name = {"teleport": None}.get(f, "speed" if f.lower().startswith("speed") else f)
        if name is None or s.lower() not in SENTIMENTS or v.lower() not in VALUES or name in seen:
            continue
        seen.add(name)
        expected.append(Triple(name, s.lower(), v.lower()))
    assert r.triples == expected
    assert len(r.triples) + len(r.rejected) == len(items)


@pytest.mark.parametrize("obj", [None, 3, b"[feature: speed]", ["x"]])
def test_parser_on_non_text(obj):
    r = parse(obj, SOCIAL)
    assert r.triples == [] and r.rejected


# --- offline rules ---------------------------------------------------------------------------

def test_paper_examples_are_all_right():
    lines = (ROOT / "experiments/language/paper_examples.jsonl").read_text().splitlines()
    assert len(lines) == 5
    b = OfflineBackend()
    for line in lines:
        ex = json.loads(line)
        got, _ = b.explain(ex["text"], task_language(ex["task"]))
        want = {(lab["feature"], lab["sentiment"], lab["value"]) for lab in ex["labels"]}
        assert {(t.feature, t.sentiment, t.value) for t in got} == want, (ex["text"], got)


@pytest.mark.parametrize("task,text,expected", [
    ("social_nav", "it avoided the humans but was slow",
     [("distance to human", "positive", "high"), ("speed", "negative", "low")]),
    ("social_nav", "the other one almost hit someone", [("distance to human", "positive", "high")]),
    ("social_nav", "it did not reach the star", [("distance to goal", "negative", "high")]),
    ("social_nav", "it crashd into a persn", [("distance to human", "negative", "low")]),
    ("reacher", "less close to the target", [("distance to target", "negative", "high")]),
    ("halfcheetah", "the other one was slower", [("speed", "positive", "high")]),
    ("walker2d", "it never fell", [("torso height", "positive", "high")]),
    ("social_nav", "", []),
    ("social_nav", "I liked the colours", []),
])
def test_offline_rules(task, text, expected):
    got, diag = OfflineBackend().explain(text, task_language(task))
    assert got == triples(*expected), diag


def _got(task, text):
    got, diag = OfflineBackend().explain(text, task_language(task))
    return {(t.feature, t.sentiment, t.value) for t in got}, diag


EFFORT = "control effort"


@pytest.mark.parametrize("task,text,expected", [
    # effort cues: force, noise, vibration, whipping, wild or crazy motion, wasted movement
    ("reacher", "it pushed with a lot of force", {(EFFORT, "negative", "high")}),
    ("halfcheetah", "used way too much force", {(EFFORT, "negative", "high")}),
    ("reacher", "the motion looked noisy", {(EFFORT, "negative", "high")}),
    ("halfcheetah", "its legs were vibrating", {(EFFORT, "negative", "high")}),
    ("reacher", "the arm kept whipping about", {(EFFORT, "negative", "high")}),
    ("reacher", "its motion went wild", {(EFFORT, "negative", "high")}),
    ("reacher", "it is not going crazy", {(EFFORT, "positive", "low")}),
    ("halfcheetah", "no wasted motion at all", {(EFFORT, "positive", "low")}),
    # calm, steady, smoother (also misspelt) are low effort where no other feature claims them
    ("reacher", "much steadier", {(EFFORT, "positive", "low")}),
    ("reacher", "calmer than the other one", {(EFFORT, "positive", "low")}),
    ("walker2d", "calm steps", {(EFFORT, "positive", "low")}),
    ("halfcheetah", "a lot smother", {(EFFORT, "positive", "low")}),
    # the walker's wobble is effort: its height comes from whether it stayed up
    ("walker2d", "wobbly but it stayed up",
     {(EFFORT, "negative", "high"), ("torso height", "positive", "high")}),
    # the quantity by its technical name, with a comparative
    ("reacher", "smaller action norm", {(EFFORT, "positive", "low")}),
    ("halfcheetah", "higher action magnitude", {(EFFORT, "negative", "high")}),
    ("reacher", "the actions were smaller", {(EFFORT, "positive", "low")}),
    ("walker2d", "its torso stayed higher", {("torso height", "positive", "high")}),
    # a cue after the feature's name is its complement, not a statement
    ("reacher", "a larger distance to the target", {("distance to target", "negative", "high")}),
    ("reacher", "it went straight there", {("distance to target", "positive", "low")}),
    ("halfcheetah", "it did not get very far", {("speed", "negative", "low")}),
    ("walker2d", "it fell after a few steps", {("torso height", "negative", "low")}),
])
def test_offline_cues(task, text, expected):
    got, diag = _got(task, text)
    assert got == expected, diag


def test_twitchy_is_effort_but_twitching_in_place_is_no_progress():
    assert _got("halfcheetah", "less twitchy than the other")[0] == {(EFFORT, "positive", "low")}
    assert _got("reacher", "the other one kept twitching")[0] == {(EFFORT, "positive", "low")}
    assert _got("halfcheetah", "it only twitched")[0] == {("speed", "negative", "low")}


@pytest.mark.parametrize("task,text,expected", [
    # a negated evaluation word counts the other way
    ("walker2d", "it did not waste any energy", {(EFFORT, "positive", "low")}),
    ("halfcheetah", "not as fast, but much less wasted motion",
     {("speed", "negative", "low"), (EFFORT, "positive", "low")}),
    # a negator does not reach past "how", "when", ...
    ("halfcheetah", "I did not like how jerky it was", {(EFFORT, "negative", "high")}),
    # "like" in a comparison is no praise
    ("halfcheetah", "it looked like it was thrashing", {(EFFORT, "negative", "high")}),
    ("social_nav", "it went slower than I would like", {("speed", "negative", "low")}),
    # a judgement in a "which" clause is of the clause before
    ("social_nav", "it was slow, which I did not like", {("speed", "negative", "low")}),
])
def test_offline_evaluation(task, text, expected):
    got, diag = _got(task, text)
    assert got == expected, diag


def test_the_nearest_magnitude_word_qualifies_a_named_feature():
    got, diag = _got("walker2d", "the other one used a lot of energy for little forward movement")
    assert got == {(EFFORT, "positive", "low"), ("speed", "positive", "high")}, diag


def test_still_after_a_verb_of_rest_is_no_connector():
    assert _got("walker2d", "the other one just stood still")[0] == {("speed", "positive", "high")}
    assert _got("halfcheetah", "it was standing still")[0] == {("speed", "negative", "low")}
    assert _got("social_nav", "it stood still while people passed")[0] >= {
        ("speed", "positive", "low")}


def test_a_concession_contrasts_expectation_not_judgement():
    want = {("speed", "positive", "high"), ("distance to human", "positive", "high")}
    assert _got("social_nav", "it was fast but still kept clear of people")[0] == want
    assert _got("social_nav", "it was quick but it still avoided everyone")[0] == want
    # a plain contrast still turns the judgement round
    assert _got("social_nav", "slower but safer")[0] == {
        ("speed", "negative", "low"), ("distance to human", "positive", "high")}


@pytest.mark.parametrize("text,expected", [
    # an explicit judgement of the same feature decides: slow is good, so fast was bad
    ("it sped through. good robots take their time", {("speed", "negative", "high")}),
    ("it hurried. I like robots that go slowly", {("speed", "negative", "high")}),
    # in one clause, speed shares the judgement of what it caused
    ("it zoomed so fast that it clipped a person",
     {("speed", "negative", "high"), ("distance to human", "negative", "low")}),
])
def test_speed_takes_its_sentiment_from_the_text(text, expected):
    got, diag = _got("social_nav", text)
    assert got == expected, diag


@pytest.mark.parametrize("text,expected", [
    ("it barely made it to the star", {("distance to goal", "positive", "low")}),
    ("it got halfway to the star", {("distance to goal", "negative", "high")}),
    ("it got further from the goal", {("distance to goal", "negative", "high")}),
    ("the angle made it easy to follow", set()),
    ("a smaller gap to the nearest person", {("distance to human", "negative", "low")}),
    ("it left a narrower margin around people", {("distance to human", "negative", "low")}),
    ("it left plenty of space for the pedestrians", {("distance to human", "positive", "high")}),
    ("it stayed further from the crowd", {("distance to human", "positive", "high")}),
])
def test_offline_social_navigation_distances(text, expected):
    got, diag = _got("social_nav", text)
    assert got == expected, diag


def test_labelled_sets_score_above_the_papers_llm():
    from predilect_jax.language.evaluate import evaluate

    for name in ("labelled.jsonl", "fresh.jsonl"):
        with open(ROOT / "experiments/language" / name) as f:
            scores, preds, errors = evaluate(f, OfflineBackend())
        assert not errors and scores["lines"] >= (150 if name == "labelled.jsonl" else 40)
        # the paper's GPT-4: feature 85.71%, sentiment 77.14%, magnitude 80%, FP 11.54%
        assert scores["feature_accuracy"] > 0.8571 and scores["sentiment_accuracy"] > 0.7714
        assert scores["magnitude_accuracy"] > 0.80
        assert scores["feature_false_positive_rate"] < 0.1154


# --- OpenAI-compatible backend ----------------------------------------------------------------

class _Handler(http.server.BaseHTTPRequestHandler):
    replies: list = []
    seen: list = []

    def log_message(self, *a):
        pass

    def do_POST(self):
        body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
        type(self).seen.append({"body": body, "auth": self.headers.get("Authorization")})
        kind, payload = type(self).replies.pop(0) if type(self).replies else ("ok", "")
        if kind == "sleep":
            time.sleep(payload)
            kind, payload = "ok", "[feature: speed, sentiment: positive, value: high]"
        if kind == "status":
            self.send_response(payload)
            self.end_headers()
            return
        data = {"ok": {"choices": [{"message": {"role": "assistant", "content": payload}}]},
                "refusal": {"choices": [{"message": {"content": None, "refusal": payload}}]},
                "raw": None}[kind]
        out = payload.encode() if kind == "raw" else json.dumps(data).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(out)))
        self.end_headers()
        self.wfile.write(out)


@pytest.fixture
def server():
    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Handler)
    _Handler.replies, _Handler.seen = [], []
    t = threading.Thread(target=srv.serve_forever, daemon=True)
    t.start()
    yield f"http://127.0.0.1:{srv.server_address[1]}/v1"
    srv.shutdown()


def test_openai_backend_sends_the_prompt_at_temperature_0_and_parses(server):
    _Handler.replies = [("ok", "[feature: distance to human, sentiment: positive, value: high]")]
    b = OpenAIBackend(base_url=server, model="m", api_key="k", retries=0)
    got, diag = b.explain("it avoided people", SOCIAL)
    assert got == triples(("distance to human", "positive", "high"))
    req = _Handler.seen[0]
    assert req["body"]["temperature"] == 0 and req["body"]["model"] == "m"
    assert req["auth"] == "Bearer k"
    assert req["body"]["messages"][0]["content"] == build_prompt("it avoided people", SOCIAL)


def test_openai_backend_reads_its_settings_from_the_environment(monkeypatch, server):
    monkeypatch.setenv("PREDILECT_LLM_BASE_URL", server)
    monkeypatch.setenv("PREDILECT_LLM_MODEL", "local-model")
    monkeypatch.setenv("OPENAI_API_KEY", "secret")
    b = OpenAIBackend()
    assert (b.base_url, b.model, b.api_key) == (server, "local-model", "secret")


@pytest.mark.parametrize("replies,needle", [
    ([("status", 500), ("status", 503), ("status", 500)], "HTTP 500"),
    ([("status", 401)], "HTTP 401"),
    ([("refusal", "I can't help with that")], "refused"),
    ([("raw", "<html>not json</html>")] * 3, "not JSON"),
    ([("ok", "I think the robot was nice.")], None),  # garbage: no triples, no crash
])
def test_openai_backend_failures_become_diagnostics(server, replies, needle):
    _Handler.replies = list(replies)
    got, diag = OpenAIBackend(base_url=server, model="m", retries=2, backoff=0.01).explain(
        "it was fast", SOCIAL)
    assert got == []
    if needle:
        assert needle in diag["error"], diag


def test_openai_backend_retries_then_succeeds(server):
    _Handler.replies = [("status", 502), ("ok", "[feature: speed, sentiment: negative, value: low]")]
    got, diag = OpenAIBackend(base_url=server, model="m", retries=2, backoff=0.01).explain(
        "slow", SOCIAL)
    assert got == triples(("speed", "negative", "low")) and diag["attempts"] == 2


def test_openai_backend_timeout_and_no_server():
    got, diag = OpenAIBackend(base_url="http://127.0.0.1:9/v1", model="m", retries=1,
                              backoff=0.01, timeout=0.5).explain("fast", SOCIAL)
    assert got == [] and "error" in diag


def test_openai_backend_times_out(server):
    _Handler.replies = [("sleep", 2.0)]
    got, diag = OpenAIBackend(base_url=server, model="m", retries=0, timeout=0.3).explain(
        "fast", SOCIAL)
    assert got == [] and "timed out" in diag["error"].lower()


def test_cache_replays_without_calling_the_backend(tmp_path, server):
    _Handler.replies = [("ok", "[feature: speed, sentiment: positive, value: high]")]
    cached = CachedBackend(OpenAIBackend(base_url=server, model="m", retries=0), tmp_path)
    first, _ = cached.explain("it was fast", SOCIAL)
    assert len(_Handler.seen) == 1
    again = CachedBackend(OpenAIBackend(base_url="http://127.0.0.1:9/v1", model="m",
                                        retries=0, timeout=0.2), tmp_path)
    second, diag = again.explain("it was fast", SOCIAL)
    assert second == first and diag["cache"] == "hit" and len(_Handler.seen) == 1
    # another model is another key: no stale answer
    other = CachedBackend(OpenAIBackend(base_url="http://127.0.0.1:9/v1", model="other",
                                        retries=0, timeout=0.2), tmp_path)
    assert other.explain("it was fast", SOCIAL)[0] == []


def test_cache_does_not_store_failures(tmp_path):
    b = CachedBackend(OpenAIBackend(base_url="http://127.0.0.1:9/v1", model="m", retries=0,
                                    timeout=0.2), tmp_path)
    b.explain("fast", SOCIAL)
    assert not list(tmp_path.glob("*.json"))


# --- CLI -------------------------------------------------------------------------------------

def test_cli_explain_prints_json(capsys):
    assert cli.main(["explain", "--env", "social_nav", "it avoided the humans but was slow"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["triples"] == [
        {"feature": "distance to human", "sentiment": "positive", "value": "high"},
        {"feature": "speed", "sentiment": "negative", "value": "low"}]


def test_cli_llm_eval_reports_bad_lines_and_scores_the_rest(tmp_path, capsys):
    good = {"id": "1", "task": "social_nav", "text": "it hit someone",
            "labels": [{"feature": "distance to human", "sentiment": "negative", "value": "low"}]}
    lines = [json.dumps(good), "{not json", json.dumps({**good, "id": "3", "task": "mars"}),
             json.dumps({**good, "id": "4", "labels": [{"feature": "speed",
                                                         "sentiment": "great", "value": "high"}]}),
             json.dumps({**good, "id": "5", "text": "it was slow", "labels": [
                 {"feature": "speed", "sentiment": "negative", "value": "low"}]})]
    data = tmp_path / "d.jsonl"
    data.write_text("\n".join(lines) + "\n")
    pred = tmp_path / "p.jsonl"
    # skipped lines make the exit status 1 unless --allow-skips; either way they count
    assert cli.main(["llm-eval", "--data", str(data), "--out", str(pred), "--json"]) == 1
    cap = capsys.readouterr()
    assert f"{data}:2: skipped: not JSON" in cap.err
    assert f"{data}:3: skipped: unknown task 'mars'" in cap.err
    assert f"{data}:4: skipped: labels[0].sentiment = 'great'" in cap.err
    scores = json.loads(cap.out)
    assert scores["items"] == 5 and scores["lines"] == 2 and scores["skipped"] == 3
    # line 3's label was readable: a missed gold feature; lines 2 and 4 had none to count.
    # Only line 1 is exact: "it was slow" reads as a plain reason (positive), labelled negative
    assert scores["feature_accuracy"] == 2 / 3 and scores["exact_item_accuracy"] == 1 / 5
    assert {t: v["items"] for t, v in scores["per_task"].items()} == {"mars": 1, "social_nav": 2}
    assert [json.loads(x)["id"] for x in pred.read_text().splitlines()] == ["1", "5"]
    assert cli.main(["llm-eval", "--data", str(data), "--allow-skips"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("5 items, backend offline: 2 scored, 3 skipped (")
    assert "counted as found nothing" in out and "| all | 5 | 66.67% |" in out


def test_cli_llm_eval_unknown_backend_is_one_line(tmp_path, capsys):
    (tmp_path / "d.jsonl").write_text("")
    assert cli.main(["llm-eval", "--data", str(tmp_path / "d.jsonl"), "--backend", "gpt9"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--backend 'gpt9' is unknown" in err
