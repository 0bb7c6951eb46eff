"""PPO on social navigation's true reward under the settings its defaults were chosen from.

  python experiments/social_nav_tuning.py [--steps 500000] [--seeds 3]

Per row (the env's progress weight, the discount, the initial log std; the rest is the
``paper`` preset), trains PPO on the true reward for ``--seeds`` seeds vmapped in one program
and prints each seed's final true return (mean episode return over the last 10% of updates,
as ``summary.json`` reports it: over the updates that logged a finished episode), their mean,
and the stars collected per 1000 env steps over the last 10% of all updates. The progress weight is part of the reward, so returns under weights 0.04
and 0.1 are on different scales; the stars compare behaviour across rows. Results:
docs/design.md, "Social navigation".
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import jax
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from predilect_jax.runs import results  # noqa: E402
from predilect_jax.core.train import DynamicParams, TrainConfig, make_train, vmap_train  # noqa: E402

# (progress weight, gamma, log std init): the paper's discount and the env's first weight,
# then the steps that led to the defaults (weight 0.1, gamma 0.95, log std 0).
ROWS = ((0.04, 0.99, 0.0), (0.04, 0.95, -0.5), (0.1, 0.99, -0.5), (0.1, 0.95, -0.5),
        (0.1, 0.95, 0.0))


def final_returns(weight: float, gamma: float, log_std: float, steps: int,
                  seeds: int) -> tuple[np.ndarray, np.ndarray]:
    """``[seeds]`` final true returns and stars per 1000 env steps (last 10% of updates) of PPO
    on the true reward under one row's settings."""
    cfg = TrainConfig.from_preset("social_nav", "paper", method="ppo-true", total_steps=steps)
    cfg = dataclasses.replace(cfg, ppo=dataclasses.replace(cfg.ppo, gamma=gamma,
                                                           log_std_init=log_std))
    cfg = cfg.with_env(progress_weight=weight)
    prog = make_train(cfg)
    dyn = DynamicParams.from_config(cfg)
    dyns = jax.tree.map(lambda x: np.stack([x] * seeds), dyn)
    rngs = jax.random.split(jax.random.PRNGKey(0), seeds)
    _, metrics = jax.jit(vmap_train(prog))(rngs, dyns)
    stars = np.asarray(metrics["goal_collected"])  # [seeds, updates], per-step means
    tail = max(1, stars.shape[1] // 10)
    return (results.last_returns(np.asarray(metrics["episode_return"])),
            1000 * stars[:, -tail:].mean(1))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=500_000)
    p.add_argument("--seeds", type=int, default=3)
    a = p.parse_args()
    print(f"social_nav, paper preset, PPO on the true reward, {a.steps:,} env steps, "
          f"{a.seeds} seeds; final true return = mean over the last 10% of updates")
    print("| progress weight | gamma | log std init | final returns | mean | stars per 1000 "
          "steps | seconds |")
    print("|---|---|---|---|---|---|---|")
    for weight, gamma, log_std in ROWS:
        t0 = time.time()
        r, stars = final_returns(weight, gamma, log_std, a.steps, a.seeds)
        print(f"| {weight} | {gamma} | {log_std:g} | {' / '.join(f'{x:.2f}' for x in r)} | "
              f"{r.mean():.2f} | {' / '.join(f'{x:.1f}' for x in stars)} | "
              f"{time.time() - t0:.0f} |", flush=True)


if __name__ == "__main__":
    main()
