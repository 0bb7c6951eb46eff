"""Backends behind one interface: ``explain(text, task) -> (triples, diagnostics)``.

* ``OfflineBackend`` (default): the rules of ``language.offline``; no network, no downloads.
* ``OpenAIBackend``: any OpenAI-compatible chat endpoint (hosted, vLLM, Ollama's ``/v1``),
  configured by ``PREDILECT_LLM_BASE_URL``, ``PREDILECT_LLM_MODEL`` and ``OPENAI_API_KEY``;
  temperature 0, explicit timeout, bounded retries. Every failure (no server, timeout, HTTP
  error, refusal, unparseable output) becomes a diagnostic and an empty explanation.
* ``CachedBackend``: wraps any backend; answers are stored on disk under a hash of the prompt,
  model and settings, so a run with LLM feedback replays exactly without the LLM.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

from predilect_jax.language.offline import explain_offline
from predilect_jax.language.parse import Triple, parse
from predilect_jax.language.prompt import build_prompt
from predilect_jax.language.registry import TaskLanguage

BACKENDS = ("offline", "openai")


class Backend:
    name = "backend"

    def settings(self) -> dict[str, Any]:
        """What, besides the prompt, determines the answer (part of the cache key)."""
        return {"backend": self.name}

    def explain(self, text: str, task: TaskLanguage) -> tuple[list[Triple], dict[str, Any]]:
        raise NotImplementedError


class OfflineBackend(Backend):
    name = "offline"
    version = 1

    def settings(self):
        return {"backend": self.name, "version": self.version}

    def explain(self, text, task):
        try:
            return explain_offline(text, task)
        except Exception as e:  # noqa: BLE001  (an explanation never crashes a run)
            return [], {"backend": self.name, "error": f"{type(e).__name__}: {e}"}


class OpenAIBackend(Backend):
    name = "openai"

    def __init__(self, base_url: str | None = None, model: str | None = None,
                 api_key: str | None = None, timeout: float = 30.0, retries: int = 2,
                 backoff: float = 1.0):
        self.base_url = (base_url or os.environ.get("PREDILECT_LLM_BASE_URL")
                         or "https://api.openai.com/v1").rstrip("/")
        self.model = model or os.environ.get("PREDILECT_LLM_MODEL") or "gpt-4o"
        self.api_key = api_key if api_key is not None else os.environ.get("OPENAI_API_KEY", "")
        self.timeout, self.retries, self.backoff = timeout, retries, backoff

    def settings(self):
        # not the URL: the same model answers the same wherever it is served, so a cache
        # made against a hosted endpoint replays offline or against a local copy
        return {"backend": self.name, "model": self.model, "temperature": 0}

    def complete(self, prompt: str) -> tuple[str | None, dict[str, Any]]:
        """The model's reply text, or None and why."""
        body = json.dumps({"model": self.model, "temperature": 0,
                           "messages": [{"role": "user", "content": prompt}]}).encode()
        headers = {"Content-Type": "application/json"}
        if self.api_key:
            headers["Authorization"] = f"Bearer {self.api_key}"
        errors = []
        for attempt in range(self.retries + 1):
            if attempt:
                time.sleep(self.backoff * 2 ** (attempt - 1))
            req = urllib.request.Request(f"{self.base_url}/chat/completions", data=body,
                                         headers=headers, method="POST")
            try:
                with urllib.request.urlopen(req, timeout=self.timeout) as r:
                    data = json.loads(r.read().decode("utf-8", "replace"))
            except urllib.error.HTTPError as e:
                errors.append(f"HTTP {e.code} {e.reason}")
                if e.code in (400, 401, 403, 404, 422):  # retrying will not help
                    break
                continue
            except (urllib.error.URLError, TimeoutError, OSError) as e:
                errors.append(f"{type(e).__name__}: {getattr(e, 'reason', e)}")
                continue
            except ValueError as e:
                errors.append(f"reply is not JSON ({e})")
                continue
            try:
                msg = data["choices"][0]["message"]
                content = msg.get("content")
            except (KeyError, IndexError, TypeError, AttributeError):
                errors.append("reply has no choices[0].message")
                continue
            if msg.get("refusal"):
                return None, {"error": f"refused: {msg['refusal']}", "attempts": attempt + 1}
            if not isinstance(content, str):
                errors.append("reply content is not text")
                continue
            return content, {"attempts": attempt + 1}
        return None, {"error": "; ".join(errors) or "no reply", "attempts": len(errors)}

    def explain(self, text, task):
        diag: dict[str, Any] = {"backend": self.name, "model": self.model}
        if not isinstance(text, str) or not text.strip():
            return [], {**diag, "note": "empty text"}
        prompt = build_prompt(text, task)
        reply, info = self.complete(prompt)
        diag.update(info)
        if reply is None:
            return [], diag
        result = parse(reply, task)
        diag.update(raw=reply, rejected=result.rejected)
        return result.triples, diag


class CachedBackend(Backend):
    """Answers of ``inner`` stored as JSON files under ``directory``, one per key."""

    def __init__(self, inner: Backend, directory: str | os.PathLike):
        self.inner = inner
        self.name = inner.name
        self.dir = Path(directory)
        self.hits = self.misses = 0

    def settings(self):
        return self.inner.settings()

    def key(self, text: str, task: TaskLanguage) -> str:
        blob = json.dumps({"prompt": build_prompt(text, task), "settings": self.settings()},
                          sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()

    def explain(self, text, task):
        path = self.dir / f"{self.key(text, task)}.json"
        if path.is_file():
            try:
                data = json.loads(path.read_text())
                self.hits += 1
                return ([Triple(**t) for t in data["triples"]],
                        {**data["diagnostics"], "cache": "hit"})
            except (ValueError, KeyError, TypeError):
                pass  # unreadable entry: ask again and overwrite it
        self.misses += 1
        triples, diag = self.inner.explain(text, task)
        if "error" not in diag:  # failures are not cached: a later run may reach the server
            self.dir.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(".tmp")
            tmp.write_text(json.dumps({"triples": [t.as_dict() for t in triples],
                                       "diagnostics": diag, "text": text, "task": task.task}))
            os.replace(tmp, path)
        return triples, {**diag, "cache": "miss"}


def make_backend(name: str, cache_dir: str | os.PathLike | None = None, **kwargs) -> Backend:
    if name not in BACKENDS:
        raise ValueError(f"unknown backend {name!r}; allowed: {', '.join(BACKENDS)}")
    b = OfflineBackend() if name == "offline" else OpenAIBackend(**kwargs)
    return CachedBackend(b, cache_dir) if cache_dir else b
