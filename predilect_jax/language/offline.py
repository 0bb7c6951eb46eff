"""The offline backend: rules over the registry's cue phrases. No network, no model files.

Steps, per explanation:

1. normalise (lower case, contractions expanded, misspelt words mapped to the closest word of
   the task's vocabulary), split into clauses at punctuation and connectors, remembering whether
   a clause is joined to the previous one by contrast ("but", "although", ...; a "though"
   closing a sentence contrasts its own clause), by concession ("but still", which contrasts
   expectation, not judgement) or neither; "still" after a verb of rest ("stood still") is no
   connector;
2. per clause, decide whom it is about: the chosen option (default) or the other one ("the other
   one almost hit someone"); a clause without a subject inherits the previous clause's, and so
   does a bare "it" within a sentence ("the other was faster but it hit people"); where the
   text names the videos by label ("A" / "B", "the left one", "the second"), the chosen one is
   the one a choice names ("I went with B", "Video 2." alone, "... so I had to pick it"), else
   the one spoken better of, a conceded point counting half (``referents``); in a clause naming
   both, each statement is about the label before it; a video named by what it did ("I went
   for the slower walker ... the fast one") is the chosen or the other one;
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
   first statement wins among equals, except that across a contrast a later statement of the
   other value stands ("it stumbled but never went down"), and so does the main clause's after
   a concession ("although it buckled, it never fell"), unless the earlier one was explicitly
   judged. A point granted by "although" / "despite" about a feature without a direction is a
   drawback of the choice ("despite its slower pace"). A text that is only a feature's name
   ("speed mostly") gives that feature at its good extreme.
"""

from __future__ import annotations

import dataclasses
import re

from predilect_jax.language import cues, referents, subjects
from predilect_jax.language.mentions import (COUNTERFACTUAL, HEDGE, Statement, _name_mentions,
                                             _negations, bare_name, end_state, not_a_cue,
                                             passing_states, priority, safety_of_pace,
                                             sentiment_sign)
from predilect_jax.language.parse import Triple
from predilect_jax.language.registry import TaskLanguage
from predilect_jax.language.text import _clauses, _compiled, _targets, normalise

_SELF = ("it", "this", "this one", "mine", "a", "the robot", "robot", "he", "she", "chosen",
         "selected", "picked", "first")
_LIKERS = {"i", "we", "you", "they", "really", "also", "do", "did", "would", "not",
           "personally", "actually", "definitely", "totally", "especially", "still"}
# words after "well" that leave it praise ("did well and", "well done")
_AFTER_WELL = {"and", "but", "too", "done", "overall", "though", "i", "enough", "so", "then"}
# negators that turn an evaluation round ("did not waste", "not bad", "barely any wasted")
_EVAL_NEGATORS = {"not", "never", "no", "nor", "without", "hardly", "barely", "less", "fewer"}


def _evaluation(clause: str) -> int:
    """+1 / -1 for an explicit evaluation in ``clause`` ("too fast", "nicely"), 0 for none. A
    negated evaluation word counts the other way ("did not waste", "not bad"); the first one
    wins, except that an unnegated "too" always makes the clause negative."""
    first = {1: -1, -1: -1}
    too = False
    # "than I would normally like" reads as "than I would like"
    clause = re.sub(r"\b(would|do) (?:normally|usually|ideally|typically|generally) ", r"\1 ",
                    clause)
    for group, polarity in ((cues.NEGATIVE, -1), (cues.POSITIVE, 1)):
        for p in group:
            for m in re.finditer(r"\b" + re.escape(p) + r"\b", clause):
                before = clause[: m.start()].split()
                if p == "like" and (not before or before[-1] not in _LIKERS):
                    continue
                after = clause[m.end():].split()[:1]
                if p == "too" and not after:
                    continue  # "it was quicker too": also, not overly
                if p in ("good", "great") and before[-1:] == ["a"] and after and \
                        after[0] in cues.MEASURES:
                    continue  # "a good inch short", "a great deal": a measure, no praise
                if p == "well" and after and after[0] not in _AFTER_WELL:
                    continue  # "well short of the star", "well ahead": a degree, no praise
                pol = polarity
                # ("would not call its motion efficient"; "less" only close: "way less
                # thrashing so more efficient" is praise)
                if not p.startswith(("not ", "no ")) and (
                        (_EVAL_NEGATORS - {"less", "fewer"}) & set(before[-4:])
                        or {"less", "fewer"} & set(before[-3:])):
                    pol = -pol
                if p in ("wasted", "waste") and after and after[0] in ("less", "fewer", "little"):
                    pol = -pol  # "wasted less energy"
                if p in ("too", "way too") and pol == polarity:
                    too = True
                if first[pol] < 0 or m.start() < first[pol]:
                    first[pol] = m.start()
    neg, pos = first[-1], first[1]
    if neg >= 0 and (pos < 0 or neg <= pos or too):
        return -1
    return 1 if pos >= 0 else 0


# a choice and its reason in one clause
_REASON = re.compile(r"\b(picked|chose|choose|pick|went with|went for|preferred|prefer|"
                     r"selected)\b.*\b(because|cause|since)\b")
# doubt whether a thing happened ("not sure either of them hit the dot"); "not sure it needed
# to kick that hard" is a judgement, not a doubt
_DOUBT = re.compile(r"\bnot (?:really )?(?:sure|certain) (?:either|whether|if|which|any)\b|"
                    r"\bno idea (?:whether|if)\b|\bcan not tell (?:whether|if)\b")
# a clause about how the video was shot, not how the robot behaved
_PRESENTATION = re.compile(r"\b(?:camera|lighting|background|colou?rs?|framing|angle|"
                           r"resolution|graphics|rendering|buffering|playback|my screen|"
                           r"on my end)\b")
# a choice and then the other option in one clause
_CHOICE_THEN_OTHER = re.compile(r"\b(?:take|took|chose|choose|picked|pick|went with|went for|"
                                r"prefer|preferred)\b.*?(?P<other>\b(?:the|that) other\b)")
# a clause on robots in general ("a lower speed around people gives them time to react")
_GENERAL = re.compile(r"(?:a|an) (?!its\b)(?:\w+ ){0,3}?(?:robot|agent|speed|pace|gait|policy|"
                      r"controller)s? (?:\w+ ){0,3}?(?:is|are|gives|give|makes|make|tends|"
                      r"should|can|will)\b|"
                      r"robots (?:that|which|who)\b")
# a quality a choice was made over ("I'd take efficient over fast", "careful over speedy")
_OVER = re.compile(r"\b(?:take|took|taking|choose|chose|choosing|prefer|preferred|preferring|pick|"
                   r"picked|value|valued|favou?r\w*|rather have)\b(?: (?!because\b|since\b|it\b|"
                   r"this\b|that\b|as\b)\w+){1,3} over (?:\w+ )?$")
# a verdict, no negated statement ("No contest, left.")
_VERDICT = re.compile(r"no (?:contest|question|doubt|brainer|comparison|competition)\b")
# a clause about both videos, which a later word on one of them outweighs
_BOTH = re.compile(r"(?:both|neither|they both|the two of them|the pair)\b")
_PICKS_IT = re.compile(r"\b(?:pick|picked|chose|choose|went with|go with|prefer|preferred|"
                       r"selected|take|took) (?:it|this one|that one)\b")



def statements(text: str, task: TaskLanguage) -> tuple[list[Statement], list[tuple[str, str]]]:
    """The statements of ``text`` and its clauses (connector kind, normalised text)."""
    table, vocab, prefixes = _compiled(task)
    norm = normalise(text, vocab, prefixes, _targets(task))
    with_conn = _clauses(norm, connectors=True)
    clauses = [c[:2] for c in with_conn]
    labelled = referents.uses_labels(norm)
    chosen_by = referents.CHOSEN_BY_PROPERTY.search(norm)
    desc = chosen_by.group(1) if chosen_by else None
    desc = None if desc in referents.NOT_PROPERTY else desc
    out, groups = [], []
    picked = None  # the group of a clause that picks "it" ("..., so I had to pick it")
    subject_other = False
    group = None
    for ci, (kind, clause) in enumerate(clauses):
        about = subjects.about_other(clause)
        if about is False and subject_other and kind not in ("sentence", "start") and \
                subjects.pronoun_subject(clause):
            about = True  # "the other one was faster but it hit people"
        if labelled:
            # videos named by label: the clause's group, inherited through pronouns
            before_group = group
            group = None if subjects.STRONG_SELF.search(clause) else referents.clause_group(
                clause, group, clauses[ci - 1][1] if ci else "")
            if group:
                about = group == "b"
        named = referents.BY_PROPERTY.search(subjects.head(clause)) if desc else None
        if named and named.group(1) not in referents.NOT_PROPERTY and \
                not referents.CHOSEN_BY_PROPERTY.search(clause):
            about = named.group(1) != desc  # "... because the fast one was lurching"
        if about is None:
            # a contrast with no subject of its own keeps the one before ("the other one was
            # faster but kept falling over"); one with a subject that names neither is this one
            about = subject_other if kind != "contrast" or subjects.NO_SUBJECT.match(
                clause) else False
        if ci and not labelled and re.match(r"(which|who)\b(?! i\b| we\b| you\b| made\b| makes\b)",
                                            clause) and \
                subjects.ENDS_WITH_OTHER.search(clauses[ci - 1][1]):
            about = True  # "better than the other, which did not finish"
        subject_other = about
        groups.append(group)
        if group and picked is None and (_PICKS_IT.search(clause) or desc and re.search(
                r"\b" + re.escape(desc) + r"\b", clause) and not re.search(
                r"\b(?:not|never|no|less)\b", clause) and
                not referents.CHOSEN_BY_PROPERTY.search(clause)):
            picked = group  # "... rollout A is calm ... I value the calm one more"
        if subjects.JUST_OTHER.fullmatch(clause) and not with_conn[ci][2]:
            # "spinning like a fairground ride, the other one": what came before was the
            # other one's
            out = [dataclasses.replace(st, about_other=True) if st.clause == ci - 1 else st
                   for st in out]
            subject_other = True
            continue
        explicit = _evaluation(clause)
        reason = not explicit and not about and bool(_REASON.search(clause))
        if reason:
            explicit = 1  # "picked it anyway because it was quicker": a reason for the choice
        if _PRESENTATION.search(clause):
            continue
        taken = []  # character spans already used by a longer cue
        # a feature named with a magnitude word ("lower goal distance") is read as a name,
        # not by the cue words inside it ("goal")
        named = [(s.position, s.position + s.length)
                 for s in _name_mentions(clause, task, set(), [], about, explicit, ci)]
        for length, name, value, rx in table:
            for m in rx.finditer(clause):
                if any(m.start() < b and a < m.end() for a, b in taken) or any(
                        a <= m.start() and m.end() <= b for a, b in named):
                    continue
                if not_a_cue(clause, m) or _DOUBT.search(clause[: m.start()]):
                    # (also "I'm not sure either of them hit the dot": a doubt, no statement)
                    continue  # "close to a coin flip", "a steady pace": no closeness, no effort
                if m.group(0).split()[0] in ("to", "from", "toward", "towards") and \
                        _after_name(clause[: m.start()], task.feature(name)):
                    continue  # "a larger distance | to the target": the name's complement
                taken.append((m.start(), m.end()))
                before = clause[: m.start()].split()[-5:]
                flips = _negations(before + m.group(0).split()[:1], m.group(0).split()[1:2],
                                   value == "low")
                flips += sum(w in cues.INVERTERS for w in before[-2:])
                # "the least jittery of the two" (but "at least it moved")
                flips += before[-1:] == ["least"] and before[-2:-1] != ["at"]
                # "almost as quick with a fraction of the effort": not as quick (but "almost as
                # jerky as the other one" is a likeness)
                flips += before[-2:] in (["almost", "as"], ["nearly", "as"]) and \
                    " as " not in clause[m.end():] + " "
                after = clause[m.end():].split()[:2]  # "collided less", "hit fewer people"
                flips += any(w in ("less", "fewer") for w in after)
                # "wasted less energy": the inverter inside the phrase
                flips += any(w in ("less", "fewer") for w in m.group(0).split()[1:-1])
                # "I'd take efficient over fast": what the choice was taken over, it was not
                flips += bool(_OVER.search(clause[: m.start()]))
                # "could have been quicker", "I wish it was smoother": it was not, a flaw
                wish = bool(COUNTERFACTUAL.search(clause[: m.start()]))
                v = ("low" if value == "high" else "high") if (flips + wish) % 2 else value
                out.append(Statement(name, v, about, -1 if wish else explicit, ci, m.start(),
                                     length, group))
        out = end_state(out, clause, ci)
        found = {st.feature for st in out if st.clause == ci}
        out += [dataclasses.replace(st, group=group) for st in
                _name_mentions(clause, task, found, taken, about, explicit, ci)]
        out += priority(clause, task, {st.feature for st in out if st.clause == ci}, ci)
        if _GENERAL.match(clause):
            # a remark on robots in general: the writer's preference, about neither video
            out = [dataclasses.replace(st, general=True, explicit=st.explicit or 1)
                   if st.clause == ci else st for st in out]
        which = subjects.OTHER_WHICH.search(clause) if not about and not labelled else None
        if which:
            out = [dataclasses.replace(st, about_other=True, explicit=0)
                   if st.clause == ci and st.position >= which.end() else st for st in out]
        turn = _CHOICE_THEN_OTHER.search(clause) if about and not labelled else None
        if turn:
            # "I'll take the slower one since the other was shaking": the choice's own words
            # are about the chosen one
            # ("I will take that over the collision the other one had": after "over", the
            # other's)
            over = re.search(r"\bover\b", clause[: turn.start("other")])
            end = over.start() if over else turn.start("other")
            out = [dataclasses.replace(st, about_other=False, explicit=0)
                   if st.clause == ci and st.position < end else st for st in out]
        named = referents.labels(clause) if labelled else []
        early = [st for st in out if st.clause == ci and named and st.position < named[0][0]]
        if early and before_group and not clause.startswith("which") and \
                not clause.startswith("on the", named[0][0]):
            # "B ... because the robot there kept clear, unlike the way the first one did": a
            # statement before the clause's first label is still about the video before
            out = [dataclasses.replace(st, group=before_group) if any(st is e for e in early)
                   else st for st in out]
            group = groups[-1] = before_group
        elif group and referents.label_at(clause, len(clause)) not in (None, group):
            # both videos in one clause ("I chose 1 because 2 went backwards"): each statement
            # is about the label before it, and the clause after about the last one
            out = [referents.regroup(st, referents.label_at(clause, st.position) or group,
                                     group, reason) if st.clause == ci else st for st in out]
            group = referents.label_at(clause, len(clause))
        # "boring but correct": a sentence that is a verdict of its own, then weighed
        weighed = kind == "sentence" and ci + 1 < len(clauses) and \
            clauses[ci + 1][0] == "contrast"
        if explicit and (clause.startswith("which ") or len(clause.split()) <= 3
                         and kind not in ("contrast", "concede") and not weighed
                         and not re.search(r"\b(not|never|no)\b", clause)) and \
                not any(st.clause == ci for st in out):
            # "it was slow, which I did not like", "slowed down, liked that": the judgement is
            # of the previous clause
            out = [dataclasses.replace(st, explicit=explicit)
                   if st.clause == ci - 1 and not st.explicit else st for st in out]
        if not any(st.clause == ci for st in out) and len(clause.split()) <= 5 and \
                not explicit and not HEDGE.search(clause) and re.search(
                r"\b(?:not|never|no)(?: \w+)?\s*$|^(?:but )?not\b", clause) and \
                not _VERDICT.match(clause):
            # "the other hit people, this one did not": the previous clause, negated (but
            # "overshot and never came back within tolerance" says something of its own)
            prev = [st for st in out if st.clause == ci - 1]
            for st in prev:
                out.append(dataclasses.replace(
                    st, value="low" if st.value == "high" else "high", about_other=about,
                    explicit=0, clause=ci, group=group))
    if not out:
        out = bare_name(clauses, task)
    conceding = referents.conceded(with_conn, groups)
    out = [dataclasses.replace(st, conceded=conceding.get(st.clause, "")) for st in out]
    if any(st.group for st in out):
        out = referents.resolve_groups(out, norm, task, picked)
    return safety_of_pace(passing_states(out, clauses), clauses, task), clauses


def _after_name(before: str, feature) -> bool:
    """Whether ``before`` (the text before a cue) ends with a name of ``feature``."""
    before = before.rstrip()
    return any(re.search(r"\b" + re.escape(a) + r"s?$", before)
               for a in (feature.name, *feature.synonyms))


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
        elif not d and s.conceded in referents.GRANTING:
            # "despite its slower pace", "although the other got there first": a point granted
            # against the choice, a flaw of the chosen video or a merit of the other
            sent.append(1 if s.about_other else -1)
        elif d:
            sent.append(sentiment_sign(s.value, d))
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
                and o.explicit and (o.about_other == s.about_other or o.general)]
        if same:
            j = min(same, key=lambda j: abs(st[j].clause - s.clause))
            sent[i] = st[j].explicit * (1 if st[j].value == s.value else -1)
            continue
        anchor = None
        for j, o in enumerate(st):
            if j != i and sent[j] and o.about_other == s.about_other and not o.general:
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
    best: dict[str, tuple[Statement, Triple]] = {}
    ranked = sorted(zip(st, sent), key=lambda p: (p[0].about_other, p[0].clause, -p[0].length,
                                                  p[0].position))
    for s, v in ranked:
        if s.general:
            continue
        value, sentiment = s.value, v
        if s.about_other:
            value = "low" if value == "high" else "high"
            sentiment = -sentiment
        t = Triple(s.feature, "positive" if sentiment > 0 else "negative", value)
        prior = best.get(s.feature)
        if prior is not None and prior[1].value != value and _BOTH.match(
                clauses[prior[0].clause][1]) and not _BOTH.match(clauses[s.clause][1]):
            prior = None  # "both fell eventually; this one remained standing longer"
        if prior is None or (prior[0].about_other == s.about_other and prior[1].value != value
                             and (s.explicit or not prior[0].explicit)
                             and (prior[0].conceded in referents.GRANTING
                                                  or any(clauses[c][0] in ("contrast", "concede")
                                                         for c in range(prior[0].clause + 1,
                                                                        s.clause + 1)))):
            # "it stumbled but never went down": across a contrast, the later word stands;
            # "although its knees buckled, it never fell": so does the main clause's
            best[s.feature] = (s, t)
    order = [f.name for f in task.features]
    triples = [best[n][1] for n in order if n in best]
    diag = {"backend": "offline",
            "statements": [dict(feature=s.feature, value=s.value, about_other=s.about_other,
                                explicit=s.explicit, clause=s.clause) for s in st]}
    return triples, diag
