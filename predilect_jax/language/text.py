"""Text preparation for the offline rules: a task's cue table and vocabulary (``compiled``),
spelling correction against it, and the split of an explanation into clauses with the connector
that joins each to the one before (steps 1 of ``language.offline``).
"""

from __future__ import annotations

import difflib
import re
from functools import lru_cache

from predilect_jax.language import cues
from predilect_jax.language.registry import TaskLanguage


_CONTRACTIONS = [
    (r"\bwon't\b", "will not"), (r"\bcan't\b", "can not"), (r"\bcannot\b", "can not"),
    (r"n't\b", " not"), (r"\bwont\b", "will not"), (r"\bdont\b", "do not"),
    (r"\bdidnt\b", "did not"), (r"\bdoesnt\b", "does not"), (r"\bwasnt\b", "was not"),
    (r"\bisnt\b", "is not"), (r"\bwerent\b", "were not"), (r"\bcouldnt\b", "could not"),
    (r"\bhasnt\b", "has not"), (r"\bhadnt\b", "had not"), (r"\bnever\b", "never"),
    (r"'s\b", ""), (r"'re\b", " are"), (r"'ve\b", " have"), (r"'d\b", " would"),
    (r"'ll\b", " will"), (r"\bw/o\b", "without"), (r"\bw/\b", "with"), (r"&", " and "),
    (r"\bppl\b", "people"), (r"\bu\b", "you"), (r"\bthx\b", "thanks"), (r"\btho\b", "though"),
    (r"\bcuz\b", "because"),
    (r"'?\bcause (?=it|its|i|the|they|this|he|she)\b", "because "), (r"\bcoz\b", "because"),
    (r"\bbc\b", "because"),
    (r"\bb/c\b", "because"),
    # "not once did it fall", "at no point did it touch anyone": it never did
    (r"\b(?:not once|never once|at no point|at no time) (?:did|was|has|had|does|is|were) "
     r"(it|they|this one|the \w+)\b", r"\1 never"), (r"\bnever once\b", "never"),
    (r"\bthru\b", "through"), (r"\blil\b", "little"),
    (r"\bw\b(?= that| the| a| his| her)", "with"), (r"\bvid\b", "video"),
    (r"\bsmth\b", "something"),
    (r"\bid (?=still|rather|want|like|prefer|have|say|never|pick|take|choose)\b", "i would "),
]
# (a point between digits is a decimal one: "stopped about 1.5 m from the target")
_SENTENCE = re.compile(r"[!?\n]+|(?:\.(?!\d))+")
# (emoji end a clause as punctuation does: "it stayed on its feet 🧍 the other one fell")
_SPLIT = re.compile(r"[!?;,:\n()\[\]\u2600-\u27bf\U0001f000-\U0001faff]+|(?:\.(?!\d))+|\s+-\s+|\s+—\s+|"
                    r"\s+(?:lol|lmao|lmfao|(?:ha){2,}h?|(?:he){2,}h?|rofl|smh)(?=\s|$)")
_HUMANS = ("human", "humans", "person", "people", "persons", "pedestrian", "pedestrians",
           "someone", "somebody", "anyone", "anybody", "man", "woman", "men", "women", "guy",
           "guys", "individual", "individuals", "walker", "walkers", "crowd", "folks", "them",
           "anything", "everything", "obstacle", "obstacles", "wall", "walls")
_FILLER = {"the", "a", "an", "was", "were", "is", "it", "its", "to", "of", "in", "on", "at",
           "and", "but", "that", "this", "one", "robot", "video", "very", "really", "so",
           "much", "more", "got", "get", "did", "do", "does", "had", "has", "have", "be",
           "been", "with", "for", "by", "from", "as", "than", "then", "there", "which", "who",
           "i", "me", "my", "you", "we", "they", "he", "she", "just", "quite", "pretty", "bit",
           "lot", "all", "also", "too", "like", "liked", "because", "since", "way", "kept",
           "keep", "keeps", "stayed", "stay", "stays", "remained", "went", "go", "goes",
           "moved", "move", "moves", "managed", "seemed", "seems", "looked", "looks", "felt",
           "almost", "nearly", "both", "each", "every", "some", "any"}


def _phrase_regex(phrase: str) -> str:
    words = phrase.split()
    parts = []
    for w in words:
        if w.endswith("*"):
            parts.append(re.escape(w[:-1]) + r"\w*")
        else:
            parts.append(re.escape(w) + r"(?:s|es|ed|ing)?")
    # filler words may sit between the words of a phrase ("hit the target", "hit a human"),
    # but not a word that undoes it ("got halfway to the star", "reached almost the goal")
    return r"\b" + (r"(?:\s+(?!" + _NO_GAP + r")\w+){0,2}?\s+").join(parts) + r"\b"


_NO_GAP = r"(?:" + "|".join(sorted(set(cues.NEGATORS) | {
    "halfway", "partway", "almost", "nearly"}, key=len, reverse=True)) + r")\b"


@lru_cache(maxsize=None)
def _phrase_compiled(phrase: str) -> re.Pattern:
    """A cue phrase's regex, compiled once: tasks that differ only in their feature names (one
    per labelled line) share their cues' regexes."""
    return re.compile(_phrase_regex(phrase))


@lru_cache(maxsize=64)
def _compiled(task: TaskLanguage):
    """Cue regexes per feature (longest first) and the task's vocabulary for spelling."""
    table = []
    vocab = (set(_FILLER) | set(cues.NEGATORS) | set(cues.INVERTERS) | set(_HUMANS)
             | set(cues.COMMON) | {w for p in cues.HIGHER + cues.LOWER for w in p.split()})
    for group in (cues.OTHER, cues.CONTRAST, cues.JOIN, cues.NEGATIVE, cues.POSITIVE):
        for p in group:
            vocab.update(p.split())
    for f in task.features:
        for value, phrases in (("high", f.high), ("low", f.low)):
            for p in phrases:
                table.append((len(p.replace("*", "")), f.name, value, _phrase_compiled(p)))
                vocab.update(w.rstrip("*") for w in p.split() if len(w.rstrip("*")) > 2)
        # a mention of the feature by name says nothing about its value; names still count as
        # vocabulary for spelling correction
        for alias in (f.name, *f.synonyms):
            vocab.update(alias.split())
    table.sort(key=lambda t: -t[0])
    prefixes = sorted({w[:-1] for f in task.features for p in (*f.high, *f.low)
                       for w in p.split() if w.endswith("*") and len(w) > 4})
    return table, sorted(vocab), tuple(prefixes)


@lru_cache(maxsize=64)
def _targets(task: TaskLanguage) -> tuple[str, ...]:
    """The words a misspelt word may be corrected to: the task's vocabulary less the common
    words that are there only to be left alone ("yes" is no misspelt "eyes", nor "stable" a
    misspelt "table")."""
    _, vocab, _ = _compiled(task)
    used = set()
    for f in task.features:
        for p in (*f.high, *f.low, f.name, *f.synonyms):
            used.update(w.rstrip("*") for w in p.split())
    return tuple(w for w in vocab if w not in cues.COMMON or w in used)


@lru_cache(maxsize=8192)
def _correct(word: str, vocab: tuple[str, ...], prefixes: tuple[str, ...],
             targets: tuple[str, ...] | None = None) -> str:
    if len(word) < 3 or word in vocab or not word.isalpha():
        return word
    if any(word.startswith(p) for p in prefixes):
        return word  # an inflection of a prefix cue ("falling" for "fall*")
    for suffix in ("s", "es", "ed", "d", "ing", "ly"):
        if word.endswith(suffix) and word[: -len(suffix)] in vocab:
            return word
    for i in range(len(word) - 1):  # two neighbouring letters swapped: "otehr", "teh"
        swapped = word[:i] + word[i + 1] + word[i] + word[i + 2:]
        if swapped != word and swapped in vocab:
            return swapped
    match = difflib.get_close_matches(word, vocab if targets is None else targets, n=1,
                                      cutoff=0.84 if len(word) > 3 else 0.85)
    return match[0] if match else word


def normalise(text: str, vocab: list[str], prefixes: tuple[str, ...] = (),
              targets: tuple[str, ...] | None = None) -> str:
    """``text`` in lower case, contractions expanded, and each word outside ``vocab`` mapped
    to the closest of ``targets`` (default: ``vocab``) where one is close enough."""
    t = " " + text.replace("’", "'").replace("`", "'") + " "
    t = re.sub(r"\b([AB12])'s\b", r"\1 its", t).lower()  # "B's arm": the label stays one
    for pat, rep in _CONTRACTIONS:
        t = re.sub(pat, rep, t)
    t = re.sub(r"(?<=[a-z])[-_](?=[a-z])", " ", t)  # "face-planted", "right-hand"
    t = re.sub(r"(\w)\1{2,}", r"\1\1", t)  # "soooo" -> "soo"
    words = re.findall(r"[a-z]+|[^a-z\s]+", t)
    vocab_t = tuple(vocab)
    return " ".join(_correct(w, vocab_t, prefixes, targets) if w.isalpha() else w for w in words)


# after these words "still" means motionless ("stood still") or is an adverb of the verb after
# it ("I would still want it slower"), not a connector
_STILL_ADJ = re.compile(r"\b(stood|stand\w*|sat|sit\w*|stay\w*|kept|keep\w*|held|hold\w*|"
                        r"remain\w*|lay|lying|completely|totally|perfectly|stock|dead|would|"
                        r"i|we|you|they)\s*$")


# a run-on sentence's second subject: "it ran forward the other one barely moved" is two clauses,
# unless a word before "the other" ties it to the first ("faster than the other one")
_OTHER_SUBJECT = re.compile(r" (?=(?:the|that) other (?:one|robot|video|bot|guy|cheetah|walker|"
                            r"arm|agent|run|clip|option)\b \w)")
_TIES = {"than", "like", "unlike", "as", "to", "from", "with", "over", "of", "vs", "versus",
         "against", "beat", "beats", "outran", "outpaced", "and", "but", "because", "cause",
         "since", "while", "whereas", "when", "behind", "past", "beside", "chose", "picked",
         "prefer", "preferred", "where", "about", "at", "for", "by", "into", "if", "though",
         "although", "then", "or", "nor", "pick", "choose", "select", "selected", "hit", "passed",
         "overtook", "beyond", "toward", "towards", "near", "around", "what", "how", "i", "is",
         "was", "whether", "in", "on", "so", "also", "even", "that", "which", "who",
         "only", "just", "not", "were", "are", "be", "been", "beating", "watched", "saw", "see",
         "both", "all", "under", "after", "before", "until", "do", "did", "does", "whilst"}


# "none of that leg mashing the other one did", "the near-collision the other one had": what
# the other did, named as a thing, not a new subject
_DENIAL = re.compile(r"\b(?:without|none of|less|fewer|over|unlike)\b")


def _new_subject(piece: str) -> list[str]:
    """``piece`` split where a run-on sentence starts a new subject naming the other video."""
    out = []
    for m in _OTHER_SUBJECT.finditer(piece):
        before, after = piece[:m.start()].split(), piece[m.end():].split()
        # (``after`` opens with "the other <noun>"; a verb of its own ends the piece: "the
        # near-collision the other one had" names a thing)
        if len(before) >= 2 and before[-1] not in _TIES and not (
                len(after) in (4, 5) and after[3] in ("did", "had", "does", "has", "was",
                                                      "showed", "made")) and \
                not _DENIAL.search(" ".join(before[-4:])):
            out.append(piece[:m.start()])
            return out + _new_subject(piece[m.end():])
    return out + [piece]


# words that open a clause of its own after "and"
_SUBJECTS = {"it", "its", "this", "that", "the", "i", "we", "they", "he", "she", "a", "an", "you",
             "then", "also", "still", "other", "both", "my", "mine", "there"}


# contrast words that may close the clause they contrast
_TRAILING = ("though", "however")


def _clauses(text: str, connectors: bool = False) -> list[tuple[str, ...]]:
    """(connector kind, clause text): kind "contrast", "concede", "join", "sentence" (the first
    clause of a sentence after the first) or "start"; with ``connectors``, two more items: the
    connector word that opens the clause ("" for none; "though" for one closing it) and whether
    the clause opens its sentence ("although it fell, it got further").

    "concede" is a clause opened by "still" ("fast but still polite"): it holds in spite of
    what came before, a contrast of expectation, not of judgement, so for sentiment it joins
    (a "but" before "still" does not make it a contrast)."""
    out, conns = [], []
    # (piece, whether it opens a sentence): pieces end at any punctuation, sentences at . ! ? ;
    parts = [(p, i == 0) for s in _SENTENCE.split(text)
             for i, p in enumerate(q for piece in _SPLIT.split(s) for q in _new_subject(piece))]
    for sent_i, (sentence, opens) in enumerate(parts):
        pieces = re.split(r"\b(" + "|".join(cues.CONTRAST + ("and", "also", "plus", "then"))
                          + r")\b", sentence)
        merged = [pieces[0]]
        for j in range(1, len(pieces), 2):
            nxt = pieces[j + 1] if j + 1 < len(pieces) else ""
            if pieces[j] == "still" and _STILL_ADJ.search(merged[-1]) or pieces[j] == "and" \
                    and (merged[-1].split()[-1:] == nxt.split()[:1] != [] or len(
                        merged) == 1 and len(merged[0].split()) == 1 and nxt.split()[:1] and
                        nxt.split()[0] not in _SUBJECTS):
                # "stood still" is no connector, nor the "and" of "round and round", nor that
                # of a pair of words opening the sentence ("slow and steady is fine by me")
                merged[-1] += pieces[j] + nxt
            else:
                merged += pieces[j: j + 2]
        pieces = merged
        if pieces[0].strip():
            out.append(("start" if not (sent_i and out) else "sentence" if opens else "join",
                        pieces[0].strip()))
            conns.append(("", opens or not out[:-1]))
        pending = None  # a connector whose clause was empty ("but" in "but still")
        for j in range(1, len(pieces), 2):
            conn, body = pieces[j], pieces[j + 1] if j + 1 < len(pieces) else ""
            if (conn in _TRAILING and not body.strip() and j + 2 >= len(pieces) and out
                    and out[-1][0] != "contrast" and pieces[j - 1].strip()):
                # "kept its distance, a bit slow though": the clause it closes is the contrast
                out[-1] = ("contrast", out[-1][1])
                conns[-1] = (conn, conns[-1][1])
                continue
            kind = ("concede" if conn == "still" else
                    "contrast" if conn in cues.CONTRAST else "join")
            if pending == "contrast" and kind == "join":
                kind = "contrast"
                conn = pending_conn
            if (kind == "concede" and pending is None and out and out[-1][0] == "contrast"
                    and j > 1
                    and len(out[-1][1].split()) <= 3 and body.strip()):
                # "but it still reached it": the subject stays with its clause
                out[-1] = ("concede", out[-1][1] + " " + body.strip())
                continue
            if body.strip():
                out.append((kind, body.strip()))
                conns.append((conn, opens and not pieces[0].strip() and j <= 3))
                pending = None
            else:
                pending, pending_conn = kind, conn
    return [(k, c, *w) for (k, c), w in zip(out, conns)] if connectors else out


# words before "like" that make it the verb ("I like", "did not like"), not a comparison
# ("looked like", "like the other one", "like crazy")
