"""Statements and the reading of a feature's own name in a clause (step 3 of
``language.offline``): the negators that bear on a cue, a feature named with a magnitude or
evaluation word next to it ("higher velocity", "speed was good"), and a text that is a bare
name ("speed mostly").
"""

from __future__ import annotations

import dataclasses
import re

from predilect_jax.language import cues


@dataclasses.dataclass
class Statement:
    feature: str
    value: str  # "high" | "low"
    about_other: bool
    explicit: int  # +1 / -1 explicit evaluation in the clause, 0 none
    clause: int
    position: int
    length: int = 0  # characters of the cue phrase: within a clause, the most specific wins
    group: str | None = None  # the label group ("a" / "b", ``referents``) of its clause


def _negations(words: list[str], rest: list[str] = ()) -> int:
    """How many negators in ``words`` (the words before a cue and the cue's first word) bear on
    the cue: none before a word that opens another clause ("did not like how jerky it was"),
    and "barely" / "hardly" before "managed" or "made it" ("barely made it halfway") says the
    thing happened, only just: no negation ("barely made progress" is one); "rather than"
    negates like "instead of". ``rest``: the cue's words after its first."""
    words = list(words) + list(rest)
    n = 0
    for i, w in enumerate(words[:len(words) - len(rest) - 1]):
        if w in _SCOPE_END:
            n = 0  # "did not like how jerky it was": the negation is the liking's
        elif w in cues.NEGATORS and not (w in ("barely", "hardly") and (
                words[i + 1] == "managed" or words[i + 1: i + 3] == ["made", "it"])):
            n += 1
        elif w == "than" and i and words[i - 1] == "rather":
            n += 1  # "a calm hand rather than a flailing one"
    return n


# words that end the scope of a negator before them
_SCOPE_END = {"how", "when", "which", "because", "while", "if", "whether", "what"}


def _name_mentions(clause, task, found, taken, about, explicit, ci) -> list[Statement]:
    """A feature named with a magnitude or evaluation next to it: "higher velocity", "speed
    was good". For an evaluation the value is the good extreme (the high one for features
    without a direction)."""
    out = []
    good = {"good", "great", "nice", "better", "excellent", "decent", "impressive"}
    bad = {"bad", "poor", "worse", "terrible", "lacking"}
    for f in task.features:
        if f.name in found:
            continue
        for alias in sorted({_spelt(a) for a in (f.name, *f.synonyms)}, key=len, reverse=True):
            m = re.search(r"\b" + re.escape(alias) + r"s?\b", clause)
            if not m or any(m.start() < b and a < m.end() for a, b in taken):
                continue
            # qualifiers within 25 characters; the nearest one decides ("a lot of energy for
            # very little forward motion": a lot of energy, little motion), a tie says nothing
            lo_at, hi_at = max(0, m.start() - 25), m.end() + 25
            hits = []  # (distance, is a higher word, word)
            for group, higher in ((cues.HIGHER, True), (cues.LOWER, False)):
                for w in group:
                    for q in re.finditer(r"\b" + re.escape(w) + r"\b", clause):
                        if q.end() <= m.start() and q.start() >= lo_at:
                            hits.append((m.start() - q.end(), higher, w))
                        elif q.start() >= m.end() and q.end() <= hi_at:
                            hits.append((q.start() - m.end(), higher, w))
            if not hits:
                break
            hits.sort()
            if len(hits) > 1 and hits[1][0] == hits[0][0] and hits[1][1] != hits[0][1]:
                break
            word = hits[0][2]
            hit_hi = hits[0][1]
            if word in good or word in bad:
                ok = word in good
                value = ("high" if f.direction >= 0 else "low") if ok else (
                    "low" if f.direction >= 0 else "high")
                expl = 1 if ok else -1
            else:
                value, expl = ("high" if hit_hi else "low"), explicit
            before = clause[: m.start()].split()[-6:]
            if _negations(before + [alias.split()[0]]) % 2:
                value = "low" if value == "high" else "high"
            out.append(Statement(f.name, value, about, expl, ci, m.start(), len(alias)))
            taken.append((m.start(), m.end()))
            break
    return out


def _spelt(name: str) -> str:
    """A feature name as it reads in normalised text ("X-velocity" -> "x velocity")."""
    return re.sub(r"(?<=[a-z])[-_](?=[a-z])", " ", name.lower())


# words around a bare name that leave it bare ("speed mostly", "just the posture")
_BARE = {"mostly", "mainly", "just", "the", "its", "overall", "better", "only", "all", "about",
         "it", "was", "honestly", "basically", "simply", "really", "probably", "i", "guess",
         "think", "for", "me", "my", "reason", "main", "because", "of", "a", "in", "general"}


def bare_name(clauses: list[tuple[str, str]], task) -> list[Statement]:
    """A text that only names a feature with a preferred direction ("speed mostly", "the
    posture, I guess"): the reason for the choice is that feature, at its good extreme."""
    words = [w for _, c in clauses for w in c.split() if w not in _BARE]
    if not words or len(words) > 4:
        return []
    text = " ".join(words)
    for f in task.features:
        if f.direction and any(text == _spelt(a) or text == _spelt(a) + "s"
                               for a in (f.name, *f.synonyms)):
            return [Statement(f.name, "high" if f.direction > 0 else "low", False, 1, 0, 0,
                              len(text))]
    return []
