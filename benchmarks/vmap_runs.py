"""Throughput of R vmapped runs vs 1 run of the whole preference-learning update.

  python benchmarks/vmap_runs.py --env halfcheetah --preset paper --runs 1,32 --updates 20 \
      [--sgd-unroll 1,8] [--ls-iterations 0,4]

Each row: R runs (baseline method, budget 400, distinct seeds) as one program; one chunk of
``--updates`` PPO updates is compiled, run once to warm up, then timed. The chunk contains the
first feedback session (200 reward-model epochs) only if it falls in it; the timed chunk is the
second one, which has none for the default settings (the steady state between sessions).
``--sgd-unroll`` repeats each row with PPO's minibatch loop unrolled that many steps;
``--ls-iterations`` repeats each row with the MJX env's line-search cap set to each value.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from predilect_jax.core.train import DynamicParams, TrainConfig, make_train, stack_params, vmap_chunk  # noqa: E402


def time_chunks(cfg: TrainConfig, runs: int, warm: int = 0, timed: int = 1):
    """(seconds of chunk ``warm``, compilation included, seconds of chunk ``timed`` after it)
    of ``runs`` vmapped runs of ``cfg`` (distinct seeds) as one program."""
    prog = make_train(cfg)
    dyn = stack_params([DynamicParams.from_config(cfg)] * runs)
    state = jax.jit(jax.vmap(prog.init))(jax.vmap(jax.random.PRNGKey)(jnp.arange(runs)), dyn)
    chunk = jax.jit(vmap_chunk(prog), donate_argnums=0)
    seconds = []
    for c in (warm, timed):
        t0 = time.perf_counter()
        state, m = chunk(state, dyn, jnp.int32(c))
        jax.block_until_ready(m)
        seconds.append(time.perf_counter() - t0)
    return tuple(seconds)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="halfcheetah")
    p.add_argument("--preset", default="paper")
    p.add_argument("--runs", default="1,32")
    p.add_argument("--updates", type=int, default=20)
    p.add_argument("--sgd-unroll", default="1")
    p.add_argument("--ls-iterations", default="0",
                   help="MJX line-search caps, comma-separated (0: the model's own)")
    a = p.parse_args()
    base_cfg = TrainConfig.from_preset(a.env, a.preset, method="baseline",
                                       updates_per_chunk=a.updates)
    print(f"device: {jax.devices()[0].device_kind}; env {a.env}, preset {a.preset}, "
          f"{base_cfg.ppo.num_envs} envs per run, {a.updates} updates per chunk", flush=True)
    rows = []
    grid = [(r, u, ls) for ls in (int(x) for x in a.ls_iterations.split(","))
            for u in (int(x) for x in a.sgd_unroll.split(","))
            for r in (int(x) for x in a.runs.split(","))]
    for r, unroll, ls in grid:
        cfg = dataclasses.replace(base_cfg, ppo=dataclasses.replace(base_cfg.ppo,
                                                                    sgd_unroll=unroll))
        if ls:
            cfg = cfg.with_env(ls_iterations=ls)
        first, dt = time_chunks(cfg, r)
        sps = r * a.updates * cfg.ppo.batch_size / dt
        cap = str(ls) if ls else "model's"
        rows.append((r, unroll, cap, sps, first))
        print(f"runs={r} sgd_unroll={unroll} ls_iterations={cap}: {sps:,.0f} env steps/s "
              f"(first chunk incl. compile {first:.1f} s)", flush=True)
    base = rows[0][3]
    print()
    print("| runs vmapped | sgd unroll | line-search cap | env steps/s (all runs) | "
          "speed-up vs first row | first chunk (compile) s |")
    print("|---|---|---|---|---|---|")
    for r, u, cap, sps, first in rows:
        print(f"| {r} | {u} | {cap} | {sps:,.0f} | {sps / base:.2f}x | {first:.1f} |")


if __name__ == "__main__":
    main()
