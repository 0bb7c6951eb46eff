"""Vocabulary files: words for a task's features, or a new task's features, without code.

A TOML (``.toml``) or JSON (``.json``) file, loaded with ``--vocab FILE`` (``explain``,
``llm-eval``, ``feedback train`` / ``report``) or ``use_vocab(load_vocab(path))``::

    # more words for a feature of a task that exists
    [halfcheetah.features."control effort"]
    synonyms = ["thrust"]              # names read in explanations
    aliases = ["action l2"]            # names a feature list may use
    high = ["hectic", "thrash*"]       # phrases: the metric was high ("*" ends a prefix)
    low = ["serene"]

    # a task of its own (no env needed to score texts with llm-eval)
    [drone]
    context = "You are a drone that must land on a pad."
    [drone.features."distance to pad"]
    feature = "pad_distance"           # the env feature column it stands for
    direction = -1                     # +1 higher is better, -1 lower, 0 neither
    high = ["missed the pad"]
    low = ["landed on the pad"]

Words are added to what the task already has (nothing is removed); a new feature of an
existing task, or a new task, needs ``feature`` and ``direction``; ``context`` replaces the
task's. Every problem is a ``VocabError`` naming the file, the place and what is allowed.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

from predilect_jax.language.registry import LanguageFeature, TaskLanguage

WORD_LISTS = ("synonyms", "aliases", "high", "low")
FEATURE_KEYS = WORD_LISTS + ("feature", "direction")
TASK_KEYS = ("context", "features")


class VocabError(ValueError):
    """A vocabulary file that cannot be used; the message names the file and the place."""


def load_vocab(path: str | Path) -> dict[str, dict[str, Any]]:
    """The checked contents of a vocabulary file: ``{task: {"context"?, "features": {name:
    {key: value}}}}``."""
    path = Path(path)
    if not path.is_file():
        raise VocabError(f"--vocab {str(path)!r}: no such file")
    text = path.read_bytes()
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(text.decode("utf-8"))
        elif path.suffix.lower() == ".toml":
            import tomllib

            data = tomllib.loads(text.decode("utf-8"))
        else:
            raise VocabError(f"{path}: a vocabulary file ends in .toml or .json")
    except (ValueError, UnicodeDecodeError, RecursionError) as e:
        if isinstance(e, VocabError):
            raise
        raise VocabError(f"{path}: unreadable ({type(e).__name__}: {str(e)[:200]})") from None
    if not isinstance(data, dict) or not data:
        raise VocabError(f"{path}: expected tables of tasks, e.g. [halfcheetah.features.speed]")
    for task, body in data.items():
        _check_task(path, task, body)
    return data


def _check_task(path: Path, task: str, body: Any) -> None:
    where = f"{path}: [{task}]"
    if not isinstance(body, dict):
        raise VocabError(f"{where}: a table with {' and/or '.join(TASK_KEYS)}, not "
                         f"{type(body).__name__}")
    bad = sorted(set(body) - set(TASK_KEYS))
    if bad:
        raise VocabError(f"{where}: unknown key {bad[0]!r}; allowed: {', '.join(TASK_KEYS)}")
    if "context" in body and not (isinstance(body["context"], str) and body["context"].strip()):
        raise VocabError(f"{where}.context: a non-empty string")
    feats = body.get("features", {})
    if not isinstance(feats, dict):
        raise VocabError(f"{where}.features: a table of features by name")
    for name, spec in feats.items():
        fwhere = f"{where}.features.{name!r}"
        if not name.strip():
            raise VocabError(f"{where}.features: a feature needs a name")
        if not isinstance(spec, dict):
            raise VocabError(f"{fwhere}: a table with {', '.join(FEATURE_KEYS)}")
        bad = sorted(set(spec) - set(FEATURE_KEYS))
        if bad:
            raise VocabError(f"{fwhere}: unknown key {bad[0]!r}; allowed: "
                             f"{', '.join(FEATURE_KEYS)}")
        for k in WORD_LISTS:
            words = spec.get(k, [])
            if not (isinstance(words, list) and all(isinstance(w, str) and w.strip()
                                                    for w in words)):
                raise VocabError(f"{fwhere}.{k}: a list of non-empty strings")
            upper = [w for w in words if w != w.lower()]
            if k in ("high", "low") and upper:
                raise VocabError(f"{fwhere}.{k}: phrases are lower case; got {upper[0]!r}")
        if "direction" in spec and spec["direction"] not in (-1, 0, 1) or isinstance(
                spec.get("direction"), bool):
            raise VocabError(f"{fwhere}.direction = {spec['direction']!r}: allowed: 1, 0, -1")
        if "feature" in spec and not (isinstance(spec["feature"], str) and spec["feature"]):
            raise VocabError(f"{fwhere}.feature: the env feature's name, a string")


def apply_vocab(base: TaskLanguage | None, task: str, body: dict[str, Any],
                source: str = "vocab") -> TaskLanguage:
    """``base`` (None: a new task) with ``body``'s words added and features declared."""
    if base is None and not body.get("context"):
        raise VocabError(f"{source}: [{task}] is a new task; it needs a context (the task "
                         "description that opens the prompt)")
    feats = list(base.features) if base is not None else []
    for name, spec in body.get("features", {}).items():
        i = next((j for j, f in enumerate(feats) if f.name == name), None)
        if i is None:
            missing = [k for k in ("feature", "direction") if k not in spec]
            if missing:
                known = ", ".join(f.name for f in feats) or "none yet"
                raise VocabError(f"{source}: [{task}.features.{name!r}] is a new feature (the "
                                 f"task has: {known}); it needs {' and '.join(missing)}")
            feats.append(LanguageFeature(
                name, spec["feature"], spec["direction"],
                **{k: tuple(dict.fromkeys(spec.get(k, ()))) for k in WORD_LISTS}))
            continue
        f = feats[i]
        changes = {k: tuple(dict.fromkeys((*getattr(f, k), *spec.get(k, ()))))
                   for k in WORD_LISTS}
        for k in ("feature", "direction"):
            if k in spec:
                changes[k] = spec[k]
        feats[i] = dataclasses.replace(f, **changes)
    if not feats:
        raise VocabError(f"{source}: [{task}] declares no features")
    context = body.get("context") or base.context
    return TaskLanguage(task=task, context=context, features=tuple(feats))


def use_vocab(vocab: dict[str, dict[str, Any]] | None, source: str = "vocab") -> None:
    """Makes ``task_language`` answer with ``vocab`` applied (None: as declared by the envs).
    Checks every task at once, so a bad file fails before any work."""
    from predilect_jax.language import tasks

    tasks.OVERRIDES.clear()
    if not vocab:
        return
    built = {}
    for task, body in vocab.items():
        try:
            base = tasks.declared_language(task)
        except KeyError:
            base = None
        built[task] = apply_vocab(base, task, body, source)
    tasks.OVERRIDES.update(built)
