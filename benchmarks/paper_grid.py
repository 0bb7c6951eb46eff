"""The 100-run paper grid's wall time per physics backend and line-search cap, and raw stepping.

  python benchmarks/paper_grid.py --env halfcheetah --physics jax,warp --ls-iterations 4,0 \
      [--steps 1000000] [--stepping 1024,4096,16384] [--json benchmarks/results/FILE.json]

Grid rows: the paper's grid (baseline, predilect and llm-only at 100/200/400 queries plus
ppo-true, 10 seeds: 100 runs, paper preset) as one sweep per (physics, cap), in one process on
one card, each into a fresh temporary folder (compilation, the 10 feedback sessions and the
final checkpoint included, as ``predilect sweep`` runs it). ``--steps`` shortens every run
(the table says so); ``--seeds`` shrinks the grid. Stepping rows: ``--stepping`` batch sizes
of the bare env under random actions (``env_throughput.rate``), per (physics, cap). The table
is printed last; ``--json`` writes the rows with the device and versions.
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
from predilect_jax import results  # noqa: E402
from predilect_jax.config import TrainConfig  # noqa: E402
from predilect_jax.grid import build_grid  # noqa: E402
from predilect_jax.sweep import Sweep  # noqa: E402

METHODS = ["baseline", "predilect", "llm-only", "ppo-true"]
QUERIES = [100, 200, 400]


def grid_row(env: str, physics: str, cap: int, steps: int | None, seeds: int,
             chunk: int) -> dict:
    """One sweep of the paper grid; its wall time and env steps/s."""
    settings = {"updates_per_chunk": chunk, **({"total_steps": steps} if steps else {})}
    if envs.is_mjx(env):  # the pure-JAX envs (a quick check of the script) have no physics
        settings.update({"env.physics": physics, "env.ls_iterations": cap})
    cfg = TrainConfig.from_settings(env, "paper", settings, method="baseline", queries=400)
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
    env_steps = len(specs) * cfg.num_chunks * cfg.steps_per_chunk
    assert out["complete"]
    return {"what": f"grid, {len(specs)} runs", "physics": physics, "ls_iterations": cap,
            "steps_per_run": cfg.num_chunks * cfg.steps_per_chunk, "wall_seconds": wall,
            "env_steps": env_steps, "env_steps_per_second": env_steps / wall}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="halfcheetah")
    p.add_argument("--physics", default="jax", help="comma-separated: jax, warp")
    p.add_argument("--ls-iterations", default="4", help="comma-separated caps (0: the model's)")
    p.add_argument("--steps", type=int, default=None, help="env steps per run (default: 1M)")
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--chunk", type=int, default=25, help="PPO updates per compiled chunk")
    p.add_argument("--stepping", default="", help="batch sizes of raw stepping, comma-separated")
    p.add_argument("--stepping-steps", type=int, default=100)
    p.add_argument("--no-grid", action="store_true", help="raw stepping rows only")
    p.add_argument("--json", default=None, help="write the rows here")
    a = p.parse_args()
    physics = [x for x in a.physics.split(",") if x]
    caps = [int(x) for x in a.ls_iterations.split(",") if x]
    rows = []
    print(f"device: {jax.devices()[0].device_kind}; env {a.env}", flush=True)
    for ph in physics:
        for cap in caps:
            if not a.no_grid:
                rows.append(grid_row(a.env, ph, cap, a.steps, a.seeds, a.chunk))
                print(rows[-1], flush=True)
            for b in (int(x) for x in a.stepping.split(",") if x):
                sps = rate(a.env, b, a.stepping_steps, cap or None, physics=ph)
                rows.append({"what": f"stepping, B={b}", "physics": ph, "ls_iterations": cap,
                             "env_steps_per_second": sps})
                print(rows[-1], flush=True)
    if a.json:
        results.write_json(Path(a.json), {"device": jax.devices()[0].device_kind,
                                          "env": a.env, "rows": rows,
                                          "environment": results.environment_info()})
    print()
    print("| what | physics | line-search cap | steps per run | wall time s | env steps/s |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        cap = r["ls_iterations"] or "model's"
        wall = f"{r['wall_seconds']:.1f}" if "wall_seconds" in r else "-"
        per = f"{r['steps_per_run']:,}" if "steps_per_run" in r else "-"
        print(f"| {r['what']} | {r['physics']} | {cap} | {per} | {wall} | "
              f"{r['env_steps_per_second']:,.0f} |")


if __name__ == "__main__":
    main()
