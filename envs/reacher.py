"""Reacher on MJX with Gym's (v5) observation, action and reward.

obs ``[11]``: cos(q[:2]), sin(q[:2]), target (x, y), qvel[:2], fingertip - target (x, y, z).
action ``[2]`` in [-1, 1]. reward: -||fingertip - target|| - sum(action^2), evaluated after the
step (Gym v5; v4 used the state before it). The target is uniform in a disk of radius 0.2 (Gym's
rejection sampling). Episodes last 50 steps. Features: ``fingertip_distance`` (m),
``control_effort`` (sum(action^2) of the clipped action applied in the step; 0 at reset).
"""

from __future__ import annotations


from envs.base import MjxEnv  # noqa: I001  (first: silences mjx's notice)
import jax
import jax.numpy as jnp
import mujoco
from brax.envs.base import State

from envs.config import ENVS, ReacherConfig  # noqa: F401  (re-exported)


class Reacher(MjxEnv):
    xml_file = "reacher.xml"
    n_frames = 2
    feature_names = ENVS["reacher"].features  # the registry (envs.config.ENVS)
    feature_directions = ENVS["reacher"].directions

    def __init__(self, config: ReacherConfig = ReacherConfig()):
        super().__init__(config)
        self._tip = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_BODY, "fingertip")
        self._target = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_BODY, "target")

    def reset(self, rng: jax.Array) -> State:
        k1, k2, k3, k4 = jax.random.split(rng, 4)
        nq, nv = self.mj_model.nq, self.mj_model.nv
        s = self.config.reset_noise_scale
        qpos = self._init_q + jax.random.uniform(k1, (nq,), minval=-s, maxval=s)
        radius = self.config.target_radius * jnp.sqrt(jax.random.uniform(k2))
        angle = 2.0 * jnp.pi * jax.random.uniform(k3)
        qpos = qpos.at[2:].set(radius * jnp.array([jnp.cos(angle), jnp.sin(angle)]))
        qvel = jax.random.uniform(k4, (nv,), minval=-0.005, maxval=0.005).at[2:].set(0.0)
        data = self.pipeline_init(qpos, qvel)
        zero = jnp.zeros(())
        metrics = {"reward/dist": zero, "reward/ctrl": zero}
        return self.make_state(
            data, self._get_obs(data), zero, zero, self._get_features(data, zero), metrics
        )

    def step(self, state: State, action: jax.Array) -> State:
        data = self.pipeline_step(state.pipeline_state, action)
        # data.ctrl is the clipped action the step applied
        features = self._get_features(data, jnp.sum(jnp.square(data.ctrl)))
        dist = -self.config.reward_dist_weight * features[0]
        ctrl = -self.config.reward_control_weight * jnp.sum(jnp.square(action))
        metrics = {"reward/dist": dist, "reward/ctrl": ctrl}
        return self.make_state(
            data, self._get_obs(data), dist + ctrl, jnp.zeros(()), features, metrics, state,
        )

    def _tip_to_target(self, data) -> jax.Array:
        return data.xpos[self._tip] - data.xpos[self._target]

    def _get_obs(self, data) -> jax.Array:
        theta = data.qpos[:2]
        return jnp.concatenate([
            jnp.cos(theta), jnp.sin(theta), data.qpos[2:], data.qvel[:2], self._tip_to_target(data)
        ])

    def _get_features(self, data, effort: jax.Array) -> jax.Array:
        return jnp.stack([jnp.linalg.norm(self._tip_to_target(data)), effort])
