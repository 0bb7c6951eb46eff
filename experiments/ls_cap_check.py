"""Does capping the MJX line search change the physics? Capped vs uncapped rollouts.

  python experiments/ls_cap_check.py [--env halfcheetah] [--caps 4,8] [--envs 32] [--steps 100]

The same batch of envs, from the same initial states, under the same uniform random actions, is
rolled out with the model's own line-search cap (50 for brax's files) and with each of
``--caps``. Prints, per cap, the mean and largest difference of the episode-so-far return from
the uncapped run's and the mean observation difference at step 10. For scale, the uncapped run
is repeated with every initial joint velocity moved by 1e-6: how far a tiny change grows.
Results: docs/benchmarks.md, "The line-search cap".
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import jax
import jax.numpy as jnp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import envs  # noqa: E402


def rollout(env, actions: jax.Array, qvel_shift: float = 0.0):
    """``actions [T, B, A]`` -> (rewards ``[T, B]``, observations ``[T, B, obs]``)."""
    batch = actions.shape[1]

    @jax.jit
    def run(key):
        s = jax.vmap(env.reset)(jax.random.split(key, batch))
        data = s.pipeline_state
        s = s.replace(pipeline_state=data.replace(qvel=data.qvel + qvel_shift))

        def one(s, a):
            s = jax.vmap(env.step)(s, a)
            return s, (s.reward, s.obs)

        return jax.lax.scan(one, s, actions)[1]

    return run(jax.random.PRNGKey(0))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="halfcheetah")
    p.add_argument("--caps", default="4,8")
    p.add_argument("--envs", type=int, default=32)
    p.add_argument("--steps", type=int, default=100)
    a = p.parse_args()
    try:
        envs.require_mjx(a.env, "--env")
    except envs.ConfigError as e:
        sys.exit(f"error: {e}")
    caps = [int(c) for c in a.caps.split(",")]
    if a.steps <= 10 or any(c < 1 for c in caps):
        sys.exit(f"--steps {a.steps} must be > 10 and --caps {a.caps!r} each >= 1")
    base_env = envs.make(a.env)
    actions = jax.random.uniform(jax.random.PRNGKey(1), (a.steps, a.envs, base_env.action_size),
                                 minval=-1, maxval=1)
    r0, o0 = rollout(base_env, actions)
    print(f"{a.env}: {a.envs} envs, {a.steps} random-action steps; model's cap "
          f"{base_env.mj_model.opt.ls_iterations}; mean {a.steps}-step return "
          f"{float(r0.sum(0).mean()):.3f}")
    print("| run | mean abs return diff | largest | mean abs obs diff at step 10 |")
    print("|---|---|---|---|")
    runs = [(f"cap {c}", rollout(envs.make(a.env, ls_iterations=c), actions)) for c in caps]
    runs.append(("model's cap, qvel + 1e-6", rollout(base_env, actions, 1e-6)))
    for name, (r, o) in runs:
        d = jnp.abs(r.sum(0) - r0.sum(0))
        print(f"| {name} | {float(d.mean()):.4f} | {float(d.max()):.4f} | "
              f"{float(jnp.abs(o[10] - o0[10]).mean()):.2e} |", flush=True)


if __name__ == "__main__":
    main()
