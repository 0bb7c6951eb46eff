"""The results tables of experiments/results/*/README.md (all but query-efficiency's, which
are doc_tables_results_qe.py's), generated from each folder's committed files: the sweeps'
``summary.json``, ``reacher-reward-variants-cpu/output.txt`` and the recorded offline fits
``benchmarks/results/reward_check-reacher*-cpu.json``. Loaded by
tools/doc_tables.py, which writes and checks them.

Some tables have columns computed from the runs' per-update metrics (``runs/*/metrics.csv``),
which the results folders do not commit; those cells are held here as the READMEs have them
(``KEPT``, and a few written into the tables' specs), and each such README says under its
table which columns they are. Tables made only of such numbers are not generated.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Callable

R = Path("experiments/results")
A = Path("experiments/archive")  # folders whose settings today's defaults no longer build
ARCHIVED = ("halfcheetah-paper-5seeds", "reacher-paper-5seeds", "reacher-paper",
            "reacher-obs-reward-cpu", "reacher-sessions-100k-cpu", "reacher-small-init-cpu",
            "social_nav-h2-cpu")


def where(folder: str) -> Path:
    """A results folder's path: under experiments/archive/ if archived."""
    return (A if folder in ARCHIVED else R) / folder


def link(doc: str, folder: str) -> str:
    """``folder``'s relative link from the README of folder ``doc``."""
    return os.path.relpath(where(folder), where(doc)) + "/"


DOCS = tuple(str(where(d) / "README.md") for d in (
    "halfcheetah-paper-5seeds", "halfcheetah-paper", "reacher-paper-5seeds", "reacher-paper",
    "reacher-paper-norm", "reacher-confirm-cpu", "selection-reacher-cpu",
    "reacher-reward-variants-cpu", "reacher-obs-norm-cpu", "reacher-alpha01-cpu",
    "reacher-obs-reward-cpu", "reacher-sessions-100k-cpu", "reacher-small-init-cpu",
    "social_nav-budget-cpu", "social_nav-h2-confirm", "social_nav-h2-cpu",
    "social_nav-h2-norm-cpu"))

# Cells from runs/*/metrics.csv (not committed), as the READMEs have them.
KEPT = {
    # Reacher: fingertip distance (m) and control cost per step, first 5% of updates -> last
    # 10%; held-out pair accuracy and per-step correlation, first 10% / 10-50% / last 10%.
    "obs-norm baseline": ["0.166 -> 0.151", "0.27 -> 0.21", "0.72 / 0.74 / 0.70",
                          "0.35 / 0.50 / 0.50"],
    "obs-norm predilect": ["0.162 -> 0.150", "0.40 -> 1.05", "0.67 / 0.71 / 0.71",
                           "0.24 / 0.20 / 0.14"],
    "alpha01 predilect": ["0.163 -> 0.148", "0.36 -> 0.50", "0.71 / 0.71 / 0.65",
                          "0.29 / 0.33 / 0.30"],
    "small-init predilect": ["0.183 -> 0.156", "0.23 -> 0.98", "0.66 / 0.60 / 0.65",
                             "0.19 / 0.15 / 0.16"],
    "small-init baseline": ["0.183 -> 0.171", "0.22 -> 0.66", "0.64 / 0.65 / 0.51",
                            "0.18 / 0.19 / 0.12"],
    # Reacher: control cost per step only.
    "paper baseline-400": ["0.30 -> 0.61"], "paper predilect-400": ["0.36 -> 1.05"],
    "obs-reward predilect": ["0.41 -> 1.34"], "obs-reward baseline": ["0.43 -> 1.01"],
    "sessions predilect": ["0.39 -> 1.12"], "sessions baseline": ["0.42 -> 0.94"],
    # social_nav-budget-cpu: stars and wall contacts per 1000 steps, per seed.
    "budget 100": ["1.2 / 0.8 / 3.2", "86 / 72 / 168"],
    "budget 400": ["0.5 / 1.6 / 1.0", "21 / 463 / 47"],
    "budget 1000": ["1.1 / 3.0 / 0.2", "413 / 376 / 99"],
    # social_nav-h2-cpu: social-force gain, distance to the nearest human, reward accuracy.
    "h2 baseline": ["1.32", "1.85", "0.60"], "h2 predilect": ["1.01", "2.51", "0.48"],
    "h2 ppo-true": ["0.50", "1.83", "-"],
    "h2-norm baseline": ["1.17", "1.69", "0.62"], "h2-norm predilect": ["1.29", "2.19", "0.64"],
    # social_nav-h2-confirm: distance to the nearest person, people touched, stars and wall
    # contacts per 1000 steps, social-force gain (mean +- 95% CI).
    "confirm all": ["1.80 +- 0.25", "12.9 +- 8.0", "**2.6 +- 1.8**", "144 +- 95",
                    "1.43 +- 0.30"],
    "confirm human_distance": ["**2.44 +- 0.34**", "**3.6 +- 2.5**", "0.4 +- 0.7",
                               "150 +- 106", "1.18 +- 0.45"],
    # The same columns for the comparison rows: the baseline's stars and wall contacts are
    # the means of "budget 100" above; PPO's contacts, stars and wall contacts are the ranges
    # of social_nav-ppo-true's 3 seeds, its distance and gain social_nav-h2-cpu's ppo-true.
    "confirm budget baseline": ["", "", "1.7", "109", ""],
    "confirm ppo-true": ["1.83", "8-14", "19-22", "1-13", "0.50"],
}


def _rows(root: Path, folder: str) -> list[dict]:
    return json.loads((root / where(folder) / "summary.json").read_text())


def _get(root: Path, folder: str, method: str, queries: int = 0, **axes) -> dict:
    (row,) = [r for r in _rows(root, folder) if r["method"] == method
              and r["queries"] == queries and all(r.get(k) == v for k, v in axes.items())]
    return row


def _table(header: list[str], rows: list[list[str]]) -> str:
    return "\n".join(["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
                     + ["|" + "|".join(f" {c} " if c else " " for c in r) + "|" for r in rows])


def mean(d: int) -> Callable[[dict], str]:
    return lambda r: f"{r['final_return_mean']:.{d}f}"


def ci(d: int, pm: str = "+-") -> Callable[[dict], str]:
    return lambda r: f"{pm} {r['final_return_ci95']:.{d}f}"


def mci(d: int) -> Callable[[dict], str]:
    return lambda r: f"{r['final_return_mean']:.{d}f} +- {r['final_return_ci95']:.{d}f}"


def per_seed(d: int) -> Callable[[dict], str]:
    return lambda r: " / ".join(f"{x:.{d}f}" for x in r["final_return_per_seed"])


def last10(key: str) -> Callable[[dict], str]:
    return lambda r: f"{r[f'reward_{key}_last10']:.2f}"


def method(r: dict) -> str:
    return r["method"]


def queries(r: dict) -> str:
    return str(r["queries"]) if r["queries"] else "-"


def seeds(r: dict) -> str:
    return str(r["seeds"])


def spec(header: list[str], rows: list[tuple]):
    """A table of ``rows`` (folder, {method, queries, axes...}, cells): each cell a string
    as it is, or a function of that folder's ``summary.json`` row; folder None: no row."""
    def table(root: Path) -> str:
        return _table(header, [[c(_get(root, folder, **key)) if callable(c) else c
                                for c in cells] for folder, key, cells in rows])
    return table


def paper(folder: str, d: int, raw: str | None = None):
    """A sweep's groups in ``summary.json`` order: final return, interval and AUC; with
    ``raw``, the same group's return and interval in that folder."""
    def table(root: Path) -> str:
        header = ["method", "queries", "seeds", "final true return (last 10% of updates)",
                  "95% CI", "AUC"] + ([f"raw inputs (`{link(folder, raw)}`)"] if raw else [])
        rows = [[method(r), queries(r), seeds(r), mean(d)(r), ci(d)(r), f"{r['auc']:.{d}f}"]
                + ([mci(d)(_get(root, raw, r["method"], r["queries"]))] if raw else [])
                for r in _rows(root, folder)]
        return _table(header, rows)
    return table


def reacher_confirm(root: Path) -> str:
    header = ["method", "return", "95% CI", "per seed (10 / 11 / 12)", "accuracy", "Spearman",
              "saturated"]
    label = {"predilect": "PREDILECT", "baseline": "baseline"}
    return _table(header, [[f"{label[r['method']]}, {r['queries']} queries", mean(1)(r),
                            ci(1)(r), per_seed(1)(r), last10("accuracy")(r),
                            last10("spearman")(r), last10("saturation")(r)]
                           for r in _rows(root, "reacher-confirm-cpu")])


def selection_reacher(root: Path) -> str:
    """Forms x explainers; bold: the best baseline and the best setting without the oracle."""
    rows = _rows(root, "selection-reacher-cpu")
    base = sorted((r for r in rows if r["method"] == "baseline"), key=lambda r: r["queries"])
    order = [("paper", "threshold", "paper")] + [
        (f, e, "all") for f in ("paper", "bounded", "bounded-scaled")
        for e in ("threshold", "comparative", "oracle")]
    key = lambda r: (r["highlight_form"], r["explainer"], r["features"])  # noqa: E731
    pred = sorted((r for r in rows if r["method"] == "predilect"), key=lambda r: order.index(
        key(r)))
    best = {id(max(base, key=lambda r: r["final_return_mean"])),
            id(max((r for r in pred if r["explainer"] != "oracle"),
                   key=lambda r: r["final_return_mean"]))}
    out = []
    for r in base + pred:
        ret = mean(1)(r)
        cells = ([f"baseline, {r['queries']} queries", "-", "-", "-"] if r in base else
                 [f"PREDILECT-{r['queries']}", r["highlight_form"], r["explainer"],
                  "paper (the literal setting)" if r["features"] == "paper" else r["features"]])
        out.append(cells + [f"**{ret}**" if id(r) in best else ret, ci(1, "±")(r),
                            per_seed(1)(r)])
    return _table(["method", "form", "explainer", "features", "return", "95% CI", "per seed"],
                  out)


def reward_variants(root: Path) -> str:
    """The rows of the script's own table in ``output.txt``, the rewards named in full."""
    names = {"true": "true: -distance - sum(a^2)", "distance": "distance: -distance",
             "zero": "zero: none"}
    text = (root / R / "reacher-reward-variants-cpu" / "output.txt").read_text()
    rows = [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in text.splitlines() if line.startswith("| ")][1:]
    return _table(["PPO reward", "final true return (per seed)",
                   "fingertip distance (m), first 5% -> last 10%", "control cost per step"],
                  [[names[r[0]]] + r[1:] for r in rows])


def h2_confirm(root: Path) -> str:
    arms = {f: _get(root, "social_nav-h2-confirm", "predilect", 100, features=f)
            for f in ("all", "human_distance")}
    top = max(arms, key=lambda f: arms[f]["final_return_mean"])
    ret = {f: mci(2)(r) if f != top else f"**{mci(2)(r)}**" for f, r in arms.items()}
    return _table(
        ["explained features", "true return", "distance to nearest person (m)",
         "people touched per 1000 steps", "stars per 1000 steps",
         "wall contacts per 1000 steps", "social-force gain"],
        [["all three", ret["all"]] + KEPT["confirm all"],
         ["distance to people only", ret["human_distance"]] + KEPT["confirm human_distance"],
         ["baseline, 100 queries (`../social_nav-budget-cpu/`, 3 seeds)",
          mci(2)(_get(root, "social_nav-budget-cpu", "baseline", 100))]
         + KEPT["confirm budget baseline"],
         ["PPO, true reward (`../social_nav-ppo-true/`, 3 seeds; distance and gain from "
          f"`{link('social_nav-h2-confirm', 'social_nav-h2-cpu')}`'s 5 seeds)",
          mci(2)(_get(root, "social_nav-ppo-true", "ppo-true"))] + KEPT["confirm ppo-true"]])


def h2_norm(root: Path) -> str:
    raw = [_get(root, "social_nav-h2-cpu", m, 100) for m in ("baseline", "predilect")]
    kept = [KEPT["h2 baseline"], KEPT["h2 predilect"]]
    return _table(
        ["method", "true return", "social-force gain", "distance to nearest human (m)",
         "reward accuracy on teacher pairs"],
        [["baseline, 100 queries", mci(2)(_get(root, "social_nav-h2-norm-cpu", "baseline",
                                               100))] + KEPT["h2-norm baseline"],
         ["predilect (distance to people only), 100 queries",
          mci(2)(_get(root, "social_nav-h2-norm-cpu", "predilect", 100))]
         + KEPT["h2-norm predilect"],
         [f"raw inputs (`{link('social_nav-h2-norm-cpu', 'social_nav-h2-cpu')}`): baseline / "
          "predilect",
          " / ".join(mean(2)(r) for r in raw)] + [f"{a} / {b}" for a, b in zip(*kept)],
         [f"ppo-true (`{link('social_nav-h2-norm-cpu', 'social_nav-h2-cpu')}`)",
          mci(2)(_get(root, "social_nav-h2-cpu",
                                                           "ppo-true"))] + KEPT["h2 ppo-true"]])


REACHER_COLS = ["fingertip distance (m)", "control cost per step", "held-out pair accuracy",
                "per-step correlation"]
CONTROL = "control cost per step, first 5% -> last 10%"


def _cpu3(folder: str, tag: str, groups: tuple, cols: list[str]):
    """method, queries, seeds, return, interval, per seed and the kept columns."""
    return spec(["method", "queries", "seeds", "final true return", "95% CI", "per seed"]
                + cols, [(folder, {"method": m, "queries": q},
                          [method, queries, seeds, mean(1), ci(1), per_seed(1)]
                          + KEPT[f"{tag} {m}"]) for m, q in groups])


def reward_check(root: Path, name: str) -> dict[str, float]:
    """The last epoch's line of a recorded ``reacher_reward_check.py`` run, as numbers."""
    text = json.loads((root / f"benchmarks/results/{name}-cpu.json").read_text())["stdout"]
    last = [ln for ln in text.splitlines() if ln.startswith("epoch ")][-1].split()
    return {"epochs": int(last[1]), **{k: float(v) for k, v in zip(last[2::2], last[3::2])}}


def reacher_offline_fit(root: Path) -> str:
    """The reward model fitted offline to 400 pairs of Reacher's initial policy."""
    fits = [(label, reward_check(root, name)) for label, name in (
        ("raw (`--raw-obs`)", "reward_check-reacher-raw"),
        ("standardised (default)", "reward_check-reacher"))]
    (epochs,) = {r["epochs"] for _, r in fits}
    lines = [f"| reward-model input | train accuracy ({epochs} epochs) | test accuracy, 2000 "
             "fresh pairs | per-step corr. with minus the control cost |", "|---|---|---|---|"]
    for label, r in fits:
        lines.append(f"| {label} | {r['train_acc']:.2f} | {r['acc']:.2f} | "
                     f"{r['corr_-ctrl']:+.2f} |")
    return "\n".join(lines)


TABLES = {
    "reacher-offline-fit": reacher_offline_fit,
    "halfcheetah-paper-5seeds": paper("halfcheetah-paper-5seeds", 0),
    "halfcheetah-paper": paper("halfcheetah-paper", 0),
    "reacher-paper-5seeds": paper("reacher-paper-5seeds", 1),
    "reacher-paper": paper("reacher-paper", 1),
    "reacher-paper-norm": paper("reacher-paper-norm", 1, raw="reacher-paper"),
    "reacher-confirm-cpu": reacher_confirm,
    "selection-reacher-cpu": selection_reacher,
    "reacher-reward-variants-cpu": reward_variants,
    "reacher-obs-norm-cpu": spec(
        ["method", "queries", "final true return", "95% CI", "per seed"] + REACHER_COLS,
        [("reacher-obs-norm-cpu", {"method": m, "queries": 400},
          [method, queries, mean(1), ci(1), per_seed(1)] + KEPT[f"obs-norm {m}"])
         for m in ("baseline", "predilect")]),
    "reacher-obs-norm-cpu-raw": spec(
        ["method", "queries", "final return, raw inputs", "control cost per step"],
        [("reacher-paper", {"method": m, "queries": 400}, [method, queries, mci(1)]
          + KEPT[f"paper {m}-400"]) for m in ("baseline", "predilect")]),
    "reacher-alpha01-cpu": spec(
        ["method", "queries", "alpha+/-", "final true return", "95% CI", "per seed"]
        + REACHER_COLS,
        [(folder, {"method": m, "queries": 400}, [method, queries, alpha, mean(1), ci(1),
                                                  per_seed(1)] + KEPT[f"{tag} {m}"])
         for folder, tag, m, alpha in (
             ("reacher-obs-norm-cpu", "obs-norm", "baseline", "0"),
             ("reacher-alpha01-cpu", "alpha01", "predilect", "0.1"),
             ("reacher-obs-norm-cpu", "obs-norm", "predilect", "1 (default)"))]),
    "reacher-obs-reward-cpu": _cpu3("reacher-obs-reward-cpu", "obs-reward",
                                    (("predilect", 200), ("baseline", 400)), [CONTROL]),
    "reacher-sessions-100k-cpu": _cpu3("reacher-sessions-100k-cpu", "sessions",
                                       (("predilect", 200), ("baseline", 400)), [CONTROL]),
    "reacher-small-init-cpu": _cpu3("reacher-small-init-cpu", "small-init",
                                    (("predilect", 400), ("baseline", 400)), REACHER_COLS),
    "social_nav-budget-cpu": spec(
        ["queries", "return (mean)", "per seed", "stars per 1000 steps",
         "wall contacts per 1000 steps"],
        [("social_nav-budget-cpu", {"method": "baseline", "queries": q},
          [queries, mci(2), per_seed(2)] + KEPT[f"budget {q}"]) for q in (100, 400, 1000)]
        + [("social_nav-ppo-true", {"method": "ppo-true"},
            ["PPO, true reward (`../social_nav-ppo-true/`)", mci(2), "", "19-22", "1-13"]),
           (None, {}, ["random actions (same folder)", "-0.81", "", "0.01", "14"])]),
    "social_nav-h2-confirm": h2_confirm,
    "social_nav-h2-cpu": spec(
        ["method", "true return", "social-force gain", "distance to nearest human (m)",
         "reward accuracy on teacher pairs"],
        [("social_nav-h2-cpu", {"method": m, "queries": q}, [label, mci(2)] + KEPT[f"h2 {m}"])
         for m, q, label in (("baseline", 100, "baseline, 100 queries"),
                             ("predilect", 100, "predilect (distance to people only), 100 "
                                                "queries"),
                             ("ppo-true", 0, "ppo-true"))]),
    "social_nav-h2-norm-cpu": h2_norm,
}
