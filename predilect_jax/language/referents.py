"""Which video a clause is about when the text names both by label ("A" / "B", "the first" /
"the second", "the left one" / "the right one"), and which of the two was chosen.

Labels make two groups: "a" (A, first, left) and "b" (B, second, right). A clause's group is
the label it names (not one it is compared with: "faster than the first"); a relative clause
("..., which shook") is about the label just before it; a clause naming none, or naming it only
by pronoun ("it", "its"), keeps the previous clause's group, and "the other one" after a label
is the other group. The chosen group is the one a choice verb names ("I picked the left one",
"B wins"; "I preferred it to A" names the other); else ``language.offline`` takes the one the
text speaks better of.
"""

from __future__ import annotations

import dataclasses
import re

from predilect_jax.language.mentions import sentiment_sign

_NOUNS = (r"(?:one|video|clip|robot|bot|arm|walker|cheetah|agent|option|policy|side|version|run|"
          r"rollout|trial|episode|controller)")
# nouns before a letter or number that make it a label ("rollout A", "video 2")
_BEFORE = r"(?:video|option|robot|walker|arm|cheetah|clip|agent|policy|rollout|run|trial|episode)"
# "the first few seconds", "the first time": an ordinal of time, not a label
_NOT_LABEL = (r"(?!\s+(?:few|time|times|half|part|second|seconds|minute|step|steps|moment|"
              r"bit|couple|try|attempt|place|thing|lap|stride|stretch|meter|metre|phase)\b)")
# a clause opening "a" + verb is the label ("A kept going"), not the article ("a bit slow")
_VERB = (r"(?:\w+ed|was|is|did|does|had|has|got|ran|moved|kept|stayed|went|just|also|then|only|"
         r"never|not|fell|stood|hit|made|took|came|seemed|looked|would|could|simply|clearly|"
         r"actually|barely|spent|stopped|walked|reached|missed|managed|wins|won|"
         r"\w+[^s\W]s|is|has|does|goes|at least|still|really|always|eventually|finally)\b")
# the verbs after which a clause-opening "left" / "right" / "l" / "r" is a video's label
# ("Left makes more progress", "R converges"), not a verb or a direction ("left plenty of room")
_BARE_VERB = (r"(?:makes|made|stands|stood|stalls|stalled|is|was|does|did|gets|got|goes|went|"
              r"moves|moved|reaches|reached|never|just|also|kept|keeps|spins|spun|falls|fell|"
              r"has|had|seems|seemed|looks|looked|overshoots|overshot|terminates|ends|ended|"
              r"stops|stopped|walks|walked|runs|ran|hits|clips|clipped|barely|basically|"
              r"actually|really|plows|cuts|converges|converged|orbits|drifts|sprints|takes|"
              r"took|keeps|wobbles|shakes|crashes|crashed|bumps|bumped|collides|collided|"
              r"covers|covered|uses|used|wastes|wasted|flails|flailed|is|at least|clearly)\b")
# a bare side right after a choice verb ("I went with right since ...")
_CHOSEN_SIDE = r"(?:(?<=\bwith )|(?<=\bpref )|(?<=\bprefer )|(?<=\bpreferred )|(?<=\bpicked )|" \
               r"(?<=\bchose ))"
_GROUP_A = re.compile(
    r"\b" + _BEFORE + r" (?:a|1|one)\b|"
    r"^(?:a|1)\b(?= " + _VERB + r"| its\b)|\b(?:a|1)$|"
    r"\b(?:the|that) first\b" + _NOT_LABEL + r"|\bfirst " + _NOUNS + r"\b|"
    r"\b(?:the|that) left(?: hand)?\b|\bon the left\b|\bleft hand\b|^left " + _NOUNS + r"\b|"
    r"\b(?<!only )(?<!one )left " + _NOUNS + r"\b(?! (?:to|over|behind|standing)\b)|"
    r"\b(?:the|that) baseline\b|^(?:left|l)\b(?= " + _BARE_VERB + r")|" + _CHOSEN_SIDE + r"(?:left|l)\b")
_GROUP_B = re.compile(
    r"\b" + _BEFORE + r" (?:b|2|two)\b|\bb\b|^2\b(?= " + _VERB + r"| its\b)|\b2$|"
    r"\b(?:the|that) second\b" + _NOT_LABEL + r"|\bsecond " + _NOUNS + r"\b|"
    r"\bthe right(?: hand)? " + _NOUNS + r"|\bon the right\b|\bright hand\b|^right " + _NOUNS
    + r"\b|\b(?<!the )right (?!one\b)" + _NOUNS + r"\b|\b(?:the|that) candidate\b|"
    r"^(?:right|r)\b(?= " + _BARE_VERB + r")|" + _CHOSEN_SIDE + r"(?:right|r)\b")
_ORDINAL = re.compile(r"\b(?:the|that) (?:first|second)\b" + _NOT_LABEL + r"|\b(?:first|second) "
                      + _NOUNS + r"\b|\bthe (?:left|right)(?: hand)? " + _NOUNS + r"|\bthe left\b"
                      r"|\bon the (?:left|right)\b|\b(?:left|right) hand\b")
# a label after these is the one compared with, not the clause's subject
_COMPARED = re.compile(r"\b(?:than|unlike|compared to|compared with|vs|versus|like|over|as|"
                       r"(?:half|twice|double|fraction|third|quarter)(?: that)? of) "
                       r"(?:video |option |robot )?(?:the |that )?(?:first|second|left|right"
                       r"|a|b)\b(?: hand)?(?: " + _NOUNS + r")?")
# ("coming the other way", "on the other side": a direction, not the other video)
_OTHER = re.compile(r"\b(?:the|that) other\b(?! way| direction| side| end| lane)|"
                    r"\b(?:other|another) (?!side\b)" + _NOUNS + r"\b")
_CHOICE = re.compile(r"\b(?:chose|choose|chosen|choosing|picked|pick|picking|preferred|prefer|"
                     r"went with|went for|go with|going with|take|voted for|selected|select|"
                     r"opted for|opting for|deploy|vote goes to|votes go to|siding with|"
                     r"side with|i would say|in favou?r of|lean|leaning|lean towards|"
                     r"leaning towards)\b"
                     r"(?P<gap>[^.;!?]{0,40}?)(?P<label>\b(?:" + _BEFORE + r" )?(?:a|b|1|2)$|"
                     r"(?:" + _BEFORE + r" )?\b(?:a|b|1|2)\b(?= because| since| as | for |"
                     r" over| to | even| although| with| despite| though|\s*[,.;]|$)|"
                     r"\b(?:the|that) (?:first|second)\b"
                     + _NOT_LABEL + r"|\bthe (?:left|right)(?: hand)?(?: " + _NOUNS + r")?\b"
                     r"|\bon the (?:left|right)|\b(?:first|second) " + _NOUNS + r"|"
                     r"\bthe (?:baseline|candidate)\b|"
                     r"\b(?:first|second)\b(?= because| since| as | for |\s*[,.;]|$))")
_LABEL = (r"(?:" + _BEFORE + r" )?(?:a|b|1|2)|(?:the )?(?:left|right|first|second)(?: hand)?"
          r"(?: " + _NOUNS + r")?|the (?:baseline|candidate)")
_WINS = re.compile(r"(?P<label>\b(?:" + _BEFORE + r" )?\b(?:a|b|1|2)|\b(?:the )?(?:first|second)"
                   r"(?: " + _NOUNS + r")?|\bthe (?:left|right)(?: hand)? " + _NOUNS + r")"
                   r" (?:wins|won|is the winner|was the winner|takes it|is my pick|"
                   r"was my pick|gets my vote|is my choice|is preferred|preferred|"
                   r"is the one i would)\b")
# a label alone as a sentence ("Video 2. Brisk pace ...", "B, although it was slow") or closing
# one after "so" or "on balance" ("B kept stalling, so A.", "..., on balance, second.")
_BARE = re.compile(r"(?:(?:^|[.!?] )(?:so |then )?|, so |\b(?:on balance|overall|all in all|in "
                   r"the end|no contest|no question|easy choice|easy call) , )(?P<label>" + _LABEL +
                   r")"
                   r"(?= ?[.!?]| , (?:although|though|even|but|despite|since|because)\b|$)")


def label_group(label: str) -> str | None:
    """The group ("a" or "b") a label names, None for none."""
    for text in (label, "the " + label + " one"):
        if _GROUP_A.search(text):
            return "a"
        if _GROUP_B.search(text):
            return "b"
    return None


def clause_group(clause: str, previous: str | None, before: str = "") -> str | None:
    """The group a clause is about; ``previous``: the group of the clause before it, ``before``
    its text: a relative clause is about the label that ends it ("quicker than the first,
    which spent its energy in spasms")."""
    if re.match(r"(which|who)\b", clause):
        last = [m for rx in (_GROUP_A, _GROUP_B) for m in rx.finditer(before)]
        if last and max(last, key=lambda m: m.end()).end() >= len(before.rstrip()) - 12:
            return label_group(max(last, key=lambda m: m.end()).group(0))
    bare = _COMPARED.sub(" ", clause)
    a, b = _GROUP_A.search(bare), _GROUP_B.search(bare)
    if a and b:
        return "a" if a.start() < b.start() else "b"
    if a or b:
        return "a" if a else "b"
    if previous and _OTHER.search(bare):
        return "b" if previous == "a" else "a"
    return previous


def labels(clause: str) -> list[tuple[int, str]]:
    """(position, group) of each label in ``clause``, in order, not counting one it is
    compared with ("faster than B")."""
    compared = [(m.start(), m.end()) for m in _COMPARED.finditer(clause)]
    return sorted((m.start(), group) for group, rx in (("a", _GROUP_A), ("b", _GROUP_B))
                  for m in rx.finditer(clause)
                  if not any(a <= m.start() < b for a, b in compared))


def label_at(clause: str, position: int) -> str | None:
    """The group of the last label in ``clause`` before ``position``."""
    before = [g for p, g in labels(clause) if p < position]
    return before[-1] if before else None


def uses_labels(text: str) -> bool:
    """Whether the (normalised) text names the videos by label."""
    return any(clause_group(c.strip(), None) for c in re.split(r"[.;!?,]", text))


def named_groups(text: str) -> set[str]:
    """The groups the (normalised) text names anywhere, compared ones included ("slower than
    A")."""
    out = set()
    for c in re.split(r"[.;!?,:]", text):
        c = c.strip()
        out |= {g for g, rx in (("a", _GROUP_A), ("b", _GROUP_B)) if rx.search(c)}
    return out


def by_letter(text: str) -> bool:
    """Whether the labels of the (normalised) text are letters only ("A", "video B"): a text
    naming one video by letter means the chosen one by "A", the other by "B", whatever it
    says of it ("A was too close to the man")."""
    return not _ORDINAL.search(_COMPARED.sub(" ", text))


# a choice of a side by its bare name, right after the verb ("Prefer right.", "pref L", "Left it
# is."): "went left" or "moved right" name a direction, so only choice verbs count
_BARE_CHOICE = re.compile(r"\b(?:prefer|preferred|pref|picked|pick|chose|choose|going with|"
                          r"went with|go with|voted|vote|choice|choosing|picking) (left|right|l|r)"
                          r"(?=\s*(?:[,.;!?]|$)| (?:because|since|as|for|it is|is better|"
                          r"then|this time)\b)|(?:^|[.!?;] )(left|right|l|r) it is\b")


def named_choice(text: str) -> str | None:
    """The group a choice verb, "wins" or "team ..." names in the (normalised) text, None for
    none."""
    team = re.search(r"\bteam (left|right|a|b|1|2)\b", text)
    if team:
        return label_group(team.group(1) if team.group(1) in "ab12" else f"the {team.group(1)}")
    for m in _CHOICE.finditer(text):
        group = label_group(m.group("label").strip())
        if group is None:
            continue
        if re.search(r"\b(?:to|over|than|instead of)\b", m.group("gap") + " "):
            return "b" if group == "a" else "a"  # "preferred it to A"
        if re.search(r"\b(?:not|never)\b", m.group("gap")):
            continue
        return group
    for m in _BARE_CHOICE.finditer(text):
        if not re.search(r"\b(?:not|never)\b(?: \w+){0,2}$", text[: m.start()].rstrip()):
            return "a" if (m.group(1) or m.group(2)) in ("left", "l") else "b"
    for rx in (_WINS, _BARE):
        for m in rx.finditer(text):
            group = label_group(m.group("label").strip())
            if group:
                return group
    return None


# connectors after which the clause before concedes a point ("it was smooth, but it missed")
# and ones that open a conceded clause ("although it fell, it got further")
_COORDINATE = {"but", "yet", "however", "nonetheless", "nevertheless", "still"}
SUBORDINATE = {"although", "though", "even if", "even though", "despite", "while", "whilst",
               "albeit"}
# of those, the ones that only grant a point ("while" may also say "at the same time")
GRANTING = SUBORDINATE - {"while", "whilst"}


def conceded(clauses: list[tuple], groups: list[str | None]) -> dict[int, str]:
    """Clauses that concede a point about the video their main clause is about: before a "but"
    about the same video ("B was smooth, yes, but it missed": the miss is the verdict), or
    opened by "although", "despite", ... ("although the first fell, it got further"). Across
    two videos a "while" compares ("A ran while B hopped"): no concession. ``clauses``: with
    connectors (``text._clauses(..., connectors=True)``), ``groups``: each clause's group.
    The result maps each conceding clause to the connector that makes it one."""
    out: dict[int, str] = {}
    for i, (kind, _, conn, opens) in enumerate(clauses):
        if conn in _COORDINATE and kind in ("contrast", "concede"):
            j = i - 1
            while j >= 0 and groups[j] == groups[i]:
                out.setdefault(j, conn)
                if clauses[j][3]:
                    break
                j -= 1
        elif conn in SUBORDINATE and kind == "contrast":
            # the main clause: the one after, or (within a sentence) the one before, unless a
            # connector, a relative pronoun or a new sentence opens it
            k = i + 1
            while opens and k < len(clauses) and not clauses[k][3] and not clauses[k][2] and \
                    re.match(r"\w+ing\b", clauses[k][1]):
                k += 1  # "although it stopped, leaving a gap, it ...": the concession goes on
            mains = [j for j in ([k] if opens else [i + 1, i - 1]) if 0 <= j < len(clauses)
                     and j not in out and not (j > i and (clauses[j][2] or clauses[j][3] or
                                                          re.match(r"(which|who|that)\b",
                                                                   clauses[j][1])))]
            if any(groups[j] == groups[i] for j in mains):
                out.update({j: conn for j in range(i, k if opens else i + 1)})
    return out


# a video named by what it did ("I went for the slower walker ... the fast one lurched")
BY_PROPERTY = re.compile(r"\bthe (\w+) (?:one|walker|robot|arm|cheetah|video|run|rollout)\b")
CHOSEN_BY_PROPERTY = re.compile(r"\b(?:take|took|chose|choose|picked|pick|went with|went for|"
                                r"prefer|preferred|value|valued) the (\w+) (?:one|walker|robot|arm|cheetah|"
                                r"video|run|rollout)\b")
NOT_PROPERTY = {"other", "first", "second", "left", "right", "chosen", "same", "last", "one",
                "selected", "rejected", "better", "worse", "best", "only", "former", "latter"}


def regroup(st, group: str, clause_group: str, reason: bool):
    """``st`` moved to the label before it; the praise of a reason for the choice stays with
    the clause's own label ("I chose 1 because 2 went backwards")."""
    explicit = 0 if reason and group != clause_group else st.explicit
    return dataclasses.replace(st, group=group, explicit=explicit)


def resolve_groups(st: list, norm: str, task,
                    picked: str | None = None) -> list:
    """Statements about labelled videos, with ``about_other`` set by the chosen group: the one
    a choice names ("I went with B"), else ``picked`` (the group of a clause picking "it", or
    of the first unnegated one with the property the chosen video was named by: "A is calm ...
    I value the calm one more"),
    else the one the text speaks better of (its statements' explicit or preferred-direction
    sentiment; a conceded point counts half), else group "a"."""
    chosen = named_choice(norm) or picked
    if chosen is None and named_groups(norm) == {"a"} and by_letter(norm):
        chosen = "a"
    if chosen is None:
        vote = 0
        for s in st:
            if s.group:
                d = task.feature(s.feature).direction
                sign = (s.explicit or sentiment_sign(s.value, d)) * (0.5 if s.conceded else 1)
                vote += sign if s.group == "a" else -sign
        groups = {s.group for s in st} - {None}
        # one video named by place or order: a tie leaves it the chosen one ("the right arm
        # wasted motion, but it was the only one touching the target")
        chosen = "b" if vote < 0 or (vote == 0 and groups == {"b"}) else "a"
    return [dataclasses.replace(s, about_other=s.group != chosen) if s.group else s for s in st]
