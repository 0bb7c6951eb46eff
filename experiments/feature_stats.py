"""Distribution of per-segment feature extremes over a PPO run, to set explainer thresholds.

  python experiments/feature_stats.py --env halfcheetah --preset paper --steps 100000

Trains PPO on the true reward and, after each chunk, reads the segments in the buffer (those the
teacher would be shown) and prints quantiles of each feature's per-segment maximum and minimum.
The explainer mentions a feature when the preferred segment's maximum exceeds its high threshold
or its minimum falls below its low one (``teacher.rule_explanation``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from predilect_jax.core.train import DynamicParams, TrainConfig, make_train  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="halfcheetah")
    p.add_argument("--preset", default="paper")
    p.add_argument("--steps", type=int, default=100_000)
    p.add_argument("--reports", type=int, default=5)
    a = p.parse_args()

    base = TrainConfig.from_preset(a.env, a.preset, method="ppo-true")
    per_chunk = max(1, a.steps // a.reports // base.ppo.batch_size)
    cfg = TrainConfig.from_preset(a.env, a.preset, method="ppo-true", updates_per_chunk=per_chunk,
                                  total_steps=per_chunk * base.ppo.batch_size * a.reports)
    prog = make_train(cfg)
    dyn = DynamicParams.from_config(cfg)
    state = jax.jit(prog.init)(jax.random.PRNGKey(0), dyn)
    chunk = jax.jit(prog.step_chunk)
    names = prog.env.feature_names
    qs = (0.1, 0.25, 0.5, 0.75, 0.9)
    print(f"{a.env} ({a.preset}); quantiles {qs} of per-segment max / min")
    for c in range(cfg.num_chunks):
        state, m = chunk(state, dyn, jnp.int32(c))
        buf = state.segments
        filled = np.asarray(jnp.arange(buf.stored.features.shape[1])[None] <
                            jnp.minimum(buf.count, buf.stored.features.shape[1])[:, None])
        feats = np.asarray(buf.stored.features)[filled]  # [N, L, F]
        steps = int(m["env_steps"][-1])
        ret = float(np.nanmean(m["episode_return"]))
        for f, name in enumerate(names):
            hi = np.quantile(feats[:, :, f].max(1), qs)
            lo = np.quantile(feats[:, :, f].min(1), qs)
            print(f"steps {steps:>8,} return {ret:8.1f} {name:>20}: max {np.round(hi, 3)} "
                  f"min {np.round(lo, 3)} (n={len(feats)})", flush=True)


if __name__ == "__main__":
    main()
