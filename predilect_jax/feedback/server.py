"""The labelling web app (Starlette, served by uvicorn).

Pages: ``/`` (tutorial, participant id and key), ``/study?participant=P&key=K`` (the next
query: two videos side by side and A / B / none; after A or B, the text page with the chosen
video still shown), a closing page that shows the participant's answers back. Forms post to
``/choose`` and ``/explain``; scripted participants use ``POST /api/answer`` (JSON) and
``GET /api/progress?participant=P&key=K``. Every answer is committed to SQLite before the
reply; bad requests get a 4xx with a message and store nothing.

Every request passes ``Guard`` first: a ``Host`` that is not one of the allowed hosts gets 421
(DNS rebinding), a POST from another origin (``Origin``, else ``Referer``) 403, a body over
``MAX_BODY`` bytes 413 (counted as it arrives, so chunked and multipart bodies are held to it
too). Every read or write of a participant's answers needs the participant's key (403 without
it); the forms carry it in a hidden field, which is also their CSRF token.
"""

from __future__ import annotations

import html
import ipaddress
import json
import re
import zipfile
from pathlib import Path
from urllib.parse import parse_qsl, quote, urlsplit

from starlette.applications import Starlette
from starlette.datastructures import Headers
from starlette.middleware import Middleware
from starlette.requests import Request
from starlette.responses import HTMLResponse, JSONResponse, RedirectResponse, Response
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from predilect_jax.feedback import queries as queries_lib
from predilect_jax.feedback.store import (ATTENTION_ID, CHOICES, MAX_TEXT, AnswerError,
                                          AnswerStore)
from predilect_jax.config import ConfigError

MAX_BODY = 64 * 1024  # bytes of a request body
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


_STYLE = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
.pair{display:flex;gap:2em;justify-content:center;margin:1em 0}
figure{margin:0;text-align:center} figure img{border:1px solid #999;max-width:100%}
figcaption{font-weight:bold;font-size:1.3em;margin-top:.3em}
button{font-size:1.1em;padding:.5em 1.5em;margin:.3em;cursor:pointer}
textarea{width:100%;font-size:1em} .progress{color:#555} .error{color:#b00}
table{border-collapse:collapse} td,th{border:1px solid #ccc;padding:.3em .6em;text-align:left}
"""


def _page(title: str, body: str, status: int = 200) -> HTMLResponse:
    return HTMLResponse(f"<!doctype html><html lang=en><head><meta charset=utf-8><title>"
                        f"{html.escape(title)}</title><style>{_STYLE}</style></head><body>"
                        f"{body}</body></html>", status_code=status)


def _e(x) -> str:
    return html.escape("" if x is None else str(x), quote=True)


# --- hosts and origins ------------------------------------------------------------------------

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


async def _read_body(receive, limit: int, headers: Headers) -> bytes | None:
    """The whole request body, counted as it arrives; ``_TooLarge`` past ``limit`` bytes,
    None if the client went away."""
    declared = headers.get("content-length")
    if declared is not None and declared.isdigit() and int(declared) > limit:
        raise _TooLarge
    chunks, size = [], 0
    while True:
        message = await receive()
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
                 limit: int = MAX_BODY):
        self.app, self.hosts, self.trusted, self.limit = app, hosts, trusted, limit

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
                body = await _read_body(receive, self.limit, headers)
            except _TooLarge:
                refused = 413, f"request body over {self.limit} bytes; nothing stored"
            else:
                if body is None:
                    return
                await self.app(scope, _replay(body, receive), send)
                return
        status, message = refused
        if scope["path"].startswith("/api/"):
            response = JSONResponse({"error": message}, status_code=status)
        else:
            response = _page("Error", f"<p class=error>{_e(message)}</p>", status)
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

def read_meta(query_dir: Path) -> dict:
    """``queries.json`` of a query folder to serve, checked (one-line errors)."""
    if not query_dir.is_dir():
        raise ConfigError(f"--queries {str(query_dir)!r}: no such folder")
    _check_meta(query_dir / "queries.json")
    try:
        meta, _ = queries_lib.load(query_dir)
    except (OSError, zipfile.BadZipFile) as e:
        raise ConfigError(f"{query_dir}: unreadable query folder ({e})") from None
    if not (query_dir / "media").is_dir():
        raise ConfigError(f"{query_dir}: no media/ folder (the videos; `predilect feedback "
                          "queries` writes them)")
    for p in meta["pairs"]:
        for side in ("a", "b"):
            if not (query_dir / p[side]).is_file():
                raise ConfigError(f"{query_dir}: pair {p['id']!r}: video {p[side]!r} is missing")
    return meta


def _check_meta(path: Path) -> None:
    """ConfigError unless ``queries.json`` (if there) has the shape the server reads."""
    if not path.exists():
        return  # queries.load names what is missing
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (ValueError, OSError) as e:
        raise ConfigError(f"{path}: unreadable ({e})") from None
    pairs = meta.get("pairs") if isinstance(meta, dict) else None
    if not isinstance(pairs, list) or not pairs:
        raise ConfigError(f"{path}: no pairs (expected an object with a non-empty \"pairs\" "
                          "list; make one with `predilect feedback queries`)")
    ids = set()
    for i, p in enumerate(pairs):
        if not (isinstance(p, dict) and all(isinstance(p.get(k), str) and p.get(k)
                                            for k in ("id", "a", "b"))):
            raise ConfigError(f"{path}: pair {i} needs string fields id, a and b")
        if p["id"] in ids or p["id"] == ATTENTION_ID:
            raise ConfigError(f"{path}: pair id {p['id']!r} is repeated or reserved")
        ids.add(p["id"])


def link(base: str, pid: str, key: str) -> str:
    """A participant's study link."""
    return f"{base.rstrip('/')}/study?participant={quote(pid)}&key={quote(key)}"


def make_app(query_dir: str | Path, db_path: str | Path, attention_check: bool = False,
             title: str = "Which robot did better?", host: str = "127.0.0.1",
             allow_hosts=(), exclusive: bool = False) -> Starlette:
    """The app; ``host`` (the bound address) and ``allow_hosts`` decide the allowed ``Host``
    names; ``exclusive`` takes the database's lock file (a serving process)."""
    query_dir = Path(query_dir)
    meta = read_meta(query_dir)
    hosts, trusted = allowed_hosts(host, allow_hosts)
    pairs = {p["id"]: p for p in meta["pairs"]}
    order = [p["id"] for p in meta["pairs"]]
    if attention_check:
        # both sides show the same video: the expected answer is "none"
        first = meta["pairs"][0]
        pairs[ATTENTION_ID] = {"id": ATTENTION_ID, "a": first["a"], "b": first["a"]}
        order.insert(len(order) // 2, ATTENTION_ID)
    store = AnswerStore(db_path, order, exclusive=exclusive)
    total = len(order)

    def error(e: AnswerError, api: bool, back_to: str = "/") -> Response:
        if api:
            return JSONResponse({"error": str(e)}, status_code=e.status)
        return _page("Error", f"<p class=error>{_e(e)}</p><p><a href='{_e(back_to)}'>back</a>"
                     "</p>", e.status)

    def figure(p: dict, side: str) -> str:
        return (f"<figure><img src='/{_e(p[side.lower()])}' alt='video {side}' width=400>"
                f"<figcaption>{side}</figcaption></figure>")

    async def index(request: Request) -> Response:
        check = ("<li>One query shows the same video twice: answer <b>none</b> there.</li>"
                 if attention_check else "")
        return _page(title, f"""
<h1>{_e(title)}</h1>
<p>You will see {total} pairs of short videos of a robot (orange) collecting stars (yellow) in a
corridor where people (blue) walk.</p>
<ol><li>Watch both videos, <b>A</b> and <b>B</b>.</li>
<li>Click the one where the robot behaved better, or <b>none</b> if neither was better.</li>
<li>Then, if you like, describe why you preferred it (you may leave the box blank).</li>{check}
</ol>
<p>Your answers are saved as you go; you can close the page and come back with your link.</p>
<p>Open the link you were given, or enter its participant id and key:</p>
<form method=get action='/study'><label>Participant id:
<input name=participant required pattern='[A-Za-z0-9_.\\-]{{1,64}}' maxlength=64></label>
<label>Key: <input name=key required maxlength=128 autocomplete=off></label>
<button type=submit>Start</button></form>""")

    async def study(request: Request) -> Response:
        pid = request.query_params.get("participant", "")
        key = request.query_params.get("key", "")
        try:
            store.check_key(pid, key)
            done, qid, pending = store.position(pid)
        except AnswerError as e:
            return error(e, api=False)
        head = f"<p class=progress>Participant {_e(pid)}</p>"
        if qid is None:
            rows = "".join(f"<tr><td>{_e(r['query_id'])}</td><td>{_e(r['choice'])}</td>"
                           f"<td>{_e(r['text'])}</td></tr>" for r in store.rows(pid))
            return _page("Thank you", f"{head}<h1>Thank you!</h1><p>All {total} queries are "
                         f"answered.</p><table><tr><th>query</th><th>choice</th><th>your "
                         f"explanation</th></tr>{rows}</table>")
        p = pairs[qid]
        k = done + 1
        hidden = (f"<input type=hidden name=participant value='{_e(pid)}'>"
                  f"<input type=hidden name=key value='{_e(key)}'>"
                  f"<input type=hidden name=query_id value='{_e(qid)}'>")
        if pending in ("A", "B"):
            return _page(f"Query {k} of {total}", f"""{head}
<p class=progress>Query {k} of {total}</p>
<h2>Please describe why you preferred video {pending}</h2>
<div class=pair>{figure(p, pending)}</div>
<form method=post action='/explain'>{hidden}
<input type=hidden name=choice value='{pending}'>
<textarea name=text rows=4 maxlength={MAX_TEXT} placeholder='optional'></textarea>
<button type=submit id=submit>Next</button></form>""")
        buttons = "".join(f"<button type=submit name=choice value='{c}' id='choose-{c}'>"
                          f"{'A' if c == 'A' else 'B' if c == 'B' else 'none'}</button>"
                          for c in CHOICES)
        return _page(f"Query {k} of {total}", f"""{head}
<p class=progress>Query {k} of {total}</p>
<h2>In which video did the robot behave better?</h2>
<div class=pair>{figure(p, 'A')}{figure(p, 'B')}</div>
<form method=post action='/choose'>{hidden}{buttons}</form>""")

    def study_url(pid: str, key: str) -> str:
        return f"/study?participant={quote(pid)}&key={quote(key)}"

    def form_action(record, fields: set[str]):
        """A form endpoint: the key checked, ``record(form)``, then the participant's next
        page (after an error, a link back to it)."""
        async def endpoint(request: Request) -> Response:
            back_to = "/"
            try:
                f = await form_body(request, fields)
                pid, key = f.get("participant", ""), f.get("key", "")
                store.check_key(pid, key)
                back_to = study_url(pid, key)
                record(f)
            except AnswerError as e:
                return error(e, api=False, back_to=back_to)
            return RedirectResponse(back_to, status_code=303)
        return endpoint

    choose = form_action(lambda f: store.choose(f["participant"], f.get("query_id", ""),
                                                f.get("choice", "")),
                         {"participant", "key", "query_id", "choice"})
    explain = form_action(lambda f: store.explain(f["participant"], f.get("query_id", ""),
                                                  f.get("choice", ""), f.get("text", "")),
                          {"participant", "key", "query_id", "choice", "text"})

    async def api_answer(request: Request) -> Response:
        try:
            body = await json_body(request)
            extra = set(body) - {"participant", "key", "query_id", "choice", "text"}
            if extra:
                raise AnswerError(f"unknown fields {sorted(extra)}; allowed: participant, key, "
                                  "query_id, choice, text")
            pid = body.get("participant", "")
            store.check_key(pid, body.get("key"))
            row, repeated = store.answer(pid, body.get("query_id", ""), body.get("choice", ""),
                                         body.get("text"))
            done, nxt, _ = store.position(pid)
        except AnswerError as e:
            return error(e, api=True)
        return JSONResponse({"ok": True, "done": done, "total": total, "next": nxt,
                             "answer": row, "repeated": repeated})

    async def api_progress(request: Request) -> Response:
        pid = request.query_params.get("participant", "")
        try:
            store.check_key(pid, request.query_params.get("key", ""))
            done, nxt, pending = store.position(pid)
        except AnswerError as e:
            return error(e, api=True)
        return JSONResponse({"done": done, "total": total, "next": nxt, "pending": pending,
                             "pair": pairs.get(nxt)})

    app = Starlette(routes=[
        Route("/", index), Route("/study", study),
        Route("/choose", choose, methods=["POST"]),
        Route("/explain", explain, methods=["POST"]),
        Route("/api/answer", api_answer, methods=["POST"]),
        Route("/api/progress", api_progress),
        Mount("/media", StaticFiles(directory=query_dir / "media"), name="media"),
    ], middleware=[Middleware(Guard, hosts=hosts, trusted=trusted)])
    app.state.store = store
    app.state.hosts = hosts
    return app


def _url_host(host: str) -> str:
    """The host part of a link to a server bound to ``host``."""
    h = host.strip().strip("[]")
    if h in _WILDCARD:
        return "127.0.0.1"
    return f"[{h}]" if ":" in h else h


def serve(query_dir: str | Path, db_path: str | Path, host: str = "127.0.0.1", port: int = 8000,
          attention_check: bool = False, allow_hosts=(), participants=(),
          url: str | None = None) -> None:
    """Serves until Ctrl-C; first enrolls ``participants`` and prints every enrolled
    participant's link (on ``url``, default ``http://HOST:PORT``). A second server on the
    same database is refused (AnswerError) before anything is served."""
    import uvicorn

    app = make_app(query_dir, db_path, attention_check=attention_check, host=host,
                   allow_hosts=allow_hosts, exclusive=True)
    store = app.state.store
    try:
        keys = store.enroll(list(participants)) if participants else store.keys()
        base = url or f"http://{_url_host(host)}:{port}"
        print(f"labelling server on http://{_url_host(host)}:{port}/ (answers in {db_path}); "
              f"Ctrl-C stops it", flush=True)
        print(f"allowed hosts: {', '.join(sorted(app.state.hosts))}", flush=True)
        if not keys:
            print(f"no participants enrolled yet: give --participant NAME, or run `predilect "
                  f"feedback participants --answers {db_path} --add NAME`", flush=True)
        for pid, key in keys.items():
            print(f"participant {pid}: {link(base, pid, key)}", flush=True)
        uvicorn.run(app, host=host, port=port, log_level="warning")
    finally:
        store.close()
