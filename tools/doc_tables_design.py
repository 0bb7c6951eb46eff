"""docs/design.md's tables and generated sentences, each from its committed files (loaded by
``tools/doc_tables.py``, which writes and checks them):

- the reward model's inputs raw or standardised: ``benchmarks/results/reward_check-*-cpu.json``
  (``experiments/reacher_reward_check.py``'s printed output);
- the explainer thresholds' evidence: ``benchmarks/results/feature_stats-*-cpu.json``;
- the gradient cosine on new queries: ``experiments/results/reacher-confirm-cpu/summary.json``;
- the reward head on ``target``: the query-efficiency folder's ``summary.json`` and
  ``multipliers.json``, the tanh runs' parts (saturation) and the two reward benches;
- named run axes against a plain vmap: ``benchmarks/results/vmap_branches-social_nav-cpu.json``;
- social navigation's returns: ``social_nav-ppo-true/`` (``reference.json``, ``summary.json``),
  the archived H2 run, ``social_nav-budget-cpu/``, ``social_nav-h2-confirm/`` and the offline
  reward checks on a policy mix.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

DOCS = ("docs/design.md",)
RESULTS = Path("experiments/results")
ARCHIVE = Path("experiments/archive")
BENCH = Path("benchmarks/results")
QE = RESULTS / "query-efficiency"
QE_ARCHIVE = ARCHIVE / "query-efficiency"
BUDGETS = (10, 25, 50, 100)


def _json(root: Path, rel):
    return json.loads((root / rel).read_text())


def _table(header: list[str], rows: list[list[str]]) -> str:
    return "\n".join(["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
                     + ["| " + " | ".join(r) + " |" for r in rows])


def _summary(root: Path, folder: str) -> list[dict]:
    base = ARCHIVE if (root / ARCHIVE / folder).is_dir() else RESULTS
    return _json(root, base / folder / "summary.json")


def _get(rows: list[dict], **want) -> dict:
    (row,) = [r for r in rows if all(r.get(k) == v for k, v in want.items())]
    return row


def _mci(r: dict) -> str:
    return f"{r['final_return_mean']:.2f} ± {r['final_return_ci95']:.2f}"


# --- experiments/reacher_reward_check.py's printed output ---------------------------------

def reward_check(root: Path, name: str) -> dict:
    """The last epoch's line, the observation std and the one-feature orderings of a
    ``reward_check-NAME-cpu.json``."""
    out = _json(root, BENCH / f"reward_check-{name}-cpu.json")["stdout"]
    std = [float(x) for x in re.search(r"observation std per dimension \[([^\]]*)\]",
                                       out)[1].split()]
    order = re.search(r"by the control cost alone ([\d.]+), by the (\w+) alone ([\d.]+)", out)
    *_, last = re.finditer(r"epoch \d+ train_acc ([\d.]+) acc ([\d.]+) corr_true ([-\d.]+)", out)
    return {"std": std, "ctrl": order[1], "feature": order[2], "by_feature": order[3],
            "train": last[1], "test": last[2], "corr": last[3]}


def design_reward_input_norm(root: Path) -> str:
    """Reacher and HalfCheetah: the reward model on 400 labelled pairs of the initial policy,
    standardised against raw observations (``--policy init``), after its 200 epochs."""
    rows = []
    for env, label in (("reacher", "Reacher"), ("halfcheetah", "HalfCheetah")):
        for suffix, inputs in (("", "standardised"), ("-raw", "raw")):
            c = reward_check(root, env + suffix)
            big = sorted(c["std"], reverse=True)
            rest = f"{min(c['std']):.2f}-{big[2]:.2f}"
            rows.append([f"{label}, {inputs}", c["train"], c["test"], c["corr"],
                         f"{c['ctrl']} / {c['by_feature']} (`{c['feature']}`)",
                         f"{big[0]:.2f}, {big[1]:.2f}; the rest {rest}"])
    return _table(["env, reward-model inputs", "train accuracy", "test accuracy",
                   "per-step correlation with the true reward",
                   "test pairs the control cost alone / the task feature alone orders as the "
                   "true return does", "observation std: largest two; the rest"], rows)


# --- experiments/feature_stats.py's printed output ----------------------------------------

LINE = re.compile(r"steps\s+([\d,]+) return\s+\S+\s+(\w+): max \[([^\]]*)\] min \[([^\]]*)\]")


def design_feature_stats(root: Path) -> str:
    """Per-segment max and min of each explained feature under PPO on the true reward: the
    median with the 10% and 90% quantiles (the printed quantiles are 10/25/50/75/90%)."""
    def f(x: float) -> str:
        return f"{x:.2f}" if abs(x) >= 0.1 else f"{x:.3f}"

    def q(text: str) -> str:
        v = [float(x) for x in text.split()]
        return f"{f(v[2])} ({f(v[0])} to {f(v[4])})"
    rows = []
    for env in ("halfcheetah", "reacher", "walker2d"):
        out = _json(root, BENCH / f"feature_stats-{env}-cpu.json")["stdout"]
        rows += [[env, f"`{m[2]}`", m[1], q(m[3]), q(m[4])] for m in LINE.finditer(out)]
    return _table(["env", "feature", "env steps", "per-segment max: median (10% to 90%)",
                   "per-segment min: median (10% to 90%)"], rows)


# --- the gradient cosine on each session's new queries ------------------------------------

def design_reacher_confirm_cosine(root: Path) -> str:
    """``grad_cosine`` over the last 10% of updates of ``reacher-confirm-cpu``."""
    rows = _summary(root, "reacher-confirm-cpu")
    r = {(x["method"], x["queries"]): x for x in rows}
    p = r[("predilect", 200)]
    return (f"`reacher-confirm-cpu` ({p['seeds']} seeds, {p['env_steps']:,} env steps), "
            "`grad_cosine` over the last 10% of updates: "
            f"{p['grad_cosine_last10']:+.2f} for PREDILECT-200, "
            f"{r[('baseline', 200)]['grad_cosine_last10']:+.2f} for baseline-200 and "
            f"{r[('baseline', 400)]['grad_cosine_last10']:+.2f} for baseline-400.")


# --- the reward head on target -------------------------------------------------------------

def _qe(root: Path, folder: str) -> dict[tuple[str, int], dict]:
    return {(r["method"], r["queries"]): r for r in _json(root, QE / "summary.json")
            if r["folder"] == folder}


def _multipliers(root: Path, folder: str) -> dict[int, dict]:
    return {r["queries"]: r for r in _json(root, QE / "multipliers.json")
            if r["folder"] == folder and r["score"] == "final true return"
            and r["method"] == "predilect"}


def _mult(r: dict | None) -> str:
    if r is None:
        return "-"
    lo, hi = r["multiplier_ci95"]
    mark = {"above": ">= ", "below": "<= "}.get(r["bound"], "")
    return f"{mark}{r['multiplier']:.2f} [{lo:.2f}, {hi:.2f}]"


def _saturation(root: Path, folder: str) -> dict[tuple[str, int], float]:
    """reward_saturation_last10 of the tanh runs, from their parts' summaries."""
    out = {}
    for path in sorted((root / QE_ARCHIVE / folder / "parts").glob("*/summary.json")):
        for r in json.loads(path.read_text()):
            if r.get("reward_saturation_last10") is not None:
                out[(r["method"], r["queries"])] = r["reward_saturation_last10"]
    return out


def design_target_heads(root: Path) -> str:
    """RL on target: final true return, paired difference, saturated policy steps and
    PREDILECT's multiplier under the tanh head (two seed sets) and the linear head."""
    tanh = ("rl-target-s0", "rl-target-s20")
    qe = {f: _qe(root, f) for f in (*tanh, "rl-target-linear-s100")}
    sat = {f: _saturation(root, f) for f in tanh}

    def both(get) -> list[str]:
        return [" / ".join(get(f, q) for f in tanh) for q in BUDGETS]
    rows = [
        ["tanh head, baseline: final true return"]
        + both(lambda f, q: f"{qe[f][('baseline', q)]['score']:.2f}"),
        ["tanh head, PREDILECT: final true return"]
        + both(lambda f, q: f"{qe[f][('predilect', q)]['score']:.2f}"),
        ["tanh head, PREDILECT - baseline, paired by seed"]
        + both(lambda f, q: f"{qe[f][('predilect', q)]['paired_difference']:+.2f}"),
        ["tanh head, baseline: policy steps with learned abs(r) > 0.95, last tenth"]
        + both(lambda f, q: f"{sat[f][('baseline', q)]:.2f}"),
        ["tanh head, PREDILECT: the same"]
        + both(lambda f, q: f"{sat[f][('predilect', q)]:.2f}"),
        ["tanh head, PREDILECT's multiplier [95%], seeds 0-19"]
        + [_mult(_multipliers(root, "rl-target-s0").get(q)) for q in BUDGETS],
        ["linear head, baseline: final true return (seeds 100-119)"]
        + [f"{qe['rl-target-linear-s100'][('baseline', q)]['score']:.2f}" for q in BUDGETS],
        ["linear head, PREDILECT: final true return (seeds 100-119)"]
        + [f"{qe['rl-target-linear-s100'][('predilect', q)]['score']:.2f}" for q in BUDGETS],
        ["linear head, PREDILECT's multiplier [95%], seeds 100-119"]
        + [_mult(_multipliers(root, "rl-target-linear-s100").get(q)) for q in BUDGETS],
    ]
    seeds = qe["rl-target-s0"][("baseline", BUDGETS[0])]["seeds"]
    return _table([f"RL on `target`, {seeds} seeds a cell (tanh: seeds 0-19 / 20-39)"]
                  + [f"{q} queries" for q in BUDGETS], rows)


def design_target_bench(root: Path) -> str:
    """target's reward bench: per-step Pearson with the true reward under either head, and the
    held-out steps the tanh head saturates."""
    def bench(folder: str) -> dict[tuple[str, int], dict]:
        base = QE_ARCHIVE if (root / QE_ARCHIVE / folder).is_dir() else QE
        return {(r["method"], r["queries"]): r
                for r in _json(root, base / folder / "target-reward-bench" / "summary.json")}
    tanh, linear = bench("bench"), bench("bench-linear")
    budgets = sorted({q for _, q in tanh})
    rows = [[label] + [f"{t[(m, q)][key]:.2f}" for q in budgets] for label, t, m, key in (
        ("Pearson, baseline, tanh head", tanh, "baseline", "pearson"),
        ("Pearson, PREDILECT, tanh head", tanh, "predilect", "pearson"),
        ("Pearson, baseline, linear head", linear, "baseline", "pearson"),
        ("Pearson, PREDILECT, linear head", linear, "predilect", "pearson"),
        ("held-out steps with learned abs(r) > 0.95, baseline, tanh head", tanh, "baseline",
         "saturation"),
        ("the same, PREDILECT, tanh head", tanh, "predilect", "saturation"))]
    return _table(["reward bench on `target`"] + [f"{q} queries" for q in budgets], rows)


# --- named run axes -------------------------------------------------------------------------

def design_vmap_branches(root: Path) -> str:
    """benchmarks/vmap_branches.py on social_nav: seconds per update, plain vmap against the
    trainer's named run axis."""
    rec = _json(root, BENCH / "vmap_branches-social_nav-cpu.json")
    (rows,) = rec["tables"]
    by = {r["branch predicates"]: r for r in rows}
    equal = re.search(r"bitwise equal: (\w+)", rec["stdout"])[1]
    return (f"Measured ({rec['date'][:10]}, {rec['machine']['cpus']}-core CPU): "
            f"{by['plain vmap']['s per update']} s per update under a plain `jax.vmap`, "
            f"{by['named axis']['s per update']} s with the named run axis "
            f"({by['named axis']['ratio']}); states and metrics bitwise equal: {equal}.")


# --- social navigation ----------------------------------------------------------------------

def design_social_nav_returns(root: Path) -> str:
    """What earns what on the corridor: fixed policies, PPO on the true reward, the learned
    rewards, and the reward model offline on a policy mix."""
    ref = {r["policy"]: r for r in _json(root, RESULTS / "social_nav-ppo-true" /
                                         "reference.json")["tables"][0]}
    ppo = _get(_summary(root, "social_nav-ppo-true"), method="ppo-true")
    h2 = _get(_summary(root, "social_nav-h2-cpu"), method="ppo-true")
    budget = _summary(root, "social_nav-budget-cpu")
    confirm = _summary(root, "social_nav-h2-confirm")
    rows = [["random actions (`social_nav-ppo-true/reference.json`)", "",
             ref["random"]["episode return"], ""],
            ["straight at the star (same file, \"greedy\")", "",
             ref["greedy"]["episode return"], ""],
            ["PPO, true reward, the PPO defaults (`social_nav-ppo-true/`)", str(ppo["seeds"]),
             _mci(ppo) + " (" + " / ".join(f"{x:.2f}" for x in ppo["final_return_per_seed"])
             + ")", ""],
            ["PPO, true reward, the `ppo-true` rows of the archived H2 run", str(h2["seeds"]),
             _mci(h2), ""]]
    for r in sorted((r for r in budget if r["method"] == "baseline"), key=lambda r: r["queries"]):
        rows.append([f"baseline, {r['queries']} queries (`social_nav-budget-cpu/`)",
                     str(r["seeds"]), _mci(r), f"{r['reward_accuracy_last10']:.2f}"])
    for feat, label in (("all", "every feature explained"),
                        ("human_distance", "distance to people only")):
        r = _get(confirm, features=feat)
        rows.append([f"PREDILECT, {r['queries']} queries, {label} (`social_nav-h2-confirm/`)",
                     str(r["seeds"]), _mci(r), f"{r['reward_accuracy_last10']:.2f}"])
    for labels in (100, 1000):
        c = reward_check(root, f"social_nav-mix-{labels}")
        rows.append([f"reward model alone, offline: {labels} labels of a greedy/random policy "
                     f"mix (`reward_check-social_nav-mix-{labels}-cpu.json`)", "", "",
                     f"{c['test']} (fresh pairs of the mix)"])
    return _table(["policy or run", "seeds", "true return per episode (last 10% of updates)",
                   "reward-model accuracy on fresh pairs (last 10% of updates)"], rows)


TABLES = {
    "design-reward-input-norm": design_reward_input_norm,
    "design-feature-stats": design_feature_stats,
    "design-reacher-confirm-cosine": design_reacher_confirm_cosine,
    "design-target-heads": design_target_heads,
    "design-target-bench": design_target_bench,
    "design-vmap-branches": design_vmap_branches,
    "design-social-nav-returns": design_social_nav_returns,
}
