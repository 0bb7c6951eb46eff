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

import re

_NOUNS = r"(?:one|video|clip|robot|arm|walker|cheetah|agent|option|policy|side|version|run)"
# "the first few seconds", "the first time": an ordinal of time, not a label
_NOT_LABEL = (r"(?!\s+(?:few|time|times|half|part|second|seconds|minute|step|steps|moment|"
              r"bit|couple|try|attempt|place|thing|lap|stride|stretch|meter|metre|phase)\b)")
# a clause opening "a" + verb is the label ("A kept going"), not the article ("a bit slow")
_VERB = (r"(?:\w+ed|was|is|did|does|had|has|got|ran|moved|kept|stayed|went|just|also|then|only|"
         r"never|not|fell|stood|hit|made|took|came|seemed|looked|would|could|simply|clearly|"
         r"actually|barely|spent|stopped|walked|reached|missed|managed|wins|won)\b")
_GROUP_A = re.compile(
    r"\b(?:video|option|robot|walker|arm|cheetah|clip|agent|policy) a\b|"
    r"^a\b(?= " + _VERB + r")|\ba$|"
    r"\b(?:the|that) first\b" + _NOT_LABEL + r"|\bfirst " + _NOUNS + r"\b|"
    r"\b(?:the|that) left(?: hand)?\b|\bon the left\b|\bleft hand\b")
_GROUP_B = re.compile(
    r"\b(?:video|option|robot|walker|arm|cheetah|clip|agent|policy) b\b|\bb\b|"
    r"\b(?:the|that) second\b" + _NOT_LABEL + r"|\bsecond " + _NOUNS + r"\b|"
    r"\bthe right(?: hand)? " + _NOUNS + r"|\bon the right\b|\bright hand\b")
_ORDINAL = re.compile(r"\b(?:the|that) (?:first|second)\b" + _NOT_LABEL + r"|\b(?:first|second) "
                      + _NOUNS + r"\b|\bthe (?:left|right)(?: hand)? " + _NOUNS + r"|\bthe left\b"
                      r"|\bon the (?:left|right)\b|\b(?:left|right) hand\b")
# a label after these is the one compared with, not the clause's subject
_COMPARED = re.compile(r"\b(?:than|unlike|compared to|compared with|vs|versus|like|over|as) "
                       r"(?:video |option |robot )?(?:the |that )?(?:first|second|left|right"
                       r"|a|b)\b(?: hand)?(?: " + _NOUNS + r")?")
_OTHER = re.compile(r"\b(?:the|that) other\b|\b(?:other|another) " + _NOUNS + r"\b")
_CHOICE = re.compile(r"\b(?:chose|choose|chosen|picked|pick|preferred|prefer|went with|"
                     r"went for|go with|going with|take|voted for|selected|select)\b"
                     r"(?P<gap>[^.;!?]{0,40}?)(?P<label>\b(?:video |option |robot )?(?:a|b)$|"
                     r"(?:video |option |robot )?\b(?:a|b)\b(?= because| since| as | for |"
                     r" over| to |\s*[,.;]|$)|\b(?:the|that) (?:first|second)\b" + _NOT_LABEL +
                     r"|\bthe (?:left|right)(?: hand)? " + _NOUNS + r"|\bon the (?:left|right)"
                     r"|\b(?:first|second) " + _NOUNS + r")")
_WINS = re.compile(r"(?P<label>\b(?:video |option |robot )?\b(?:a|b)|\b(?:the )?(?:first|second)"
                   r"(?: " + _NOUNS + r")?|\bthe (?:left|right)(?: hand)? " + _NOUNS + r")"
                   r" (?:wins|won|is the winner|was the winner|takes it|is my pick|"
                   r"was my pick|gets my vote)\b")


def label_group(label: str) -> str | None:
    """The group ("a" or "b") a label names, None for none."""
    if _GROUP_A.search(label):
        return "a"
    if _GROUP_B.search(label):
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


def uses_labels(text: str) -> bool:
    """Whether the (normalised) text names the videos by label."""
    return any(clause_group(c.strip(), None) for c in re.split(r"[.;!?,]", text))


def by_letter(text: str) -> bool:
    """Whether the labels of the (normalised) text are letters only ("A", "video B"): a text
    naming one video by letter means the chosen one by "A", the other by "B", whatever it
    says of it ("A was too close to the man")."""
    return not _ORDINAL.search(_COMPARED.sub(" ", text))


def named_choice(text: str) -> str | None:
    """The group a choice verb or "wins" names in the (normalised) text, None for none."""
    for m in _CHOICE.finditer(text):
        group = label_group(m.group("label").strip())
        if group is None:
            continue
        if re.search(r"\b(?:to|over|than|instead of)\b", m.group("gap") + " "):
            return "b" if group == "a" else "a"  # "preferred it to A"
        if re.search(r"\b(?:not|never)\b", m.group("gap")):
            continue
        return group
    for m in _WINS.finditer(text):
        group = label_group(m.group("label").strip())
        if group:
            return group
    return None
