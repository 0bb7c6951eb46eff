"""The offline backend: rules over the registry's cue phrases. No network, no model files.

Steps, per explanation:

1. normalise (lower case, contractions expanded, misspelt words mapped to the closest word of
   the task's vocabulary), split into clauses at punctuation and connectors, remembering whether
   a clause is joined to the previous one by contrast ("but", "although", ...), by concession
   ("but still", which contrasts expectation, not judgement) or neither; "still" after a verb
   of rest ("stood still") is no connector;
2. per clause, decide whom it is about: the chosen option (default) or the other one ("the other
   one almost hit someone"); a clause without a subject inherits the previous clause's;
3. find cue phrases; a cue's value (high / low) is inverted by a negator before it in the clause
   ("did not hit", "avoided hitting"; not across "how", "when", ...: "did not like how jerky it
   was") and by a comparative inverter ("less close", "a smaller gap"); a cue right after the
   feature's name is the name's complement ("a larger distance to the target"), and the name
   with the nearest magnitude word makes the statement ("lower action magnitude");
4. sentiment: explicit evaluation in the clause ("too fast", "nicely"; a negated one counts the
   other way: "did not waste energy") wins; else the feature's preferred direction (a closer
   goal is good); for a feature without a direction, an explicit judgement of the same feature
   decides ("it rushed; I prefer robots that take their time"), else the nearest evaluated
   statement, in the same clause or in another one, inverted across each contrast; a lone
   statement about the chosen option is positive (it is a reason for the choice);
5. a statement about the other option becomes one about the chosen option with value and
   sentiment inverted ("the other was faster" -> the chosen one was slow, which the user liked);
6. one triple per feature: statements about the chosen option beat ones about the other; the
   first statement wins among equals.
"""

from __future__ import annotations

import dataclasses
import re

from predilect_jax.language import cues
from predilect_jax.language.parse import Triple
from predilect_jax.language.registry import TaskLanguage
from predilect_jax.language.text import (_clauses, _compiled, normalise)

_SELF = ("it", "this", "this one", "mine", "a", "the robot", "robot", "he", "she", "chosen",
         "selected", "picked", "first")
@dataclasses.dataclass
class Statement:
    feature: str
    value: str  # "high" | "low"
    about_other: bool
    explicit: int  # +1 / -1 explicit evaluation in the clause, 0 none
    clause: int
    position: int
    length: int = 0  # characters of the cue phrase: within a clause, the most specific wins


_LIKERS = {"i", "we", "you", "they", "really", "also", "do", "did", "would", "not",
           "personally", "actually", "definitely", "totally", "especially", "still"}
# negators that turn an evaluation round ("did not waste", "not bad", "barely any wasted")
_EVAL_NEGATORS = {"not", "never", "no", "nor", "without", "hardly", "barely", "less", "fewer"}


def _evaluation(clause: str) -> int:
    """+1 / -1 for an explicit evaluation in ``clause`` ("too fast", "nicely"), 0 for none. A
    negated evaluation word counts the other way ("did not waste", "not bad"); the first one
    wins, except that an unnegated "too" always makes the clause negative."""
    first = {1: -1, -1: -1}
    too = False
    for group, polarity in ((cues.NEGATIVE, -1), (cues.POSITIVE, 1)):
        for p in group:
            for m in re.finditer(r"\b" + re.escape(p) + r"\b", clause):
                before = clause[: m.start()].split()
                if p == "like" and (not before or before[-1] not in _LIKERS):
                    continue
                pol = polarity
                if not p.startswith(("not ", "no ")) and _EVAL_NEGATORS & set(before[-2:]):
                    pol = -pol
                if p in ("too", "way too") and pol == polarity:
                    too = True
                if first[pol] < 0 or m.start() < first[pol]:
                    first[pol] = m.start()
    neg, pos = first[-1], first[1]
    if neg >= 0 and (pos < 0 or neg <= pos or too):
        return -1
    return 1 if pos >= 0 else 0


_VERBS = ("was|is|did|does|do|had|has|went|got|ran|moved|kept|stayed|avoided|hit|reached|"
          "not|never|seemed|looked|made|just|also|then|only|managed|could|would|walked|"
          "collected|picked|stopped|waited|gave|took|came|fell|stood|crashed|bumped|missed")
_COMPARED = re.compile(r"\b(than|like|unlike|as|compared to|compared with|vs|versus) (the|that) "
                       r"(other|second|rejected|first)( one| video| robot| option| clip)?\b|"
                       r"\b(than|like|unlike|as|compared to|vs|versus) (b|option b|video b)\b")


def _about_other(clause: str) -> bool | None:
    clause = _COMPARED.sub(" ", clause)  # "faster than the other one" is about the chosen one
    if re.match(r"\s*(option |video |robot )?b\b", clause):
        return True
    if re.match(r"\s*(option |video |robot )a\b|\s*a\s*$|\s*a (" + _VERBS + r")\b", clause):
        return False
    if re.search(r"\b(the|that) (other|second|rejected|alternative|first)\b|\b(other|another) "
                 r"(one|video|robot|option|clip|alternative|agent|arm|walker|cheetah)\b|"
                 r"\b(option|video|clip) (b)\b|\bthe (left|right) one\b|\bthe others\b", clause):
        return True
    if re.search(r"\b(it|this one|this robot|this video|mine|option a|video a|the chosen|"
                 r"the one i (chose|picked|preferred)|the selected)\b", clause):
        return False
    return None


def statements(text: str, task: TaskLanguage) -> tuple[list[Statement], list[tuple[str, str]]]:
    """The statements of ``text`` and its clauses (connector kind, normalised text)."""
    table, vocab, prefixes = _compiled(task)
    clauses = _clauses(normalise(text, vocab, prefixes))
    out = []
    subject_other = False
    for ci, (kind, clause) in enumerate(clauses):
        about = _about_other(clause)
        if about is None:
            about = subject_other if kind != "contrast" else False
        subject_other = about
        explicit = _evaluation(clause)
        taken = []  # character spans already used by a longer cue
        for length, name, value, rx in table:
            for m in rx.finditer(clause):
                if any(m.start() < b and a < m.end() for a, b in taken):
                    continue
                if m.group(0).split()[0] in ("to", "from", "toward", "towards") and \
                        _after_name(clause[: m.start()], task.feature(name)):
                    continue  # "a larger distance | to the target": the name's complement
                taken.append((m.start(), m.end()))
                before = clause[: m.start()].split()[-5:]
                flips = _negations(before + m.group(0).split()[:1])
                flips += sum(w in cues.INVERTERS for w in before[-2:])
                after = clause[m.end():].split()[:2]  # "collided less", "hit fewer people"
                flips += any(w in ("less", "fewer") for w in after)
                v = ("low" if value == "high" else "high") if flips % 2 else value
                out.append(Statement(name, v, about, explicit, ci, m.start(), length))
        found = {st.feature for st in out if st.clause == ci}
        out += _name_mentions(clause, task, found, taken, about, explicit, ci)
        if explicit and clause.startswith("which ") and not any(st.clause == ci for st in out):
            # "it was slow, which I did not like": the judgement is of the previous clause
            out = [dataclasses.replace(st, explicit=explicit)
                   if st.clause == ci - 1 and not st.explicit else st for st in out]
        if not any(st.clause == ci for st in out) and len(clause.split()) <= 5 and re.search(
                r"\b(not|never|no)\b", clause):
            # "the other hit people, this one did not": the previous clause, negated
            prev = [st for st in out if st.clause == ci - 1]
            for st in prev:
                out.append(dataclasses.replace(
                    st, value="low" if st.value == "high" else "high", about_other=about,
                    explicit=0, clause=ci))
    return out, clauses


def _after_name(before: str, feature) -> bool:
    """Whether ``before`` (the text before a cue) ends with a name of ``feature``."""
    before = before.rstrip()
    return any(re.search(r"\b" + re.escape(a) + r"s?$", before)
               for a in (feature.name, *feature.synonyms))


def _negations(words: list[str]) -> int:
    """How many negators in ``words`` (the words before a cue and the cue's first word) bear on
    the cue: none before a word that opens another clause ("did not like how jerky it was"),
    and "barely" / "hardly" before "made" or "managed" ("barely made it halfway") says the
    thing happened, only just: no negation."""
    n = 0
    for i, w in enumerate(words[:-1]):
        if w in _SCOPE_END:
            n = 0  # "did not like how jerky it was": the negation is the liking's
        elif w in cues.NEGATORS and not (w in ("barely", "hardly")
                                         and words[i + 1] in ("made", "managed")):
            n += 1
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
        for alias in sorted((f.name, *f.synonyms), key=len, reverse=True):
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
            before = clause[: m.start()].split()[-4:]
            if sum(w in cues.NEGATORS for w in before) % 2:
                value = "low" if value == "high" else "high"
            out.append(Statement(f.name, value, about, expl, ci, m.start(), len(alias)))
            taken.append((m.start(), m.end()))
            break
    return out


def _sentiment(value: str, direction: int) -> int:
    if direction == 0:
        return 0
    return 1 if (value == "high") == (direction > 0) else -1


def explain_offline(text: str, task: TaskLanguage) -> tuple[list[Triple], dict]:
    """Triples for ``text`` and diagnostics (the statements found, per clause)."""
    if not isinstance(text, str) or not text.strip():
        return [], {"backend": "offline", "statements": [], "note": "empty text"}
    st, clauses = statements(text, task)
    # sentiment of each statement, as a property of the option it is about
    sent = []
    for s in st:
        d = task.feature(s.feature).direction
        if s.explicit:
            sent.append(s.explicit)
        elif d:
            sent.append(_sentiment(s.value, d))
        else:
            sent.append(0)
    # features without a direction: an explicit judgement of the same feature decides ("it
    # rushed; I prefer robots that take their time": slow is good, so fast is bad); else the
    # sentiment of the nearest evaluated statement, in the same clause ("so fast it almost hit
    # a kid") or across clauses, inverted across each contrast
    for i, s in enumerate(st):
        if sent[i]:
            continue
        same = [j for j, o in enumerate(st) if j != i and o.feature == s.feature
                and o.explicit and o.about_other == s.about_other]
        if same:
            j = min(same, key=lambda j: abs(st[j].clause - s.clause))
            sent[i] = st[j].explicit * (1 if st[j].value == s.value else -1)
            continue
        anchor = None
        for j, o in enumerate(st):
            if j != i and sent[j] and o.about_other == s.about_other:
                d = (abs(o.clause - s.clause), abs(o.position - s.position))
                if anchor is None or d < (abs(st[anchor].clause - s.clause),
                                          abs(st[anchor].position - s.position)):
                    anchor = j
        if anchor is not None:
            lo, hi = sorted((st[anchor].clause, s.clause))
            contrasts = sum(clauses[c][0] == "contrast" for c in range(lo + 1, hi + 1))
            sent[i] = sent[anchor] * (-1 if contrasts % 2 else 1)
        else:
            # a lone statement: about the chosen option it is a reason for the choice;
            # about the other option, a reason against it
            sent[i] = -1 if s.about_other else 1
    best: dict[str, tuple[tuple, Triple]] = {}
    for s, v in zip(st, sent):
        value, sentiment = s.value, v
        if s.about_other:
            value = "low" if value == "high" else "high"
            sentiment = -sentiment
        t = Triple(s.feature, "positive" if sentiment > 0 else "negative", value)
        rank = (s.about_other, s.clause, -s.length, s.position)
        if s.feature not in best or rank < best[s.feature][0]:
            best[s.feature] = (rank, t)
    order = [f.name for f in task.features]
    triples = [best[n][1] for n in order if n in best]
    diag = {"backend": "offline",
            "statements": [dict(feature=s.feature, value=s.value, about_other=s.about_other,
                                explicit=s.explicit, clause=s.clause) for s in st]}
    return triples, diag
