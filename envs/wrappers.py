"""Time limit, automatic reset and episode statistics for a batch of environments.

``wrap(env)`` returns an env whose ``reset(rng)`` takes a ``[B, 2]`` batch of keys and whose
``step`` takes ``[B, A]`` actions. After ``step``:

* ``info["termination"]`` ``[B]``: the episode reached a terminal state;
* ``info["truncation"]`` ``[B]``: it hit the time limit without terminating;
* ``done = max(termination, truncation)``;
* ``info["last_obs"]`` ``[B, O]``: the observation reached by this step *before* any reset (for
  bootstrapping at truncation); ``obs`` is already the first observation of the next episode;
* ``info["episode_return"]``, ``info["episode_length"]`` ``[B]``: true return and length of the
  episode that just ended (valid where ``done``), running values otherwise.

Resets draw fresh initial states from a key carried in ``info["reset_rng"]``; they are computed
under ``lax.cond`` only when some env of the batch is done.
"""

from __future__ import annotations

import envs.base  # noqa: F401,I001  (first: silences mjx's notice)
import jax
import jax.numpy as jnp
from brax.envs.base import Env, State, Wrapper


def _where(done: jax.Array, x: jax.Array, y: jax.Array) -> jax.Array:
    return jnp.where(done.reshape(done.shape + (1,) * (x.ndim - done.ndim)), x, y)


class BatchedAutoReset(Wrapper):
    """Vmaps ``env`` over a leading batch axis, adds a time limit and automatic resets."""

    def __init__(self, env: Env, episode_length: int, run_axis: str | None = None):
        super().__init__(env)
        self.episode_length = int(episode_length)
        # when batches of envs are themselves vmapped over runs with this axis name, the reset
        # branch is taken if any run needs it (else vmap turns it into a select: a reset per step)
        self.run_axis = run_axis
        self.feature_names = getattr(env, "feature_names", ())
        self.feature_directions = getattr(env, "feature_directions", ())
        self.logged_info = getattr(env, "logged_info", ())

    def reset(self, rng: jax.Array) -> State:
        keys = jax.vmap(jax.random.split)(rng)
        state = jax.vmap(self.env.reset)(keys[:, 0])
        b = rng.shape[0]
        zero = jnp.zeros((b,), jnp.float32)
        info = dict(state.info)
        info.update(
            reset_rng=keys[:, 1],
            steps=zero,
            truncation=zero,
            termination=zero,
            last_obs=state.obs,
            running_return=zero,
            episode_return=zero,
            episode_length=zero,
        )
        return state.replace(done=zero, info=info)

    def step(self, state: State, action: jax.Array) -> State:
        info = state.info
        inner = state.replace(info={k: info[k] for k in ("features", "true_reward", "termination")})
        nstate = jax.vmap(self.env.step)(inner, action)
        steps = info["steps"] + 1.0
        term = nstate.info["termination"]
        trunc = jnp.where(term > 0, 0.0, (steps >= self.episode_length).astype(jnp.float32))
        done = jnp.maximum(term, trunc)
        ret = info["running_return"] + nstate.info["true_reward"]

        keys = jax.vmap(jax.random.split)(info["reset_rng"])
        reset_rng, fresh_keys = keys[:, 0], keys[:, 1]

        def do_reset(_):
            fresh = jax.vmap(self.env.reset)(fresh_keys)
            ps = jax.tree.map(lambda a, b: _where(done > 0, a, b), fresh.pipeline_state,
                              nstate.pipeline_state)
            return ps, _where(done > 0, fresh.obs, nstate.obs)

        def no_reset(_):
            return nstate.pipeline_state, nstate.obs

        need = jnp.any(done > 0)
        if self.run_axis is not None:
            need = jax.lax.psum(need.astype(jnp.int32), self.run_axis) > 0
        ps, obs = jax.lax.cond(need, do_reset, no_reset, None)
        new_info = dict(info)
        # the env's own per-step entries (e.g. social_nav's gain), as of this step
        new_info.update({k: v for k, v in nstate.info.items() if k in info})
        new_info.update(
            features=nstate.info["features"],
            true_reward=nstate.info["true_reward"],
            termination=term,
            truncation=trunc,
            last_obs=nstate.obs,
            reset_rng=reset_rng,
            steps=jnp.where(done > 0, 0.0, steps),
            running_return=jnp.where(done > 0, 0.0, ret),
            episode_return=jnp.where(done > 0, ret, info["episode_return"]),
            episode_length=jnp.where(done > 0, steps, info["episode_length"]),
        )
        return nstate.replace(pipeline_state=ps, obs=obs, done=done, info=new_info)


def wrap(env: Env, episode_length: int | None = None,
         run_axis: str | None = None) -> BatchedAutoReset:
    """Batched env with time limit ``episode_length`` (default: the env's own)."""
    return BatchedAutoReset(env, episode_length or env.episode_length, run_axis)
