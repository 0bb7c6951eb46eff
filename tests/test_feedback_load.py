"""The labelling server under a study's load and slow clients (docs/reliability.md): 40
participants answering at once through three SIGKILLs, idle and slow-headers connections that
are cut, and a request body that does not arrive in time."""

import importlib.util
import json
import socket
import threading
import time
from pathlib import Path

import pytest

from predilect_jax.feedback import queries as queries_lib
from predilect_jax.feedback.guard import timed_h11
from predilect_jax.feedback.server import make_app

uvicorn = pytest.importorskip("uvicorn")
ROOT = Path(__file__).resolve().parents[1]


def _load_benchmark():
    spec = importlib.util.spec_from_file_location("feedback_load",
                                                  ROOT / "benchmarks" / "feedback_load.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_forty_participants_through_three_sigkills_lose_and_repeat_nothing(tmp_path):
    row = _load_benchmark().run_load(tmp_path, participants=40, pairs=6, kills=3, idle=40)
    assert row["errors"] == [], row["errors"]
    assert row["restarts"] == 3
    assert row["lost"] == 0 and row["duplicates"] == 0, row["lost_examples"]
    assert row["unfinished"] == 0  # every participant went on where they were, to the end
    # an answer may be stored with its reply lost in a crash, never acknowledged unstored
    assert row["answers"] == row["stored"] >= row["acknowledged"] >= 0.9 * row["answers"]


@pytest.fixture(scope="module")
def slow_server(tmp_path_factory):
    """A server whose first request's headers must come within 1 s and whose bodies must be
    whole 1 s after their headers."""
    tmp = tmp_path_factory.mktemp("slow")
    qdir = tmp / "q"
    queries_lib.export(qdir, num_pairs=2, segment_length=10, seed=1, scale=10)
    app = make_app(qdir, tmp / "a.db", body_timeout=1.0)
    keys = app.state.store.enroll(["p1"])
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning",
                                           http=timed_h11(1.0), timeout_keep_alive=1))
    t = threading.Thread(target=server.run, daemon=True)
    t.start()
    for _ in range(200):
        if server.started:
            break
        time.sleep(0.05)
    yield port, keys["p1"], tmp / "a.db"
    server.should_exit = True
    t.join(10)
    app.state.store.close()


def _served_while(port: int, key: str) -> bool:
    """Whether a participant's progress request is answered (200) right now."""
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(f"GET /api/progress?participant=p1&key={key} HTTP/1.1\r\nHost: 127.0.0.1"
                  "\r\nConnection: close\r\n\r\n".encode())
        reply = b""
        while chunk := s.recv(4096):
            reply += chunk
    return reply.startswith(b"HTTP/1.1 200")


def _closed_within(s: socket.socket, seconds: float) -> tuple[bool, bytes]:
    s.settimeout(seconds)
    got = b""
    try:
        while chunk := s.recv(4096):
            got += chunk
    except (socket.timeout, TimeoutError):
        return False, got
    except ConnectionResetError:
        pass
    return True, got


def test_slow_headers_and_silent_connections_are_cut_and_others_served(slow_server):
    port, key, _ = slow_server
    silent = [socket.create_connection(("127.0.0.1", port), timeout=5) for _ in range(20)]
    slow = [socket.create_connection(("127.0.0.1", port), timeout=5) for _ in range(20)]
    for s in slow:
        s.sendall(b"POST /api/answer HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Ty")
    try:
        assert _served_while(port, key)  # 40 stalled connections stop no one
        t0 = time.perf_counter()
        for s in silent + slow:
            closed, _ = _closed_within(s, 5.0)
            assert closed  # by the server, about 1 s after it connected
        assert time.perf_counter() - t0 < 5.0
    finally:
        for s in silent + slow:
            s.close()


def test_a_body_that_does_not_arrive_in_time_gets_408_and_stores_nothing(slow_server):
    import sqlite3

    port, key, db = slow_server
    body = json.dumps({"participant": "p1", "key": key, "query_id": "q000",
                       "choice": "A"}).encode()
    with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
        s.sendall(b"POST /api/answer HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: "
                  b"application/json\r\nContent-Length: " + str(len(body)).encode()
                  + b"\r\n\r\n" + body[:10])
        assert _served_while(port, key)  # the stalled request stops no one either
        closed, reply = _closed_within(s, 5.0)
    assert reply.startswith(b"HTTP/1.1 408"), reply[:200]
    assert b"not complete 1 s after its headers" in reply
    with sqlite3.connect(db) as c:
        assert c.execute("SELECT COUNT(*) FROM answers").fetchone()[0] == 0
