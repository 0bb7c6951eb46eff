"""Statements and the reading of a feature's own name in a clause (step 3 of
``language.offline``): the negators that bear on a cue, a feature named with a magnitude or
evaluation word next to it ("higher velocity", "speed was good"), a feature named as what
matters ("speed is what I care about"), cue matches that say nothing of their feature ("close
to a coin flip", "a steady pace"), and a text that is a bare name ("speed mostly").
"""

from __future__ import annotations

import dataclasses
import re

from predilect_jax.language import cues

# a wish for what the video did not show ("could have been quicker", "I would have liked it
# to open up", "I wish it were smoother")
COUNTERFACTUAL = re.compile(r"\b(?:could|should|might) have been\b|\bwish (?:it|they) "
                            r"(?:was|were|had|would)\b|\b(?:i d|id|would) (?:still |rather |"
                            r"really )?(?:want|like|prefer) it\b|\bwould have (?:liked|preferred|"
                            r"wanted) (?:it|them) to\b|\bwould like it to\b")
# doubt about what one saw, not a negated statement ("it got closer but I am not sure")
HEDGE = re.compile(r"\bnot (really )?(sure|certain|positive)\b|\bno idea\b|\bnot know\b")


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
    conceded: str = ""  # the connector of a clause that concedes a point ("although", "but")
    general: bool = False  # said of robots in general ("a lower speed gives people time")


def _negations(words: list[str], rest: list[str] = (), low: bool = False) -> int:
    """How many negators in ``words`` (the words before a cue and the cue's first word) bear on
    the cue: none before a word that opens another clause ("did not like how jerky it was"),
    and "barely" / "hardly" before "managed" or "made it" ("barely made it halfway") says the
    thing happened, only just: no negation ("barely made progress" is one); "rather than"
    negates like "instead of". ``rest``: the cue's words after its first; ``low``: whether the
    cue says the feature was low, which "barely" / "hardly" only stress ("barely shuffled a
    metre")."""
    words = list(words) + list(rest)
    n = 0
    for i, w in enumerate(words[:len(words) - len(rest) - 1]):
        if w in _SCOPE_END:
            n = 0  # "did not like how jerky it was": the negation is the liking's
        elif w in cues.NEGATORS and not (w in ("barely", "hardly") and (
                low or words[i + 1] == "managed" or words[i + 1: i + 3] == ["made", "it"])):
            n += 1
        elif w == "than" and "rather" in words[max(0, i - 3): i]:
            n += 1  # "a calm hand rather than a flailing one", "I'd rather that than it fall"
        elif w == "before" and i and words[i - 1] in ("ended", "finished", "over", "out"):
            n += 1  # "the clip ended before it reached the dot"
    return n


# praise of a quantity that says it was right, not high: no value for a feature without a
# direction ("at a reasonable speed")
_MODERATE = {"reasonable", "comfortable", "healthy", "respectable", "solid", "decent", "sensible",
             "acceptable", "fine"}
# words that end the scope of a negator before them
_SCOPE_END = {"how", "when", "which", "because", "while", "if", "whether", "what"}


def _name_mentions(clause, task, found, taken, about, explicit, ci) -> list[Statement]:
    """A feature named with a magnitude or evaluation next to it: "higher velocity", "speed
    was good". For an evaluation the value is the good extreme (the high one for features
    without a direction)."""
    out = []
    good = {"good", "great", "nice", "better", "excellent", "decent", "impressive", "reasonable",
            "comfortable", "generous", "healthy", "respectable", "solid", "sensible", "acceptable",
            "fine"}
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
                        if w == "much" and re.match(r" \w+er\b", clause[q.end():]):
                            continue  # "much lower": a degree of the comparative
                        measure = re.match(r" (?:a|an) (\w+)", clause[q.end():])
                        if w == "half" and measure and measure.group(1) in cues.MEASURES:
                            continue  # "half a metre": a measure, not half the quantity
                        if w in ("more", "less", "much") and q.end() < m.start() and \
                                clause[q.end(): m.start()].strip():
                            continue  # "a more deliberate velocity profile": the adjective's
                        if q.end() <= m.start() and q.start() >= lo_at:
                            hits.append((m.start() - q.end(), higher, w, q.start()))
                        elif q.start() >= m.end() and q.end() <= hi_at:
                            hits.append((q.start() - m.end(), higher, w, q.start()))
            if not hits:
                break
            hits.sort()
            if len(hits) > 1 and hits[1][0] == hits[0][0] and hits[1][1] != hits[0][1]:
                break
            word = hits[0][2]
            hit_hi = hits[0][1]
            if word in _MODERATE and not f.direction:
                break  # "a reasonable speed": neither fast nor slow
            if word in good or word in bad:
                ok = word in good
                value = ("high" if f.direction >= 0 else "low") if ok else (
                    "low" if f.direction >= 0 else "high")
                expl = 1 if ok else -1
            else:
                value, expl = ("high" if hit_hi else "low"), explicit
            before = clause[: m.start()].split()[-6:]
            if hits[0][3] < m.start() and word in cues.NEGATORS:
                before = [w for w in before if w != word]  # "zero forward displacement": low
            if _negations(before + [alias.split()[0]]) % 2:
                value = "low" if value == "high" else "high"
            if hits[0][3] > m.end() and re.search(r"\b(?:not|never|hardly|barely)\b",
                                                  clause[m.end(): hits[0][3]]):
                # "speed was not great": the judgement and the value both turn
                value = "low" if value == "high" else "high"
                expl = -expl if word in good or word in bad else expl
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


# a feature named as what matters ("speed is what I care about", "I value a small error")
_PRIORITY = (r"(?:is|was) (?:what i (?:care|cared) (?:most )?about|what matters|my (?:main |top )?"
             r"priority|the priority|what i value|all that matters)|matters (?:most|more)")
_PRIORITY_BEFORE = r"\bi (?:care|cared) (?:most |mainly |mostly )?about (?:the )?"


def priority(clause: str, task, found: set, ci: int) -> list[Statement]:
    """A feature named as what matters to the writer: the writer's preference, its good
    extreme (the high one for features without a direction), explicitly good."""
    out = []
    for f in task.features:
        if f.name in found:
            continue
        for alias in sorted({_spelt(a) for a in (f.name, *f.synonyms)}, key=len, reverse=True):
            a = re.escape(alias)
            m = re.search(r"\b" + a + r"s? (?:" + _PRIORITY + ")", clause) or re.search(
                _PRIORITY_BEFORE + a + r"s?\b", clause)
            if m:
                out.append(Statement(f.name, "low" if f.direction < 0 else "high", False, 1,
                                     ci, m.start(), len(alias)))
                break
    return out


_MOTION = r"(?:pace|clip|progress|gallop|speed|velocity|rhythm|rate|advance|cadence|forward)"
# "its progress was steadier": the steadiness of another feature's quantity
_MOTION_WAS = re.compile(r"\b" + _MOTION + r" (?:was|is|looked|looks|seemed|stayed|remained) "
                         r"(?:\w+ )?$|\b(?:moved|moves|walked|walks|ran|runs|advanced|advances|"
                         r"progressed|went|goes|marched|trotted|jogged) $")
# a cue word that here judges the choice or qualifies another feature's noun
_NOT_A_CUE = re.compile(r"(?:\w+ ){0,3}?close to (?:a |an |the )?(?:coin|toss|tie|draw|call|"
                        r"arbitrary|random|identical|equal|even|same|impossible|perfect|nothing|"
                        r"zero|none|minimum|minimal|optimal|ideal|textbook|natural|normal)\b|"
                        r"far (?:too|more|less|much|\w+er)\b|lost (?:some |a little |a bit of |"
                        r"more |much )?time\b|r[au]ns? out\b(?! of road)|flip\w* (?:a )?coin\b|"
                        r"exactly (?:a|an)\b|lost (?:my |all |his |her )?patience\b|"
                        r"(?:about|around|round) the bush\b|(?<=\bso )respect\b|"
                        r"(?<=\bsteady )win\w* the race\b|"
                        # "clumsy in their different ways": manners, no obstruction
                        r"in (?:\w+ ){1,2}ways\b|"
                        r"(?:stood|stands?|standing) out\b|(?:near|nearer|close to|towards?) the "
                        r"(?:end|start|beginning|middle)\b(?! of the (?:corridor|hall))|"
                        r"within (?:a |an |the )?(?:few|couple|second|seconds|minute|minutes|"
                        r"moment|bit)\b|(?:went|go\w*) over (?:the|a|an|it|there)\b")
# a posture aimed at, not held ("legs flailing wildly just to keep balance")
_BALANCE = re.compile(r"(?:keep\w* |kept )?(?:its )?balance|balanced|upright|stay\w* up|standing")
_PURPOSE = re.compile(r"\b(?:just|only|order|\w+ing(?: \w+){0,3}?) to (?:keep |stay |remain )?$")
# a place after a slow pace: where the pace was kept ("a slow, deliberate pace through the
# crowd", "slowed down near the people"), not how close it came ("full speed through the
# crowd" still is)
_PLACE = re.compile(r"(?:through|thru|near|among|close to|between)\b")
_PACE_BEFORE = re.compile(r"\b(?:slow\w*|low|lower|measured|deliberate\w*|leisurely|steady|"
                          r"steadily)(?: \w+){0,2}? $")
# "stopped right on the mark": where it ended, not how fast it went
_STRAIGHT_WAY = re.compile(r" (?:away|off|to|ahead|for|into|at|down|across|there|line|back)\b")
# words before "race" / "running" that make it a noun or a manner ("the whole race", "clean
# running")
_MANNER = {"the", "a", "whole", "this", "that", "smooth", "clean", "tidy", "efficient", "fluid",
           "steady", "nice", "good", "calm", "relaxed", "easy", "graceful", "elegant",
           "smoother", "cleaner", "steadier", "calmer"}
# words before "run" / "runs" that make it one of the videos
_VIDEO_RUN = {"chosen", "other", "rejected", "both", "either", "neither", "each", "first",
              "second", "winning", "losing", "selected", "preferred", "my", "two", "last",
              "these", "those", "left", "right", "better", "worse", "previous", "earlier",
              "later", "test", "training", "evaluation", "every", "single", "whole"}
_WHERE_STOPPED = re.compile(r"(?:stopp\w*|stops?|halt\w*) (?:right |just |well |very |"
                            r"(?:about |around |maybe )?a (?:\w+ ){1,3}?|\w+ly )?"
                            r"(?:on|at|short|shy|near|before|beside|next|partway|halfway)\b|"
                            # "stalls a couple of metres short" (but "stalled halfway": slow)
                            r"stall\w* (?:right |just |well |(?:about |around |maybe )?"
                            r"a (?:\w+ ){1,3}?)?(?:short|shy|near|before)\b|"
                            r"(?:stopp\w*|stops?|halt\w*|stall\w*) (?:(?!for )\S+ ){0,4}?(?:short|shy)\b"
                            r"(?! while| time| moment| bit| pause| spell| period)|"
                            # "stalled about halfway down the corridor", "stopped 1.5 m from it"
                            r"stall\w* (?:about |around |roughly )?halfway (?:down|along|across|"
                            r"through|to)\b|(?:stopp\w*|stops?|halt\w*|stall\w*) (?:about |around |"
                            r"roughly |maybe |perhaps )?[\d.]+ ?(?:m|cm|metres?|meters?|feet|ft)? "
                            r"(?:from|away)\b")


def before_word(clause: str, m: re.Match) -> str:
    """The word before the match ``m`` in ``clause`` ("" for none)."""
    return (clause[: m.start()].split()[-1:] or [""])[0]


def not_a_cue(clause: str, m: re.Match) -> bool:
    """Whether the cue matched at ``m`` is here no statement of its feature: a verdict ("close
    to a coin flip"), the manner of another feature's quantity ("a steady pace", "its progress
    was steadier", "moved steadily"), a degree ("far too much", "by far"), lost time, or where
    the robot stopped ("stopped right on the mark")."""
    if _NOT_A_CUE.match(clause, m.start()):
        return True
    if _PLACE.match(m.group(0)) and _PACE_BEFORE.search(clause[: m.start()]):
        return True  # "a measured pace through the crowd": where, not how close
    if _BALANCE.match(m.group(0)) and _PURPOSE.search(clause[: m.start()]):
        return True  # "flailing its legs to stay balanced": an aim, not a posture
    if m.group(0).endswith(" going") and (len(m.group(0).split()) > 2 or before_word(
            clause, m) in ("before", "to")):
        # "gets where it is going" (words in the phrase's gap); "scrabbles in place before
        # getting going", "slow to get going": slow
        return True
    if " " in m.group(0):
        return False
    before = clause[: m.start()]
    prev = before.split()[-1:]
    if m.group(0) in ("race", "run", "running", "stalls", "stall") and prev and prev[0] in _MANNER:
        return True  # "the whole race", "smooth running": a noun, no speed
    if m.group(0) in ("run", "runs") and prev and prev[0] in _VIDEO_RUN and not (
            prev[0] in ("left", "right") and not before.strip().count(" ")):
        # (but a clause-opening "Left runs, right crawls" names a video by its side)
        return True  # "the chosen run", "both runs look identical": the videos
    if m.group(0) == "straight" and _STRAIGHT_WAY.match(clause, m.end()):
        return True  # "fell flat straight away", "went straight to": no posture
    if m.group(0).startswith("stead") and re.match(r"\w* " + _MOTION + r"\b", clause[m.start():]):
        return True  # "a steady pace": the manner of the pace (a cue "steady pace" still counts)
    return bool(_WHERE_STOPPED.match(clause, m.start()) or m.group(0).startswith("stead")
                and _MOTION_WAS.search(before) or m.group(0) == "far" and before.endswith("by "))


def _said(st: Statement, clauses: list[tuple[str, str]]) -> str:
    """The text of ``st``'s clause from where its cue starts."""
    return clauses[st.clause][1][st.position:]


def safety_of_pace(out: list[Statement], clauses: list[tuple[str, str]], task) -> list[Statement]:
    """``out`` less a "safe" / "safer" that only says a slow pace was the safe one ("slower =
    safer", "a slower, more deliberate pace ... the safer of the two"): a statement of slowness
    earlier in the same clause, or in one of the two before it with no contrast between."""
    def cue(st):  # the bare word: a name ("a safe distance") is no such remark
        return (_said(st, clauses).split() or [""])[0]
    slow = [st for st in out if task.feature(st.feature).direction == 0 and st.value == "low"
            and not st.about_other]
    def before(o, st):  # ``o`` said shortly before ``st``, with no contrast between
        return o.clause == st.clause and o.position < st.position or \
            st.clause - 2 <= o.clause < st.clause and not any(
                clauses[c][0] in ("contrast", "concede") for c in range(o.clause + 1, st.clause + 1))
    return [st for st in out if not (cue(st) in ("safe", "safer", "safest", "safely") and not
                                     _said(st, clauses).startswith("safe dist")
                                     and any(before(o, st) for o in slow))]


_AT_FIRST = re.compile(r"\b(?:at first|initially|to begin with|early on|at the start|in the "
                       r"beginning|for the first (?:\w+ )?(?:second|seconds|few|couple|moment|"
                       r"moments|bit|part|stretch|steps?))\b")


def passing_states(out: list[Statement], clauses: list[tuple[str, str]]) -> list[Statement]:
    """``out`` less what a clause says held "at first" ("for the first second") where a later
    clause says the other of the same feature of the same video ("it went backwards at first.
    Ended up well ahead anyway" ends ahead), and less an overshoot where another statement says
    where it ended ("it reached the red thing quicker even tho it overshot a lil")."""
    def held(st):  # the value, as said of the chosen video
        return st.value if not st.about_other else "low" if st.value == "high" else "high"

    def passing(st):  # an overshoot is a way there: where the arm ended says more
        return re.match(r"over ?sho", _said(st, clauses))
    early = {i for i, (_, c) in enumerate(clauses) if _AT_FIRST.search(c)}
    return [st for st in out if not any(
        o.feature == st.feature and held(o) != held(st) and not passing(o) and (
            st.clause in early and o.clause > st.clause or passing(st)) for o in out)]


def end_state(out: list[Statement], clause: str, ci: int) -> list[Statement]:
    """``out`` less the statements of clause ``ci`` that a later one of the same feature after
    "before" / "until" / "eventually" overrides: "overshot the target a couple of times before
    settling on it" ends on the target."""
    for st in [s for s in out if s.clause == ci]:
        if re.search(r"\b(?:before|until|eventually|finally)(?: \w+ly)? $", clause[: st.position]):
            out = [o for o in out if not (o.clause == ci and o.feature == st.feature
                                          and o.position < st.position and o.value != st.value)]
    return out


def sentiment_sign(value: str, direction: int) -> int:
    """+1 where ``value`` of a feature with ``direction`` is the good one, -1 where it is the
    bad one, 0 for a feature without a direction."""
    if direction == 0:
        return 0
    return 1 if (value == "high") == (direction > 0) else -1
