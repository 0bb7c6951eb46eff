"""docs/language.md's score tables and the few sentences that quote scores (``language-summary``,
``language-round9-reading``), made from the recorded ``predilect llm-eval --json`` outputs.

Every file is ``experiments/results/language-eval/NAME-COMMIT.json``: the offline rules of
commit COMMIT on the data set NAME (one file of ``experiments/language/``, or a set's files
joined), recorded by ``experiments/language_eval_outputs.sh``. A row over a whole set reads its
file's top level, a task's row its ``per_task`` entry, a part's row the part's own file.
Loaded by ``tools/doc_tables.py`` (standard library only).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

DOCS = ("docs/language.md",)
RESULTS = Path("experiments/results/language-eval")
TASKS = ("halfcheetah", "reacher", "social_nav", "walker2d")
HEAD7 = ("| {first} | items | feature accuracy | false positives | sentiment | magnitude | "
         "exact triples | exact items |\n|---|---|---|---|---|---|---|---|")
# Not a measurement of this project: GPT-4's scores in the PREDILECT paper's Table 4 (feature
# accuracy, false positives, sentiment, magnitude, in percent).
GPT4_FOUR = (85.71, 11.54, 77.14, 80.00)
GPT4 = ("| paper's GPT-4 (Table 4) | - | " + " | ".join(f"{v:.2f}%" for v in GPT4_FOUR)
        + " | - | - |")
METRICS = ("feature_accuracy", "feature_false_positive_rate", "sentiment_accuracy",
           "magnitude_accuracy", "exact_triple_recall", "exact_item_accuracy")


def scores(root: Path, name: str, commit: str, task: str | None = None) -> dict:
    """The recorded scores of ``name`` under the rules of ``commit`` (of one task: ``task``)."""
    s = json.loads((root / RESULTS / f"{name}-{commit}.json").read_text())
    return s["per_task"][task] if task else s


def _pct(v: float | None) -> str:
    return "-" if v is None else f"{100 * v:.2f}%"


def row7(label: str, s: dict, bold: str = "") -> str:
    """A row of the seven-column tables, as ``llm-eval`` prints it. ``bold``: "label" (the
    label only) or "row" (the label and the four measures the aims are set on)."""
    cells = [_pct(s[m]) for m in METRICS]
    if bold == "row":
        cells[:4] = [f"**{c}**" for c in cells[:4]]
    if bold:
        label = f"**{label}**"
    return f"| {label} | {s['items']} | " + " | ".join(cells) + " |"


def four(s: dict, decimals: int = 1) -> str:
    """feature accuracy / false positives / sentiment / magnitude, in percent."""
    return " / ".join(f"{100 * s[m]:.{decimals}f}" for m in METRICS[:4])


def _set_rows(root: Path, name: str, commit: str, label: str, parts: dict[str, str]) -> list:
    """A held-out set under one commit's rules: the whole set (bold), each task, each part."""
    whole = scores(root, name, commit)
    if whole["skipped"]:
        label = label[:-1] + f"; {whole['lines']} scored, {whole['skipped']} skipped)"
    rows = [row7(label, whole, "row")]
    rows += [row7(t, scores(root, name, commit, t)) for t in TASKS]
    rows += [row7(f"{p} ({who})", scores(root, f"{name}-{p}", commit)) for p, who in parts.items()]
    return rows


HELDOUT = {"part-a": "crowd workers", "part-b": "researchers", "part-c": "museum visitors"}
HELDOUT2 = {"part-d": "crowd workers", "part-e": "researchers", "part-f": "festival visitors"}
HELDOUT3 = {"part-g": "older adults", "part-h": "high-school students",
            "part-i": "designers, animators, dancers"}
HELDOUT4 = {"part-j": "the public at large", "part-k": "engineers and scientists",
            "part-l": "phone answers"}
HELDOUT5 = {"part-m": "adults online", "part-n": "technical professionals",
            "part-o": "tiring lab participants"}


def language_blind(root: Path) -> str:
    """The blind dev and test splits before (568ce8a) and after (189b72a) the tuning on dev."""
    before, after = "568ce8a", "189b72a"
    return "\n".join([
        HEAD7.format(first="split, rules"),
        row7("dev, before tuning", scores(root, "blind-dev", before)),
        row7("dev, after (tuned on it)", scores(root, "blind-dev", after)),
        row7("test, before tuning", scores(root, "blind-test", before), "label"),
        row7("test, after", scores(root, "blind-test", after), "row"),
        GPT4])


def _files(root: Path, rows: list[tuple[str, str, str]], after: str, items: bool) -> str:
    """Development files before and after a round: (label, name, commit before) per row."""
    head = "| file | items | before | after |" if items else "| file | before | after |"
    lines = [head, "|---|" + "---|" * (3 if items else 2)]
    for label, name, before in rows:
        b, a = scores(root, name, before), scores(root, name, after)
        n = f" {a['items']} |" if items else ""
        lines.append(f"| {label} |{n} {four(b)} | {four(a)} |")
    return "\n".join(lines)


FILES2 = (("blind dev", "blind-dev"), ("blind test", "blind-test"), ("dev-d", "dev-d"),
          ("dev-e", "dev-e"), ("dev-f", "dev-f"))
OWN = (("labelled", "labelled"), ("fresh", "fresh"), ("paper examples", "paper-examples"))


def language_round2_files(root: Path) -> str:
    """The second round: every development file before (153bba6) and after (031b7d8)."""
    rows = [(label, name, "153bba6") for label, name in FILES2 + OWN[:1]]
    return _files(root, rows, "031b7d8", items=False)


def language_round2_heldout(root: Path) -> str:
    """The held-out set's first scoring, rules of 031b7d8."""
    return "\n".join([HEAD7.format(first="set")]
                     + _set_rows(root, "heldout", "031b7d8", "held out, all", HELDOUT) + [GPT4])


def language_round3_files(root: Path) -> str:
    """The third round: every development file before (3bfd561) and after (f52821b)."""
    rows = [(label, name, "3bfd561") for label, name in FILES2
            + (('dev-g (blind first scoring in the "before" column)', "dev-g"),) + OWN]
    return _files(root, rows, "f52821b", items=True)


def language_round3_heldout(root: Path) -> str:
    """The held-out set's second scoring, rules of f52821b."""
    return "\n".join([HEAD7.format(first="set")]
                     + _set_rows(root, "heldout", "f52821b", "held out, all", HELDOUT))


def language_round4_files(root: Path) -> str:
    """The fourth round: every development file before (b58da16) and after (4dbfdd5)."""
    new = tuple((f'{f} (blind first scoring in "before")', f) for f in ("dev-h", "dev-i", "dev-j"))
    rows = [(label, name, "b58da16") for label, name in FILES2 + (("dev-g", "dev-g"),) + new
            + OWN]
    return _files(root, rows, "4dbfdd5", items=True)


def language_round4_heldout(root: Path) -> str:
    """heldout-2's first scoring and heldout's third, rules of 4dbfdd5."""
    return "\n".join(
        [HEAD7.format(first="set")]
        + _set_rows(root, "heldout-2", "4dbfdd5", "heldout-2, all (first scoring)", HELDOUT2)
        + _set_rows(root, "heldout", "4dbfdd5", "heldout, all (third scoring)", HELDOUT)
        + [GPT4])


def language_round5_heldout(root: Path) -> str:
    """heldout-2's second scoring, rules of d56e036."""
    return "\n".join([HEAD7.format(first="set")] + _set_rows(
        root, "heldout-2", "d56e036", "heldout-2, all (second scoring)", HELDOUT2))


def language_round6_files(root: Path) -> str:
    """The sixth round: every development file before (f2a7eee; dev-q to dev-s at add489e,
    their first scoring) and after (a735bd8)."""
    early = FILES2 + (("dev-g", "dev-g"),) + tuple((f, f) for f in (
        "dev-h", "dev-i", "dev-j", "dev-k", "dev-l"))
    rows = [(label, name, "f2a7eee") for label, name in early]
    rows.append(('dev-m (first scoring in "before")', "dev-m", "f2a7eee"))
    rows += [(f"{f} (first scoring)", f, "f2a7eee") for f in ("dev-n", "dev-o", "dev-p")]
    rows += [(f"{f} (first scoring)", f, "add489e") for f in ("dev-q", "dev-r", "dev-s")]
    rows += [(label, name, "f2a7eee") for label, name in OWN]
    return _files(root, rows, "a735bd8", items=True)


def language_round6_heldout(root: Path) -> str:
    """heldout-3's first scoring, rules of a735bd8."""
    return "\n".join([HEAD7.format(first="set")] + _set_rows(
        root, "heldout-3", "a735bd8", "heldout-3, all (first scoring)", HELDOUT3) + [GPT4])


def language_round7_heldout(root: Path) -> str:
    """heldout-4's first scoring, heldout-3's second and heldout-2's third, rules of 5c08cab."""
    c = "5c08cab"
    return "\n".join(
        [HEAD7.format(first="set")]
        + _set_rows(root, "heldout-4", c, "heldout-4, all (first scoring)", HELDOUT4)
        + [row7("heldout-3, all (second scoring)", scores(root, "heldout-3", c)),
           row7("heldout-2, all (third scoring)", scores(root, "heldout-2", c)), GPT4])


def language_round8_heldout(root: Path) -> str:
    """heldout-5's first scoring, heldout-4's second and heldout-3's third, rules of e19c653."""
    c = "e19c653"
    return "\n".join(
        [HEAD7.format(first="set")]
        + _set_rows(root, "heldout-5", c, "heldout-5, all (first scoring)", HELDOUT5)
        + [row7("heldout-4, all (second scoring)", scores(root, "heldout-4", c)),
           row7("heldout-3, all (third scoring)", scores(root, "heldout-3", c))])


NINTH = (("first", "eighth round", "5bbd230"), ("second", "ninth round", "0112b55"),
         ("third", "review fixes", "31214b0"))


def language_round9_heldout(root: Path) -> str:
    """heldout-6 and heldout-7 with the eighth round's rules (5bbd230), the ninth's (0112b55)
    and the shipped rules after the review fixes (31214b0); both sets joined at 31214b0."""
    lines = [HEAD7.format(first="set, rules")]
    order = [(n, k) for n in ("heldout-6", "heldout-7") for k in NINTH[:2]]
    order += [(n, NINTH[2]) for n in ("heldout-6", "heldout-7")]
    for name, (scoring, rules, c) in order:
        bold = "row" if scoring == "second" or (name, scoring) == ("heldout-7", "third") else ""
        lines.append(row7(f"{name}, {scoring} scoring, {rules} ({c})", scores(root, name, c),
                          bold))
    lines += [row7("both, third scoring", scores(root, "heldout-6-7", "31214b0")), GPT4]
    return "\n".join(lines)


def language_round9_tasks(root: Path) -> str:
    """heldout-6 and heldout-7 per task, first (5bbd230) and second (0112b55) scoring."""
    cols = [(name, scoring, c) for name in ("heldout-6", "heldout-7")
            for scoring, _, c in NINTH[:2]]
    lines = ["| task | " + " | ".join(f"{n}, {s}" for n, s, _ in cols) + " |",
             "|---|" + "---|" * len(cols)]
    for t in TASKS:
        lines.append(f"| {t} | " + " | ".join(four(scores(root, n, c, t)) for n, _, c in cols)
                     + " |")
    return "\n".join(lines)


def language_blind_tasks(root: Path) -> str:
    """The blind test split per task after the tuning (189b72a)."""
    return "\n".join([HEAD7.format(first="test, after, per task")]
                      + [row7(t, scores(root, "blind-test", "189b72a", t)) for t in TASKS])


def language_round5_files(root: Path) -> str:
    """dev-k and dev-l: their first scoring, unread (4dbfdd5), and after the round (d56e036)."""
    rows = [(f'{f} (first scoring in "before")', f, "4dbfdd5") for f in ("dev-k", "dev-l")]
    return _files(root, rows, "d56e036", items=True)


def language_round7_files(root: Path) -> str:
    """The seventh round: dev-t to dev-v's first scoring and dev-h to dev-j, with the sixth
    round's rules (a735bd8), and after (5c08cab)."""
    rows = [(f'{f} (first scoring in "before")', f, "a735bd8")
            for f in ("dev-t", "dev-u", "dev-v")]
    rows += [(f, f, "a735bd8") for f in ("dev-h", "dev-i", "dev-j")]
    return _files(root, rows, "5c08cab", items=True)


def language_round8_files(root: Path) -> str:
    """The eighth round: dev-w to dev-y's first scoring (f4d0be7), the other files that moved
    at their last recorded rules (5c08cab, a735bd8), and after (e19c653)."""
    rows = [(f'{f} (first scoring, f4d0be7, in "before")', f, "f4d0be7")
            for f in ("dev-w", "dev-x", "dev-y")]
    rows += [(f'{f} ("before": {c})', f, c) for f, c in (
        ("dev-i", "5c08cab"), ("dev-j", "5c08cab"), ("dev-n", "a735bd8"))]
    return _files(root, rows, "e19c653", items=True)


def language_round9_files(root: Path) -> str:
    """The ninth round's development text with the eighth round's rules (5bbd230) and the
    shipped ones (31214b0): the five former held-out sets, every blind/ file, the own sets."""
    rows = [("the five former held-out sets (`heldout-1-5`)", "heldout-1-5", None),
            ("the same, social navigation only", "heldout-1-5", "social_nav"),
            ("every `blind/` file (`blind-all`)", "blind-all", None),
            ("labelled", "labelled", None), ("fresh", "fresh", None),
            ("blind test", "blind-test", None)]
    lines = ["| files | items | eighth round (5bbd230) | shipped rules (31214b0) |",
             "|---|---|---|---|"]
    for label, name, task in rows:
        b, a = scores(root, name, "5bbd230", task), scores(root, name, "31214b0", task)
        lines.append(f"| {label} | {a['items']} | {four(b, 2)} | {four(a, 2)} |")
    return "\n".join(lines)


PARTS9 = (("heldout-6", "p", "public online"), ("heldout-6", "q", "lab study"),
          ("heldout-6", "r", "people beside machines"), ("heldout-6", "s", "second language"),
          ("heldout-6", "t", "gamers, coaches, pet owners"),
          ("heldout-7", "u", "technical professionals"), ("heldout-7", "v", "crowd workers"),
          ("heldout-7", "w", "researchers"), ("heldout-7", "x", "museum visitors"),
          ("heldout-7", "y", "adults online"))


def language_round9_parts(root: Path) -> str:
    """heldout-6 and heldout-7 per file, second scoring (0112b55)."""
    return "\n".join([HEAD7.format(first="file, second scoring")] + [
        row7(f"{s}/part-{p} ({who})", scores(root, f"{s}-part-{p}", "0112b55"))
        for s, p, who in PARTS9])


AIM = 95.0  # the aim for feature accuracy on unseen text, in percent (the language issue)
# The first scoring of every held-out set written since the sixth round: (set, rules).
FIRSTS = (("heldout-3", "a735bd8"), ("heldout-4", "5c08cab"), ("heldout-5", "e19c653"),
          ("heldout-6", "5bbd230"), ("heldout-7", "5bbd230"))


def language_summary(root: Path) -> str:
    """The page's opening sentences: heldout-6 and heldout-7 under the shipped rules (31214b0)
    beside the paper's GPT-4, the first scorings since the sixth round, the weak parts."""
    six, seven = scores(root, "heldout-6", "31214b0"), scores(root, "heldout-7", "31214b0")
    both = {m: f"{100 * six[m]:.1f}% and {100 * seven[m]:.1f}%" for m in METRICS[:4]}
    gpt = ", ".join(f"{v:.1f}%" for v in GPT4_FOUR)
    firsts = ", ".join(f"{100 * scores(root, n, c)['feature_accuracy']:.1f}% (`{n}`)"
                       for n, c in FIRSTS)
    nav = scores(root, "heldout-7", "31214b0", "social_nav")["feature_accuracy"]
    tech = scores(root, "heldout-7-part-u", "0112b55")["feature_accuracy"]
    return (f"On `heldout-6` and `heldout-7` the shipped offline rules (commit 31214b0) find "
            f"{both['feature_accuracy']} of the features with "
            f"{both['feature_false_positive_rate']} false positives, and read "
            f"{both['sentiment_accuracy']} of sentiments and {both['magnitude_accuracy']} of "
            f"values right; the paper's GPT-4 (its Table 4): {gpt}. The first scorings of the "
            f"held-out sets written since the sixth round of rules found {firsts} of the "
            f"features. The weak parts: social navigation ({100 * nav:.1f}% of `heldout-7`'s "
            f"features) and technical prose by non-roboticists ({100 * tech:.1f}% of "
            f"`heldout-7/part-u`, ninth round's rules 0112b55).")


def language_round9_reading(root: Path) -> str:
    """heldout-7's feature accuracy against the aim before and after the ninth round, and the
    sampling error of its gold features (normal approximation, 95%)."""
    before, after = scores(root, "heldout-7", "5bbd230"), scores(root, "heldout-7", "31214b0")
    p, n = after["feature_accuracy"], after["counts"]["gold_features"]
    half = 100 * 1.96 * (p * (1 - p) / n) ** 0.5

    def gap(s: dict) -> str:
        d = 100 * s["feature_accuracy"] - AIM
        return f"{abs(d):.2f} points {'over' if d >= 0 else 'short of'}"
    return (f"`heldout-7`, whose kinds match the earlier sets', was {gap(before)} the "
            f"feature-accuracy aim before the round and is {gap(after)} it after it; the 95% "
            f"interval of a feature accuracy of "
            f"{100 * p:.1f}% on its {n} gold features is about ±{half:.1f} points (normal "
            f"approximation), so that margin is inside the sampling error.")


TABLES: dict[str, Callable[[Path], str]] = {
    "language-summary": language_summary,
    "language-blind-tasks": language_blind_tasks,
    "language-round5-files": language_round5_files,
    "language-round7-files": language_round7_files,
    "language-round8-files": language_round8_files,
    "language-round9-files": language_round9_files,
    "language-round9-parts": language_round9_parts,
    "language-round9-reading": language_round9_reading,
    "language-blind": language_blind,
    "language-round2-files": language_round2_files,
    "language-round2-heldout": language_round2_heldout,
    "language-round3-files": language_round3_files,
    "language-round3-heldout": language_round3_heldout,
    "language-round4-files": language_round4_files,
    "language-round4-heldout": language_round4_heldout,
    "language-round5-heldout": language_round5_heldout,
    "language-round6-files": language_round6_files,
    "language-round6-heldout": language_round6_heldout,
    "language-round7-heldout": language_round7_heldout,
    "language-round8-heldout": language_round8_heldout,
    "language-round9-heldout": language_round9_heldout,
    "language-round9-tasks": language_round9_tasks,
}
