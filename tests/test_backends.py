"""The OpenAI-compatible backend against broken servers, and the parser's reasons for giving no
triple: each failure class of the HTTP and JSON layers becomes the text's diagnostic (never an
exception), transient failures are retried with backoff and others are not, reads are bounded;
fuzzed replies and fuzzed HTTP responses always end in triples or a non-empty diagnostic."""

import http.client
import json
import random
import socket
import ssl
import threading
import time
import urllib.error

import pytest

from predilect_jax.cli import main as cli
from predilect_jax.language.backends import (MAX_REPLY_BYTES, OpenAIBackend, ReplyError,
                                             classify, reply_content)
from predilect_jax.language.cache import CachedBackend
from predilect_jax.language.evaluate import evaluate
from predilect_jax.language.parse import SENTIMENTS, VALUES, Triple, parse
from predilect_jax.language.tasks import task_language

SOCIAL = task_language("social_nav")
GOOD_TEXT = "[feature: speed, sentiment: negative, value: low]"
GOOD_TRIPLES = [Triple("speed", "negative", "low")]


# --- a scripted raw HTTP server ---------------------------------------------------------------

HANG = "hang"


def chat(content) -> bytes:
    return json.dumps({"choices": [{"message": {"role": "assistant",
                                                "content": content}}]}).encode()


def http_reply(body: bytes, status: bytes = b"200 OK", headers: tuple[bytes, ...] = (),
               length: int | None = None) -> bytes:
    """A complete HTTP/1.1 response; ``length`` overrides the Content-Length (None: the body's;
    -1: none, the body ends when the connection closes)."""
    n = len(body) if length is None else length
    head = [b"HTTP/1.1 " + status, b"Content-Type: application/json", b"Connection: close",
            *headers]
    if n >= 0:
        head.append(b"Content-Length: %d" % n)
    return b"\r\n".join(head) + b"\r\n\r\n" + body


GOOD = http_reply(chat(GOOD_TEXT))


class RawServer:
    """Answers request i with ``replies[i]`` (after the last: ``GOOD``): bytes sent and then the
    connection closed; ``HANG``: the request is read and nothing is ever sent; a callable: it is
    given the connection. Records each request's body in ``requests``."""

    def __init__(self):
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self.url = f"http://127.0.0.1:{self.port}/v1"
        self.replies: list = []
        self.eager = False  # reply before reading the request (to a client that speaks TLS)
        self.requests: list[bytes] = []
        self.stop = threading.Event()
        self.lock = threading.Lock()
        self.thread = threading.Thread(target=self.serve, daemon=True)
        self.thread.start()

    def serve(self):
        while not self.stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            threading.Thread(target=self.handle, args=(conn,), daemon=True).start()

    def handle(self, conn):
        with conn:
            try:
                conn.settimeout(5)
                body = b"" if self.eager else read_request(conn)
                with self.lock:
                    self.requests.append(body)
                    reply = self.replies.pop(0) if self.replies else GOOD
                if reply == HANG:
                    self.stop.wait(10)
                elif callable(reply):
                    reply(conn)
                else:
                    conn.sendall(reply)
            except OSError:
                pass  # the client gave up first (as it should on an over-long header)

    def close(self):
        self.stop.set()
        self.thread.join(2)
        self.sock.close()


def read_request(conn) -> bytes:
    data = b""
    while b"\r\n\r\n" not in data:
        chunk = conn.recv(65536)
        if not chunk:
            return b""
        data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    length = 0
    for line in head.split(b"\r\n")[1:]:
        key, _, value = line.partition(b":")
        if key.strip().lower() == b"content-length":
            length = int(value)
    while len(body) < length:
        body += conn.recv(65536)
    return body


@pytest.fixture
def raw():
    srv = RawServer()
    yield srv
    srv.close()


class Sleeps(list):
    """Records the delays the backend asks for instead of sleeping."""

    def __call__(self, seconds):
        self.append(seconds)


def backend(url, **kw):
    kw.setdefault("retries", 2)
    kw.setdefault("timeout", 2.0)
    return OpenAIBackend(base_url=url, model="m", api_key="", sleep=kw.pop("sleep", Sleeps()),
                         **kw)


def failed(b, text="it was slow"):
    """explain's result for a text that must fail: (error, diagnostics)."""
    got, diag = b.explain(text, SOCIAL)
    assert got == [] and isinstance(diag.get("error"), str) and diag["error"], diag
    assert diag["attempts"] == len(diag["failures"]) >= 1, diag
    return diag["error"], diag


# --- each failure class through a real socket -------------------------------------------------

def test_truncated_body_is_retried_then_named(raw):
    raw.replies = [http_reply(b'{"choices": [', length=1000)] * 3
    sleeps = Sleeps()
    error, diag = failed(backend(raw.url, backoff=0.5, sleep=sleeps))
    assert "reply truncated (IncompleteRead" in error and "after 3 tries" in error
    assert len(raw.requests) == 3 and sleeps == [0.5, 1.0]


def test_truncated_chunked_body(raw):
    raw.replies = [b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n400\r\n{\"cho"]
    error, _ = failed(backend(raw.url, retries=0))
    assert "reply truncated (IncompleteRead" in error


@pytest.mark.parametrize("reply,needle", [
    (b"HTTP/1.1 abc OK\r\n\r\n", "bad status line (BadStatusLine"),
    (b"SSH-2.0-OpenSSH_9.6\r\n\r\n", "bad status line (BadStatusLine"),
    (b"HTTP/1.1 99999 Big\r\n\r\n", "bad status line (BadStatusLine"),
    (b"HTTP/1.1 200 " + b"x" * 70_000 + b"\r\n\r\n", "over-long line (LineTooLong"),
    (b"HTTP/1.1 200 OK\r\nX-Big: " + b"a" * 70_000 + b"\r\n\r\n" + chat(GOOD_TEXT),
     "over-long line (LineTooLong"),
    (b"HTTP/1.1 200 OK\r\n" + b"X-A: 1\r\n" * 150 + b"\r\n", "got more than 100 headers"),
])
def test_broken_http_is_named_and_not_retried(raw, reply, needle):
    raw.replies = [reply] * 3
    error, diag = failed(backend(raw.url))
    assert needle in error and diag["attempts"] == 1 and len(raw.requests) == 1, diag


def test_closed_without_reply_is_retried(raw):
    raw.replies = [b"", b"", b""]
    error, _ = failed(backend(raw.url))
    assert "RemoteDisconnected" in error and "after 3 tries" in error and len(raw.requests) == 3


@pytest.mark.parametrize("body,needle", [
    (b"[" * 100_000, "nested too deeply"),
    (b'{"a":' * 100_000, "nested too deeply"),
    (b"<html>Bad gateway</html>", "reply is not JSON (Expecting value at line 1 column 1): "
                                  "'<html>Bad gateway</html>'"),
    (b"", "reply is not JSON"),
    (b'{"choices": [{"message": {"content": "x"}}]} trailing', "reply is not JSON (Extra data"),
    (b'\xff\xfe{"choices": []}', "reply is not UTF-8"),
    (b"[]", "reply JSON is a list, not an object"),
    (b"null", "reply JSON is null"),
    (b'"text"', "reply JSON is a string"),
    (b"{}", "reply JSON has no choices"),
    (b'{"choices": []}', "reply JSON has an empty choices list"),
    (b'{"choices": {"0": 1}}', "reply JSON has choices as an object"),
    (b'{"choices": [1]}', "reply JSON has no choices[0].message.content"),
    (b'{"choices": [{"text": "hi"}]}', "reply JSON has no choices[0].message.content"),
    (b'{"choices": [{"message": {"role": "assistant"}}]}',
     "reply JSON has no choices[0].message.content"),
    (b'{"choices": [{"message": {"content": 5}}]}',
     "choices[0].message.content as a number, not text"),
    (b'{"choices": [{"message": {"content": ["a"]}}]}',
     "choices[0].message.content as a list, not text"),
    (b'{"error": {"message": "model m not found"}}', "server error in the reply: 'model m not"),
    (b'{"choices": [{"message": {"content": null, "refusal": "no"}}]}', "refused: 'no'"),
])
def test_bad_json_is_named_and_not_retried(raw, body, needle):
    raw.replies = [http_reply(body)] * 3
    error, diag = failed(backend(raw.url))
    assert needle in error, error
    assert diag["attempts"] == 1 and len(raw.requests) == 1


def test_body_over_the_limit_declared(raw):
    raw.replies = [http_reply(b" " * 2000 + chat(GOOD_TEXT))]
    error, _ = failed(backend(raw.url, max_reply_bytes=1000))
    assert error.startswith("reply over 1000 bytes (Content-Length ")


@pytest.mark.parametrize("chunked", [False, True])
def test_body_over_the_default_limit_undeclared(raw, chunked):
    assert MAX_REPLY_BYTES == 1 << 20
    body = b" " * (MAX_REPLY_BYTES + 100) + chat(GOOD_TEXT)
    if chunked:
        raw.replies = [b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n"
                       + b"%x\r\n" % len(body) + body + b"\r\n0\r\n\r\n"]
    else:
        raw.replies = [http_reply(body, length=-1)]
    error, diag = failed(backend(raw.url))
    assert error == f"reply over {MAX_REPLY_BYTES} bytes" and diag["attempts"] == 1


def test_body_at_the_limit_is_read(raw):
    body = chat(GOOD_TEXT)
    raw.replies = [http_reply(body + b" " * (1000 - len(body)), length=-1)]
    got, diag = backend(raw.url, max_reply_bytes=1000).explain("slow", SOCIAL)
    assert got == GOOD_TRIPLES and "error" not in diag


def test_500_then_good_reply_is_retried(raw):
    raw.replies = [http_reply(b"", b"500 Internal Server Error"), GOOD]
    sleeps = Sleeps()
    got, diag = backend(raw.url, backoff=0.25, sleep=sleeps).explain("slow", SOCIAL)
    assert got == GOOD_TRIPLES and diag["attempts"] == 2 and "error" not in diag
    assert len(raw.requests) == 2 and sleeps == [0.25]


def test_5xx_every_time_names_the_status_and_the_tries(raw):
    raw.replies = [http_reply(b"", b"503 Service Unavailable")] * 3
    sleeps = Sleeps()
    error, diag = failed(backend(raw.url, backoff=1.0, sleep=sleeps))
    assert error == "HTTP 503 Service Unavailable after 3 tries"
    assert diag["failures"] == ["HTTP 503 Service Unavailable"] * 3
    assert len(raw.requests) == 3 and sleeps == [1.0, 2.0]


def test_429_waits_as_long_as_retry_after_says(raw):
    raw.replies = [http_reply(b"", b"429 Too Many Requests", (b"Retry-After: 7",)), GOOD]
    sleeps = Sleeps()
    got, diag = backend(raw.url, backoff=0.1, sleep=sleeps).explain("slow", SOCIAL)
    assert got == GOOD_TRIPLES and sleeps == [7.0] and len(raw.requests) == 2


@pytest.mark.parametrize("status", [b"400 Bad Request", b"401 Unauthorized", b"404 Not Found",
                                    b"302 Found"])
def test_4xx_and_redirects_are_not_retried(raw, status):
    body = json.dumps({"error": {"message": "Incorrect API key provided"}}).encode()
    raw.replies = [http_reply(body, status, (b"Location: http://127.0.0.1:9/",))] * 3
    sleeps = Sleeps()
    error, diag = failed(backend(raw.url, sleep=sleeps))
    assert error == f"HTTP {status.decode()}: 'Incorrect API key provided'"
    assert len(raw.requests) == 1 and diag["attempts"] == 1 and sleeps == []


def test_a_hanging_server_times_out(raw):
    raw.replies = [HANG, HANG]
    t0 = time.monotonic()
    error, _ = failed(backend(raw.url, retries=1, timeout=0.3))
    assert "timed out after 0.3s" in error and "after 2 tries" in error
    assert time.monotonic() - t0 < 3 and len(raw.requests) == 2


def test_a_body_that_stops_arriving_times_out(raw):
    def stall(conn):
        conn.sendall(http_reply(chat(GOOD_TEXT))[:-5])
        raw.stop.wait(10)

    raw.replies = [stall]
    error, _ = failed(backend(raw.url, retries=0, timeout=0.3))
    assert "timed out" in error


def test_a_dripping_body_is_cut_at_the_deadline(raw):
    def drip(conn):
        reply = http_reply(chat(GOOD_TEXT))
        head, body = reply[:reply.index(b"\r\n\r\n") + 4], reply[reply.index(b"\r\n\r\n") + 4:]
        conn.sendall(head)
        for i in range(len(body)):
            if raw.stop.wait(0.05):
                return
            conn.sendall(body[i:i + 1])

    raw.replies = [drip]
    t0 = time.monotonic()
    error, _ = failed(backend(raw.url, retries=0, timeout=0.3))
    assert "timed out reading the reply" in error and time.monotonic() - t0 < 2.5  # not 5 s


def test_connection_refused_is_retried_then_named():
    with socket.create_server(("127.0.0.1", 0)) as s:
        port = s.getsockname()[1]  # closed on leaving: nothing listens there any more
    sleeps = Sleeps()
    error, diag = failed(backend(f"http://127.0.0.1:{port}/v1", sleep=sleeps))
    assert error == "connection refused (no server at the URL?) after 3 tries"
    assert sleeps == [1.0, 2.0]


def test_tls_to_a_plain_http_server_is_an_ssl_error(raw):
    raw.replies, raw.eager = [GOOD] * 3, True
    error, diag = failed(backend(raw.url.replace("http://", "https://")))
    assert error.startswith("TLS error (SSLError"), error
    assert diag["attempts"] == 1


def test_a_reply_without_triples_says_why(raw):
    raw.replies = [http_reply(chat("The robot was nice."))]
    got, diag = backend(raw.url).explain("it was nice", SOCIAL)
    assert got == [] and "error" not in diag
    assert diag["note"].startswith("no 'feature:' key in the reply")


# --- a batch: one text fails, the others get their answers ------------------------------------

def test_one_failing_text_does_not_stop_the_batch(raw):
    raw.replies = [GOOD, b"HTTP/1.1 abc\r\n\r\n", http_reply(chat(
        "[feature: distance to human, sentiment: positive, value: high]"))]
    b = backend(raw.url)
    out = [b.explain(t, SOCIAL) for t in ("it was slow", "it was fast", "it avoided people")]
    assert out[0][0] == GOOD_TRIPLES and "error" not in out[0][1]
    assert out[1][0] == [] and "BadStatusLine" in out[1][1]["error"]
    assert out[2][0] == [Triple("distance to human", "positive", "high")]


def test_llm_eval_scores_every_line_when_some_replies_are_broken(raw, tmp_path):
    raw.replies = [GOOD, http_reply(b"[" * 100_000), http_reply(b"", length=50), b"", b"", GOOD]
    lab = [{"feature": "speed", "sentiment": "negative", "value": "low"}]
    lines = [json.dumps({"id": str(i), "task": "social_nav", "text": f"slow {i}", "labels": lab})
             for i in range(4)]
    cached = CachedBackend(backend(raw.url), tmp_path)
    scores, preds, errors = evaluate(lines, cached)
    assert not errors and scores["lines"] == 4 and len(preds) == 4
    assert [bool(p["triples"]) for p in preds] == [True, False, False, True]
    assert "nested too deeply" in preds[1]["diagnostics"]["error"]
    assert "after 3 tries" in preds[2]["diagnostics"]["error"]  # truncated, truncated, closed
    assert len(list(tmp_path.glob("*.json"))) == 2  # failures are not cached


def test_cli_explain_with_a_broken_server_prints_the_diagnostic(raw, monkeypatch, capsys):
    raw.replies = [b"HTTP/1.1 abc\r\n\r\n"]
    monkeypatch.setenv("PREDILECT_LLM_BASE_URL", raw.url)
    assert cli.main(["explain", "--env", "social_nav", "--backend", "openai", "it was slow"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["triples"] == [] and "BadStatusLine" in out["diagnostics"]["error"]


def test_cache_write_failure_keeps_the_answer(raw, tmp_path):
    (tmp_path / "c").write_text("a file where the cache folder should be")
    got, diag = CachedBackend(backend(raw.url), tmp_path / "c").explain("slow", SOCIAL)
    assert got == GOOD_TRIPLES and diag["cache"] == "miss" and "cache_error" in diag


def test_a_url_without_a_scheme_is_a_diagnostic():
    error, diag = failed(backend("localhost:8000/v1"))
    assert error.startswith("cannot send the request") and diag["attempts"] == 1


def test_settings_are_checked():
    with pytest.raises(ValueError, match="timeout"):
        OpenAIBackend(base_url="http://x/v1", timeout=None)
    with pytest.raises(ValueError, match="retries"):
        OpenAIBackend(base_url="http://x/v1", retries=-1)


# --- every exception class through the backend's send() -------------------------------------

class Scripted(OpenAIBackend):
    """``send`` returns or raises the next of ``script`` instead of using the network."""

    def __init__(self, script, **kw):
        super().__init__(base_url="http://unused/v1", model="m", api_key="", sleep=Sleeps(),
                         **kw)
        self.script, self.sent = list(script), 0

    def send(self, body):
        self.sent += 1
        item = self.script.pop(0) if self.script else chat(GOOD_TEXT)
        if isinstance(item, BaseException):
            raise item
        return item


def _http_error(code, reason="", headers=None):
    import email.message
    import io

    msg = email.message.Message()
    for k, v in (headers or {}).items():
        msg[k] = v
    return urllib.error.HTTPError("http://x/v1", code, reason, msg, io.BytesIO(b"not json"))


@pytest.mark.parametrize("exc,needle,transient", [
    (http.client.IncompleteRead(b"abc", 10), "reply truncated (IncompleteRead: 3 bytes read, "
                                             "10 more expected)", True),
    (http.client.BadStatusLine("junk"), "bad status line (BadStatusLine: 'junk')", False),
    (http.client.LineTooLong("header line"), "over-long line (LineTooLong", False),
    (http.client.RemoteDisconnected("closed"), "RemoteDisconnected", True),
    (http.client.UnknownProtocol("HTTP/9"), "broken HTTP reply (UnknownProtocol", False),
    (http.client.HTTPException("got more than 100 headers"), "got more than 100 headers", False),
    (_http_error(503, "Service Unavailable"), "HTTP 503 Service Unavailable", True),
    (_http_error(429, "Too Many Requests"), "HTTP 429 Too Many Requests", True),
    (_http_error(408, "Request Timeout"), "HTTP 408 Request Timeout", True),
    (_http_error(400, "Bad Request"), "HTTP 400 Bad Request", False),
    (_http_error(401), "HTTP 401", False),
    (_http_error(404, "Not Found"), "HTTP 404 Not Found", False),
    (TimeoutError("timed out"), "timed out after 30s (TimeoutError)", True),
    (socket.timeout("timed out"), "timed out after 30s", True),
    (urllib.error.URLError(TimeoutError("timed out")), "timed out", True),
    (urllib.error.URLError(ConnectionRefusedError(111, "Connection refused")),
     "connection refused", True),
    (ConnectionResetError(104, "Connection reset by peer"), "connection lost "
                                                            "(ConnectionResetError", True),
    (urllib.error.URLError(socket.gaierror(socket.EAI_NONAME, "Name or service not known")),
     "cannot resolve the host", False),
    (urllib.error.URLError(socket.gaierror(socket.EAI_AGAIN, "Temporary failure")),
     "cannot resolve the host", True),
    (urllib.error.URLError("unknown url type: ftp"), "cannot send the request", False),
    (OSError(101, "Network is unreachable"), "network error (OSError: Network is unreachable)",
     True),
    (ssl.SSLCertVerificationError(1, "certificate verify failed"), "TLS certificate", False),
    (ssl.SSLError(1, "wrong version number"), "TLS error (SSLError", False),
    (ssl.SSLEOFError(8, "EOF occurred in violation of protocol"), "TLS error (SSLEOFError", True),
    (urllib.error.URLError(ssl.SSLError(1, "wrong version number")), "TLS error", False),
    (RecursionError("maximum recursion depth exceeded"), "nested too deeply", False),
    (UnicodeDecodeError("utf-8", b"\xff", 0, 1, "invalid start byte"), "not valid text", False),
    (ValueError("unknown url type: 'localhost/v1'"), "cannot send the request (ValueError",
     False),
    (KeyError("x"), "unexpected KeyError", False),
    (ReplyError("reply over 5 bytes"), "reply over 5 bytes", False),
])
def test_every_exception_class_becomes_a_diagnostic(exc, needle, transient):
    b = Scripted([exc, exc, exc])
    error, diag = failed(b)
    assert needle in error, error
    assert b.sent == (3 if transient else 1) and diag["attempts"] == b.sent
    assert classify(exc, 30.0).transient == transient


def test_retry_after_is_capped():
    b = Scripted([_http_error(503, "Service Unavailable", {"Retry-After": "100000"})],
                 backoff=0.5)
    got, _ = b.explain("slow", SOCIAL)
    assert got == GOOD_TRIPLES and b.sleep == [60.0]


def test_explain_never_raises_even_on_an_internal_error(monkeypatch):
    b = Scripted([])
    monkeypatch.setattr("predilect_jax.language.backends.parse", lambda *a: 1 / 0)
    got, diag = b.explain("slow", SOCIAL)
    assert got == [] and "internal error (ZeroDivisionError" in diag["error"]


# --- the parser's reasons ---------------------------------------------------------------------

@pytest.mark.parametrize("reply,reason", [
    ("", "empty reply"),
    ("   \n", "empty reply"),
    ("The robot was nice.", "no 'feature:' key in the reply (expected [feature: ..., sentiment:"),
    ("Speed: negative, low", "no 'feature:' key in the reply (it names 'speed', but not as"),
    ("distance-to-humans was high", "it names 'distance to human'"),
    ("[feature: , sentiment: positive, value: high]", "no feature name"),
    ("[feature: wall, sentiment: positive, value: high]",
     "unknown feature 'wall'; allowed: distance to goal, distance to human, speed"),
    ("[feature: speed, value: high]", "no sentiment for 'speed'"),
    ("[feature: speed, sentiment: positive]", "no value for 'speed'"),
    ("[feature: speed, sentiment: great, value: high]",
     "sentiment 'great' for 'speed': allowed: positive, negative"),
    ("[feature: speed, sentiment: positive, value: 3]",
     "value '3' for 'speed': allowed: high, low"),
    ("[feature: wall] [feature: speed, sentiment: meh]",
     "all 2 items rejected; first: unknown feature 'wall'"),
    (None, "model output is a NoneType, not text"),
    (b"[feature: speed]", "model output is a bytes, not text"),
])
def test_parser_says_why_there_is_no_triple(reply, reason):
    r = parse(reply, SOCIAL)
    assert r.triples == [] and reason in r.reason, r


def test_parser_gives_no_reason_when_there_are_triples():
    r = parse(GOOD_TEXT + " [feature: wall, sentiment: positive, value: high]", SOCIAL)
    assert r.triples == GOOD_TRIPLES and r.reason == "" and len(r.rejected) == 1


def test_parser_error_is_a_reason(monkeypatch):
    monkeypatch.setattr("predilect_jax.language.parse._parse", lambda *a: 1 / 0)
    r = parse("x", SOCIAL)
    assert r.triples == [] and r.reason.startswith("parser error ZeroDivisionError")


# --- fuzz: every case ends in triples or a non-empty diagnostic -------------------------------

VALID_REPLY = ("Here you go:\n[feature: distance to human, sentiment: positive, value: high]\n"
               "[feature: speed, sentiment: negative, value: low]")
_ALPHABET = "[]{}:,;=-\n \"'`*_featursnimvlhgopdc" + "".join(map(chr, range(32, 127)))


def mutate_text(rng: random.Random, text: str) -> str:
    s = list(text)
    for _ in range(rng.randint(1, 8)):
        op = rng.randrange(5)
        i = rng.randrange(len(s) + 1)
        if op == 0 and s:
            del s[min(i, len(s) - 1)]
        elif op == 1:
            s.insert(i, rng.choice(_ALPHABET))
        elif op == 2 and s:
            s[min(i, len(s) - 1)] = rng.choice(_ALPHABET)
        elif op == 3:
            j = rng.randrange(len(s) + 1)
            s = s[:min(i, j)] + s[max(i, j):]
        else:
            word = rng.choice(["feature", "sentiment", "value", "magnitude", "speed", ":"])
            s[i:i] = list(word)
    return "".join(s)


def fuzz_texts(rng: random.Random, n: int):
    for k in range(n):
        if k % 3 == 0:
            yield bytes(rng.randrange(256) for _ in range(rng.randrange(200))).decode(
                "utf-8", "replace")
        else:
            yield mutate_text(rng, VALID_REPLY)


def test_fuzz_parser_always_gives_triples_or_a_reason():
    rng = random.Random(0)
    outcomes = {"triples": 0, "reason": 0, "no_key": 0}
    for text in fuzz_texts(rng, 300):
        r = parse(text, SOCIAL)
        for t in r.triples:
            assert t.feature in SOCIAL.names and t.sentiment in SENTIMENTS and t.value in VALUES
        if r.triples:
            outcomes["triples"] += 1
            assert r.reason == ""
        else:
            assert isinstance(r.reason, str) and r.reason.strip(), (text, r)
            outcomes["reason"] += 1
            outcomes["no_key"] += r.reason.startswith("no 'feature:' key")
    assert sum(outcomes.values()) - outcomes["no_key"] == 300
    # both branches are exercised, so the test cannot pass on one of them alone
    assert outcomes["triples"] >= 50 and outcomes["reason"] >= 50 and outcomes["no_key"] >= 20


def mutate_bytes(rng: random.Random, data: bytes) -> bytes:
    b = bytearray(data)
    op = rng.randrange(7)
    if op == 0:  # truncate
        return bytes(b[:rng.randrange(len(b) + 1)])
    if op == 1:  # flip some bytes
        for _ in range(rng.randint(1, 6)):
            b[rng.randrange(len(b))] = rng.randrange(256)
        return bytes(b)
    if op == 2:  # insert junk
        i = rng.randrange(len(b) + 1)
        return bytes(b[:i]) + bytes(rng.randrange(256) for _ in range(rng.randint(1, 20))) \
            + bytes(b[i:])
    if op == 3:  # nest
        depth = rng.choice([10, 1000, 50_000])
        return b"[" * depth + bytes(b) + b"]" * rng.choice([0, depth])
    if op == 4:  # random bytes
        return bytes(rng.randrange(256) for _ in range(rng.randrange(300)))
    if op == 5:  # duplicate a slice
        i, j = sorted(rng.randrange(len(b) + 1) for _ in range(2))
        return bytes(b[:j]) + bytes(b[i:j]) + bytes(b[j:])
    return bytes(b)  # unchanged: some must succeed


def fuzz_bodies(rng: random.Random, n: int):
    shapes = [chat(VALID_REPLY), chat(mutate_text(rng, VALID_REPLY)), b"[]", b"{}",
              b'{"choices": []}', b'{"choices": [{"message": {"content": 3}}]}']
    for _ in range(n):
        yield mutate_bytes(rng, rng.choice(shapes[:2] * 3 + shapes[2:]))


def test_fuzz_replies_through_the_backend_always_end_in_triples_or_a_diagnostic():
    rng = random.Random(0)
    bodies = list(fuzz_bodies(rng, 300))
    b = Scripted([])
    outcomes = {"triples": 0, "note": 0, "error": 0}
    for body in bodies:
        b.script = [body]
        got, diag = b.explain("it avoided people but was slow", SOCIAL)
        if got:
            outcomes["triples"] += 1
            assert "error" not in diag and not diag.get("note")
        elif "error" in diag:
            outcomes["error"] += 1
            assert isinstance(diag["error"], str) and diag["error"].strip(), diag
        else:
            outcomes["note"] += 1
            assert isinstance(diag.get("note"), str) and diag["note"].strip(), (body, diag)
        # a body is either content or an error of reply_content, never another exception
        try:
            assert isinstance(reply_content(body), str)
        except ReplyError as e:
            assert e.message
    assert sum(outcomes.values()) == 300, outcomes
    assert outcomes["triples"] >= 20 and outcomes["error"] >= 100 and outcomes["note"] >= 5, \
        outcomes


def fuzz_http(rng: random.Random, n: int):
    good = http_reply(chat(VALID_REPLY))
    head_end = good.index(b"\r\n\r\n")
    for _ in range(n):
        op = rng.randrange(6)
        if op == 0:  # mutate the status line and headers, keep the body
            yield mutate_bytes(rng, good[:head_end]) + good[head_end:]
        elif op == 1:  # mutate the body, keep the headers (Content-Length may now be wrong)
            yield good[:head_end + 4] + mutate_bytes(rng, good[head_end + 4:])
        elif op == 2:  # anything
            yield mutate_bytes(rng, good)
        elif op == 3:  # another status
            code = rng.choice([b"200 OK", b"204 No Content", b"301 Moved", b"400 Bad",
                               b"429 Slow down", b"500 Oops", b"503 Busy", b"999 What"])
            yield http_reply(chat(VALID_REPLY), code)
        elif op == 4:  # the body through mutations of its own, delimited by the close
            yield http_reply(next(fuzz_bodies(rng, 1)), length=-1)
        else:
            yield good


def test_fuzz_http_replies_always_end_in_triples_or_a_diagnostic(raw):
    rng = random.Random(0)
    replies = list(fuzz_http(rng, 300))
    b = backend(raw.url, retries=1, timeout=2.0)
    outcomes = {"triples": 0, "note": 0, "error": 0}
    errors = set()
    for reply in replies:
        raw.replies = [reply, reply]
        got, diag = b.explain("it avoided people but was slow", SOCIAL)
        if got:
            outcomes["triples"] += 1
        elif "error" in diag:
            outcomes["error"] += 1
            assert isinstance(diag["error"], str) and diag["error"].strip(), diag
            errors.add(diag["error"].split(" (")[0].split(":")[0])
        else:
            outcomes["note"] += 1
            assert diag["note"].strip(), diag
    assert sum(outcomes.values()) == 300
    assert outcomes["triples"] >= 30 and outcomes["error"] >= 30
    assert len(errors) >= 5, errors  # many failure classes were met, each named


# --- the backend over time: a server that degrades and recovers (docs/reliability.md) --------

def _reset(conn):
    """Closes with a TCP reset (SO_LINGER 0): the client sees ConnectionResetError."""
    import struct

    conn.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))


def test_a_connection_reset_is_retried_then_named(raw):
    raw.replies = [_reset, _reset, _reset]
    error, diag = failed(backend(raw.url))
    assert "ConnectionResetError" in error and "after 3 tries" in error, error
    assert len(raw.requests) == 3


def test_a_degrading_server_is_retried_with_bounded_backoff_and_reported_per_text(raw):
    """Ten texts against a server that rate-limits, fails, resets, hangs and recovers: each
    text gets at most ``retries + 1`` tries with waits of backoff, 2 x backoff (or the server's
    Retry-After, capped), and every text ends in triples or its own diagnostic."""
    too_many = http_reply(b"slow down", b"429 Too Many Requests", (b"Retry-After: 3",))
    unavailable = http_reply(b"", b"503 Service Unavailable")
    raw.replies = [too_many, GOOD,                    # text 0: one 429, then fine
                   unavailable, unavailable, GOOD,   # text 1: two 503s, then fine
                   _reset, GOOD,                     # text 2: a reset, then fine
                   HANG, GOOD,                       # text 3: a timeout, then fine
                   too_many, unavailable, _reset,    # text 4: three failures: reported
                   GOOD, GOOD, GOOD, GOOD, GOOD]     # texts 5-9: the server is back
    sleeps = Sleeps()
    b = backend(raw.url, retries=2, backoff=0.5, timeout=0.5, sleep=sleeps)
    results = [b.explain(f"it was slow {i}", SOCIAL) for i in range(10)]
    assert [bool(t) for t, _ in results] == [True] * 4 + [False] + [True] * 5
    assert [d["attempts"] for _, d in results] == [2, 3, 2, 2, 3, 1, 1, 1, 1, 1]
    assert "after 3 tries" in results[4][1]["error"] and len(results[4][1]["failures"]) == 3
    assert "ConnectionResetError" in results[4][1]["error"]
    assert sleeps == [3.0, 0.5, 1.0, 0.5, 0.5, 3.0, 1.0]  # Retry-After, else doubling
    assert all(s <= max(3.0, 0.5 * 2 ** 2) for s in sleeps)
