"""Query-efficiency tables: RL budget curves and the effective query multiplier, from the
RL sweeps (one per budget and one of ppo-true under each rl-ENV-sSEED/parts/, as
experiments/query_efficiency_rl.sh makes them) and the reward benches
(`predilect reward-bench`), into experiments/results/query-efficiency/.

    .venv/bin/python experiments/query_efficiency.py [RESULTS_DIR]

Writes ``summary.json`` (RL rows: env, method, queries, seeds, score = mean final true return,
score_ci95, the paired difference to the baseline with its interval), ``multipliers.json``
(bench and RL rows: env, measure, method, score, queries, seeds, multiplier, multiplier_ci95;
with the rows of ../ceiling/multipliers.json, the confirmed settings')
``plots/rl-ENV-sSEED.png`` and ``tables.md`` (one markdown table per RL curve).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from predilect_jax.runs import results  # noqa: E402
from predilect_jax.analysis.multiplier import finals_multipliers, sweep_finals  # noqa: E402
from predilect_jax.runs.summary import ci95  # noqa: E402


def rl_rows(env: str, finals) -> list[dict]:
    rows = []
    base = {q: v for (m, q), v in finals.items() if m == "baseline"}
    for (method, q), per_seed in sorted(finals.items()):
        x = np.asarray(list(per_seed.values()))
        row = {"env": env, "measure": "rl", "method": method, "queries": q or None,
               "seeds": int(x.size), "score": float(x.mean()), "score_ci95": ci95(x),
               "score_name": "final true return"}
        if method not in ("baseline", "ppo-true") and q in base:
            common = sorted(set(per_seed) & set(base[q]))
            d = np.asarray([per_seed[k] - base[q][k] for k in common])
            row["paired_difference"] = float(d.mean())
            row["paired_difference_ci95"] = ci95(d)
        rows.append(row)
    return rows


def rl_table(curve: str, rows: list[dict], mult: list[dict], finals: dict) -> str:
    """The markdown table of one RL curve: each method's mean final return with its 95%
    interval per budget, the paired difference, the seeds where PREDILECT ends higher and
    the multiplier with its interval."""
    budgets = sorted({r["queries"] for r in rows if r["method"] == "baseline"})
    by = {(r["method"], r["queries"]): r for r in rows}
    m = {r["queries"]: r for r in mult if r["method"] == "predilect"}
    fmt = lambda r: f"{r['score']:.2f} ± {r['score_ci95']:.2f}" if r else "-"  # noqa: E731
    lines = [f"| `{curve}` | " + " | ".join(f"{q} queries" for q in budgets) + " |",
             "|---|" + "---|" * len(budgets)]
    for method in ("baseline", "predilect"):
        lines.append(f"| {method} | " + " | ".join(fmt(by.get((method, q))) for q in budgets)
                     + " |")
    diff, better, mul = [], [], []
    for q in budgets:
        r = by.get(("predilect", q))
        diff.append(f"{r['paired_difference']:+.2f} ± {r['paired_difference_ci95']:.2f}"
                    if r and "paired_difference" in r else "-")
        a, b = finals.get(("predilect", q), {}), finals.get(("baseline", q), {})
        common = sorted(set(a) & set(b))
        better.append(f"{sum(a[k] > b[k] for k in common)} of {len(common)}" if common else "-")
        x = m.get(q)
        if x:
            lo, hi = x["multiplier_ci95"]
            mark = {"above": ">= ", "below": "<= "}.get(x["bound"], "")
            mul.append(f"{mark}{x['multiplier']:.2f} [{lo:.2f}, {hi:.2f}]")
        else:
            mul.append("-")
    lines.append("| PREDILECT - baseline, paired | " + " | ".join(diff) + " |")
    lines.append("| PREDILECT ends higher | " + " | ".join(better) + " |")
    lines.append("| multiplier [95%] | " + " | ".join(mul) + " |")
    ppo = by.get(("ppo-true", None)) or by.get(("ppo-true", 0))
    tail = f"\n\nPPO on the true reward: {fmt(ppo)} ({ppo['seeds']} seeds)." if ppo else ""
    return "\n".join(lines) + tail


def plot_rl(env: str, rows: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.6))
    for method in ("baseline", "predilect"):
        rs = sorted((r for r in rows if r["method"] == method), key=lambda r: r["queries"])
        if not rs:
            continue
        q = np.asarray([r["queries"] for r in rs])
        y = np.asarray([r["score"] for r in rs])
        ci = np.asarray([r["score_ci95"] or 0.0 for r in rs])
        ax.plot(q, y, marker="o", label=f"{method} ({rs[0]['seeds']} seeds)")
        ax.fill_between(q, y - ci, y + ci, alpha=0.2)
    for r in rows:
        if r["method"] == "ppo-true":
            ax.axhline(r["score"], color="k", ls="--", lw=1, label="PPO, true reward")
    ax.set_xscale("log")
    ax.set_xlabel("queries")
    ax.set_ylabel("final true return")
    ax.set_title(f"{env}: RL budget curve")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    for ext in ("png", "svg"):
        fig.savefig(out / f"{env}.{ext}", dpi=110)
    plt.close(fig)


def main(root: Path) -> None:
    summary, mult, tables = [], [], []
    # experiments/archive/query-efficiency/: the curves and bench of target's replaced tanh
    # head, still in the tables (their rows keep their folder names)
    archive = root.parents[1] / "archive" / root.name
    homes = [root] + ([archive] if archive.is_dir() else [])
    for curve in sorted((c for h in homes for c in h.glob("rl-*/")), key=lambda c: c.name):
        finals: dict = {}
        for part in sorted(curve.glob("parts/*-*/")):  # one sweep per budget, and ppo-true
            if (part / "summary.json").exists():
                env, f = sweep_finals(part)
                for k, v in f.items():
                    finals.setdefault(k, {}).update(v)
        if not finals:
            continue
        rows = rl_rows(env, finals)
        for r in rows:
            r["folder"] = curve.name
        summary += rows
        curve_mult = [{**m, "folder": curve.name} for m in finals_multipliers(env, finals)]
        mult += curve_mult
        plot_rl(curve.name, rows, curve.parent / "plots")
        tables.append(rl_table(curve.name, rows, [m for m in curve_mult
                                                  if m["score"] == "final true return"], finals))
    for bench in sorted((b for h in homes for b in h.glob("bench*/*-reward-bench")),
                        key=lambda b: b.relative_to(b.parents[1])):
        f = bench / "multipliers.json"
        if f.exists():
            mult += [{**m, "folder": str(bench.relative_to(bench.parents[1]))}
                     for m in json.loads(f.read_text())]
    ceiling = root.parent / "ceiling" / "multipliers.json"  # confirmed settings' (rule 5)
    if ceiling.exists():
        mult += json.loads(ceiling.read_text())
    (root / "tables.md").write_text(
        "# RL budget curves (written by experiments/query_efficiency.py from the parts)\n\n"
        "Final true return (mean over the last 10% of updates) with 95% intervals (Student t "
        "over seeds; the multiplier's from a paired bootstrap; \">=\" marks a lower bound).\n\n"
        + "\n\n".join(tables) + "\n")
    results.write_json(root / "summary.json", summary)
    results.write_json(root / "multipliers.json", mult)
    for m in mult:
        if m["score"] in ("accuracy", "final true return"):
            lo, hi = m["multiplier_ci95"]
            print(f"{m['env']:10s} {m['measure']:5s} {m['method']:13s} {m['queries']:4d} "
                  f"x{m['multiplier']:.2f} [{lo:.2f}, {hi:.2f}] {m['bound']}  ({m['folder']})")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else
         Path(__file__).resolve().parent / "results" / "query-efficiency")
