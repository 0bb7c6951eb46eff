"""Reference behaviour on the social-navigation corridor: random and scripted policies.

  python experiments/social_nav_reference.py --envs 256 --steps 2000

Per policy, over all envs: stars collected, human contacts and wall contacts per 1000 steps,
and the mean true return of finished episodes; the same per-step quantities the trainer logs
for PPO (``goal_collected``, ``human_contacts``, ``wall_contact``), so they compare with a run's
metrics.csv.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import envs  # noqa: E402
from envs.wrappers import wrap  # noqa: E402
from predilect_jax.feedback.queries import towards_star  # noqa: E402


def rollout(policy: str, n: int, steps: int, seed: int = 0) -> dict[str, float]:
    env = envs.make("social_nav")
    benv = wrap(env)
    def step(state, k):
        rand = jax.random.uniform(k, (n, env.action_size), minval=-1.0, maxval=1.0)
        action = rand if policy == "random" else towards_star(env, state.obs, rand)
        if policy == "greedy-no-gain":
            action = action.at[:, 2].set(0.0)
        nxt = benv.step(state, action)
        i = nxt.info
        return nxt, (i["goal_collected"], i["human_contacts"], i["wall_contact"], nxt.done,
                     i["episode_return"])

    @jax.jit
    def run(rng):
        k1, k2 = jax.random.split(rng)
        _, out = jax.lax.scan(step, benv.reset(jax.random.split(k1, n)),
                              jax.random.split(k2, steps))
        return out

    goals, humans, walls, done, ret = map(np.asarray, run(jax.random.PRNGKey(seed)))
    per = 1000.0 / (n * steps)
    return {"stars / 1000 steps": goals.sum() * per, "human contacts / 1000 steps":
            humans.sum() * per, "wall contacts / 1000 steps": walls.sum() * per,
            "episode return": float(ret[done > 0].mean()) if (done > 0).any() else float("nan")}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=256)
    ap.add_argument("--steps", type=int, default=2000)
    a = ap.parse_args()
    rows = {p: rollout(p, a.envs, a.steps) for p in ("random", "greedy", "greedy-no-gain")}
    keys = list(next(iter(rows.values())))
    print("| policy | " + " | ".join(keys) + " |")
    print("|---" * (len(keys) + 1) + "|")
    for p, r in rows.items():
        print(f"| {p} | " + " | ".join(f"{r[k]:.2f}" for k in keys) + " |")


if __name__ == "__main__":
    main()
