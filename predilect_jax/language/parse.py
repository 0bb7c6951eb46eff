"""A strict, tolerant parser of ``[feature: X, sentiment: positive|negative, value: high|low]``.

Tolerant of layout: case, spacing, quotes, markdown, missing or other brackets, JSON-like keys,
``=`` or ``-`` for ``:``, ``magnitude`` for ``value``, plurals and the registry's synonyms of
feature names. Strict on content: an item whose feature is not one of the task's, or whose
sentiment / value is not one of the allowed words, is rejected with a reason, never guessed.
A reply that yields no triple says why (``ParseResult.reason``). ``parse`` never raises.
"""

from __future__ import annotations

import dataclasses
import re

from predilect_jax.language.registry import TaskLanguage

SENTIMENTS = ("positive", "negative")
VALUES = ("high", "low")


@dataclasses.dataclass(frozen=True)
class Triple:
    feature: str
    sentiment: str  # "positive" | "negative"
    value: str  # "high" | "low"

    def as_dict(self) -> dict[str, str]:
        return dataclasses.asdict(self)


@dataclasses.dataclass
class ParseResult:
    """triples: the accepted items; rejected: ``{"item": text, "reason": why}`` per refused item;
    reason: why there is no triple at all ("" when there are triples)."""

    triples: list[Triple]
    rejected: list[dict[str, str]]
    reason: str = ""


_KEY = re.compile(r"\bfeatures?\b\s*[:=\-]", re.I)
_FIELD = {
    "feature": re.compile(r"\bfeatures?\b\s*[:=\-]\s*(.*?)(?=[,;\]\)\}\n|]|\bsentiment\b|\bvalue\b|"
                          r"\bmagnitude\b|$)", re.I | re.S),
    "sentiment": re.compile(r"\bsentiments?\b\s*[:=\-]\s*(.*?)(?=[,;\]\)\}\n|]|\bvalue\b|"
                            r"\bmagnitude\b|\bfeatures?\b|$)", re.I | re.S),
    "value": re.compile(r"\b(?:value|magnitude)s?\b\s*[:=\-]\s*(.*?)(?=[,;\]\)\}\n|]|"
                        r"\bsentiment\b|\bfeatures?\b|$)", re.I | re.S),
}
_JUNK = re.compile(r"[\"'`*_#\[\]{}()<>|]+")


def _clean(s: str) -> str:
    s = _JUNK.sub(" ", s)
    return re.sub(r"\s+", " ", s).strip().strip(".:,;-").strip().lower()


def _singular(word: str) -> str:
    if len(word) > 3 and word.endswith("ies"):
        return word[:-3] + "y"
    if len(word) > 3 and word.endswith("es") and word[-3] in "sxz":
        return word[:-2]
    if len(word) > 3 and word.endswith("s") and not word.endswith("ss"):
        return word[:-1]
    return word


def normalize_name(s: str) -> str:
    return " ".join(_singular(w) for w in re.split(r"[\s\-_./]+", _clean(s)) if w)


def feature_index(task: TaskLanguage) -> dict[str, str]:
    """Normalised name or synonym -> the feature's registry name."""
    out = {}
    for f in task.features:
        for alias in (f.name, *f.synonyms):
            out.setdefault(normalize_name(alias), f.name)
    return out


def parse(output, task: TaskLanguage) -> ParseResult:
    """Triples in ``output`` (any object; non-strings give no triples) for ``task``."""
    try:
        result = _parse(output if isinstance(output, str) else "", task,
                        None if isinstance(output, str) else type(output).__name__)
        if not result.triples:
            result.reason = no_triple_reason(output, result.rejected, task)
        return result
    except Exception as e:  # noqa: BLE001  (the contract is: never raise)
        why = f"parser error {type(e).__name__}: {e}"
        return ParseResult([], [{"item": "", "reason": why}], why)


_FORMAT = "[feature: ..., sentiment: ..., value: ...]"


def no_triple_reason(output, rejected: list[dict[str, str]], task: TaskLanguage) -> str:
    """Why ``output`` gave no triple: its rejections, else what the reply lacks."""
    if rejected:
        first = rejected[0]["reason"]
        n = len(rejected)
        return first if n == 1 else f"all {n} items rejected; first: {first}"
    if not isinstance(output, str):
        return f"model output is a {type(output).__name__}, not text"
    if not output.strip():
        return "empty reply"
    named = mentioned_features(output, task)
    if named:
        return (f"no 'feature:' key in the reply (it names {', '.join(map(repr, named))}, but "
                f"not as {_FORMAT})")
    return f"no 'feature:' key in the reply (expected {_FORMAT})"


def mentioned_features(text: str, task: TaskLanguage) -> list[str]:
    """Registry names of the features whose name or synonym occurs in ``text`` as words."""
    words = f" {_words(text)} "
    found = []
    for f in task.features:
        if any(f" {_words(a)} " in words for a in (f.name, *f.synonyms) if _words(a)):
            found.append(f.name)
    return found


def _words(s: str) -> str:
    return " ".join(_singular(w) for w in re.findall(r"[a-z0-9]+", s.lower()))


def _parse(text: str, task: TaskLanguage, bad_type: str | None) -> ParseResult:
    if bad_type is not None:
        return ParseResult([], [{"item": "", "reason": f"model output is a {bad_type}, not text"}])
    names = feature_index(task)
    text = re.sub(r"[*`\"'\u2018\u2019\u201c\u201d]+", "", text).replace("_", " ")
    starts = [m.start() for m in _KEY.finditer(text)]
    triples, rejected, seen = [], [], set()
    for i, start in enumerate(starts):
        item = text[start: starts[i + 1] if i + 1 < len(starts) else len(text)]
        shown = item.strip()[:200]
        fields = {}
        for key, rx in _FIELD.items():
            m = rx.search(item)
            fields[key] = _clean(m.group(1)) if m else None
        feat, sent, val = fields["feature"], fields["sentiment"], fields["value"]
        if not feat:
            rejected.append({"item": shown, "reason": "no feature name"})
            continue
        name = names.get(normalize_name(feat))
        if name is None:
            rejected.append({"item": shown, "reason": f"unknown feature {feat!r}; allowed: "
                             f"{', '.join(task.names)}"})
            continue
        checked = {}
        for key, word, allowed in (("sentiment", sent, SENTIMENTS), ("value", val, VALUES)):
            if word is None:
                checked[key] = f"no {key} for {name!r}"
                break
            word = word.split(" ")[0]
            if word not in allowed:
                checked[key] = f"{key} {word!r} for {name!r}: allowed: {', '.join(allowed)}"
                break
            checked[key] = word
        else:
            sent, val = checked["sentiment"], checked["value"]
            checked = None
        if checked is not None:
            rejected.append({"item": shown, "reason": list(checked.values())[-1]})
            continue
        if name in seen:
            rejected.append({"item": shown, "reason": f"feature {name!r} given twice; the first "
                             "is kept"})
            continue
        seen.add(name)
        triples.append(Triple(name, sent, val))
    return ParseResult(triples, rejected)


def format_triples(triples: list[Triple]) -> str:
    """Triples in the prompt's output format, one per line."""
    return "\n".join(f"[feature: {t.feature}, sentiment: {t.sentiment}, value: {t.value}]"
                     for t in triples)
