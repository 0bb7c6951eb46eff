"""A pure-JAX env written from scratch for PREDILECT: a cart on a rail must come to rest on a
mark. It follows brax's Env API and declares its features once, with their words.

    predilect train --env examples.slider:Slider --preset smoke --method predilect

obs ``[3]``: (position, velocity, mark - position); action ``[1]``: the force, in [-1, 1].
True reward: -|mark - position| - 0.05 force^2 per step (what the simulated teacher compares
and ppo-true learns from).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
from brax.envs.base import Env, State


@dataclasses.dataclass(frozen=True)
class SliderConfig:
    """The env's settings (``--env-kwargs episode_length=100,friction=0.2``)."""

    episode_length: int = 50
    dt: float = 0.1
    friction: float = 0.5  # velocity lost per second, as a fraction
    mark_range: float = 1.0  # the mark is drawn uniformly in [-mark_range, mark_range]


class Slider(Env):
    config_class = SliderConfig
    # the columns of state.info["features"], and which way is better
    feature_names = ("distance_to_mark", "speed", "control_effort")
    feature_directions = ("lower", "neither", "lower")
    # words for the language layer: a text's "overshot" is a high distance_to_mark
    feature_words = {
        "distance_to_mark": {"synonyms": ["distance", "error"], "units": "m",
                             "high": ["overshot", "missed the mark", "far from the mark",
                                      "stopped short"],
                             "low": ["on the mark", "right on", "stopped at the mark"]},
        "speed": {"synonyms": ["velocity"], "units": "m/s", "high": ["fast", "rushed"],
                  "low": ["slow", "crept"]},
        "control_effort": {"synonyms": ["effort", "force"],
                           "high": ["jerky", "pushed hard", "slammed"],
                           "low": ["smooth", "gentle"]},
    }
    description = "You are a cart on a rail that must come to rest on a marked spot."
    # the threshold explainer's ((low per feature), (high per feature))
    thresholds = ((0.05, 0.0, 0.01), (0.5, 1.0, 0.5))
    key_event = ("distance_to_mark", "<", 0.05, "the cart within 5 cm of the mark")

    def __init__(self, config: SliderConfig = SliderConfig()):
        self.config = config

    @property
    def observation_size(self) -> int:
        return 3

    @property
    def action_size(self) -> int:
        return 1

    @property
    def backend(self) -> str:
        return "jax"

    @property
    def episode_length(self) -> int:
        return self.config.episode_length

    def _obs(self, p: dict) -> jax.Array:
        return jnp.stack([p["x"], p["v"], p["mark"] - p["x"]]).astype(jnp.float32)

    def reset(self, rng: jax.Array) -> State:
        k1, k2 = jax.random.split(rng)
        r = self.config.mark_range
        p = {"x": jax.random.uniform(k1, (), minval=-r, maxval=r), "v": jnp.zeros(()),
             "mark": jax.random.uniform(k2, (), minval=-r, maxval=r)}
        zero = jnp.zeros((), jnp.float32)
        info = {"features": jnp.zeros(3, jnp.float32), "true_reward": zero, "termination": zero}
        return State(p, self._obs(p), zero, zero, {}, info)

    def step(self, state: State, action: jax.Array) -> State:
        c, p = self.config, state.pipeline_state
        force = jnp.clip(action[0], -1.0, 1.0)
        v = p["v"] * (1.0 - c.friction * c.dt) + force * c.dt
        x = p["x"] + v * c.dt
        p = {"x": x, "v": v, "mark": p["mark"]}
        dist = jnp.abs(p["mark"] - x)
        reward = (-dist - 0.05 * force**2).astype(jnp.float32)
        features = jnp.stack([dist, jnp.abs(v), force**2]).astype(jnp.float32)
        info = dict(state.info, features=features, true_reward=reward)
        return state.replace(pipeline_state=p, obs=self._obs(p), reward=reward, info=info)

    def render_frames(self, states: dict, height: int, width: int) -> np.ndarray:
        """uint8 ``[T, height, width, 3]`` of ``[T]`` pipeline states: the rail, the mark in
        red, the cart in blue (for videos and query clips)."""
        x, mark = np.asarray(states["x"]), np.asarray(states["mark"])
        frames = np.full((len(x), height, width, 3), 255, np.uint8)
        span = 2.0 * max(self.config.mark_range, 1e-6) * 1.25

        def col(u):
            return np.clip(((u / span + 0.5) * (width - 1)).astype(int), 0, width - 1)

        frames[:, height // 2, :] = 120  # the rail
        for t in range(len(x)):
            m, cx = col(mark[t]), col(x[t])
            frames[t, height // 4: 3 * height // 4, max(0, m - 1): m + 2] = (220, 40, 40)
            frames[t, height // 2 - 4: height // 2 + 5, max(0, cx - 6): cx + 7] = (40, 80, 220)
        return frames
