"""The 100-run paper grid's wall time per physics backend and line-search cap, against raw
stepping, and the cost of PREDILECT's update against the baseline's.

  python benchmarks/paper_grid.py --env halfcheetah --physics jax,warp --ls-iterations 4,0 \
      [--steps 1000000] [--stepping 1024,4096,16384] [--update-ratio 20] \
      [--json benchmarks/results/paper-grid.json]

Grid rows: the paper's grid (baseline, predilect and llm-only at 100/200/400 queries plus
ppo-true, 10 seeds: 100 runs, paper preset) as one sweep per (physics, cap), in one process on
one card, each into a fresh temporary folder (compilation, the 10 feedback sessions and the
final checkpoint included, as ``predilect sweep`` runs it), each with raw stepping of the same
physics at the grid's total batch (runs x envs per run) measured right after. ``--steps``
shortens every run (the table says so); ``--seeds`` shrinks the grid. ``--stepping`` adds raw
stepping at other batch sizes; ``--update-ratio N`` times N updates of PREDILECT against the
baseline at the grid's run count. The table is printed last; ``--json`` writes the rows with the
card and versions.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402

import envs  # noqa: E402

from benchmarks.env_throughput import rate  # noqa: E402
from benchmarks.vmap_runs import time_chunks  # noqa: E402
from predilect_jax.runs import results  # noqa: E402
from predilect_jax.config import TrainConfig  # noqa: E402
from predilect_jax.runs.grid import build_grid  # noqa: E402
from predilect_jax.runs.sweep import Sweep  # noqa: E402

METHODS = ["baseline", "predilect", "llm-only", "ppo-true"]
QUERIES = [100, 200, 400]


def grid_row(env: str, physics: str, cap: int, steps: int | None, seeds: int,
             chunk: int, raw_steps: int) -> dict:
    """One sweep of the paper grid (its wall time and env steps/s) and, in the same process,
    raw stepping of the same physics at the grid's total batch (runs x envs per run)."""
    cfg = _config(env, physics, cap, steps, chunk)
    specs = build_grid(METHODS, QUERIES, seeds, cfg.pref.max_queries)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "grid"
        folder.mkdir()
        meta = {"train": results.json_form(cfg), "env": env,
                "grid": [dataclasses.asdict(s) for s in specs],
                "steps_per_run": cfg.num_chunks * cfg.steps_per_chunk}
        results.write_json(folder / "sweep.json", meta)
        t0 = time.perf_counter()
        out = Sweep(cfg, specs, folder, meta, checkpoint_every=10**6).run()
        wall = time.perf_counter() - t0
    assert out["complete"]
    env_steps = len(specs) * cfg.num_chunks * cfg.steps_per_chunk
    batch = len(specs) * cfg.ppo.num_envs
    raw = rate(env, batch, raw_steps, **_physics(env, physics, cap))
    return {"runs": len(specs), "physics": physics, "ls_iterations": cap,
            "card": jax.devices()[0].device_kind, "steps_per_run": meta["steps_per_run"],
            "wall_s": wall, "env_steps": env_steps, "env_steps_per_s": env_steps / wall,
            "raw_batch": batch, "raw_env_steps_per_s": raw,
            "grid_vs_raw": env_steps / wall / raw}


def update_ratio(env: str, physics: str, cap: int, runs: int, updates: int) -> dict:
    """Seconds per update of ``runs`` vmapped runs of predilect and of baseline: a chunk of
    ``updates`` updates without a feedback session, timed after another one (the compilation)."""
    out = {}
    for method in ("baseline", "predilect"):
        cfg = _config(env, physics, cap, None, updates, method=method)
        sessions = {u for u, _ in cfg.session_schedule()}
        warm, timed = [c for c in range(cfg.num_chunks)
                       if not sessions & set(range(c * updates, (c + 1) * updates))][:2]
        out[method] = time_chunks(cfg, runs, warm, timed)[1] / updates
    return {"runs": runs, "physics": physics, "ls_iterations": cap,
            "baseline_s_per_update": out["baseline"], "predilect_s_per_update": out["predilect"],
            "ratio": out["predilect"] / out["baseline"]}


def _physics(env: str, physics: str, cap: int) -> dict:
    """The env overrides of a (physics, cap); none for the pure-JAX envs (a quick check of the
    script), which have no physics settings."""
    return {"physics": physics, "ls_iterations": cap} if envs.is_mjx(env) else {}


def _config(env, physics, cap, steps, chunk, method="baseline") -> TrainConfig:
    settings = {"updates_per_chunk": chunk, **({"total_steps": steps} if steps else {}),
                **{f"env.{k}": v for k, v in _physics(env, physics, cap).items()}}
    return TrainConfig.from_settings(env, "paper", settings, method=method, queries=400)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="halfcheetah")
    p.add_argument("--physics", default="jax", help="comma-separated: jax, warp")
    p.add_argument("--ls-iterations", default="4", help="comma-separated caps (0: the model's)")
    p.add_argument("--steps", type=int, default=None, help="env steps per run (default: 1M)")
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--chunk", type=int, default=25, help="PPO updates per compiled chunk")
    p.add_argument("--raw-steps", type=int, default=100, help="steps of each raw-stepping row")
    p.add_argument("--stepping", default="", help="more raw-stepping batch sizes, e.g. "
                   "1024,4096,16384")
    p.add_argument("--update-ratio", type=int, default=0, metavar="UPDATES",
                   help="also time UPDATES updates of predilect against baseline at the grid's "
                        "run count (first physics and cap)")
    p.add_argument("--no-grid", action="store_true", help="no grid rows")
    p.add_argument("--json", default=None, help="write the rows here, e.g. "
                   "benchmarks/results/paper-grid.json")
    a = p.parse_args()
    physics = [x for x in a.physics.split(",") if x]
    caps = [int(x) for x in a.ls_iterations.split(",") if x]
    card = jax.devices()[0].device_kind
    print(f"device: {card}; env {a.env}", flush=True)
    rows, stepping, ratio = [], [], None
    for ph in physics:
        for cap in caps:
            if not a.no_grid:
                rows.append(grid_row(a.env, ph, cap, a.steps, a.seeds, a.chunk, a.raw_steps))
                print(rows[-1], flush=True)
            for b in (int(x) for x in a.stepping.split(",") if x):
                stepping.append({"batch": b, "physics": ph, "ls_iterations": cap, "card": card,
                                 "env_steps_per_s": rate(a.env, b, a.raw_steps,
                                                         **_physics(a.env, ph, cap))})
                print(stepping[-1], flush=True)
    if a.update_ratio:
        runs = len(build_grid(METHODS, QUERIES, a.seeds, 400))
        ratio = update_ratio(a.env, physics[0], caps[0], runs, a.update_ratio)
        print(ratio, flush=True)
    if a.json:
        results.write_json(Path(a.json), {
            "card": card, "env": a.env, "rows": rows, "stepping": stepping,
            "predilect_vs_baseline_update": ratio and ratio["ratio"], "update_timing": ratio,
            "environment": results.environment_info()})
    print()
    print("| runs | physics | line-search cap | steps per run | wall s | env steps/s | raw "
          "stepping at the same batch | grid / raw |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['runs']} | {r['physics']} | {r['ls_iterations'] or 'model'} | "
              f"{r['steps_per_run']:,} | {r['wall_s']:.1f} | {r['env_steps_per_s']:,.0f} | "
              f"{r['raw_env_steps_per_s']:,.0f} (B={r['raw_batch']}) | {r['grid_vs_raw']:.2f} |")
    for r in stepping:
        print(f"| raw stepping B={r['batch']} | {r['physics']} | {r['ls_iterations'] or 'model'}"
              f" | - | - | {r['env_steps_per_s']:,.0f} | - | - |")
    if ratio:
        print(f"PREDILECT update / baseline update at {ratio['runs']} runs: {ratio['ratio']:.3f}")


if __name__ == "__main__":
    main()
