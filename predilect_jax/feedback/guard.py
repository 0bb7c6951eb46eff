"""What every request of the labelling app passes first (``Guard``, an ASGI middleware): a
``Host`` that is not one of the allowed hosts gets 421 (DNS rebinding), a POST from another
origin (``Origin``, else ``Referer``) 403, a body over ``MAX_BODY`` bytes 413, counted as it
arrives so chunked and multipart bodies are held to it too; every reply carries no-store
caching, a same-origin referrer policy and a frame-forbidding CSP. ``form_body`` and
``json_body`` read a request's body strictly (4xx for anything malformed).
"""

from __future__ import annotations

import asyncio
import ipaddress
import json
import re
from urllib.parse import parse_qsl, urlsplit

from starlette.datastructures import Headers
from starlette.requests import Request
from starlette.responses import JSONResponse

from predilect_jax.config import ConfigError
from predilect_jax.feedback.pages import esc, page
from predilect_jax.feedback.store import AnswerError


MAX_BODY = 64 * 1024  # bytes of a request body
BODY_TIMEOUT = 10.0  # seconds from a request's headers to the end of its body (else 408)
HEADER_TIMEOUT = 10.0  # seconds from a connection's start to its first request's headers
MAX_FIELDS = 16  # fields of a form
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")
_WILDCARD = ("", "0.0.0.0", "::")
_HOST_NAME = re.compile(r"[a-z0-9]([a-z0-9.-]{0,251}[a-z0-9])?|[0-9a-f:.]{2,45}")
_NETLOC = re.compile(r"[A-Za-z0-9.:\[\]-]{1,260}")
_DEFAULT_PORT = {"http": 80, "https": 443}
_HEADERS = [  # on every reply
    (b"x-content-type-options", b"nosniff"),
    (b"referrer-policy", b"same-origin"),  # the key in a page's URL never leaves the site
    (b"x-frame-options", b"DENY"),
    (b"content-security-policy", b"default-src 'self'; style-src 'unsafe-inline'; "
                                 b"frame-ancestors 'none'; form-action 'self'; base-uri 'none'"),
]


def check_host_name(name: str) -> str:
    """``name`` (an ``--allow-host`` value) lowercased, or ValueError: a host name or an IP
    address, without scheme, port or path."""
    n = name.strip().lower()
    if n.startswith("[") and n.endswith("]"):
        n = n[1:-1]
    if not _HOST_NAME.fullmatch(n):
        raise ConfigError(f"--allow-host {name!r}: give a host name or an IP address (no "
                          "scheme, port or path)")
    return n


def _is_loopback(name: str) -> bool:
    if name == "localhost":
        return True
    try:
        return ipaddress.ip_address(name).is_loopback
    except ValueError:
        return False


def allowed_hosts(host: str, extra=()) -> tuple[frozenset[str], frozenset[str]]:
    """(every host name a request may name in ``Host``, the ``extra`` ones).

    The bound address, plus ``localhost`` / ``127.0.0.1`` / ``::1`` when it is a loopback or
    wildcard address, plus ``extra`` (``--allow-host``: a public name behind a reverse proxy).
    """
    bound = host.strip().strip("[]").lower()
    names = set()
    if bound not in _WILDCARD:
        names.add(bound)
    if bound in _WILDCARD or _is_loopback(bound):
        names.update(LOOPBACK_NAMES)
    trusted = frozenset(check_host_name(x) for x in extra)
    return frozenset(names | trusted), trusted


def _hostport(netloc: str, default_port: int | None = None) -> tuple[str, int | None] | None:
    """(host name, port) of a ``Host`` header or a URL's authority; None if malformed."""
    if not _NETLOC.fullmatch(netloc):
        return None
    try:
        u = urlsplit("//" + netloc)
        port = u.port
    except ValueError:
        return None
    if not u.hostname:
        return None
    return u.hostname, port if port is not None else default_port


def _origin(value: str) -> tuple[str, str, int | None] | None:
    """(scheme, host name, port) of an ``Origin`` or ``Referer`` value; None if not http(s)."""
    try:
        u = urlsplit(value)
    except ValueError:
        return None
    if u.scheme not in _DEFAULT_PORT:
        return None
    hp = _hostport(u.netloc, _DEFAULT_PORT[u.scheme])
    return None if hp is None else (u.scheme, *hp)


# --- the guard in front of every route --------------------------------------------------------

class _TooLarge(Exception):
    pass


async def _read_body(receive, limit: int, headers: Headers,
                     timeout: float = BODY_TIMEOUT) -> bytes | None:
    """The whole request body, counted as it arrives; ``_TooLarge`` past ``limit`` bytes,
    ``TimeoutError`` if it is not whole ``timeout`` seconds after the headers, None if the
    client went away."""
    declared = headers.get("content-length")
    if declared is not None and declared.isdigit() and int(declared) > limit:
        raise _TooLarge
    chunks, size = [], 0
    deadline = asyncio.get_running_loop().time() + timeout
    while True:
        left = deadline - asyncio.get_running_loop().time()
        message = await asyncio.wait_for(receive(), max(left, 0.0))
        if message["type"] == "http.disconnect":
            return None
        chunk = message.get("body", b"")
        size += len(chunk)
        if size > limit:
            raise _TooLarge
        chunks.append(chunk)
        if not message.get("more_body", False):
            return b"".join(chunks)


def _replay(body: bytes, receive):
    """A ``receive`` that gives ``body`` once, then the client's further messages."""
    given = False

    async def replay():
        nonlocal given
        if not given:
            given = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()
    return replay


def _secured(send, no_store: bool):
    async def secured(message):
        if message["type"] == "http.response.start":
            extra = _HEADERS + ([(b"cache-control", b"no-store")] if no_store else [])
            message = {**message, "headers": list(message.get("headers", [])) + extra}
        await send(message)
    return secured


class Guard:
    """ASGI middleware before every route: the Host check, the Origin check of every request
    that is not GET or HEAD, the body limit, and security headers on every reply."""

    def __init__(self, app, hosts: frozenset[str], trusted: frozenset[str] = frozenset(),
                 limit: int = MAX_BODY, body_timeout: float = BODY_TIMEOUT):
        self.app, self.hosts, self.trusted, self.limit = app, hosts, trusted, limit
        self.body_timeout = body_timeout

    def refusal(self, scope, headers: Headers) -> tuple[int, str] | None:
        """(status, message) of a request refused before its body is read, or None."""
        host = headers.get("host")
        if host is None:
            return 400, "no Host header"
        hp = _hostport(host)
        if hp is None or hp[0] not in self.hosts:
            return 421, (f"Host {host!r} is not served here (a server meant to answer to "
                         "that name is started with --allow-host NAME)")
        if scope["method"] in ("GET", "HEAD"):
            return None
        source, value = "Origin", headers.get("origin")
        if value is None:
            source, value = "Referer", headers.get("referer")
        if value is None:  # not a browser (browsers send Origin on every cross-site POST)
            return None
        origin = _origin(value)
        if origin is None:
            return 403, f"{source} {value!r}: a request from another site is refused"
        scheme, name, port = origin
        same = (name, port) == (hp[0], hp[1] if hp[1] is not None else _DEFAULT_PORT[scheme])
        if not (same or name in self.trusted):
            return 403, f"{source} {value!r}: a request from another site is refused"
        return None

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        send = _secured(send, no_store=not scope["path"].startswith("/media/"))
        headers = Headers(scope=scope)
        refused = self.refusal(scope, headers)
        if refused is None:
            try:
                body = await _read_body(receive, self.limit, headers, self.body_timeout)
            except _TooLarge:
                refused = 413, f"request body over {self.limit} bytes; nothing stored"
            except TimeoutError:
                refused = 408, (f"request body not complete {self.body_timeout:g} s after its "
                                "headers; nothing stored")
            else:
                if body is None:
                    return
                await self.app(scope, _replay(body, receive), send)
                return
        status, message = refused
        if scope["path"].startswith("/api/"):
            response = JSONResponse({"error": message}, status_code=status)
        else:
            response = page("Error", f"<p class=error>{esc(message)}</p>", status)
        response.headers["connection"] = "close"  # the body may be unread: drop the connection
        await response(scope, receive, send)


# --- request bodies ---------------------------------------------------------------------------

def _content_type(request: Request) -> tuple[str, str | None]:
    """(media type, charset or None) of a request."""
    value = request.headers.get("content-type", "")
    kind, _, params = value.partition(";")
    charset = None
    for p in params.split(";"):
        k, _, v = p.strip().partition("=")
        if k.lower() == "charset":
            charset = v.strip().strip('"').lower()
    return kind.strip().lower(), charset


def _utf8(body: bytes, what: str) -> str:
    try:
        return body.decode("utf-8")
    except UnicodeDecodeError:
        raise AnswerError(f"{what}: not valid UTF-8") from None


async def form_body(request: Request, fields: set[str]) -> dict[str, str]:
    """A url-encoded form with fields among ``fields`` (each at most once), strictly decoded."""
    kind, charset = _content_type(request)
    if kind != "application/x-www-form-urlencoded" or charset not in (None, "utf-8"):
        raise AnswerError(f"content type {kind or 'none'!r}: the forms send "
                          "application/x-www-form-urlencoded (UTF-8)", status=415)
    text = _utf8(await request.body(), "form")
    try:
        pairs = parse_qsl(text, keep_blank_values=True, encoding="utf-8", errors="strict",
                          max_num_fields=MAX_FIELDS)
    except UnicodeDecodeError:
        raise AnswerError("form: a field is not valid UTF-8") from None
    except ValueError:
        raise AnswerError(f"form: more than {MAX_FIELDS} fields") from None
    out: dict[str, str] = {}
    for k, v in pairs:
        if k not in fields:
            raise AnswerError(f"form: unknown field {k!r}; allowed: {', '.join(sorted(fields))}")
        if k in out:
            raise AnswerError(f"form: field {k!r} given twice")
        out[k] = v
    return out


async def json_body(request: Request) -> dict:
    """A JSON object (UTF-8; no content type, or application/json)."""
    kind, charset = _content_type(request)
    if kind not in ("", "application/json") or charset not in (None, "utf-8"):
        raise AnswerError(f"content type {kind!r}: send application/json (UTF-8)", status=415)
    text = _utf8(await request.body(), "body")
    try:
        body = json.loads(text)
    except RecursionError:
        raise AnswerError("body: JSON nested too deeply") from None
    except ValueError:
        raise AnswerError("body: not JSON") from None
    if not isinstance(body, dict):
        raise AnswerError("body: must be a JSON object")
    return body


# --- the app ----------------------------------------------------------------------------------


def timed_h11(header_timeout: float = HEADER_TIMEOUT):
    """uvicorn's h11 protocol with a deadline on a connection's first request: a client that
    has not sent whole headers ``header_timeout`` seconds after connecting (a slow-headers
    client, or one that never sends) is disconnected. Idle keep-alive connections are closed
    by uvicorn's own ``timeout_keep_alive``."""
    from uvicorn.protocols.http.h11_impl import H11Protocol

    class TimedH11(H11Protocol):
        def connection_made(self, transport):
            super().connection_made(transport)
            self._header_timer = self.loop.call_later(header_timeout, self._too_slow)

        def _too_slow(self):
            self._header_timer = None
            if self.cycle is None and not self.transport.is_closing():
                self.transport.close()

        def handle_events(self):
            super().handle_events()
            if self.cycle is not None and self._header_timer is not None:
                self._header_timer.cancel()
                self._header_timer = None

        def connection_lost(self, exc):
            if self._header_timer is not None:
                self._header_timer.cancel()
                self._header_timer = None
            super().connection_lost(exc)
    return TimedH11
