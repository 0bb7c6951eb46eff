"""Whom a clause is about: the chosen option, the other one, or (``None``) whichever the clause
before was about (step 2 of ``language.offline``). Clauses naming the videos by label are
``referents``' concern.
"""

from __future__ import annotations

import re

_VERBS = ("was|is|did|does|do|had|has|went|got|ran|moved|kept|stayed|avoided|hit|reached|"
          "not|never|seemed|looked|made|just|also|then|only|managed|could|would|walked|"
          "collected|picked|stopped|waited|gave|took|came|fell|stood|crashed|bumped|missed")
_COMPARED = re.compile(r"\b(than|like|unlike|as|compared to|compared with|vs|versus|outran|before|"
                       r"ahead of|"
                       r"outpaced|outpaces|out paces|out paced|outperformed|overtook|beat) "
                       r"(in |with |for |on )?((the|that) (second|rejected|first|alternative)|"
                       r"((the|that) )?other)( one| video| robot| option| clip| run| rollout)?\b|"
                       r"\b(than|like|unlike|as|compared to|vs|versus) (b|option b|video b)\b|"
                       r"\b(versus|vs|against) [\w. ]{0,20}?for (the|that) other( one| video| robot)?\b|"
                       r"\b(half|twice|double|triple|fraction|third|quarter|times)( that| the "
                       r"\w+(?: \w+)?)? of (the|that) "
                       r"(other|second|rejected|first)( one| video| robot| option| clip| run)?\b|"
                       r"\bout (?:ran|run|runs|running|paced|paces|walked|distanced|performed) "
                       r"(?:the|that) other( one| video| robot| option| clip| run)?\b")


_DENIED_OTHERS = re.compile(r"(\b(?:without|none of|no|not|never|less|fewer)\b.*?)"
                            r"(?:\b(?:that |which )?the other(?: one| robot| video)? "
                            r"(?:did|had|does|has|showed|made)\b|\b(?:of|in|from|seen in|shown by) "
                            r"(?:the|that) (?:other|rejected|alternative)(?: one| robot| video| clip|"
                            r" run)?\b)")


def about_other(clause: str) -> bool | None:
    """True for a clause about the other option ("the other one hit people", "because other
    was flailing"), False for one about the chosen option ("it was faster than the other
    one"), None where the clause does not say."""
    clause = _COMPARED.sub(" ", clause)  # "faster than the other one" is about the chosen one
    # "without all the kicking the other one did": the other's doing, denied of this one
    clause = _DENIED_OTHERS.sub(r"\1", clause)
    if re.match(r"\s*(option |video |robot )?b\b", clause):
        return True
    if re.match(r"\s*(option |video |robot )a\b|\s*a\s*$|\s*a (" + _VERBS + r")\b", clause):
        return False
    # "it got to the target, which the other one never managed": the relative clause does
    # not name the subject
    clause = re.split(r"(?<=\w) (?:which|that the|who)\b", clause)[0]
    if re.search(r"\b(the|that) (other|second|rejected|alternative|first|loser|losing)\b"
                 r"(?! (?:time|few|half|couple|place|try|attempt|steps?|seconds?|minutes?|way|"
                 r"direction|side|end|lane|"
                 r"moments?|bit|part|lap|hurdle|corner|bend|stretch|metres?|meters?))|"
                 r"\b(other|another) "
                 r"(one|video|robot|bot|option|clip|alternative|agent|arm|walker|cheetah|run|"
                 r"rollout|trial)\b|"
                 r"^\s*(?:because |since |cause |and |but )?other\b|"
                 r"\b(option|video|clip) (b)\b|\bthe (left|right) one\b|\bthe others\b|"
                 r"\bthe one (?:i|we) (?:did not|never|would not) (?:pick|choose|chose|prefer|"
                 r"select|go with|like)\b|\bthe one i rejected\b", clause):
        return True
    if re.search(r"\b(it|this one|this robot|this video|mine|option a|video a|the chosen|"
                 r"the one i (chose|picked|preferred)|the selected)\b", head(clause)):
        return False
    return None


def head(clause: str) -> str:
    """The clause up to its first subordinate part: "it" in "further than where it started",
    "never found it" or "spun like it had lost its mind" is not the clause's subject."""
    part = re.split(r"\b(than|where|when|until|unless|whereas|so that|like|as if|as though)\b",
                    clause)[0]
    return re.sub(r"\b(found|reach\w*|hit|touch\w*|made|make|get|got|did|do|grant|give|gave) it\b",
                  " ", part)  # ("I'll grant it that": no subject)


def pronoun_subject(clause: str) -> bool:
    """Whether the clause's subject is a bare "it" ("it hit people"), which names whichever
    option the sentence was about."""
    return bool(re.match(r"\s*(\w+ ){0,1}(it|its)\b", clause)) and not STRONG_SELF.search(clause)


# a clause that ends naming the other option, so that a "which" after it is about that option
ENDS_WITH_OTHER = re.compile(r"\b(?:the|that) other(?: one| video| robot| clip)?\s*$|"
                             r"\bthan other(?: one)?\s*$")
# "... than other which not moved at all": what follows the "which" is about the other option
# and "... further than the one that stood still": what follows "the one" is the other's
OTHER_WHICH = re.compile(r"\bother(?: one| video| robot| clip)? (?:which|who|that)\b|"
                         r"\b(?:than|unlike) the one\b(?! i (?:chose|picked))")
STRONG_SELF = re.compile(r"\b(this one|this robot|this video|mine|the chosen|the selected|"
                         r"the one i (chose|picked|preferred))\b")
# a clause that opens with its verb: it has no subject of its own
NO_SUBJECT = re.compile(r"(?:kept|keeps|kept on|went|fell|falls|crashed|crashes|hit|hits|ran|runs|"
                        r"stumbled|tripped|bumped|missed|flailed|wobbled|spun|got|gets|ended|"
                        r"ends|then|also|nearly|almost|barely|still|did|does|never|was|is)\b")
# a clause that only names the other option, as the subject of the one before
JUST_OTHER = re.compile(r"(?:that (?:is |was )?|this (?:is |was )?|it (?:is |was )?|was )?"
                        r"(?:the|that) other(?: one| video| robot| clip)?")
