"""Shared pieces of the environments: the MJX base class and config validation.

Every environment follows brax's ``Env`` interface (``reset(rng)``, ``step(state, action)``,
``observation_size``, ``action_size``) and returns a ``brax.envs.base.State`` whose ``info`` holds

* ``features``: ``[F]`` float32, the per-step metrics named by ``env.feature_names``, whose
  preferred direction is ``env.feature_directions`` (+1 higher is better, -1 lower, 0 neither);
* ``true_reward``: scalar float32, the task reward (also in ``state.reward``);
* ``termination``: scalar float32, 1.0 when the episode ended in a terminal state.

Truncation (time limits) and automatic resets are added by ``envs.wrappers``, never by an env.
"""

from __future__ import annotations

from typing import Any, ClassVar, Sequence

import contextlib
import io

import jax
import jax.numpy as jnp
import mujoco
from etils import epath

from envs.config import ConfigError, MjxEnvConfig, check_positive  # noqa: F401  (re-exported)

with contextlib.redirect_stdout(io.StringIO()):  # mjx prints a notice when warp is absent
    from brax.envs.base import Env, State
    from mujoco import mjx


def brax_asset(name: str) -> str:
    """Path of an MJCF file shipped with brax (Gym-equivalent models, tuned for MJX)."""
    return str(epath.resource_path("brax") / "envs" / "assets" / name)


def require_warp() -> None:
    """Raises ``ConfigError`` saying how to install MuJoCo Warp when ``warp`` does not import."""
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # warp prints a banner at first use
            import warp  # noqa: F401
    except ImportError:
        raise ConfigError("physics = 'warp' needs the warp-lang package (MuJoCo Warp): pip "
                          "install -c constraints.txt -e '.[warp]' (warp-lang 1.18, about 150 MB); "
                          "or use physics = 'jax'") from None


class JaxEnv(Env):
    """Base of the pure-JAX envs: ``config.episode_length`` and the "jax" backend."""

    config: Any

    @property
    def backend(self) -> str:
        return "jax"

    @property
    def episode_length(self) -> int:
        return self.config.episode_length


class MjxEnv(Env):
    """An environment stepping an MJX model ``n_frames`` physics steps per action.

    Subclasses set ``xml_file``, ``n_frames``, ``feature_names``, ``feature_directions`` and implement ``reset``, ``step``.
    """

    xml_file: ClassVar[str]
    n_frames: ClassVar[int]
    feature_names: ClassVar[Sequence[str]]
    feature_directions: ClassVar[Sequence[int]]  # per feature: +1 higher is better, -1 lower, 0 neither

    def __init__(self, config: MjxEnvConfig):
        config.validate()
        self.config = config
        self.mj_model = mujoco.MjModel.from_xml_path(brax_asset(self.xml_file))
        if config.ls_iterations:
            self.mj_model.opt.ls_iterations = config.ls_iterations
        if config.physics == "warp":
            require_warp()
        self.mjx_model = mjx.put_model(self.mj_model, impl=config.physics)
        self._init_q = jnp.asarray(self.mj_model.qpos0, dtype=jnp.float32)
        self._ctrl_range = jnp.asarray(self.mj_model.actuator_ctrlrange, dtype=jnp.float32)

    # --- brax Env interface -------------------------------------------------------------------
    @property
    def observation_size(self) -> int:
        rng = jax.random.PRNGKey(0)
        return int(jax.eval_shape(self.reset, rng).obs.shape[-1])

    @property
    def action_size(self) -> int:
        return int(self.mj_model.nu)

    @property
    def backend(self) -> str:
        return "mjx"

    @property
    def dt(self) -> float:
        return float(self.mj_model.opt.timestep) * self.n_frames

    @property
    def episode_length(self) -> int:
        return self.config.episode_length

    # --- physics ------------------------------------------------------------------------------
    def pipeline_init(self, qpos: jax.Array, qvel: jax.Array) -> mjx.Data:
        # MuJoCo Warp builds its data from the C model; MJX in JAX from its own
        model = self.mj_model if self.config.physics == "warp" else self.mjx_model
        data = mjx.make_data(model, impl=self.config.physics)
        data = data.replace(qpos=qpos, qvel=qvel, ctrl=jnp.zeros(self.mj_model.nu))
        return mjx.forward(self.mjx_model, data)

    def pipeline_step(self, data: mjx.Data, action: jax.Array) -> mjx.Data:
        ctrl = jnp.clip(action, self._ctrl_range[:, 0], self._ctrl_range[:, 1])

        def one(d, _):
            return mjx.step(self.mjx_model, d.replace(ctrl=ctrl)), None

        return jax.lax.scan(one, data, None, length=self.n_frames)[0]

    def make_state(
        self,
        data: mjx.Data,
        obs: jax.Array,
        reward: jax.Array,
        termination: jax.Array,
        features: jax.Array,
        metrics: dict[str, jax.Array],
        prev: State | None = None,
    ) -> State:
        """A State; ``prev``'s info and metrics entries (e.g. ones wrappers add) are kept."""
        info = dict(prev.info) if prev is not None else {}
        if prev is not None:
            metrics = {**prev.metrics, **metrics}
        info.update(
            features=features.astype(jnp.float32),
            true_reward=jnp.asarray(reward, jnp.float32),
            termination=jnp.asarray(termination, jnp.float32),
        )
        return State(
            pipeline_state=data,
            obs=obs.astype(jnp.float32),
            reward=jnp.asarray(reward, jnp.float32),
            done=jnp.asarray(termination, jnp.float32),
            metrics={k: jnp.asarray(v, jnp.float32) for k, v in metrics.items()},
            info=info,
        )
