"""A tiny pure-JAX environment with a known optimal return, for fast tests.

Each step shows a target c ~ U(-target_range, target_range) in the observation; the action a is
rewarded with 1 - (clip(a, -1, 1) - c)^2. A fresh target is drawn every step, so the optimal
policy a = c earns exactly 1 per step and ``episode_length`` per episode. If ``fail_error`` > 0,
an error |a - c| above it terminates the episode (to exercise terminations).

obs ``[2]``: (c, t / episode_length). action ``[1]``. Features: ``target_error`` = |a - c|.
"""

from __future__ import annotations

import dataclasses

from envs.base import JaxEnv  # noqa: I001  (first: silences mjx's notice)
import jax
import jax.numpy as jnp
from brax.envs.base import State

from envs.config import ENVS, TargetConfig  # noqa: F401  (re-exported)


@jax.tree_util.register_pytree_node_class
@dataclasses.dataclass
class TargetPipeline:
    """The env's physical state: current target, step count and a PRNG key."""

    target: jax.Array
    t: jax.Array
    rng: jax.Array

    def tree_flatten(self):
        return (self.target, self.t, self.rng), None

    @classmethod
    def tree_unflatten(cls, aux, children):
        return cls(*children)


class Target(JaxEnv):
    feature_names = ENVS["target"].features  # the registry (envs.config.ENVS)
    feature_directions = ENVS["target"].directions

    def __init__(self, config: TargetConfig = TargetConfig()):
        config.validate()
        self.config = config

    @property
    def observation_size(self) -> int:
        return 2

    @property
    def action_size(self) -> int:
        return 1


    def optimal_return(self) -> float:
        return float(self.config.episode_length)

    def _draw(self, rng):
        rng, k = jax.random.split(rng)
        r = self.config.target_range
        return rng, jax.random.uniform(k, (), minval=-r, maxval=r)

    def _obs(self, p: TargetPipeline) -> jax.Array:
        return jnp.stack([p.target, p.t / self.config.episode_length]).astype(jnp.float32)

    def reset(self, rng: jax.Array) -> State:
        rng, target = self._draw(rng)
        p = TargetPipeline(target, jnp.zeros((), jnp.float32), rng)
        zero = jnp.zeros((), jnp.float32)
        info = {"features": jnp.zeros(1), "true_reward": zero, "termination": zero}
        return State(p, self._obs(p), zero, zero, {"reward/match": zero}, info)

    def step(self, state: State, action: jax.Array) -> State:
        p = state.pipeline_state
        error = jnp.abs(jnp.clip(action[0], -1.0, 1.0) - p.target)
        reward = (1.0 - error**2).astype(jnp.float32)
        fail = self.config.fail_error
        term = jnp.asarray((error > fail) if fail > 0 else False, jnp.float32)
        rng, target = self._draw(p.rng)
        p = TargetPipeline(target, p.t + 1.0, rng)
        info = dict(state.info, features=error[None].astype(jnp.float32), true_reward=reward,
                    termination=term)
        return state.replace(pipeline_state=p, obs=self._obs(p), reward=reward, done=term,
                             metrics={**state.metrics, "reward/match": reward}, info=info)
