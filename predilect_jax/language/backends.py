"""Backends behind one interface: ``explain(text, task) -> (triples, diagnostics)``.

* ``OfflineBackend`` (default): the rules of ``language.offline``; no network, no downloads.
* ``OpenAIBackend``: any OpenAI-compatible chat endpoint (hosted, vLLM, Ollama's ``/v1``),
  configured by ``PREDILECT_LLM_BASE_URL``, ``PREDILECT_LLM_MODEL`` and ``OPENAI_API_KEY``;
  temperature 0, a timeout on every request, a bounded read (``MAX_REPLY_BYTES``), and retries
  with exponential backoff for transient failures only (connection errors, timeouts, HTTP 408,
  429 and 5xx). Every failure (no server, timeout, HTTP error, broken HTTP, a reply that is not
  JSON or not a chat completion, a refusal) becomes the text's diagnostic ``error`` and an empty
  explanation; ``explain`` never raises, so one bad reply never stops a batch.
* ``CachedBackend`` (``language.cache``): wraps any backend; answers are stored on disk under a
  hash of the prompt, model and settings, so a run with LLM feedback replays exactly without
  the LLM.

Diagnostics are a dict per text: ``backend``, ``model``; on success ``attempts``, ``raw`` (the
model's reply), ``rejected`` (the parser's refused items) and, when no triple came out,
``note`` (the parser's reason); on failure ``error`` (the last failure, with the number of tries
when there were several), ``attempts`` and ``failures`` (one line per try).
"""

from __future__ import annotations

import http.client
import json
import os
import socket
import ssl
import time
import urllib.error
import urllib.request
from collections.abc import Callable
from typing import Any

from predilect_jax.language.backend import Backend  # noqa: F401  (the base, re-exported)
from predilect_jax.language.cache import CachedBackend  # noqa: F401  (re-exported)
from predilect_jax.language.limits import too_long
from predilect_jax.language.offline import explain_offline
from predilect_jax.language.parse import Triple, parse
from predilect_jax.language.prompt import build_prompt
from predilect_jax.language.registry import TaskLanguage

BACKENDS = ("offline", "openai")


class OfflineBackend(Backend):
    name = "offline"
    version = 1

    def settings(self):
        return {"backend": self.name, "version": self.version}

    def explain(self, text, task):
        if isinstance(text, str) and too_long(text):
            return [], {"backend": self.name, "error": too_long(text)}
        try:
            return explain_offline(text, task)
        except Exception as e:  # noqa: BLE001  (an explanation never crashes a run)
            return [], {"backend": self.name, "error": f"{type(e).__name__}: {e}"}


MAX_REPLY_BYTES = 1 << 20  # a chat reply of a few triples is a few KiB; longer is broken
MAX_ERROR_BYTES = 4096  # of an HTTP error's body, read for the server's message
MAX_RETRY_AFTER = 60.0  # seconds: the most a server's Retry-After may make a retry wait
_CHUNK = 1 << 16


class ReplyError(Exception):
    """One try failed: ``message`` says how; ``transient`` whether another try may succeed."""

    def __init__(self, message: str, transient: bool = False, retry_after: float | None = None):
        super().__init__(message)
        self.message, self.transient, self.retry_after = message, transient, retry_after


class _NoRedirect(urllib.request.HTTPRedirectHandler):
    """A redirect is an error (``HTTP 3xx``): it would turn the POST into a GET."""

    def redirect_request(self, *args, **kwargs):
        return None


def _shown(data: Any, n: int = 80) -> str:
    """A short, printable excerpt for a diagnostic."""
    text = data.decode("utf-8", "replace") if isinstance(data, bytes | bytearray) else str(data)
    return repr(text[:n]) + ("..." if len(text) > n else "")


def _kind(obj: Any) -> str:
    return {dict: "an object", list: "a list", str: "a string", type(None): "null",
            bool: "a boolean", int: "a number", float: "a number"}.get(type(obj), "a value")


def read_bounded(r, limit: int = MAX_REPLY_BYTES, timeout: float | None = None) -> bytes:
    """The body of response ``r``: at most ``limit`` bytes, complete by ``timeout`` seconds.

    ``ReplyError`` when the body is longer than ``limit``, shorter than its Content-Length
    (truncated), or still arriving ``timeout`` seconds after the headers.
    """
    declared = getattr(r, "length", None)  # http.client's Content-Length; None when chunked
    if isinstance(declared, int) and declared > limit:
        raise ReplyError(f"reply over {limit} bytes (Content-Length {declared})")
    read = getattr(r, "read1", r.read)  # one system call per chunk: the deadline is checked
    deadline = None if timeout is None else time.monotonic() + timeout
    chunks, size = [], 0
    while chunk := read(min(_CHUNK, limit + 1 - size)):
        chunks.append(chunk)
        size += len(chunk)
        if size > limit:
            raise ReplyError(f"reply over {limit} bytes")
        if deadline is not None and time.monotonic() > deadline:
            raise ReplyError(f"timed out reading the reply (not complete {timeout:g}s after "
                             "its headers)", transient=True)
    if isinstance(declared, int) and size < declared:
        raise ReplyError(f"reply truncated (IncompleteRead: {size} of {declared} bytes)",
                         transient=True)
    return b"".join(chunks)


def reply_content(raw: bytes) -> str:
    """``choices[0].message.content`` of a chat-completion body; ``ReplyError`` why not."""
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ReplyError(f"reply is not UTF-8 ({e.reason} at byte {e.start})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ReplyError(f"reply is not JSON ({e.msg} at line {e.lineno} column {e.colno}): "
                         f"{_shown(text)}") from None
    except RecursionError:
        raise ReplyError("reply JSON is nested too deeply to decode (RecursionError)") from None
    if not isinstance(data, dict):
        raise ReplyError(f"reply JSON is {_kind(data)}, not an object with choices")
    if "choices" not in data and data.get("error") is not None:
        err = data["error"]
        msg = err.get("message", err) if isinstance(err, dict) else err
        raise ReplyError(f"server error in the reply: {_shown(msg, 200)}")
    choices = data.get("choices")
    if not isinstance(choices, list) or not choices:
        what = "no choices" if choices is None else (
            "an empty choices list" if choices == [] else f"choices as {_kind(choices)}")
        raise ReplyError(f"reply JSON has {what}, not choices[0].message.content")
    first = choices[0]
    msg = first.get("message") if isinstance(first, dict) else None
    if not isinstance(msg, dict):
        raise ReplyError("reply JSON has no choices[0].message.content")
    if msg.get("refusal"):
        raise ReplyError(f"refused: {_shown(msg['refusal'], 200)}")
    content = msg.get("content")
    if content is None:
        raise ReplyError("reply JSON has no choices[0].message.content")
    if not isinstance(content, str):
        raise ReplyError(f"reply JSON has choices[0].message.content as {_kind(content)}, "
                         "not text")
    return content


def _http_error(e: urllib.error.HTTPError) -> ReplyError:
    """``HTTP <code> <reason>[: the server's message]``; transient for 408, 429 and 5xx."""
    code = e.code if isinstance(e.code, int) else 0
    text = f"HTTP {code} {e.reason}".rstrip() if e.reason else f"HTTP {code}"
    try:
        read = getattr(e.fp, "read1", None) or e.read  # what came with the headers: no wait
        body = read(MAX_ERROR_BYTES) if e.fp is not None else b""
        err = json.loads(body.decode("utf-8", "replace")).get("error") if body else None
        msg = err.get("message") if isinstance(err, dict) else err
        if isinstance(msg, str) and msg.strip():
            text += f": {_shown(msg.strip(), 200)}"
    except Exception:  # noqa: BLE001  (the status is the diagnostic; its body is a bonus)
        pass
    finally:
        e.close()
    retry_after = None
    try:
        retry_after = min(max(float(e.headers.get("Retry-After", "")), 0.0), MAX_RETRY_AFTER)
    except (AttributeError, TypeError, ValueError):
        pass
    return ReplyError(text, transient=code in (408, 429) or 500 <= code < 600,
                      retry_after=retry_after)


def classify(e: BaseException, timeout: float | None = None) -> ReplyError:
    """The diagnostic of any exception of one try, and whether to try again."""
    try:
        return _classify(e, timeout)
    except Exception:  # noqa: BLE001  (an exception without the usual attributes)
        return ReplyError(f"unexpected {type(e).__name__}")


def _classify(e: BaseException, timeout: float | None) -> ReplyError:
    if isinstance(e, ReplyError):
        return e
    if isinstance(e, urllib.error.HTTPError):
        return _http_error(e)
    if isinstance(e, urllib.error.URLError):
        if isinstance(e.reason, BaseException):
            return _classify(e.reason, timeout)
        return ReplyError(f"cannot send the request ({e.reason})")
    name = type(e).__name__
    if isinstance(e, TimeoutError):  # socket.timeout included
        after = f" after {timeout:g}s" if timeout is not None else ""
        return ReplyError(f"timed out{after} ({name})", transient=True)
    if isinstance(e, http.client.IncompleteRead):
        more = f", {e.expected} more expected" if e.expected is not None else ""
        return ReplyError(f"reply truncated (IncompleteRead: {len(e.partial)} bytes read{more})",
                          transient=True)
    if isinstance(e, http.client.RemoteDisconnected):
        return ReplyError("server closed the connection without a reply (RemoteDisconnected)",
                          transient=True)
    if isinstance(e, http.client.LineTooLong):
        return ReplyError(f"reply has an over-long line (LineTooLong: {e})")
    if isinstance(e, http.client.BadStatusLine):
        return ReplyError(f"bad status line (BadStatusLine: {_shown(e.line)})")
    if isinstance(e, http.client.HTTPException):
        return ReplyError(f"broken HTTP reply ({name}: {_shown(e, 200)})")
    if isinstance(e, ssl.SSLCertVerificationError):
        why = getattr(e, "verify_message", None) or e.strerror or e
        return ReplyError(f"TLS certificate not accepted ({why})")
    if isinstance(e, ssl.SSLError):
        return ReplyError(f"TLS error ({name}: {getattr(e, 'reason', None) or e.strerror or e})",
                          transient=isinstance(e, ssl.SSLEOFError | ssl.SSLZeroReturnError))
    if isinstance(e, ConnectionRefusedError):
        return ReplyError("connection refused (no server at the URL?)", transient=True)
    if isinstance(e, ConnectionError):
        return ReplyError(f"connection lost ({name}: {e.strerror or e})", transient=True)
    if isinstance(e, socket.gaierror):
        return ReplyError(f"cannot resolve the host ({e.strerror or e})",
                          transient=e.errno == socket.EAI_AGAIN)
    if isinstance(e, OSError):
        return ReplyError(f"network error ({name}: {e.strerror or e})", transient=True)
    if isinstance(e, RecursionError):
        return ReplyError("reply nested too deeply (RecursionError)")
    if isinstance(e, UnicodeError):
        return ReplyError(f"reply is not valid text ({name}: {e})")
    if isinstance(e, ValueError):  # a URL without a scheme, a header value with a newline
        return ReplyError(f"cannot send the request ({name}: {_shown(e, 200)})")
    return ReplyError(f"unexpected {name}: {_shown(e, 200)}")


class OpenAIBackend(Backend):
    """An OpenAI-compatible chat endpoint.

    Args:
      timeout: seconds, for each connect and each read, and for the body once headers came.
      retries: tries after the first, for transient failures only.
      backoff: seconds before the first retry, doubled for each next one (or the server's
        ``Retry-After``, up to ``MAX_RETRY_AFTER``, when longer).
      max_reply_bytes: the longest reply body read.
      sleep: how to wait between tries (``time.sleep``; tests pass a recorder).
    """

    name = "openai"

    def __init__(self, base_url: str | None = None, model: str | None = None,
                 api_key: str | None = None, timeout: float = 30.0, retries: int = 2,
                 backoff: float = 1.0, max_reply_bytes: int = MAX_REPLY_BYTES,
                 sleep: Callable[[float], Any] | None = None):
        if not (isinstance(timeout, int | float) and timeout > 0):
            raise ValueError(f"timeout = {timeout!r}: must be a positive number of seconds")
        if not (isinstance(retries, int) and retries >= 0):
            raise ValueError(f"retries = {retries!r}: must be an integer >= 0")
        self.base_url = (base_url or os.environ.get("PREDILECT_LLM_BASE_URL")
                         or "https://api.openai.com/v1").rstrip("/")
        self.model = model or os.environ.get("PREDILECT_LLM_MODEL") or "gpt-4o"
        self.api_key = api_key if api_key is not None else os.environ.get("OPENAI_API_KEY", "")
        self.timeout, self.retries, self.backoff = timeout, retries, backoff
        self.max_reply_bytes = max_reply_bytes
        self.sleep = time.sleep if sleep is None else sleep
        self._opener = urllib.request.build_opener(_NoRedirect)

    def settings(self):
        # not the URL: the same model answers the same wherever it is served, so a cache
        # made against a hosted endpoint replays offline or against a local copy
        return {"backend": self.name, "model": self.model, "temperature": 0}

    def send(self, body: bytes) -> bytes:
        """One POST of ``body`` to ``/chat/completions``: the reply body (bounded, timed)."""
        headers = {"Content-Type": "application/json"}
        if self.api_key:
            headers["Authorization"] = f"Bearer {self.api_key}"
        req = urllib.request.Request(f"{self.base_url}/chat/completions", data=body,
                                     headers=headers, method="POST")
        with self._opener.open(req, timeout=self.timeout) as r:
            return read_bounded(r, self.max_reply_bytes, self.timeout)

    def delay(self, attempt: int, failure: ReplyError) -> float:
        """Seconds to wait after failed try ``attempt`` (1-based)."""
        wait = self.backoff * 2 ** (attempt - 1)
        return max(wait, failure.retry_after or 0.0)

    def complete(self, prompt: str) -> tuple[str | None, dict[str, Any]]:
        """The model's reply text, or None and why (``error``, ``attempts``, ``failures``)."""
        body = json.dumps({"model": self.model, "temperature": 0,
                           "messages": [{"role": "user", "content": prompt}]}).encode()
        failures: list[str] = []
        for attempt in range(1, self.retries + 2):
            try:
                return reply_content(self.send(body)), {"attempts": attempt}
            except Exception as e:  # noqa: BLE001  (every failure is a diagnostic)
                failure = classify(e, self.timeout)
            failures.append(failure.message)
            if not failure.transient or attempt > self.retries:
                break
            self.sleep(self.delay(attempt, failure))
        n = len(failures)
        error = failures[-1] if n == 1 else f"{failures[-1]} after {n} tries"
        return None, {"error": error, "attempts": n, "failures": failures}

    def explain(self, text, task):
        diag: dict[str, Any] = {"backend": self.name, "model": self.model}
        try:
            return self._explain(text, task, diag)
        except Exception as e:  # noqa: BLE001  (an explanation never crashes a run)
            return [], {**diag, "error": f"internal error ({type(e).__name__}: {_shown(e, 200)})"}

    def _explain(self, text, task, diag):
        if not isinstance(text, str) or not text.strip():
            return [], {**diag, "note": "empty text"}
        if too_long(text):  # never sent: the reply would be cut or the request refused
            return [], {**diag, "error": too_long(text)}
        reply, info = self.complete(build_prompt(text, task))
        diag.update(info)
        if reply is None:
            return [], diag
        result = parse(reply, task)
        diag.update(raw=reply, rejected=result.rejected)
        if not result.triples:
            diag["note"] = result.reason
        return result.triples, diag


def make_backend(name: str, cache_dir: str | os.PathLike | None = None, **kwargs) -> Backend:
    if name not in BACKENDS:
        raise ValueError(f"unknown backend {name!r}; allowed: {', '.join(BACKENDS)}")
    b = OfflineBackend() if name == "offline" else OpenAIBackend(**kwargs)
    if not cache_dir:
        return b
    return CachedBackend(b, cache_dir)
