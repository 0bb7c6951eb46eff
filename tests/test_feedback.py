"""Human feedback: query export, the labelling server (HTTP and a real browser), durable
answers, training from them, export and report."""

import csv
import json
import os
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from predilect_jax.cli import main as cli
from predilect_jax.feedback import queries as queries_lib
from predilect_jax.feedback import study
from predilect_jax.feedback.server import make_app
from predilect_jax.feedback.store import MAX_TEXT, enroll
from predilect_jax.language.backends import make_backend

starlette_testclient = pytest.importorskip("starlette.testclient")
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"


@pytest.fixture(scope="module")
def qdir(tmp_path_factory):
    out = tmp_path_factory.mktemp("queries") / "q"
    queries_lib.export(out, num_pairs=3, segment_length=10, seed=1, scale=10)
    return out


PARTICIPANTS = ["p1", "p2", "p", "alice"]


def client(qdir, db, **kw):
    """A test client of the app on 127.0.0.1 (an allowed host); ``c.keys``: the enrolled
    participants' keys."""
    app = make_app(qdir, db, **kw)
    c = starlette_testclient.TestClient(app, base_url="http://127.0.0.1")
    c.keys = app.state.store.enroll(PARTICIPANTS)
    return c


def keyed(c, d):
    """``d`` (a form or JSON body, or query parameters) with its participant's key."""
    return {**d, "key": c.keys.get(d.get("participant"), "")}


def stored(db):
    with sqlite3.connect(db) as c:
        return c.execute("SELECT participant, query_id, choice, text, done FROM answers "
                         "ORDER BY chosen_at").fetchall()


def test_query_export_writes_videos_and_exact_segments(qdir):
    meta, arrays = queries_lib.load(qdir)
    assert [p["id"] for p in meta["pairs"]] == ["q000", "q001", "q002"]
    assert meta["feature_names"] == ["goal_distance", "human_distance", "speed"]
    assert arrays["obs"].shape[:3] == (3, 2, 10) and arrays["features"].shape == (3, 2, 10, 3)
    for p in meta["pairs"]:
        for side in "ab":
            with Image.open(qdir / p[side]) as im:
                assert im.n_frames == 10 and im.size[0] > im.size[1]
    assert not np.allclose(arrays["obs"][:, 0], arrays["obs"][:, 1])  # two different segments
    with np.load(qdir / "states.npz") as z:  # the states behind the videos, per step
        assert z["robot"].shape == (3, 2, 10, 2) and z["humans"].shape == (3, 2, 10, 3, 2)
        # the stored features are those of the stored states (distance to the star)
        dist = np.linalg.norm(z["goal"] - z["robot"], axis=-1)
        np.testing.assert_allclose(arrays["features"][..., 0], dist, rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="already holds queries.json"):
        queries_lib.export(qdir, num_pairs=1)
    with pytest.raises(ValueError, match="env 'nope' is unknown; allowed: "):
        queries_lib.export(qdir.parent / "x", env_name="nope", num_pairs=1)
    with pytest.raises(ValueError, match="video format 'avi' is unknown"):
        queries_lib.export(qdir.parent / "y", num_pairs=1, video_format="avi")


def test_form_click_through_stores_each_step_and_escapes_text(qdir, tmp_path):
    db = tmp_path / "a.db"
    c = client(qdir, db)
    assert "Participant id" in c.get("/").text
    r = c.get("/study", params=keyed(c, {"participant": "p1"}))
    assert "Query 1 of 3" in r.text and "/media/q000_a.gif" in r.text
    r = c.post("/choose", data=keyed(c, {"participant": "p1", "query_id": "q000", "choice": "B"}))
    assert "why you preferred video B" in r.text and "/media/q000_b.gif" in r.text
    assert "/media/q000_a.gif" not in r.text  # only the chosen video stays on screen
    assert stored(db) == [("p1", "q000", "B", None, 0)]  # committed before the page moved on
    r = c.post("/explain", data=keyed(c, {
        "participant": "p1", "query_id": "q000", "choice": "B",
        "text": "<script>alert('x')</script> it kept away from people"}))
    assert "Query 2 of 3" in r.text
    c.post("/choose", data=keyed(c, {"participant": "p1", "query_id": "q001", "choice": "none"}))
    c.post("/choose", data=keyed(c, {"participant": "p1", "query_id": "q002", "choice": "A"}))
    # a restart of the app (same database) resumes on the pending text page
    c = client(qdir, db)
    r = c.get("/study", params=keyed(c, {"participant": "p1"}))
    assert "why you preferred video A" in r.text and "Query 3 of 3" in r.text
    r = c.post("/explain", data=keyed(c, {"participant": "p1", "query_id": "q002",
                                          "choice": "A", "text": ""}))
    assert "Thank you" in r.text
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt;" in r.text and "<script>" not in r.text
    assert [row[:3] for row in stored(db)] == [("p1", "q000", "B"), ("p1", "q001", "none"),
                                               ("p1", "q002", "A")]


@pytest.mark.parametrize("body,status,message", [
    ({"participant": "p1", "query_id": "q999", "choice": "A"}, 404, "unknown query id 'q999'"),
    ({"participant": "p1", "query_id": "q000", "choice": "C"}, 422, "choice 'C': allowed"),
    ({"participant": "p1", "query_id": "q000", "choice": "A", "text": "x" * (MAX_TEXT + 1)},
     413, f"at most {MAX_TEXT}"),
    ({"participant": "p 1;drop", "query_id": "q000", "choice": "A"}, 422, "participant id"),
    ({"participant": "p1", "query_id": "q000", "choice": "A", "rating": 5}, 422,
     "unknown fields ['rating']"),
    ({"participant": "p1", "query_id": "q000", "choice": "none", "text": "both bad"}, 422,
     "give none with a choice of 'none'"),
])
def test_bad_api_requests_are_refused_and_store_nothing(qdir, tmp_path, body, status, message):
    db = tmp_path / "a.db"
    c = client(qdir, db)
    r = c.post("/api/answer", json=keyed(c, body))
    assert r.status_code == status and message in r.json()["error"]
    assert stored(db) == []


def test_bad_form_requests_and_bodies_are_refused(qdir, tmp_path):
    db = tmp_path / "a.db"
    c = client(qdir, db)
    assert c.post("/api/answer", content=b"{not json").status_code == 422
    assert c.post("/api/answer", content=b"x" * 70_000).status_code == 413
    r = c.post("/choose", data=keyed(c, {"participant": "p1", "query_id": "q000",
                                         "choice": "maybe"}))
    assert r.status_code == 422 and "choice &#x27;maybe&#x27;" in r.text
    r = c.post("/explain", data=keyed(c, {"participant": "p1", "query_id": "q000",
                                          "choice": "A", "text": "why"}))
    assert r.status_code == 409  # no choice yet
    assert stored(db) == []
    c.post("/api/answer", json=keyed(c, {"participant": "p1", "query_id": "q000", "choice": "A"}))
    r = c.post("/api/answer", json=keyed(c, {"participant": "p1", "query_id": "q000",
                                             "choice": "B"}))
    assert r.status_code == 409  # an answer is never overwritten
    assert stored(db) == [("p1", "q000", "A", "", 1)]


def test_attention_check_is_served_and_reported(qdir, tmp_path):
    db = tmp_path / "a.db"
    c = client(qdir, db, attention_check=True)
    assert c.get("/api/progress", params=keyed(c, {"participant": "p"})).json()["total"] == 4
    for q, choice in [("q000", "A"), ("attention", "none"), ("q001", "B"), ("q002", "none")]:
        r = c.post("/api/answer", json=keyed(c, {"participant": "p", "query_id": q,
                                                 "choice": choice}))
        assert r.status_code == 200, r.text
    rep = study.report(db)
    assert rep["answers"] == 3 and rep["attention_passed"] == 1 == rep["attention_checks"]
    assert rep["share_none"] == pytest.approx(1 / 3)


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve(qdir, db, port):
    p = subprocess.Popen([sys.executable, "-m", "predilect_jax.cli", "feedback", "serve",
                          "--queries", str(qdir), "--answers", str(db), "--port", str(port)],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    for _ in range(200):
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=1)
            return p
        except (urllib.error.URLError, ConnectionError):
            time.sleep(0.1)
    p.kill()
    raise AssertionError(f"server did not start: {p.stdout.read().decode()}")


def _post(port, body):
    req = urllib.request.Request(f"http://127.0.0.1:{port}/api/answer",
                                 data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    return json.loads(urllib.request.urlopen(req, timeout=10).read())


def test_killing_the_server_between_answers_loses_nothing(qdir, tmp_path):
    db, port = tmp_path / "a.db", _free_port()
    key = enroll(db, ["p1"])["p1"]
    p = _serve(qdir, db, port)
    try:
        assert _post(port, {"participant": "p1", "key": key, "query_id": "q000", "choice": "A",
                            "text": "faster"})["done"] == 1
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    p = _serve(qdir, db, port)
    try:
        prog = json.loads(urllib.request.urlopen(
            f"http://127.0.0.1:{port}/api/progress?participant=p1&key={key}", timeout=10).read())
        assert prog["done"] == 1 and prog["next"] == "q001"
        _post(port, {"participant": "p1", "key": key, "query_id": "q001", "choice": "B"})
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    assert stored(db) == [("p1", "q000", "A", "faster", 1), ("p1", "q001", "B", "", 1)]


def _chromium_ready():
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the playwright package is not installed (pip install -e '.[test]')"
    if not os.path.exists(CHROMIUM):
        return (f"no Chromium at {CHROMIUM} (Debian: apt-get install chromium; .ci/run does "
                "this)")
    return None


CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]


@pytest.fixture
def live_server(qdir, tmp_path):
    import uvicorn

    db, port = tmp_path / "a.db", _free_port()
    server = uvicorn.Server(uvicorn.Config(make_app(qdir, db), host="127.0.0.1", port=port,
                                           log_level="warning"))
    t = threading.Thread(target=server.run, daemon=True)
    t.start()
    for _ in range(100):
        if server.started:
            break
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}", db
    server.should_exit = True
    t.join(10)


@pytest.mark.slow
def test_browser_click_through_two_queries(live_server):
    reason = _chromium_ready()
    if reason:
        pytest.skip(reason)
    from playwright.sync_api import sync_playwright

    url, db = live_server
    key = enroll(db, ["alice"])["alice"]
    dialogs = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page()
        page.on("dialog", lambda d: (dialogs.append(d.message), d.dismiss()))
        page.goto(url + "/")
        page.fill("input[name=participant]", "alice")
        page.fill("input[name=key]", key)
        page.click("button[type=submit]")
        assert "Query 1 of 3" in page.content()
        page.click("#choose-A")
        assert page.locator("h2").inner_text() == "Please describe why you preferred video A"
        assert page.locator("img[alt='video A']").count() == 1
        assert page.locator("img[alt='video B']").count() == 0
        page.fill("textarea[name=text]", "<script>alert('hi')</script> it kept its distance")
        page.click("#submit")
        assert "Query 2 of 3" in page.content()
        page.click("#choose-none")
        assert "Query 3 of 3" in page.content()
        page.reload()  # a reload resumes where the participant was
        assert "Query 3 of 3" in page.content()
        page.goto(url + f"/study?participant=alice&key={key}")
        browser.close()
    assert not dialogs  # the stored text never ran as a script
    assert stored(db) == [("alice", "q000", "A", "<script>alert('hi')</script> it kept its "
                           "distance", 1), ("alice", "q001", "none", None, 1)]


def _recorded_answers(qdir, db):
    c = client(qdir, db)
    for pid, q, choice, text in [("p1", "q000", "A", "it stayed far from the people"),
                                 ("p1", "q001", "B", "it reached the star quickly"),
                                 ("p1", "q002", "none", None),
                                 ("p2", "q000", "B", ""), ("p2", "q001", "A", "too slow")]:
        body = {"participant": pid, "query_id": q, "choice": choice}
        if text is not None:
            body["text"] = text
        assert c.post("/api/answer", json=keyed(c, body)).status_code == 200


def test_answers_become_labels_and_explanations(qdir, tmp_path):
    db = tmp_path / "a.db"
    _recorded_answers(qdir, db)
    from predilect_jax.feedback.store import read_rows

    buf, records = study.build_queries(qdir, read_rows(db), make_backend("offline"))
    by = {(r["participant"], r["query_id"]): r for r in records}
    assert by[("p1", "q000")]["label"] == 1.0 and by[("p2", "q000")]["label"] == 0.0
    assert by[("p1", "q002")]["label"] == 0.5
    np.testing.assert_array_equal(np.asarray(buf.label), [1.0, 0.0, 0.5, 0.0, 1.0])
    _, arrays = queries_lib.load(qdir)
    np.testing.assert_array_equal(np.asarray(buf.pairs.obs[1]), arrays["obs"][1])  # exact join
    # "stayed far from the people": human_distance (feature 1), positive, high
    e = buf.explanation
    assert bool(e.present[0, 1]) and float(e.sentiment[0, 1]) == 1.0 and bool(e.high[0, 1])
    assert not np.asarray(e.present[2]).any()  # a tie carries no explanation
    assert not np.asarray(e.present[3]).any()  # an empty text neither
    buf2, _ = study.build_queries(qdir, read_rows(db), make_backend("offline"), none="drop")
    assert buf2.label.shape == (4,)


@pytest.mark.slow
def test_train_command_makes_a_run_folder_that_plot_reads(qdir, tmp_path, capsys):
    db = tmp_path / "a.db"
    _recorded_answers(qdir, db)
    cache = tmp_path / "a-language-cache"
    args = ["feedback", "train", "--answers", str(db), "--queries", str(qdir), "--run",
            str(tmp_path / "runs"), "--preset", "smoke", "--steps", "1024", "--seeds", "2"]
    assert cli.main(args) == 0
    folder = next((tmp_path / "runs").iterdir())
    meta = json.loads((folder / "sweep.json").read_text())
    assert meta["kind"] == "feedback" and meta["feedback"]["answers_used"] == 5
    assert len(list((folder / "runs").iterdir())) == 2
    rows = list(csv.DictReader(open(next((folder / "runs").iterdir()) / "metrics.csv")))
    assert rows and "reward_accuracy" in rows[0]
    assert len(list(cache.glob("*.json"))) == 3  # the three non-empty texts, cached
    records = [json.loads(line) for line in open(folder / "answers.jsonl")]
    assert sum(r["used"] for r in records) == 5
    assert cli.main(["plot", str(folder)]) == 0
    assert (folder / "plots" / "curves.png").exists()
    # the trained reward model scored on pairs ordered by their true returns
    _, arrays = queries_lib.load(qdir)
    true = arrays["true_reward"].sum(-1)
    held = study.pair_accuracy(folder, "predilect-q5-s0", qdir, tie=0.0)
    assert held["pairs"] == int((true[:, 0] != true[:, 1]).sum())
    assert 0.0 <= held["accuracy"] <= 1.0 and -1.0 <= held["return_correlation"] <= 1.0


def test_export_and_report_with_labels(qdir, tmp_path, capsys):
    db = tmp_path / "a.db"
    _recorded_answers(qdir, db)
    out = tmp_path / "answers.csv"
    assert cli.main(["feedback", "export", "--answers", str(db), "--out", str(out)]) == 0
    rows = list(csv.DictReader(open(out)))
    assert len(rows) == 5 and rows[0]["text"] == "it stayed far from the people"
    labels = tmp_path / "labels.csv"
    labels.write_text("participant,query_id,feature,sentiment,value\n"
                      "p1,q000,distance to human,positive,high\n"
                      "p1,q001,distance to goal,positive,low\n"
                      "p2,q001,speed,negative,low\n")
    capsys.readouterr()
    assert cli.main(["feedback", "report", "--answers", str(db), "--queries", str(qdir),
                     "--labels", str(labels), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["answers"] == 5 and rep["share_none"] == pytest.approx(0.2)
    assert rep["share_with_text"] == pytest.approx(3 / 4)
    assert rep["llm"]["lines"] == 3 and rep["llm"]["counts"]["gold_features"] == 3
    assert rep["llm"]["feature_accuracy"] == 1.0  # the offline rules find all three


def test_feedback_command_errors_are_one_line(tmp_path, capsys):
    assert cli.main(["feedback", "export", "--answers", str(tmp_path / "none.db")]) == 2
    assert "no such answer database" in capsys.readouterr().err
    assert cli.main(["feedback", "serve", "--queries", str(tmp_path)]) == 2
    assert "no queries.json" in capsys.readouterr().err


@pytest.mark.slow
def test_queries_from_a_trained_run_use_its_policy(tmp_path, capsys):
    assert cli.main(["sweep", "--env", "social_nav", "--preset", "smoke", "--methods",
                     "ppo-true", "--seeds", "2", "--steps", "512", "--out", str(tmp_path),
                     "--name", "tiny", "--quiet"]) == 0
    folder = next(tmp_path.glob("tiny-*"))
    from predilect_jax.runs.sweep import load_run_state

    prog, state = load_run_state(folder, "ppo-true-q0-s1")
    assert int(state.ppo.env_steps) > 0 and prog.config.env == "social_nav"
    with pytest.raises(ValueError, match="run 'nope' is not in"):
        load_run_state(folder, "nope")
    out = tmp_path / "q"
    assert cli.main(["feedback", "queries", "--out", str(out), "--pairs", "2",
                     "--segment-length", "8", "--run", str(folder), "--run-name",
                     "ppo-true-q0-s1"]) == 0
    meta, arrays = queries_lib.load(out)
    assert meta["policy"] == "run" and meta["run"]["name"] == "ppo-true-q0-s1"
    assert arrays["action"].shape == (2, 2, 8, 3)


@pytest.mark.parametrize("env,preset", [("social_nav", "paper"), ("halfcheetah", "paper"),
                                        ("reacher", "smoke")])
def test_train_config_round_trips_through_its_json(env, preset):
    from predilect_jax.runs.results import _jsonable
    from predilect_jax.core.train import TrainConfig

    cfg = TrainConfig.from_preset(env, preset, explain_features=("human_distance",)
                                  if env == "social_nav" else None)
    d = json.loads(json.dumps(_jsonable(cfg)))
    assert TrainConfig.from_json(d) == cfg
    with pytest.raises(ValueError, match="does not match"):
        TrainConfig.from_json({**d, "no_such_field": 1})
    # a folder recorded before a field existed: the field takes its default
    older = {**d, "pref": {k: v for k, v in d["pref"].items() if k != "reward_input"}}
    assert TrainConfig.from_json(older) == cfg


def _queries_cli(tmp_path, name, env_vars):
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    env.setdefault("JAX_COMPILATION_CACHE_DIR", str(Path.cwd() / ".cache" / "jax"))
    env.update(env_vars)
    # in tmp_path: MuJoCo writes MUJOCO_LOG.TXT into the working directory when GL fails
    return subprocess.run([sys.executable, "-m", "predilect_jax.cli", "feedback", "queries",
                           "--env", "reacher", "--out", str(tmp_path / name), "--pairs", "1",
                           "--segment-length", "6"], capture_output=True, text=True, env=env,
                          timeout=600, cwd=tmp_path)


@pytest.mark.slow
def test_mjx_segments_render_with_mujoco_or_say_what_is_missing(tmp_path):
    bad = _queries_cli(tmp_path, "glfw", {"MUJOCO_GL": "glfw"})  # glfw without a display
    assert bad.returncode == 2
    assert "MuJoCo could not open an OpenGL context with MUJOCO_GL=glfw" in bad.stderr
    assert "set MUJOCO_GL=egl" in bad.stderr
    ok = _queries_cli(tmp_path, "egl", {})  # the command's default: MUJOCO_GL=egl
    if ok.returncode == 2 and "OpenGL context" in ok.stderr:
        pytest.skip("no EGL here for MuJoCo's offscreen renderer: " + ok.stderr.strip()[-200:])
    assert ok.returncode == 0, ok.stderr[-2000:]
    meta, _ = queries_lib.load(tmp_path / "egl")
    with Image.open(tmp_path / "egl" / meta["pairs"][0]["a"]) as im:
        assert im.n_frames == 6
        frame = np.asarray(im.convert("RGB"))
    assert frame.std() > 5  # a picture, not a blank frame


@pytest.mark.slow
def test_pairs_selected_by_ensemble_disagreement(tmp_path):
    assert cli.main(["sweep", "--env", "social_nav", "--preset", "smoke", "--methods",
                     "baseline", "--queries", "10", "--seeds", "1", "--steps", "1024",
                     "--ensemble", "3", "--out", str(tmp_path), "--name", "ens", "--quiet"]) == 0
    folder = next(tmp_path.glob("ens-*"))
    out = queries_lib.export(tmp_path / "q", num_pairs=3, segment_length=8, run=folder,
                             select="disagreement", videos=False)
    meta, arrays = queries_lib.load(out)
    # the kept pairs are the most disputed of the candidates, in sampled order
    pool = queries_lib.POOL_FACTOR * 3
    from predilect_jax.runs.sweep import load_run_state

    run_policy = load_run_state(folder)
    cand, _ = queries_lib.sample_pairs("social_nav", pool, 8, 0, "run", run_policy=run_policy)
    scores = queries_lib.disagreement(run_policy, cand)
    top = np.sort(np.argsort(-scores)[:3])
    np.testing.assert_array_equal(arrays["obs"], cand["obs"][top])
    np.testing.assert_allclose([p["disagreement"] for p in meta["pairs"]], scores[top],
                               rtol=1e-6)
    assert scores[top].min() >= np.delete(scores, top).max()
    with pytest.raises(ValueError, match="needs --run with a reward-model ensemble"):
        queries_lib.export(tmp_path / "q2", num_pairs=1, select="disagreement")
