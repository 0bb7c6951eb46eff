"""brax's own inverted pendulum (cart-pole, ``brax.envs.get_environment``), not an env of
this package, wrapped to expose three features its user declares.

    predilect train --env examples.pendulum:Pendulum --preset smoke --method predilect

The wrapper keeps brax's observation, action and reward (1 per step while the pole stays
within 0.2 rad, which ends the episode) and adds per-step features read off the observation
(cart position, pole angle) and the action.
"""

from __future__ import annotations

import dataclasses
import warnings

import jax
import jax.numpy as jnp
from brax.envs.base import Env, State


@dataclasses.dataclass(frozen=True)
class PendulumConfig:
    episode_length: int = 200
    backend: str = "generalized"  # brax's physics: generalized, positional, spring or mjx


class Pendulum(Env):
    config_class = PendulumConfig
    feature_names = ("pole_angle", "cart_offset", "push_effort")
    feature_directions = ("lower", "lower", "lower")
    feature_words = {
        "pole_angle": {"synonyms": ["tilt", "lean"], "units": "rad",
                       "high": ["fell over", "tipped", "wobbl*", "toppl*"],
                       "low": ["upright", "balanced", "steady"]},
        "cart_offset": {"synonyms": ["cart position"], "units": "m",
                        "high": ["drifted", "ran off", "wandered"],
                        "low": ["centred", "stayed in the middle"]},
        "push_effort": {"synonyms": ["effort"], "high": ["jerky", "pushed hard"],
                        "low": ["smooth", "gentle"]},
    }
    description = "You are a cart that must keep a pole balanced upright on top of it."

    def __init__(self, config: PendulumConfig = PendulumConfig()):
        from brax import envs as brax_envs

        self.config = config
        with warnings.catch_warnings():  # brax's notice that its own pipelines are unmaintained
            warnings.simplefilter("ignore")
            self.env = brax_envs.get_environment("inverted_pendulum", backend=config.backend)

    @property
    def observation_size(self) -> int:
        return self.env.observation_size

    @property
    def action_size(self) -> int:
        return self.env.action_size

    @property
    def backend(self) -> str:
        return self.env.backend

    @property
    def episode_length(self) -> int:
        return self.config.episode_length

    def _state(self, inner: State, action: jax.Array) -> State:
        # brax's obs: (cart position, pole angle, their velocities)
        features = jnp.stack([jnp.abs(inner.obs[1]), jnp.abs(inner.obs[0]),
                              jnp.sum(jnp.clip(action, -1.0, 1.0) ** 2)]).astype(jnp.float32)
        reward = jnp.asarray(inner.reward, jnp.float32)
        done = jnp.asarray(inner.done, jnp.float32)
        info = {"features": features, "true_reward": reward, "termination": done}
        return State(inner, inner.obs, reward, done, {}, info)

    def reset(self, rng: jax.Array) -> State:
        return self._state(self.env.reset(rng), jnp.zeros(self.env.action_size))

    def step(self, state: State, action: jax.Array) -> State:
        return self._state(self.env.step(state.pipeline_state, action), action)
