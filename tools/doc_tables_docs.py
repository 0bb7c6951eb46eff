"""The README's and docs/'s tables of sweep results, benchmark text outputs and the labelling
server's load test, each from its committed files (loaded by ``tools/doc_tables.py``)."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.record import tables as _md_tables  # noqa: E402

DOCS = ("README.md", "docs/design.md", "docs/benchmarks.md", "docs/reliability.md",
        "docs/feedback.md")
RESULTS = Path("experiments/results")
ARCHIVE = Path("experiments/archive")  # earlier settings' folders


def _dir(root: Path, folder: str) -> Path:
    """A results folder, under experiments/archive/ where it was archived."""
    return root / (ARCHIVE if (root / ARCHIVE / folder).is_dir() else RESULTS) / folder


def _summary(root: Path, folder: str) -> list[dict]:
    return json.loads((_dir(root, folder) / "summary.json").read_text())


def _ret(x: float) -> str:
    """A return as the docs write it: whole numbers from 100 up, one decimal below."""
    return f"{x:.0f}" if abs(x) >= 100 else f"{x:.1f}"


def readme_paper_grids(root: Path) -> str:
    """The paper grids: final true return, mean over seeds, per method and budget."""
    lines = ["| env | baseline 100 / 200 / 400 | PREDILECT 100 / 200 / 400 | LLM-only 100 / 200 / "
             "400 | PPO, true reward |", "|---|---|---|---|---|"]
    for env, folder in (("HalfCheetah", "halfcheetah-paper"), ("Reacher", "reacher-paper-norm")):
        by = {(r["method"], r["queries"]): r["final_return_mean"] for r in _summary(root, folder)}
        cells = [" / ".join(_ret(by[(m, q)]) for q in (100, 200, 400))
                 for m in ("baseline", "predilect", "llm-only")]
        lines.append(f"| {env} | " + " | ".join(cells) + f" | {_ret(by[('ppo-true', 0)])} |")
    return "\n".join(lines)


def design_selection_reacher(root: Path) -> str:
    """The Reacher CPU probe of highlight forms and explainers (last-10% means)."""
    rows = _summary(root, "selection-reacher-cpu")
    def pick(**want):
        (r,) = [r for r in rows if all(r.get(k) == v for k, v in want.items())]
        return r
    groups = [
        ("baseline-200 / baseline-400",
         [pick(method="baseline", queries=q) for q in (200, 400)]),
        ("paper form, threshold / comparative / oracle",
         [pick(highlight_form="paper", explainer=e, features="all")
          for e in ("threshold", "comparative", "oracle")]),
        ("paper form, threshold, paper features (literal)",
         [pick(highlight_form="paper", explainer="threshold", features="paper")]),
        ("bounded, threshold / comparative / oracle",
         [pick(highlight_form="bounded", explainer=e) for e in ("threshold", "comparative",
                                                                "oracle")]),
        ("bounded-scaled, threshold / comparative / oracle",
         [pick(highlight_form="bounded-scaled", explainer=e)
          for e in ("threshold", "comparative", "oracle")]),
    ]
    lines = ["| setting | final return | saturated steps | Spearman |", "|---|---|---|---|"]
    for label, rs in groups:
        cols = [" / ".join(_ret(r["final_return_mean"]) for r in rs),
                " / ".join(f"{r['reward_saturation_last10']:.2f}" for r in rs),
                " / ".join(f"{r['reward_spearman_last10']:.2f}" for r in rs)]
        lines.append(f"| {label} | " + " | ".join(cols) + " |")
    return "\n".join(lines)


def reliability_feedback_load(root: Path) -> str:
    """The labelling server under load, with three SIGKILL restarts."""
    r = json.loads((root / "benchmarks/results/feedback_load-cpu.json").read_text())
    cols = ("participants", "answers", "acknowledged", "stored", "duplicates", "lost",
            "restarts", "idle_connections")
    return "\n".join([
        "| participants | answers | acknowledged | stored | duplicated | lost | restarts | idle "
        "connections | p50 | p99 |", "|---|---|---|---|---|---|---|---|---|---|",
        "| " + " | ".join(str(r[c]) for c in cols)
        + f" | {r['p50_ms']:.1f} ms | {r['p99_ms']:.1f} ms |"])


def _profile(root: Path, env: str) -> tuple[dict[str, float], list[str]]:
    text = (root / f"benchmarks/results/update_profile-{env}-cpu.txt").read_text()
    (rows,) = _md_tables(text)
    parts = {r["part"]: float(r["ms per call"]) for r in rows}
    m = re.search(r"at every update ([\d.]+) ms .*at every 10th ([\d.]+) ms .*: ([\d.]+x)", text)
    return parts, [m[1], m[2], m[3]]


def bench_update_profile_cpu(root: Path) -> str:
    """Where an update's time goes on the CPU, from update_profile's text outputs."""
    (t, (t1, t10, tx)), (s, (s1, s10, sx)) = _profile(root, "target"), _profile(root,
                                                                              "social_nav")
    def ms(x: float) -> str:
        return f"{x:,.0f}" if x >= 2000 else f"{x:.1f}"
    rows = [("update without a session", "update (no session)"),
            ("PPO update (rollout, GAE, SGD)", "PPO update"), ("rollout alone", "rollout"),
            ("reward-model measurement (`evaluate`)", "evaluate"),
            ("feedback session", "feedback session"),
            ("its reward-model training", "reward training"),
            ("10 updates, measured at every update", "10 updates, measured every 1"),
            ("10 updates, measured at every 10th", "10 updates, measured every 10")]
    lines = ["| part, ms per call | target (20 runs) | social_nav (8 runs) |", "|---|---|---|"]
    lines += [f"| {label} | {ms(t[k])} | {ms(s[k])} |" for label, k in rows]
    lines.append(f"| per update with its share of the sessions, before / after | {t1} / {t10} | "
                 f"{s1} / {s10} |")
    lines.append(f"| speed-up | {tx} | {sx} |")
    return "\n".join(lines)


def _timing(root: Path, folder: str) -> dict:
    (batch,) = json.loads((_dir(root, folder) / "timing.json").read_text()).values()
    return batch


def _sweep_row(label: str, runs: int, steps: int, seconds: float, how: str, digits: int) -> str:
    return (f"| {label} | {runs} | {steps:,} | {seconds:.{digits}f} s | {steps / seconds:,.0f} | "
            f"{how} |").replace(" |  |", " | |")


def _parts_table(root: Path, folder: str, env: str, hows: list[str], digits: int) -> list[str]:
    """A sweep's parts (one per device command), then its total when it has several."""
    t = _timing(root, folder)
    parts = t["parts"]
    if len(parts) == 1:
        return [_sweep_row(env, t["runs"], t["env_steps"], t["wall_seconds"], hows[0], digits)]
    rows = [_sweep_row(f"{env}, part {k + 1}", t["runs"], p["env_steps"], p["wall_seconds"],
                       how, digits) for k, (p, how) in enumerate(zip(parts, hows, strict=True))]
    return rows + [_sweep_row(f"{env}, total", t["runs"], t["env_steps"], t["wall_seconds"],
                              "", digits)]


def bench_paper_sweeps_5seeds(root: Path) -> str:
    """The 25-run paper-preset sweeps of 2026-12-14 (two envs sharing one card)."""
    lines = ["| env | runs | env steps (all runs) | wall time | env steps/s | how |",
             "|---|---|---|---|---|---|"]
    lines += _parts_table(root, "reacher-paper-5seeds", "reacher",
                          ["sharing the card with the HalfCheetah sweep"], 0)
    lines += _parts_table(root, "halfcheetah-paper-5seeds", "halfcheetah",
                          ["sharing the card with the Reacher sweep (incl. compile)",
                           "alone, after `--resume` (incl. restore)"], 0)
    return "\n".join(lines)


def bench_paper_grid_reacher(root: Path) -> str:
    """The first 100-run Reacher grid, in two device commands."""
    return "\n".join(["| env | runs | env steps (all runs) | sweep wall time | env steps/s | how |",
                      "|---|---|---|---|---|---|"] + _parts_table(
        root, "reacher-paper", "reacher", ["alone; compilation included",
                                           "alone, after `--resume` (restore included)"], 1))


def bench_paper_grids_100(root: Path) -> str:
    """The paper grids of 2026-12-16, one command per env, with their line-search cap."""
    lines = ["| env | runs | line-search cap | env steps (all runs) | sweep wall time | env "
             "steps/s |", "|---|---|---|---|---|---|"]
    for env, folder in (("halfcheetah", "halfcheetah-paper"), ("reacher", "reacher-paper-norm")):
        t = _timing(root, folder)
        sweep = json.loads((_dir(root, folder) / "sweep.json").read_text())
        cap = dict(sweep["train"]["env_overrides"]).get("ls_iterations")
        lines.append(f"| {env} | {t['runs']} | {cap or 'the model\'s (50)'} | "
                     f"{t['env_steps']:,} | {t['wall_seconds']:.1f} s | "
                     f"{t['env_steps'] / t['wall_seconds']:,.0f} |")
    return "\n".join(lines)


def feedback_study_sim(root: Path) -> str:
    """The scripted labelling study: each method's reward model on held-out study pairs and
    on current-policy pairs, and the final true return (``feedback_study.py``'s table)."""
    lines = ["| method | answers | seeds | held-out study pairs: accuracy (per seed) | correlation "
             "of predicted and true segment returns | current-policy pairs: accuracy, first 10% "
             "of updates | last 10% | final true return |", "|---|---|---|---|---|---|---|---|"]
    for method in ("predilect", "baseline"):
        (folder,) = sorted((root / RESULTS / "feedback-study-sim").glob(f"study-{method}-*"))
        (summ,) = json.loads((folder / "summary.json").read_text())
        held = list(json.loads((folder / "heldout.json").read_text())["runs"].values())
        def mean(key: str) -> float:
            return sum(h[key] for h in held) / len(held)
        lines.append(
            f"| {method} | {summ['queries']} | {summ['seeds']} | {mean('accuracy'):.3f} ("
            + ", ".join(f"{h['accuracy']:.2f}" for h in held) + f") | "
            f"{mean('return_correlation'):.2f} | {mean('accuracy_first10'):.3f} | "
            f"{mean('accuracy_last10'):.3f} | {summ['final_return_mean']:.2f} |")
    return "\n".join(lines)


def design_social_nav_tuning(root: Path) -> str:
    """PPO on social navigation's true reward under the settings the defaults came from."""
    rec = json.loads((root / RESULTS / "social_nav-tuning-cpu" / "output.json").read_text())
    (rows,) = rec["tables"]
    lines = ["| progress weight | gamma | log std init | final returns | mean | stars per 1000 "
             "steps |", "|---|---|---|---|---|---|"]
    for r in rows:
        gamma = r["gamma"] + (" (paper)" if r["gamma"] == "0.99" else "")
        lines.append(f"| {r['progress weight']} | {gamma} | {r['log std init']} | "
                     f"{r['final returns']} | {r['mean']} | {r['stars per 1000 steps']} |")
    return "\n".join(lines)


TABLES = {
    "feedback-study-sim": feedback_study_sim,
    "design-social-nav-tuning": design_social_nav_tuning,
    "bench-paper-sweeps-5seeds": bench_paper_sweeps_5seeds,
    "bench-paper-grid-reacher": bench_paper_grid_reacher,
    "bench-paper-grids-100": bench_paper_grids_100,
    "readme-paper-grids": readme_paper_grids,
    "design-selection-reacher": design_selection_reacher,
    "reliability-feedback-load": reliability_feedback_load,
    "bench-update-profile-cpu": bench_update_profile_cpu,
}
