"""Where does Reacher's return go without a control-cost signal? PPO on three rewards.

  python experiments/reacher_reward_variants.py [--steps 1000000] [--seeds 3]

The paper preset's PPO for Reacher, trained on
  * ``true``: Reacher's reward, -distance - sum(action^2) (the ppo-true method);
  * ``distance``: minus the fingertip distance alone (the true reward with the control cost
    added back), i.e. what a reward model that only learned the distance would give;
  * ``zero``: no reward at all, so nothing but PPO's own dynamics moves the policy.
All variants and seeds are one vmapped program (the variant is a dynamic weight). Prints, per
variant, the final true return (episodes of the last 10% of updates) and the per-step
fingertip distance and control cost over the first 5% and the last 10% of updates.
Results: experiments/archive/reacher-paper/README.md.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import envs  # noqa: E402
from envs.wrappers import wrap  # noqa: E402
from predilect_jax.runs import results  # noqa: E402
from predilect_jax.core.ppo import PPO, PPOParams  # noqa: E402
from predilect_jax.core.train import TrainConfig  # noqa: E402

# (weight of the true reward, weight of the control cost added back)
VARIANTS = {"true": (1.0, 0.0), "distance": (1.0, 1.0), "zero": (0.0, 0.0)}


def reward_fn(weights, obs, action, next_obs, true_reward):
    del obs, next_obs
    ctrl = jnp.sum(jnp.square(jnp.clip(action, -1.0, 1.0)), axis=-1)  # the env clips too
    return weights[0] * true_reward + weights[1] * ctrl


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=1_000_000)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--chunk", type=int, default=100, help="updates per compiled call")
    a = p.parse_args()
    cfg = TrainConfig.from_preset("reacher", "paper", method="ppo-true")
    env = envs.make("reacher")
    assert env.config.reward_control_weight == 1.0
    ppo = PPO(wrap(env), cfg.ppo, reward_fn)
    hp = PPOParams.from_config(cfg.ppo)
    names = [n for n in VARIANTS for _ in range(a.seeds)]
    weights = jnp.asarray([VARIANTS[n] for n in names])
    keys = jax.vmap(jax.random.PRNGKey)(jnp.asarray([s for _ in VARIANTS for s in range(a.seeds)]))
    chunks = -(-(a.steps // cfg.ppo.batch_size) // a.chunk)  # whole chunks: at least --steps

    def one_update(state, w):
        state, m, traj = ppo.update(state, hp, w)
        act = jnp.clip(traj.action, -1.0, 1.0)
        return state, dict(episode_return=m["episode_return"],
                           distance=traj.features[..., 0].mean(),
                           ctrl=jnp.square(act).sum(-1).mean())

    def chunk(state, w):
        return jax.lax.scan(lambda s, _: one_update(s, w), state, None, length=a.chunk)

    state = jax.jit(jax.vmap(lambda k: ppo.init(k, hp)))(keys)
    run = jax.jit(jax.vmap(chunk))
    out, t0 = [], time.perf_counter()
    for c in range(chunks):
        state, m = run(state, weights)
        out.append(jax.tree.map(np.asarray, m))
        done = (c + 1) * a.chunk * cfg.ppo.batch_size
        print(f"chunk {c + 1}/{chunks}: {done:,} steps per run, "
              f"{len(names) * done / (time.perf_counter() - t0):,.0f} steps/s", flush=True)
    m = {k: np.concatenate([o[k] for o in out], axis=1) for k in out[0]}
    n = m["distance"].shape[1]
    head, tail = slice(0, max(1, n // 20)), slice(n - max(1, n // 10), n)
    final = results.last_returns(m["episode_return"])
    print()
    print(f"{a.seeds} seeds x {n * cfg.ppo.batch_size:,} env steps per run, paper preset")
    print("| PPO reward | final true return (per seed) | fingertip distance (m) | "
          "control cost per step |")
    print("|---|---|---|---|")
    for v in VARIANTS:
        i = [j for j, nm in enumerate(names) if nm == v]
        d, c = m["distance"][i], m["ctrl"][i]
        print(f"| {v} | {np.mean(final[i]):.1f} ({' / '.join(f'{x:.1f}' for x in final[i])}) | "
              f"{d[:, head].mean():.3f} -> {d[:, tail].mean():.3f} | "
              f"{c[:, head].mean():.2f} -> {c[:, tail].mean():.2f} |")


if __name__ == "__main__":
    main()
