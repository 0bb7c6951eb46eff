"""Envs of one's own, defined outside the package for the tests of docs/your-own-env.md."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
from brax.envs.base import Env, State


@dataclasses.dataclass(frozen=True)
class PushConfig:
    episode_length: int = 16
    gain: float = 1.0


class Push(Env):
    """A point pushed towards 0 along a line: obs ``[2]`` (position, step / episode_length),
    action ``[1]`` (the push); reward -|position| - 0.1 push^2. Features: the push's size
    (``push_force``, lower is better) and the distance to 0 (``distance``, lower is better)."""

    config_class = PushConfig
    feature_names = ("push_force", "distance")
    feature_directions = ("lower", -1)
    feature_words = {"push_force": {"synonyms": ["push"], "high": ["pushed too hard", "shoved"],
                                    "low": ["gentle", "softly"], "units": "N"}}
    description = "You are a robot that must push a block to the line's centre."

    def __init__(self, config: PushConfig = PushConfig()):
        self.config = config

    @property
    def observation_size(self) -> int:
        return 2

    @property
    def action_size(self) -> int:
        return 1

    @property
    def backend(self) -> str:
        return "jax"

    def _obs(self, x, t):
        return jnp.stack([x, t / self.config.episode_length]).astype(jnp.float32)

    def reset(self, rng: jax.Array) -> State:
        x = jax.random.uniform(rng, (), minval=-1.0, maxval=1.0)
        zero = jnp.zeros((), jnp.float32)
        ps = {"x": x, "t": zero}
        info = {"features": jnp.zeros(2), "true_reward": zero, "termination": zero}
        return State(ps, self._obs(x, zero), zero, zero, {}, info)

    def features(self, push, x):
        return jnp.stack([jnp.abs(push), jnp.abs(x)]).astype(jnp.float32)

    def step(self, state: State, action: jax.Array) -> State:
        push = jnp.clip(action[0], -1.0, 1.0)
        x = state.pipeline_state["x"] + 0.2 * self.config.gain * push
        t = state.pipeline_state["t"] + 1.0
        reward = (-jnp.abs(x) - 0.1 * push**2).astype(jnp.float32)
        info = dict(state.info, features=self.features(push, x), true_reward=reward)
        return state.replace(pipeline_state={"x": x, "t": t}, obs=self._obs(x, t),
                             reward=reward, info=info)


class Bare(Push):
    """Push with nothing declared: ``register_env`` declares its features."""

    feature_names = None
    feature_directions = None
    feature_words = None
    description = None
    config_class = None


class NotJittable(Push):
    def step(self, state, action):
        if action[0] > 0:  # a Python branch on a traced value
            action = -action
        return super().step(state, action)


class ThreeFeatures(Push):
    def features(self, push, x):
        return jnp.stack([jnp.abs(push), jnp.abs(x), x]).astype(jnp.float32)


class BadDirection(Push):
    feature_directions = (2, -1)


class NotAnEnv:
    """Has a config but no Env API."""

    config_class = PushConfig
