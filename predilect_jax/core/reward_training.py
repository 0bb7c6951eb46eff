"""Training the reward model on the labelled queries: ``train_reward(prog, state, dyn,
epochs)``, the body of ``TrainProgram.train_reward``, and the row buckets its steps compute."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import optax

from predilect_jax.core import segments
from predilect_jax.core.state import DynamicParams, TrainState, labelled_obs_stats


def reward_buckets(batch_size: int, smallest: int = 8) -> tuple[int, ...]:
    """Row counts a reward-model step may compute: powers of two from ``smallest`` up to
    ``batch_size`` (which is always the last), e.g. 128 -> (8, 16, 32, 64, 128)."""
    sizes, s = [], smallest
    while s < batch_size:
        sizes.append(s)
        s *= 2
    return (*sizes, batch_size)


def bucket_branch(need: jax.Array, sizes: tuple[int, ...]) -> jax.Array:
    """The ``lax.switch`` branch of a step whose batch holds ``need`` labelled queries: 0 (no
    step) for none, else 1 + the index of the smallest bucket in ``sizes`` that holds them."""
    bounds = jnp.asarray(sizes, jnp.int32)
    return jnp.where(need > 0, jnp.searchsorted(bounds, need) + 1, 0)


def train_reward(prog, state: TrainState, dyn: DynamicParams, epochs) -> TrainState:
    """``epochs`` passes over the labelled queries in random batches of ``pref.batch_size``.

    The labelled queries come first in each epoch's order, so batch ``j`` holds
    ``clip(n - j * batch_size, 0, batch_size)`` of them at its start and padding after.
    Padding weighs nothing in the loss, so each step computes only the smallest bucket
    (``reward_buckets``) that holds the batch's labelled queries, the same for all vmapped
    runs: an early session of 10 queries costs a 16-row step, not a 128-row one. The result
    is the full batch's up to float rounding."""
    p = prog.config.pref
    m, bs = p.max_queries, p.batch_size
    steps = math.ceil(m / bs)
    sizes = reward_buckets(bs)
    tx = prog.reward_optimizer(dyn.reward_lr)
    q = state.queries
    if p.reward_obs_norm:
        state = state.replace(reward_obs_stats=labelled_obs_stats(q, state.reward_obs_stats))
    grad = jax.grad(lambda prm, b, w: prog.reward_loss(prm, state.reward_obs_stats, b, dyn, w))
    n_valid = q.valid.sum()
    weights = state.label_weight  # [K, M] or None

    def step_on(size):
        def do(c, ix, is_real):
            batch = jax.tree.map(lambda a: a[ix[:size]], q)
            batch = batch.replace(valid=batch.valid & is_real[:size])
            g = grad(c[0], batch, None if weights is None else weights[:, ix[:size]])
            upd, o2 = tx.update(g, c[1], c[0])
            return optax.apply_updates(c[0], upd), o2
        return do

    branches = [lambda c, ix, is_real: c] + [step_on(size) for size in sizes]

    def epoch(_, carry):
        params, opt_state, rng = carry
        rng, k = jax.random.split(rng)
        # valid queries first, in random order; pad the last batch with invalid ones
        order = jnp.argsort(jnp.where(q.valid, jax.random.uniform(k, (m,)), 2.0))
        pad = steps * bs - m
        idx = jnp.concatenate([order, jnp.zeros(pad, order.dtype)]).reshape(steps, bs)
        real = jnp.concatenate([jnp.ones(m, bool), jnp.zeros(pad, bool)]).reshape(steps, bs)

        def sgd(c, x):
            ix, is_real, j = x
            mine = jnp.clip(n_valid - j * bs, 0, bs)  # labelled queries in this batch
            need = prog.max_over_runs(mine)
            # branch 0 (no run has a labelled query here) skips the step
            branch = bucket_branch(need, sizes)
            new = jax.lax.switch(branch, branches, c, ix, is_real)
            return jax.tree.map(lambda n, o: jnp.where(mine > 0, n, o), new, c), None

        (params, opt_state), _ = jax.lax.scan(
            sgd, (params, opt_state), (idx, real, jnp.arange(steps)))
        return params, opt_state, rng

    params, opt_state, rng = jax.lax.fori_loop(
        0, epochs, epoch, (state.reward_params, state.reward_opt_state, state.rng))
    return state.replace(reward_params=params, reward_opt_state=opt_state, rng=rng)


def normalise_reward(prog, state: TrainState, dyn: DynamicParams) -> TrainState:
    """With ``dyn.reward_norm``: each member's shift and scale set to the mean and std of
    its per-step reward over the segments the buffer holds (the policy's recent steps),
    so that PPO sees mean 0 and std 1; shift 0 and scale 1 otherwise (where no run has it
    on, ``prog.any_run``, without computing the buffer's rewards)."""
    k = prog.config.pref.ensemble
    on = dyn.reward_norm > 0
    shift, scale = jax.lax.cond(prog.any_run(on), lambda: _buffer_stats(prog, state, on),
                                lambda: (jnp.zeros(k), jnp.ones(k)))
    return state.replace(reward_shift=shift, reward_scale=scale)


def _buffer_stats(prog, state: TrainState, on: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(shift, scale) ``[K]``: each member's mean and std over the held segments where
    ``on``, 0 and 1 where not."""
    buf = state.segments
    held = segments.held(buf).astype(jnp.float32)  # [B, C]
    r = prog.rewards(state.reward_params, state.reward_obs_stats, buf.stored.obs,
                     buf.stored.action)  # [K, B, C, L]
    w = jnp.broadcast_to(held[None, :, :, None], r.shape)
    n = jnp.maximum(w.sum((1, 2, 3)), 1.0)
    mean = (r * w).sum((1, 2, 3)) / n
    std = jnp.sqrt(((r - mean[:, None, None, None]) ** 2 * w).sum((1, 2, 3)) / n)
    return jnp.where(on, mean, 0.0), jnp.where(on, jnp.maximum(std, 1e-6), 1.0)


def explore_bonus(prog, reward_params, obs: jax.Array) -> jax.Array:
    """``state_entropy_bonus`` of a rollout's ``obs`` ``[T, B, O]`` at ``pref.explore_k``,
    times the weight ``TrainProgram.ppo_reward`` passes last in ``reward_params``. Where no
    run's weight is above 0 (``prog.any_run``: the default, and every run after the last
    session) the neighbour search is skipped and the bonus is 0."""
    k = min(prog.config.pref.explore_k, obs.shape[0] * obs.shape[1] - 1)
    w = reward_params[-1]
    return jax.lax.cond(prog.any_run(w > 0), lambda: w * state_entropy_bonus(obs, k),
                        lambda: jnp.zeros(obs.shape[:2], obs.dtype))


def state_entropy_bonus(obs: jax.Array, k: int) -> jax.Array:
    """PEBBLE's particle estimate of state entropy on one rollout batch: for each step of
    ``obs`` ``[T, B, O]``, log(1 + its distance to the ``k``-th nearest other step) among the
    batch's observations standardised per dimension, z-scored over the batch, ``[T, B]``.
    Rare states score high, crowded ones low; its mean over the batch is 0."""
    t, b, o = obs.shape
    x = obs.reshape(t * b, o)
    x = (x - x.mean(0)) / (x.std(0) + 1e-6)
    sq = (x * x).sum(-1)
    d2 = jnp.maximum(sq[:, None] + sq[None, :] - 2.0 * x @ x.T, 0.0)
    d2 = jnp.where(jnp.eye(t * b, dtype=bool), jnp.inf, d2)  # not itself
    kth = -jax.lax.top_k(-d2, k)[0][:, -1]  # the k-th smallest
    e = jnp.log1p(jnp.sqrt(kth))
    z = (e - e.mean()) / (e.std() + 1e-6)
    return z.reshape(t, b)
