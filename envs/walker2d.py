"""Walker2d on MJX with Gym's (v4/v5) observation, action, reward and termination.

obs ``[17]``: torso height z, qpos[2:] (7), clip(qvel, -10, 10) (9); z is the torso's world
height (Gym's qpos[1] with its joint reference of 1.25). action ``[6]`` in [-1, 1].
reward: x_velocity + healthy_reward - 1e-3 * sum(action^2); the episode terminates when z leaves
(0.8, 2.0) or the torso angle leaves (-1, 1). dt = 4 * 0.002 s; time limit 1000 steps.
Features: ``x_velocity`` (m/s), ``torso_height`` (m), ``control_effort`` (sum(action^2) of the
clipped action applied in the step; 0 at reset).
"""

from __future__ import annotations


from envs.base import MjxEnv  # noqa: I001  (first: silences mjx's notice)
import jax
import jax.numpy as jnp
import mujoco
from brax.envs.base import State

from envs.config import ENVS, Walker2dConfig  # noqa: F401  (re-exported)


class Walker2d(MjxEnv):
    xml_file = "walker2d.xml"
    n_frames = 4
    feature_names = ENVS["walker2d"].features  # the registry (envs.config.ENVS)
    feature_directions = ENVS["walker2d"].directions

    def __init__(self, config: Walker2dConfig = Walker2dConfig()):
        super().__init__(config)
        self._torso = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_BODY, "torso")

    def reset(self, rng: jax.Array) -> State:
        k1, k2 = jax.random.split(rng)
        s = self.config.reset_noise_scale
        nq, nv = self.mj_model.nq, self.mj_model.nv
        qpos = self._init_q + jax.random.uniform(k1, (nq,), minval=-s, maxval=s)
        qvel = jax.random.uniform(k2, (nv,), minval=-s, maxval=s)
        data = self.pipeline_init(qpos, qvel)
        zero = jnp.zeros(())
        metrics = {"reward/forward": zero, "reward/healthy": zero, "reward/ctrl": zero}
        features = jnp.stack([zero, self._height(data), zero])
        return self.make_state(data, self._get_obs(data), zero, zero, features, metrics)

    def step(self, state: State, action: jax.Array) -> State:
        c = self.config
        data0 = state.pipeline_state
        data = self.pipeline_step(data0, action)
        x_velocity = (data.qpos[0] - data0.qpos[0]) / self.dt
        z, angle = self._height(data), data.qpos[2]
        healthy = (z > c.healthy_z_min) & (z < c.healthy_z_max) & (jnp.abs(angle) < c.healthy_angle_max)
        forward = c.forward_reward_weight * x_velocity
        ctrl = -c.ctrl_cost_weight * jnp.sum(jnp.square(action))
        metrics = {
            "reward/forward": forward,
            "reward/healthy": jnp.asarray(c.healthy_reward, jnp.float32),
            "reward/ctrl": ctrl,
        }
        reward = forward + c.healthy_reward + ctrl
        # data.ctrl is the clipped action the step applied
        features = jnp.stack([x_velocity, z, jnp.sum(jnp.square(data.ctrl))])
        return self.make_state(
            data, self._get_obs(data), reward, 1.0 - healthy, features, metrics, state
        )

    def _height(self, data) -> jax.Array:
        return data.xpos[self._torso, 2]

    def _get_obs(self, data) -> jax.Array:
        return jnp.concatenate(
            [self._height(data)[None], data.qpos[2:], jnp.clip(data.qvel, -10.0, 10.0)]
        )
