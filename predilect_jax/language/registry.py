"""Language features of each task: what the model is shown, and what the offline rules read.

An env module declares ``LANGUAGE = TaskLanguage(...)``; ``task_language(name)`` finds it through
the env registry, so adding an env never touches the language code. Each ``LanguageFeature``
names the env feature (a column of the per-step feature tensor) it stands for.
"""

from __future__ import annotations

import dataclasses
import importlib


@dataclasses.dataclass(frozen=True)
class LanguageFeature:
    """One feature as language sees it.

    Attributes:
      name: as shown to the model and written in triples, e.g. "distance to human".
      feature: the env feature (``env.feature_names``) it maps to.
      direction: +1 higher is better, -1 lower is better, 0 no fixed direction.
      synonyms: other names a model or a person may use for the feature ("human distance").
      high: phrases saying the metric was high ("far from people", "fast").
      low: phrases saying it was low ("hit someone", "slow").
      (Phrases are lower case words; ``*`` ends a prefix: "collid*" matches "collided".)
    """

    name: str
    feature: str
    direction: int
    synonyms: tuple[str, ...] = ()
    high: tuple[str, ...] = ()
    low: tuple[str, ...] = ()


@dataclasses.dataclass(frozen=True)
class TaskLanguage:
    """task: env name; context: the task description that opens the prompt."""

    task: str
    context: str
    features: tuple[LanguageFeature, ...]

    @property
    def names(self) -> list[str]:
        return [f.name for f in self.features]

    def feature(self, name: str) -> LanguageFeature:
        for f in self.features:
            if f.name == name:
                return f
        raise KeyError(name)

    def with_features(self, names: list[str] | None, context: str | None) -> TaskLanguage:
        """A copy restricted to ``names`` (in that order) and/or with another context."""
        feats = self.features
        if names:
            known = {f.name: f for f in self.features}
            missing = [n for n in names if n not in known]
            if missing:
                raise KeyError(f"feature {missing[0]!r} is not one of task {self.task!r}'s "
                               f"({', '.join(known)})")
            feats = tuple(known[n] for n in names)
        return dataclasses.replace(self, features=feats, context=context or self.context)


def task_language(task: str) -> TaskLanguage:
    """The ``LANGUAGE`` declared by env ``task``'s module."""
    import envs

    if task not in envs.names():
        raise KeyError(f"unknown task {task!r}; allowed: {', '.join(envs.names())}")
    module = importlib.import_module(envs.module_name(task))
    lang = getattr(module, "LANGUAGE", None)
    if lang is None:
        raise KeyError(f"env {task!r} declares no LANGUAGE (language features)")
    return lang
