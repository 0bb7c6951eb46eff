"""The interface every language backend has: ``explain(text, task) -> (triples, diagnostics)``
and the ``settings`` that, besides the prompt, determine its answer. The backends themselves are
in ``language.backends``; the answer cache that wraps any of them in ``language.cache``."""

from __future__ import annotations

from typing import Any

from predilect_jax.language.parse import Triple
from predilect_jax.language.registry import TaskLanguage


class Backend:
    name = "backend"

    def settings(self) -> dict[str, Any]:
        """What, besides the prompt, determines the answer (part of the cache key)."""
        return {"backend": self.name}

    def explain(self, text: str, task: TaskLanguage) -> tuple[list[Triple], dict[str, Any]]:
        raise NotImplementedError
