"""``CachedBackend``: answers of any backend stored on disk, one JSON file per key.

The key is a SHA-256 of the prompt and the backend's settings (model, temperature, rules
version), so a run with LLM feedback replays exactly without the LLM. Each entry holds its text,
task and a SHA-256 of its content; an entry that cannot be read, holds another text or fails its
digest (a truncated write, a flipped byte, an edit) is never used: it is moved to
``DIR/set_aside/``, named in the text's diagnostics (``cache_set_aside``) and in
``set_aside``, and the backend is asked again. Failed answers are not stored: a later run may
reach the server. Writes are atomic (a reader never sees half a file).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import time
from pathlib import Path
from typing import Any

from predilect_jax.language.backend import Backend
from predilect_jax.language.parse import Triple
from predilect_jax.language.prompt import build_prompt
from predilect_jax.language.registry import TaskLanguage


def _content_digest(entry: dict[str, Any]) -> str:
    body = {k: v for k, v in entry.items() if k != "sha256"}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


class CacheEntryError(ValueError):
    pass


class CachedBackend(Backend):
    """Answers of ``inner`` stored as JSON files under ``directory``, one per key."""

    def __init__(self, inner: Backend, directory: str | os.PathLike):
        self.inner = inner
        self.name = inner.name
        self.dir = Path(directory)
        self.hits = self.misses = 0
        self.set_aside: list[str] = []  # one line per unusable entry moved away

    def settings(self):
        return self.inner.settings()

    def key(self, text: str, task: TaskLanguage) -> str:
        entry = {"prompt": build_prompt(text, task), "settings": self.settings()}
        if self.settings().get("backend") == "offline":  # the rules read every cue word
            entry["vocabulary"] = dataclasses.asdict(task)
        blob = json.dumps(entry, sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()

    def _read(self, path: Path, text: str, task: TaskLanguage):
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, ValueError, RecursionError) as e:
            raise CacheEntryError(f"not JSON ({type(e).__name__})") from None
        if not isinstance(data, dict):
            raise CacheEntryError("not a JSON object")
        if data.get("text") != text or data.get("task") != task.task:
            raise CacheEntryError("holds another text or task than its key's")
        if "sha256" in data and data["sha256"] != _content_digest(data):
            raise CacheEntryError("its content differs from its digest")
        try:
            return ([Triple(**t) for t in data["triples"]],
                    {**data["diagnostics"], "cache": "hit"})
        except (KeyError, TypeError, ValueError) as e:
            raise CacheEntryError(f"not an answer ({type(e).__name__}: {e})") from None

    def _set_aside(self, path: Path, why: str) -> str:
        aside = self.dir / "set_aside"
        try:
            aside.mkdir(parents=True, exist_ok=True)
            dst = aside / f"{path.stem}.{time.strftime('%Y%m%d-%H%M%S')}.json"
            os.replace(path, dst)
            line = f"{path}: {why}; moved to {dst} and asked again"
        except OSError as e:
            line = f"{path}: {why}; not used, and could not be moved ({e.strerror or e})"
        self.set_aside.append(line)
        return line

    def explain(self, text, task):
        path = self.dir / f"{self.key(text, task)}.json"
        aside = None
        if path.is_file():
            try:
                found = self._read(path, text, task)
                self.hits += 1
                return found
            except OSError as e:
                aside = f"{path}: unreadable ({e.strerror or e}); asked again"
            except CacheEntryError as e:
                aside = self._set_aside(path, str(e))
        self.misses += 1
        triples, diag = self.inner.explain(text, task)
        diag = {**diag, "cache": "miss"}
        if aside:
            diag["cache_set_aside"] = aside
        if "error" not in diag:  # failures are not cached: a later run may reach the server
            entry = {"triples": [t.as_dict() for t in triples],
                     "diagnostics": {k: v for k, v in diag.items()
                                     if k not in ("cache", "cache_set_aside")},
                     "text": text, "task": task.task}
            try:
                self.store(path, {**entry, "sha256": _content_digest(entry)})
            except (OSError, TypeError, ValueError) as e:  # the answer stands, uncached
                diag["cache_error"] = f"{type(e).__name__}: {e}"
        return triples, diag

    def store(self, path: Path, entry: dict[str, Any]) -> None:
        """Writes ``entry`` to ``path`` atomically (a reader never sees half a file)."""
        self.dir.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(entry))
        os.replace(tmp, path)
