"""The labelling server's defences: body limit, Host and Origin checks, participant keys (and
the forms' CSRF token), one answer per query under races, malformed bodies, file modes, the
CSV export and the command line's one-line errors. Server tests run a real uvicorn."""

import csv
import http.client
import io
import json
import os
import shutil
import stat
import subprocess
import sys
import threading
import time
from urllib.parse import parse_qs, quote, urlencode, urlsplit

import pytest
import uvicorn
from test_feedback import _free_port, _serve, qdir, stored  # noqa: F401  (qdir: a fixture)

from predilect_jax.cli import main as cli
from predilect_jax.feedback import store as store_lib
from predilect_jax.feedback.server import MAX_BODY, allowed_hosts, check_host_name, make_app
from predilect_jax.feedback.store import AnswerError, AnswerStore, enroll, read_rows
from predilect_jax.config import ConfigError

JSON = {"Content-Type": "application/json"}
FORM = {"Content-Type": "application/x-www-form-urlencoded"}


class Live:
    """A uvicorn server of ``make_app`` in a thread, with p1 and p2 enrolled."""

    def __init__(self, qdir, db, **kw):
        self.db, self.port = db, _free_port()
        self.app = make_app(qdir, db, **kw)
        self.keys = self.app.state.store.enroll(["p1", "p2"])
        self.server = uvicorn.Server(uvicorn.Config(self.app, host="127.0.0.1", port=self.port,
                                                    log_level="warning"))
        self.thread = threading.Thread(target=self.server.run, daemon=True)
        self.thread.start()
        for _ in range(200):
            if self.server.started:
                break
            time.sleep(0.05)

    def stop(self):
        self.server.should_exit = True
        self.thread.join(10)
        self.app.state.store.close()

    def call(self, method, path, body=None, headers=None, chunked=False):
        """(status, body text, response headers); a refusal before the whole body was sent
        still reads the reply."""
        conn = http.client.HTTPConnection("127.0.0.1", self.port, timeout=20)
        try:
            try:
                conn.request(method, path, body=body, headers=headers or {},
                             encode_chunked=chunked)
            except (BrokenPipeError, ConnectionResetError):
                pass
            r = conn.getresponse()
            return r.status, r.read().decode("utf-8", "replace"), r.headers
        finally:
            conn.close()

    def answer(self, body, headers=JSON):
        data = body if isinstance(body, bytes) else json.dumps(body).encode()
        return self.call("POST", "/api/answer", data, headers)

    def keyed(self, pid="p1", **fields):
        return {"participant": pid, "key": self.keys[pid], **fields}


@pytest.fixture
def live(qdir, tmp_path):  # noqa: F811
    servers = []

    def start(db=None, **kw):
        servers.append(Live(qdir, db or tmp_path / "a.db", **kw))
        return servers[-1]
    yield start
    for s in servers:
        s.stop()


def _chunks(data: bytes, size: int = 4096):
    for i in range(0, len(data), size):
        yield data[i:i + size]


def _form(fields: dict) -> bytes:
    return urlencode(fields).encode()


# --- 1. the body limit, counted as the body arrives ------------------------------------------

def test_chunked_bodies_over_the_limit_get_413_and_store_nothing(live):
    s = live()
    pad = MAX_BODY * 3
    # valid answers padded past the limit: JSON whitespace, an unused form field, a file part
    json_body = json.dumps(s.keyed(query_id="q000", choice="A")).encode() + b" " * pad
    form_body = _form({**s.keyed(query_id="q000", choice="A"), "pad": "x" * pad})
    boundary = "b0undary"
    parts = "".join(f"--{boundary}\r\nContent-Disposition: form-data; name=\"{k}\"\r\n\r\n{v}\r\n"
                    for k, v in s.keyed(query_id="q000", choice="A").items())
    multipart = (parts + f"--{boundary}\r\nContent-Disposition: form-data; name=\"f\"; "
                 f"filename=\"big.bin\"\r\nContent-Type: application/octet-stream\r\n\r\n"
                 ).encode() + b"\0" * pad + f"\r\n--{boundary}--\r\n".encode()
    for path, body, ctype in [
            ("/api/answer", json_body, "application/json"),
            ("/choose", form_body, "application/x-www-form-urlencoded"),
            ("/choose", multipart, f"multipart/form-data; boundary={boundary}")]:
        status, text, _ = s.call("POST", path, _chunks(body), {"Content-Type": ctype},
                                 chunked=True)
        assert status == 413 and f"request body over {MAX_BODY} bytes" in text, (path, text)
    # a 100 MB chunked body is cut off too
    status, text, _ = s.call("POST", "/api/answer", (b" " * 65536 for _ in range(1600)), JSON,
                             chunked=True)
    assert status == 413
    assert stored(s.db) == []
    # under the limit, the same JSON answer is stored; a multipart form is not a form we send
    small = multipart.replace(b"\0" * pad, b"\0" * 10)
    status, text, _ = s.call("POST", "/choose", small,
                             {"Content-Type": f"multipart/form-data; boundary={boundary}"})
    assert status == 415 and stored(s.db) == []
    assert s.answer(json_body[:-pad])[0] == 200
    assert stored(s.db) == [("p1", "q000", "A", "", 1)]


# --- 2. Host and Origin -----------------------------------------------------------------------

def test_foreign_host_gets_421_naming_it(live):
    s = live(allow_hosts=["study.example.org"])
    for path in ("/", "/media/q000_a.gif", f"/api/progress?participant=p1&key={s.keys['p1']}"):
        status, text, _ = s.call("GET", path, headers={"Host": f"evil.example:{s.port}"})
        assert status == 421 and "evil.example" in text
    for host in (f"127.0.0.1:{s.port}", f"localhost:{s.port}", f"[::1]:{s.port}",
                 "study.example.org", "Study.Example.Org:443"):
        assert s.call("GET", "/", headers={"Host": host})[0] == 200, host
    for host in ("", "127.0.0.1:x", "127.0.0.1/evil", "local\thost"):
        assert s.call("GET", "/", headers={"Host": host})[0] in (400, 421), host


def test_allowed_hosts_follow_the_bound_address():
    loop = {"127.0.0.1", "localhost", "::1"}
    assert allowed_hosts("127.0.0.1")[0] == loop
    assert allowed_hosts("0.0.0.0")[0] == loop
    assert allowed_hosts("192.168.1.5")[0] == {"192.168.1.5"}
    hosts, trusted = allowed_hosts("127.0.0.1", ["Study.Example.org", "[2001:db8::1]"])
    assert hosts == loop | {"study.example.org", "2001:db8::1"}
    assert trusted == {"study.example.org", "2001:db8::1"}
    for bad in ("https://study.example.org", "study.example.org:443", "a/b", ""):
        with pytest.raises(ConfigError, match="--allow-host"):
            check_host_name(bad)


def test_posts_from_another_origin_get_403_and_store_nothing(live):
    s = live(allow_hosts=["study.example.org"])
    body = json.dumps(s.keyed(query_id="q000", choice="A")).encode()
    for headers in [{"Origin": "http://evil.example", "Content-Type": "text/plain"},
                    {"Origin": "http://evil.example", **JSON},
                    {"Origin": "null", **JSON},
                    {"Origin": f"http://127.0.0.1:{s.port + 1}", **JSON},  # another local site
                    {"Referer": "http://evil.example/page", **JSON}]:
        status, text, _ = s.answer(body, headers)
        assert status == 403 and "another site" in text, headers
    form = _form(s.keyed(query_id="q000", choice="A"))
    assert s.call("POST", "/choose", form, {"Origin": "http://evil.example", **FORM})[0] == 403
    assert stored(s.db) == []
    # the page's own origin, a trusted name behind a proxy, or no browser at all
    assert s.answer(body, {"Origin": f"http://127.0.0.1:{s.port}", **JSON})[0] == 200
    assert s.answer(body, {"Origin": "https://study.example.org", **JSON})[0] == 200
    assert s.answer(body, {"Referer": f"http://localhost:{s.port}/study",
                           "Host": f"localhost:{s.port}", **JSON})[0] == 200
    assert s.answer(body)[0] == 200
    assert stored(s.db) == [("p1", "q000", "A", "", 1)]


# --- participant keys and the forms' CSRF token -----------------------------------------------

def test_every_read_and_write_needs_the_participants_key(live):
    s = live()
    k1, k2 = s.keys["p1"], s.keys["p2"]
    for key in ("", k2, k1[:-1] + ("a" if k1[-1] != "a" else "b"), "é" * 20, k1 + "x"):
        assert s.call("GET", f"/api/progress?participant=p1&key={quote(key)}")[0] == 403
        assert s.call("GET", f"/study?participant=p1&key={quote(key)}")[0] == 403
        body = {"participant": "p1", "key": key, "query_id": "q000", "choice": "A"}
        assert s.answer(body)[0] == 403
        assert s.call("POST", "/choose", _form(body), FORM)[0] == 403
    assert s.answer({"participant": "p1", "key": [k1], "query_id": "q000",
                     "choice": "A"})[0] == 403
    assert s.answer({"participant": "p1", "query_id": "q000", "choice": "A"})[0] == 403
    status, text, _ = s.call("GET", f"/api/progress?participant=nobody&key={k1}")
    assert status == 403 and "not enrolled, or the key does not match" in text
    assert stored(s.db) == []
    status, text, _ = s.call("GET", f"/api/progress?participant=p1&key={k1}")
    assert status == 200 and json.loads(text)["next"] == "q000"


def test_keys_are_compared_in_constant_time(tmp_path, monkeypatch):
    calls = []
    real = store_lib.hmac.compare_digest
    monkeypatch.setattr(store_lib.hmac, "compare_digest",
                        lambda a, b: calls.append((a, b)) or real(a, b))
    st = AnswerStore(tmp_path / "a.db", ["q000"])
    key = st.enroll(["p1"])["p1"]
    st.check_key("p1", key)
    for bad in ("x" * 32, None):
        with pytest.raises(AnswerError) as e:
            st.check_key("p1", bad)
        assert e.value.status == 403
    with pytest.raises(AnswerError):
        st.check_key("nobody", key)  # compared against a stand-in key, not skipped
    assert len(calls) == 4 and calls[0] == (key.encode(), key.encode())
    st.close()


def test_forms_carry_the_key_as_their_csrf_token(live):
    s = live()
    k = s.keys["p1"]
    status, page, headers = s.call("GET", f"/study?participant=p1&key={k}")
    assert status == 200 and f"name=key value='{k}'" in page
    assert headers["Cache-Control"] == "no-store" and headers["Referrer-Policy"] == "same-origin"
    assert "frame-ancestors 'none'" in headers["Content-Security-Policy"]
    origin = {"Origin": f"http://127.0.0.1:{s.port}", **FORM}
    forged = {"participant": "p1", "query_id": "q000", "choice": "A"}  # same origin, no token
    assert s.call("POST", "/choose", _form(forged), origin)[0] == 403
    assert stored(s.db) == []
    status, _, headers = s.call("POST", "/choose", _form({**forged, "key": k}), origin)
    assert status == 303 and headers["Location"] == f"/study?participant=p1&key={k}"
    assert stored(s.db) == [("p1", "q000", "A", None, 0)]


def test_participants_command_enrolls_and_prints_the_same_links_again(tmp_path, capsys):
    db = str(tmp_path / "a.db")
    assert cli.main(["feedback", "participants", "--answers", db, "--add", "ann", "bob",
                     "--url", "https://study.example.org/"]) == 0
    first = capsys.readouterr().out.splitlines()
    assert len(first) == 2 and first[0].startswith(
        "participant ann: https://study.example.org/study?participant=ann&key=")
    keys = {line.split()[1].rstrip(":"): parse_qs(urlsplit(line.split()[2]).query)["key"][0]
            for line in first}
    assert keys == enroll(db, [])
    st = AnswerStore(db, ["q000"])
    st.answer("ann", "q000", "A", "it was quick")
    st.close()
    # later: the same links again, and adding an enrolled participant keeps its key
    assert cli.main(["feedback", "participants", "--answers", db, "--add", "ann",
                     "--url", "https://study.example.org"]) == 0
    assert capsys.readouterr().out.splitlines() == first
    # a new key for a leaked link: the old one stops working, the answers stay
    assert cli.main(["feedback", "participants", "--answers", db, "--add", "ann",
                     "--new-key"]) == 0
    new = enroll(db, [])["ann"]
    assert new != keys["ann"] and enroll(db, [])["bob"] == keys["bob"]
    st = AnswerStore(db, ["q000"])
    with pytest.raises(AnswerError):
        st.check_key("ann", keys["ann"])
    st.check_key("ann", new)
    assert [r["text"] for r in st.rows("ann")] == ["it was quick"]
    st.close()
    assert os.stat(db).st_mode & 0o777 == 0o600
    assert cli.main(["feedback", "participants", "--answers", str(tmp_path / "no.db")]) == 2
    assert "no such answer database" in capsys.readouterr().err


def test_serve_enrolls_participants_and_prints_their_links(qdir, tmp_path, capsys,  # noqa: F811
                                                           monkeypatch):
    served = []
    monkeypatch.setattr(uvicorn, "run", lambda app, **kw: served.append(kw))
    db = tmp_path / "a.db"
    args = ["feedback", "serve", "--queries", str(qdir), "--answers", str(db), "--port", "8123",
            "--participant", "zed", "--participant", "amy", "--allow-host", "study.example.org",
            "--url", "https://study.example.org"]
    assert cli.main(args) == 0 and len(served) == 1
    kw = served[0]
    assert {k: kw[k] for k in ("host", "port", "log_level", "timeout_keep_alive")} == {
        "host": "127.0.0.1", "port": 8123, "log_level": "warning", "timeout_keep_alive": 5}
    assert kw["http"].__name__ == "TimedH11"  # slow-headers clients are cut
    out = capsys.readouterr().out
    keys = enroll(db, [])
    assert list(keys) == ["zed", "amy"]
    for pid, key in keys.items():
        assert f"participant {pid}: https://study.example.org/study?participant={pid}&key={key}" \
            in out
    assert "allowed hosts: 127.0.0.1, ::1, localhost, study.example.org" in out
    assert cli.main(args) == 0 and enroll(db, []) == keys  # a restart keeps the keys


# --- 3. one answer per (participant, query), under races, across servers ---------------------

def test_a_repeated_answer_is_acknowledged_and_a_different_one_refused(live):
    s = live()
    body = s.keyed(query_id="q000", choice="A", text="it was faster")
    status, first, _ = s.answer(body)
    assert status == 200 and json.loads(first)["repeated"] is False
    status, again, _ = s.answer({**body, "text": "  it was faster "})  # a retry
    assert status == 200 and json.loads(again)["repeated"] is True
    assert json.loads(again)["answer"] == json.loads(first)["answer"]
    for change in ({"choice": "B"}, {"text": "it was slower"}, {"choice": "none", "text": ""}):
        status, text, _ = s.answer({**body, **change})
        assert status == 409 and "already answered" in text
    # the forms: a repeated click or text is acknowledged, another choice or text refused
    form = {**s.keyed(query_id="q000"), "choice": "A"}
    assert s.call("POST", "/choose", _form(form), FORM)[0] == 303
    assert s.call("POST", "/choose", _form({**form, "choice": "none"}), FORM)[0] == 409
    assert s.call("POST", "/explain", _form({**form, "text": "it was faster"}), FORM)[0] == 303
    assert s.call("POST", "/explain", _form({**form, "text": "other"}), FORM)[0] == 409
    assert stored(s.db) == [("p1", "q000", "A", "it was faster", 1)]


def test_concurrent_different_answers_give_one_200_and_409s(live):
    s = live()
    bodies = [s.keyed(query_id="q001", choice=c, text=t) for c in ("A", "B")
              for t in ("fast", "slow", "calm", "near", "far", "")]
    barrier = threading.Barrier(len(bodies))
    results = [None] * len(bodies)

    def post(i):
        barrier.wait()
        results[i] = s.answer(bodies[i])

    threads = [threading.Thread(target=post, args=(i,)) for i in range(len(bodies))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(30)
    statuses = sorted(r[0] for r in results)
    assert statuses == [200] + [409] * (len(bodies) - 1)
    win = bodies[[r[0] for r in results].index(200)]
    assert stored(s.db) == [("p1", "q001", win["choice"], win["text"], 1)]


def test_two_stores_on_one_database_never_both_store_an_answer(tmp_path):
    db = tmp_path / "a.db"
    stores = [AnswerStore(db, ["q000"]) for _ in range(2)]  # as two servers without the lock
    pids = [f"p{i}" for i in range(10)]
    answers = [("A", "t0"), ("B", "t1"), ("A", "t2"), ("B", "t3"), ("none", None)]
    for pid in pids:
        barrier = threading.Barrier(len(answers))
        outcome = []

        def answer(st, choice, text, pid=pid, barrier=barrier, outcome=outcome):
            barrier.wait()
            try:
                st.answer(pid, "q000", choice, text)
                outcome.append(choice)
            except AnswerError as e:
                outcome.append(e.status)

        threads = [threading.Thread(target=answer, args=(stores[i % 2], *a))
                   for i, a in enumerate(answers)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(30)
        wins = [o for o in outcome if o != 409]
        assert len(wins) == 1 and outcome.count(409) == len(answers) - 1, outcome
        assert [r["choice"] for r in read_rows(db) if r["participant"] == pid] == wins
    for st in stores:
        st.close()


def test_a_second_server_on_one_database_is_refused(qdir, tmp_path):  # noqa: F811
    db = tmp_path / "a.db"
    first = AnswerStore(db, ["q000"], exclusive=True)
    with pytest.raises(AnswerError, match="another labelling server"):
        AnswerStore(db, ["q000"], exclusive=True)
    first.close()
    AnswerStore(db, ["q000"], exclusive=True).close()  # the lock goes with its holder
    key = enroll(db, ["p1"])["p1"]
    port = _free_port()
    p = _serve(qdir, db, port)
    try:
        second = subprocess.run([sys.executable, "-m", "predilect_jax.cli", "feedback", "serve",
                                 "--queries", str(qdir), "--answers", str(db), "--port",
                                 str(_free_port())], capture_output=True, text=True, timeout=120)
        assert second.returncode == 2
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1 and f"another labelling server (pid {p.pid})" in lines[0]
        assert os.stat(f"{db}.lock").st_mode & 0o777 == 0o600
    finally:
        p.kill()
        out = p.communicate()[0].decode()
    # the first server printed the participant's link
    assert f"participant p1: http://127.0.0.1:{port}/study?participant=p1&key={key}" in out


# --- 4. a text is stored with the choice it was written for ----------------------------------

def test_a_text_for_a_changed_choice_is_refused(live):
    s = live()
    form = s.keyed(query_id="q000")
    assert s.call("POST", "/choose", _form({**form, "choice": "A"}), FORM)[0] == 303
    _, page, _ = s.call("GET", f"/study?participant=p1&key={s.keys['p1']}")
    assert "name=choice value='A'" in page  # the text page says which choice it explains
    assert s.call("POST", "/choose", _form({**form, "choice": "B"}), FORM)[0] == 303  # stale tab
    status, text, _ = s.call("POST", "/explain",
                             _form({**form, "choice": "A", "text": "A was better"}), FORM)
    assert status == 409 and "explains A, but the stored choice is B" in text
    assert stored(s.db) == [("p1", "q000", "B", None, 0)]
    assert s.call("POST", "/explain", _form({**form, "text": "x"}), FORM)[0] == 422  # no choice
    assert s.call("POST", "/explain", _form({**form, "choice": "B", "text": "B was calmer"}),
                  FORM)[0] == 303
    assert stored(s.db) == [("p1", "q000", "B", "B was calmer", 1)]


# --- 5. malformed bodies get a 4xx -----------------------------------------------------------

@pytest.mark.parametrize("body,status", [
    ({"query_id": ["q000"], "choice": "A"}, 422),
    ({"query_id": {"q": 0}, "choice": "A"}, 422),
    ({"query_id": "q000", "choice": ["A"]}, 422),
    ({"query_id": "q000", "choice": "A", "text": 5}, 422),
    ({"query_id": "q000", "choice": "A", "participant": {"p": 1}}, 422),
    (b'{"participant": "p1", "key": "KEY", "query_id": "q000", "choice": "A", '
     b'"text": "\\ud800"}', 422),  # a lone surrogate
    (b"[" * 30_000 + b"]" * 30_000, 422),  # nested too deeply (still under the limit)
    (b'{"a": ' * 5_000 + b"1" + b"}" * 5_000, 422),
    (b"[1, 2]", 422), (b'"p1"', 422), (b"null", 422),
    (b'{"participant": "p\xff1"}', 422),  # not UTF-8
    ('{"participant": "p1"}'.encode("utf-16"), 422),
    (b'{"participant": 1' + b"0" * 5000 + b"}", 422),  # an integer too long to convert
])
def test_malformed_json_bodies_get_4xx_and_store_nothing(live, body, status):
    s = live()
    if isinstance(body, dict):
        body = json.dumps(s.keyed(**body)).encode()
    body = body.replace(b"KEY", s.keys["p1"].encode())
    got, text, _ = s.answer(body)
    assert got == status, text
    assert "error" in json.loads(text) and stored(s.db) == []


@pytest.mark.parametrize("path,body,ctype,status", [
    ("/api/answer", b"{}", "text/plain", 415),
    ("/api/answer", b"{}", "application/x-www-form-urlencoded", 415),
    ("/api/answer", b"{}", "application/json; charset=latin-1", 415),
    ("/choose", b"participant=p1&choice=A", "application/json", 415),
    ("/choose", b"participant=p1&key=KEY&query_id=q000&choice=%ff", None, 422),
    ("/explain", b"participant=p1&key=KEY&query_id=q000&choice=A&text=%ED%A0%80", None, 422),
    ("/choose", b"participant=p1&key=KEY&query_id=q000&choice=\xff", None, 422),
    ("/choose", b"participant=p1&key=KEY&query_id=q000&choice=A&choice=B", None, 422),
    ("/choose", b"participant=p1&key=KEY&query_id=q000&choice=A&rating=5", None, 422),
    ("/choose", b"&".join([b"a=1"] * 40), None, 422),
])
def test_malformed_forms_and_content_types_get_4xx(live, path, body, ctype, status):
    s = live()
    body = body.replace(b"KEY", s.keys["p1"].encode())
    got, text, _ = s.call("POST", path, body,
                          {"Content-Type": ctype or "application/x-www-form-urlencoded"})
    assert got == status, text
    assert stored(s.db) == []


# --- 6. ids match whole --------------------------------------------------------------------

def test_participant_ids_match_whole(live, tmp_path):
    s = live()
    for pid in ("p1\n", "p1\r\n", "\np1"):
        status, text, _ = s.answer({"participant": pid, "key": s.keys["p1"],
                                    "query_id": "q000", "choice": "A"})
        assert status == 422 and "participant id" in text
        with pytest.raises(AnswerError, match="participant id"):
            store_lib.check_participant(pid)
        with pytest.raises(AnswerError, match="participant id"):
            enroll(tmp_path / "b.db", [pid])
    assert stored(s.db) == []


# --- 7. file modes, CSV cells, paths --------------------------------------------------------

def test_database_files_are_created_owner_only(live, tmp_path):
    old = os.umask(0o022)
    try:
        s = live(db=tmp_path / "study.db", exclusive=True)
        assert s.answer(s.keyed(query_id="q000", choice="A"))[0] == 200
        for suffix in ("", "-wal", "-shm", ".lock"):
            path = f"{s.db}{suffix}"
            assert stat.S_IMODE(os.stat(path).st_mode) == 0o600, path
        legacy = tmp_path / "old.db"  # a database of an earlier version, world-readable
        AnswerStore(legacy, []).close()
        os.chmod(legacy, 0o644)
        AnswerStore(legacy, []).close()
        assert stat.S_IMODE(os.stat(legacy).st_mode) == 0o600
    finally:
        os.umask(old)


def test_csv_export_neutralises_formulas(tmp_path, capsys):
    db = tmp_path / "a.db"
    texts = ['=HYPERLINK("http://evil.example","click")', "+1+2", "-3", "@SUM(A1)",
             "it was =fine", "calm"]
    st = AnswerStore(db, [f"q{i}" for i in range(len(texts))])
    for i, text in enumerate(texts):
        st.answer("p1", f"q{i}", "A", text)
    st.answer("-p", "q0", "B", "fine")
    st._db.execute("UPDATE answers SET text=? WHERE query_id='q5'", ("\tcalm\r",))  # raw cells
    st.close()
    assert cli.main(["feedback", "export", "--answers", str(db)]) == 0
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    by = {(r["participant"], r["query_id"]): r for r in rows}
    assert [by[("p1", f"q{i}")]["text"] for i in range(len(texts))] == [
        "'" + texts[0], "'+1+2", "'-3", "'@SUM(A1)", "it was =fine", "'\tcalm\r"]
    assert by[("'-p", "q0")]["choice"] == "B"
    assert float(by[("p1", "q0")]["chosen_at"]) > 0  # numbers are numbers


@pytest.mark.parametrize("name", ["a#b.db", "a?mode=rwc.db", "a%23b.db", "sp ace.db"])
def test_database_paths_are_opened_exactly(tmp_path, capsys, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    st = AnswerStore(name, ["q000"])
    st.answer("p1", "q000", "none")
    st.close()
    before = sorted(os.listdir(tmp_path))
    assert before == [name]
    assert [r["choice"] for r in read_rows(name)] == ["none"]
    assert cli.main(["feedback", "export", "--answers", name]) == 0
    assert "p1,q000,none" in capsys.readouterr().out
    assert sorted(os.listdir(tmp_path)) == before  # no stray file
    with pytest.raises(AnswerError, match="no such answer database"):
        read_rows(tmp_path / "a")


# --- command-line errors are one line --------------------------------------------------------

def test_bad_serve_and_export_input_is_one_line(qdir, tmp_path, capsys):  # noqa: F811
    def serve(folder, db=None):
        return cli.main(["feedback", "serve", "--queries", str(folder), "--answers",
                         str(db or tmp_path / "a.db"), "--port", str(_free_port())])

    empty = tmp_path / "empty"
    shutil.copytree(qdir, empty)
    (empty / "queries.json").write_text("{}")
    no_media = tmp_path / "no_media"
    shutil.copytree(qdir, no_media)
    shutil.rmtree(no_media / "media")
    no_segments = tmp_path / "no_segments"
    shutil.copytree(qdir, no_segments)
    (no_segments / "segments.npz").unlink()
    cases = [
        (lambda: serve(qdir, tmp_path / "missing" / "a.db"), "does not exist"),
        (lambda: serve(empty), "no pairs"),
        (lambda: serve(no_media), "no media/ folder"),
        (lambda: serve(no_segments), "segments.npz"),
        (lambda: serve(tmp_path / "nowhere"), "no such folder"),
        (lambda: serve(qdir, tmp_path), "is a folder"),
        (lambda: cli.main(["feedback", "serve", "--queries", str(qdir), "--allow-host",
                           "http://x", "--answers", str(tmp_path / "b.db")]), "--allow-host"),
        (lambda: cli.main(["feedback", "export", "--answers", str(tmp_path / "missing" / "a.db")]),
         "no such answer database"),
        (lambda: cli.main(["feedback", "participants"]), "give --answers"),
    ]
    (tmp_path / "real.db").write_bytes(b"")
    AnswerStore(tmp_path / "real.db", []).close()
    cases.append((lambda: cli.main(["feedback", "export", "--answers", str(tmp_path / "real.db"),
                                    "--out", str(tmp_path / "missing" / "a.csv")]), "--out"))
    (tmp_path / "junk.db").write_bytes(b"not sqlite" * 100)
    cases.append((lambda: serve(qdir, tmp_path / "junk.db"), "not an answer database"))
    for run, message in cases:
        assert run() == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and message in err, err
