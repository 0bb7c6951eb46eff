"""HalfCheetah on MJX with Gym's (v4/v5) observation, action and reward.

obs ``[17]``: qpos[1:] (8) then qvel (9). action ``[6]`` in [-1, 1].
reward: forward_reward_weight * x_velocity - ctrl_cost_weight * sum(action^2), with
x_velocity = (qpos[0]' - qpos[0]) / dt and dt = 5 * 0.01 s. Never terminates; the time limit
(1000 steps) is the wrapper's. Features: ``x_velocity`` (m/s), ``control_effort``
(sum(action^2) of the clipped action applied in the step; 0 at reset).
"""

from __future__ import annotations


from envs.base import MjxEnv  # noqa: I001  (first: silences mjx's notice)
import jax
import jax.numpy as jnp
from brax.envs.base import State

from envs.config import ENVS, HalfCheetahConfig  # noqa: F401  (re-exported)


class HalfCheetah(MjxEnv):
    xml_file = "half_cheetah.xml"
    n_frames = 5
    feature_names = ENVS["halfcheetah"].features  # the registry (envs.config.ENVS)
    feature_directions = ENVS["halfcheetah"].directions

    def __init__(self, config: HalfCheetahConfig = HalfCheetahConfig()):
        super().__init__(config)

    def reset(self, rng: jax.Array) -> State:
        k1, k2 = jax.random.split(rng)
        s = self.config.reset_noise_scale
        nq, nv = self.mj_model.nq, self.mj_model.nv
        qpos = self._init_q + jax.random.uniform(k1, (nq,), minval=-s, maxval=s)
        qvel = s * jax.random.normal(k2, (nv,))
        data = self.pipeline_init(qpos, qvel)
        zero = jnp.zeros(())
        metrics = {"reward/run": zero, "reward/ctrl": zero, "x_position": data.qpos[0]}
        return self.make_state(data, self._get_obs(data), zero, zero, jnp.zeros(2), metrics)

    def step(self, state: State, action: jax.Array) -> State:
        data0 = state.pipeline_state
        data = self.pipeline_step(data0, action)
        x_velocity = (data.qpos[0] - data0.qpos[0]) / self.dt
        run = self.config.forward_reward_weight * x_velocity
        ctrl = -self.config.ctrl_cost_weight * jnp.sum(jnp.square(action))
        metrics = {"reward/run": run, "reward/ctrl": ctrl, "x_position": data.qpos[0]}
        return self.make_state(
            data, self._get_obs(data), run + ctrl, jnp.zeros(()), self._get_features(data0, data),
            metrics, state,
        )

    def _get_obs(self, data) -> jax.Array:
        return jnp.concatenate([data.qpos[1:], data.qvel])

    def _get_features(self, data0, data) -> jax.Array:
        # data.ctrl is the clipped action the step applied
        return jnp.stack([(data.qpos[0] - data0.qpos[0]) / self.dt,
                          jnp.sum(jnp.square(data.ctrl))])
