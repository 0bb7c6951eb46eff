"""Reward-model training with bucketed steps (each step computes only the rows that hold
labelled queries) against full-batch steps (every step computes ``pref.batch_size`` rows),
side by side on one machine, and the RL runs per hour that follow.

  python benchmarks/reward_steps.py --env target --budgets 10,50,200 --runs 20 [--sweep]

Part 1, one row per budget: ``--runs`` vmapped reward models trained on random labelled pairs
with the training schedule (10 sessions: the first with ``initial_epochs``, the rest with
``epochs``), timed after a warm-up call, both ways; the parameters of the two ways agree to
float rounding (printed as the largest difference). Part 2 (``--sweep``): whole runs of the
preset (PPO and preference learning, ``--runs`` seeds, one budget) both ways, as env steps/s
and runs per hour.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from predilect_jax.analysis import reward_bench  # noqa: E402
from predilect_jax.core import reward_training, train as train_mod
from predilect_jax.core.state import stack_params  # noqa: E402
from predilect_jax.core.train import TrainConfig, make_train, vmap_train  # noqa: E402


def _full(bs, smallest=8):
    return (bs,)


def time_reward(cfg: TrainConfig, budget: int, runs: int, full: bool) -> tuple[float, object]:
    """(seconds, parameters) of ``runs`` vmapped reward-model trainings at ``budget``."""
    orig = reward_training.reward_buckets
    if full:
        reward_training.reward_buckets = _full
    try:
        prog = make_train(cfg)
        k_pool = jax.random.PRNGKey(123)
        nf = len(prog.env.feature_names)
        t, o, a = cfg.pref.segment_length, prog.env.observation_size, prog.env.action_size
        n = 256
        ks = jax.random.split(k_pool, 4)
        segs = reward_bench.segments.Segments(
            jax.random.normal(ks[0], (n, t, o)), jax.random.uniform(ks[1], (n, t, a), minval=-1),
            jax.random.normal(ks[2], (n, t)), jax.random.uniform(ks[3], (n, t, nf)),
            jnp.zeros((n, t)))
        pool = reward_bench.Pool(segs, jnp.zeros(n, jnp.int32), 1)
        dyn = stack_params([reward_bench.variant_params(prog, "predilect", budget)] * runs)
        p = prog.with_run_axis(train_mod.RUN_AXIS)
        fn = jax.jit(jax.vmap(lambda k, d: reward_bench.train_on_pool(p, k, pool, d).reward_params,
                              axis_name=train_mod.RUN_AXIS))
        keys = jax.vmap(jax.random.PRNGKey)(jnp.arange(runs))
        jax.block_until_ready(fn(keys, dyn))
        t0 = time.perf_counter()
        out = jax.block_until_ready(fn(keys, dyn))
        return time.perf_counter() - t0, out
    finally:
        reward_training.reward_buckets = orig


def time_runs(cfg: TrainConfig, budget: int, runs: int, full: bool) -> float:
    """Seconds of ``runs`` whole vmapped runs (PPO and preference learning), after a warm-up."""
    orig = reward_training.reward_buckets
    if full:
        reward_training.reward_buckets = _full
    try:
        prog = make_train(cfg)
        dyn = stack_params([train_mod.DynamicParams.from_config(cfg, method="predilect",
                                                                queries=budget)] * runs)
        fn = jax.jit(vmap_train(prog))
        keys = jax.vmap(jax.random.PRNGKey)(jnp.arange(runs))
        jax.block_until_ready(fn(keys, dyn)[1])
        t0 = time.perf_counter()
        jax.block_until_ready(fn(keys, dyn)[1])
        return time.perf_counter() - t0
    finally:
        reward_training.reward_buckets = orig


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="target")
    p.add_argument("--preset", default="paper")
    p.add_argument("--budgets", default="10,50,200")
    p.add_argument("--runs", type=int, default=20)
    p.add_argument("--steps", type=int, default=None, help="env steps per run in --sweep")
    p.add_argument("--sweep", action="store_true", help="also time whole runs")
    a = p.parse_args()
    cfg = TrainConfig.from_preset(a.env, a.preset, method="predilect")
    print(f"device: {jax.devices()[0].device_kind}; env {a.env}, preset {a.preset}, "
          f"{a.runs} runs vmapped, reward MLP {tuple(cfg.pref.reward_hidden)}, batch "
          f"{cfg.pref.batch_size}, segments of {cfg.pref.segment_length}", flush=True)
    rows = []
    for b in (int(x) for x in a.budgets.split(",")):
        full, pf = time_reward(cfg, b, a.runs, True)
        fast, pb = time_reward(cfg, b, a.runs, False)
        diff = max(float(jnp.abs(x - y).max()) for x, y in zip(jax.tree.leaves(pf),
                                                               jax.tree.leaves(pb)))
        rows.append((b, full, fast, diff))
        print(f"budget {b}: full {full:.2f} s, bucketed {fast:.2f} s", flush=True)
    print()
    print("| budget | full-batch steps s | bucketed steps s | speed-up | largest parameter "
          "difference |")
    print("|---|---|---|---|---|")
    for b, full, fast, diff in rows:
        print(f"| {b} | {full:.2f} | {fast:.2f} | {full / fast:.2f}x | {diff:.1e} |")
    if a.sweep:
        if a.steps:
            cfg = TrainConfig.from_preset(a.env, a.preset, method="predilect", total_steps=a.steps)
        steps = cfg.num_chunks * cfg.steps_per_chunk
        print()
        print(f"whole runs: {steps:,} env steps each, {a.runs} vmapped")
        print("| budget | full-batch env steps/s | bucketed env steps/s | full runs/h | "
              "bucketed runs/h | speed-up |")
        print("|---|---|---|---|---|---|")
        for b in (int(x) for x in a.budgets.split(",")):
            full = time_runs(cfg, b, a.runs, True)
            fast = time_runs(cfg, b, a.runs, False)
            print(f"| {b} | {a.runs * steps / full:,.0f} | {a.runs * steps / fast:,.0f} | "
                  f"{a.runs * 3600 / full:,.0f} | {a.runs * 3600 / fast:,.0f} | "
                  f"{full / fast:.2f}x |", flush=True)


if __name__ == "__main__":
    main()
