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
    """The Reacher CPU probe of highlight forms and explainers (last-10% means): return,
    saturation, Spearman, the share of labelled queries explained, the gradient cosine."""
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
    lines = ["| setting | final return | saturated steps | Spearman | queries explained | "
             "gradient cosine |", "|---|---|---|---|---|---|"]
    for label, rs in groups:
        cols = [" / ".join(_ret(r["final_return_mean"]) for r in rs),
                " / ".join(f"{r['reward_saturation_last10']:.2f}" for r in rs),
                " / ".join(f"{r['reward_spearman_last10']:.2f}" for r in rs),
                " / ".join(f"{r['explained_fraction_last10']:.2f}" for r in rs),
                " / ".join(f"{r['grad_cosine_last10']:+.2f}" for r in rs)]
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
    (share,) = [r["share of an update"].split()[0] for r in rows if r["part"] == "feedback session"]
    m = re.search(r"at every update ([\d.]+) ms .*at every 10th ([\d.]+) ms .*: ([\d.]+x)", text)
    return parts, [m[1], m[2], m[3], share]


def bench_update_profile_cpu(root: Path) -> str:
    """Where an update's time goes on the CPU, from update_profile's text outputs."""
    (t, (t1, t10, tx, tshare)), (s, (s1, s10, sx, sshare)) = (_profile(root, "target"),
                                                              _profile(root, "social_nav"))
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
    lines.insert(8, f"| a session every 20 updates, per update, as a share of an update without "
                    f"one | {tshare} | {sshare} |")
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


def bench_reacher_sharing(root: Path) -> str:
    """The 25-run Reacher sweep (sharing its card) against the 100-run grid (alone): how much
    more throughput than runs the grid had."""
    shared, alone = _timing(root, "reacher-paper-5seeds"), _timing(root, "reacher-paper")
    rate = {k: t["env_steps"] / t["wall_seconds"] for k, t in (("shared", shared),
                                                               ("alone", alone))}
    runs, speed = alone["runs"] / shared["runs"], rate["alone"] / rate["shared"]
    return (f"The {shared['runs']}-run Reacher sweep ran at {rate['shared'] / 1000:,.0f}k env "
            f"steps/s next to the HalfCheetah sweep, the {alone['runs']}-run grid at "
            f"{rate['alone'] / 1000:,.0f}k alone: {runs:.0f} times the runs, {speed:.0f} times the "
            "env steps/s" + (", more than the extra runs explain." if speed > runs else "."))


def _ls_check(root: Path, env: str) -> tuple[dict[str, dict[str, str]], float]:
    """ls_cap_check's rows by run and its mean 100-step return, for one env."""
    rec = json.loads((root / f"benchmarks/results/ls_cap_check-{env}-cpu.json").read_text())
    (rows,) = rec["tables"]
    mean = float(re.search(r"mean 100-step return (-?[\d.]+)", rec["stdout"])[1])
    return {r["run"]: r for r in rows}, mean


def bench_ls_cap_returns(root: Path) -> str:
    """The mean 100-step return of the line-search check per env, and whether cap 8 gave cap
    4's numbers."""
    names = {"halfcheetah": "HalfCheetah", "walker2d": "Walker2d", "reacher": "Reacher"}
    checks = {env: _ls_check(root, env) for env in names}
    same = all({k: v for k, v in rows["cap 8"].items() if k != "run"}
               == {k: v for k, v in rows["cap 4"].items() if k != "run"}
               for rows, _ in checks.values())
    returns = ", ".join(f"{mean:.1f} for {names[env]}" for env, (_, mean) in checks.items())
    return (f"(The mean 100-step return there is {returns}.) Cap 8 gives "
            + ("the same numbers as cap 4 on all three." if same else
               "other numbers than cap 4 on at least one env."))


def bench_ls_cap_cpu(root: Path) -> str:
    """The line-search cap on the 2-core CPU: stepping alone and a paper-preset update."""
    def rec(name: str) -> tuple[list[dict[str, str]], str]:
        r = json.loads((root / f"benchmarks/results/{name}.json").read_text())
        (rows,) = r["tables"]
        return rows, r["command"]
    steps, _ = rec("env_throughput-halfcheetah-ls-cpu")
    step = {r["line-search cap"]: r for r in steps if r["env"] == "halfcheetah"}
    upds, command = rec("vmap_runs-halfcheetah-ls-cpu")
    upd = {r["line-search cap"]: r["env steps/s (all runs)"] for r in upds}
    updates = re.search(r"--updates (\d+)", command)[1]
    num = lambda x: float(x.replace(",", ""))  # noqa: E731
    model, sps = "model's", "env steps/s"
    return "\n".join([
        "| what | env steps/s, the model's cap (50) | cap 4 | ratio | file |",
        "|---|---|---|---|---|",
        f"| {step['50']['parallel envs']} envs, stepping alone (random actions) | "
        f"{step['50'][sps]} | {step['4'][sps]} | {num(step['4'][sps]) / num(step['50'][sps]):.2f} "
        "| `env_throughput-halfcheetah-ls-cpu.json` |",
        f"| one paper-preset run, a timed chunk of {updates} updates | {upd[model]} | {upd['4']} "
        f"| {num(upd['4']) / num(upd[model]):.2f} | `vmap_runs-halfcheetah-ls-cpu.json` |"])


def bench_ppo_true_cap(root: Path) -> str:
    """The HalfCheetah grids' PPO on the true reward with the cap and without it."""
    def row(folder: str) -> dict:
        (r,) = [r for r in _summary(root, folder) if r["method"] == "ppo-true"]
        return r
    capped, uncapped = row("halfcheetah-paper"), row("halfcheetah-paper-5seeds")
    first = capped["final_return_per_seed"][:uncapped["seeds"]]
    return "\n".join([
        f"- capped, seeds 0-{len(first) - 1}: mean {sum(first) / len(first):.0f};",
        f"- uncapped (the {uncapped['seeds']}-seed sweep), seeds 0-{uncapped['seeds'] - 1}: mean "
        f"{uncapped['final_return_mean']:.0f} ± {uncapped['final_return_ci95']:.0f};",
        f"- capped, all {capped['seeds']} seeds: {capped['final_return_mean']:.0f} ± "
        f"{capped['final_return_ci95']:.0f}."])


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


def _studies(root: Path) -> dict[str, Path]:
    return {m: next(iter(sorted((root / RESULTS / "feedback-study-sim").glob(f"study-{m}-*"))))
            for m in ("predilect", "baseline")}


def feedback_study_sim_run(root: Path) -> str:
    """The scripted study's answers (its ``report.md``) and each training's wall time."""
    (rows,) = _md_tables((root / RESULTS / "feedback-study-sim" / "report.md").read_text())
    rep = {r["measure"]: r["value"] for r in rows}
    none = "share of 'none'"
    secs = {m: _timing(root, str(f.relative_to(root / RESULTS)))["wall_seconds"]
            for m, f in _studies(root).items()}
    return (f"{rep['finished answers']} answers from {rep['participants']} participants, "
            f"{rep['A/B answers with a text']} of the A/B answers with a text, "
            f"{rep[none]} \"none\" (`report.md`); training took "
            f"{secs['predilect']:.0f} s for PREDILECT and {secs['baseline']:.0f} s for the "
            "baseline (the `timing.json` of each `study-*` folder).")


def feedback_study_sim_reading(root: Path) -> str:
    """What the scripted study's held-out scores say, beside PPO on the true reward."""
    held = {m: json.loads((f / "heldout.json").read_text()) for m, f in _studies(root).items()}
    def mean(m: str, key: str) -> float:
        runs = list(held[m]["runs"].values())
        return sum(r[key] for r in runs) / len(runs)
    acc = {m: mean(m, "accuracy") for m in held}
    cor = {m: mean(m, "return_correlation") for m in held}
    (ppo,) = [r for r in _summary(root, "social_nav-ppo-true") if r["method"] == "ppo-true"]
    how = "only a little better than chance" if max(acc.values()) < 0.65 else "better than chance"
    helps = acc["predilect"] > acc["baseline"] and cor["predilect"] > cor["baseline"]
    return (f"Both reward models order the {held['predilect']['heldout_pairs']} held-out pairs of "
            f"the study's own policy {how} ({acc['predilect']:.2f} with the explanations, "
            f"{acc['baseline']:.2f} without), and the explanations "
            + ("help" if helps else "do not help") + " here: the correlation of predicted and "
            f"true returns is {cor['predilect']:.2f} with them against {cor['baseline']:.2f} "
            f"without. PPO on the true reward reaches {ppo['final_return_mean']:.2f} "
            "(`experiments/results/social_nav-ppo-true/`).")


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


def _gpu_record(root: Path, name: str) -> str:
    """A GPU benchmark's recorded output (benchmarks/record.py): its tables, then the card,
    date and file."""
    r = json.loads((root / f"benchmarks/results/{name}.json").read_text())
    card = r["stdout"].splitlines()[0].removeprefix("device: ").split(";")[0]
    out = []
    for rows in r["tables"]:
        head = list(rows[0])
        out += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        out += ["| " + " | ".join(row[h] for h in head) + " |" for row in rows]
        out.append("")
    return "\n".join(out) + (f"\n{card}, {r['date'][:10]}, `{r['command']}` "
                             f"(`benchmarks/results/{name}.json`)")


def bench_gpu_vmap_runs(root: Path) -> str:
    return _gpu_record(root, "vmap_runs-halfcheetah-1-32-gpu")


def bench_gpu_env_throughput(root: Path) -> str:
    return _gpu_record(root, "env_throughput-social_nav-gpu")


def bench_gpu_ls_cap_env(root: Path) -> str:
    return _gpu_record(root, "env_throughput-halfcheetah-ls-gpu")


TABLES = {
    "bench-gpu-vmap-runs": bench_gpu_vmap_runs,
    "bench-gpu-env-throughput": bench_gpu_env_throughput,
    "bench-gpu-ls-cap-env": bench_gpu_ls_cap_env,
    "feedback-study-sim": feedback_study_sim,
    "design-social-nav-tuning": design_social_nav_tuning,
    "bench-paper-sweeps-5seeds": bench_paper_sweeps_5seeds,
    "bench-paper-grid-reacher": bench_paper_grid_reacher,
    "bench-paper-grids-100": bench_paper_grids_100,
    "readme-paper-grids": readme_paper_grids,
    "design-selection-reacher": design_selection_reacher,
    "reliability-feedback-load": reliability_feedback_load,
    "bench-update-profile-cpu": bench_update_profile_cpu,
    "bench-reacher-sharing": bench_reacher_sharing,
    "bench-ls-cap-returns": bench_ls_cap_returns,
    "bench-ls-cap-cpu": bench_ls_cap_cpu,
    "bench-ppo-true-cap": bench_ppo_true_cap,
    "feedback-study-sim-run": feedback_study_sim_run,
    "feedback-study-sim-reading": feedback_study_sim_reading,
}
