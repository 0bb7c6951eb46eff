"""The results tables of experiments/results/query-efficiency/README.md, generated from the
folder's committed files (loaded by tools/doc_tables.py, which writes and checks them).

- RL budget curves: each method's mean final true return with its 95% interval from the
  parts' ``summary.json`` (one sweep per budget, or one for all), the paired difference from
  the folder's ``summary.json``, the seeds where PREDILECT ends higher from the parts'
  per-seed finals, the multiplier from ``multipliers.json``;
- the reward bench on social_nav and Reacher: ``bench-gpu/*-reward-bench/summary.json`` and
  ``multipliers.json``;
- the selection rule's step 1: the mean Spearman over budgets 10-100 of
  ``bench/`` (tanh head) and ``bench-linear/`` (linear head).

The README's note of the GPU runs still to do is not a result and stays hand-written.
"""

from __future__ import annotations

import json
from pathlib import Path

QE = Path("experiments/results/query-efficiency")
QE_ARCHIVE = Path("experiments/archive/query-efficiency")  # the tanh-head target runs
DOCS = (str(QE / "README.md"),)


def qdir(root: Path, name: str) -> Path:
    """A query-efficiency sub-folder, relative to ``root``: archived or current."""
    return QE_ARCHIVE / name if (root / QE_ARCHIVE / name).is_dir() else QE / name


def _json(root: Path, rel) -> list:
    return json.loads((root / rel).read_text())


def _table(header: list[str], rows: list[list[str]]) -> str:
    return "\n".join(["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
                     + ["|" + "|".join(f" {c} " if c else " " for c in r) + "|" for r in rows])


def _mult(r: dict | None, bold: bool = False) -> str:
    """"2.39 [1.00, 3.75]", ">=" for a lower bound, "<=" for an upper one; with ``bold``, the
    query-efficiency criterion (as ``doc_tables.mult``): at least 1.5, whole interval above 1."""
    if r is None:
        return "-"
    lo, hi = r["multiplier_ci95"]
    text = ({"above": ">= ", "below": "<= "}.get(r["bound"], "")
            + f"{r['multiplier']:.2f} [{lo:.2f}, {hi:.2f}]")
    crit = bold and r["multiplier"] >= 1.5 and lo > 1.0
    return f"**{text}**" if crit else text


def _parts(root: Path, curve: str) -> dict[tuple[str, int], dict]:
    """{(method, queries): row} of every part's ``summary.json`` of an RL curve."""
    out = {}
    for f in sorted((root / qdir(root, curve) / "parts").glob("*/summary.json")):
        for r in _json(root, f.relative_to(root)):
            out[(r["method"], r["queries"])] = r
    return out


def _finals(r: dict) -> dict:
    """{seed: final return} of a part's row; seeds are positions where the row names none
    (a part's groups list the same seeds in the same order)."""
    return dict(zip(r.get("final_return_seeds") or range(len(r["final_return_per_seed"])),
                    r["final_return_per_seed"]))


def rl_curve(curve: str, short: bool):
    """One RL budget curve as experiments/query_efficiency.py writes it into tables.md;
    ``short``: budgets after the first written without "queries"."""
    def table(root: Path) -> str:
        parts = _parts(root, curve)
        diff = {r["queries"]: r for r in _json(root, QE / "summary.json")
                if r["folder"] == curve and r["method"] == "predilect"}
        mult = {r["queries"]: r for r in _json(root, QE / "multipliers.json")
                if r["folder"] == curve and r["score"] == "final true return"
                and r["method"] == "predilect"}
        budgets = sorted(q for m, q in parts if m == "baseline")
        header = [f"`{curve}`"] + [f"{q} queries" if not short or i == 0 else str(q)
                                   for i, q in enumerate(budgets)]
        pm = lambda r: f"{r['final_return_mean']:.2f} ± {r['final_return_ci95']:.2f}"  # noqa: E731
        rows = [[m] + [pm(parts[(m, q)]) for q in budgets] for m in ("baseline", "predilect")]
        rows.append(["PREDILECT - baseline, paired"] + [
            f"{diff[q]['paired_difference']:+.2f} ± {diff[q]['paired_difference_ci95']:.2f}"
            for q in budgets])
        higher = []
        for q in budgets:
            a, b = _finals(parts[("predilect", q)]), _finals(parts[("baseline", q)])
            common = set(a) & set(b)
            higher.append(f"{sum(a[k] > b[k] for k in common)} of {len(common)}")
        rows.append(["PREDILECT ends higher"] + higher)
        rows.append(["multiplier [95%]"] + [_mult(mult.get(q)) for q in budgets])
        return _table(header, rows)
    return table


def rl_head_spearman(root: Path) -> str:
    """Selection rule, step 1: mean per-step Spearman over budgets 10-100 per head."""
    rows = []
    for head, folder in (("tanh", "bench"), ("linear", "bench-linear")):
        s = _json(root, qdir(root, folder) / "target-reward-bench" / "summary.json")
        def mean(method: str) -> float:
            per_budget = [[r["spearman"] for r in s if r["method"] == method
                           and r["queries"] == q] for q in (10, 25, 50, 100)]
            if any(len(x) != 1 for x in per_budget):
                raise ValueError(f"{folder}: not one {method} row per budget 10-100")
            return sum(x[0] for x in per_budget) / len(per_budget)
        rows.append([head, f"{mean('baseline'):.3f}", f"{mean('predilect'):.3f}"])
    return _table(["head", "baseline", "PREDILECT"], rows)


def bench(env: str, label: str, scores: tuple[str, ...], budgets=(10, 25, 50, 100, 200)):
    """The reward bench on one env: held-out accuracy and per-step Pearson of the baseline,
    PREDILECT and oracle windows, and PREDILECT's multipliers of ``scores``."""
    def table(root: Path) -> str:
        folder = QE / "bench-gpu" / f"{env}-reward-bench"
        s = {(r["method"], r["queries"]): r for r in _json(root, folder / "summary.json")}
        m = {(r["score"], r["queries"]): r for r in _json(root, folder / "multipliers.json")
             if r["method"] == "predilect"}
        seeds = s[("baseline", budgets[0])]["seeds"]
        header = [f"{label}, {seeds} seeds", f"{budgets[0]} queries"] + [str(q) for q in
                                                                         budgets[1:]]
        methods = (("baseline", "baseline"), ("PREDILECT", "predilect"), ("oracle", "oracle"))
        rows = [[f"accuracy: {name}"] + [f"{s[(method, q)]['accuracy']:.3f}" for q in budgets]
                for name, method in methods]
        rows.append(["Pearson: baseline / PREDILECT / oracle"] + [
            " / ".join(f"{s[(method, q)]['pearson']:.2f}" for _, method in methods)
            for q in budgets])
        for score, name in (("accuracy", "accuracy"), ("pearson", "Pearson")):
            if score in scores:
                rows.append([f"PREDILECT's {name} multiplier [95%]"]
                            + [_mult(m.get((score, q)), bold=True) for q in budgets])
        return _table(header, rows)
    return table


TABLES = {
    "qe-rl-target-s0": rl_curve("rl-target-s0", short=False),
    "qe-rl-target-s20": rl_curve("rl-target-s20", short=False),
    "qe-rl-target-linear-s100": rl_curve("rl-target-linear-s100", short=False),
    "qe-rl-target-linear-s120": rl_curve("rl-target-linear-s120", short=False),
    "qe-head-spearman": rl_head_spearman,
    "qe-bench-social_nav": bench("social_nav", "social_nav", ("accuracy", "pearson")),
    "qe-bench-reacher": bench("reacher", "Reacher", ("accuracy",)),
    "qe-rl-social_nav-s0": rl_curve("rl-social_nav-s0", short=True),
    "qe-rl-social_nav-s20": rl_curve("rl-social_nav-s20", short=True),
    "qe-rl-reacher-cpu100k-s0": rl_curve("rl-reacher-cpu100k-s0", short=True),
}
