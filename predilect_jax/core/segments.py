"""Segments of the current policy's experience, in a fixed-capacity buffer, and pair sampling.

Each env keeps one segment in progress. A segment is ``length`` consecutive steps; after it is
complete the env waits a random gap of 0..max_gap steps before starting the next one (paper
appendix: "collected sequentially with a randomly sized interval"). An episode end inside a
segment does not cut it: the env restarts and the segment continues (paper appendix), and the
first step of the new episode is marked in ``restart`` so highlight windows can mask it.

Completed segments go to a ring of ``capacity`` slots per env: ``[B, C, length, ...]``.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class Segments:
    """A batch of segments; leading axes ``[...]`` then time ``[L]``.

    obs ``[..., L, O]``, action ``[..., L, A]``, true_reward ``[..., L]``,
    features ``[..., L, F]``, restart ``[..., L]`` (1.0 where the step begins a new episode).
    """

    obs: jax.Array
    action: jax.Array
    true_reward: jax.Array
    features: jax.Array
    restart: jax.Array


@struct.dataclass
class SegmentBuffer:
    current: Segments  # [B, L, ...] segment in progress per env
    pos: jax.Array  # [B] next write position in the current segment
    gap: jax.Array  # [B] steps to wait before the next segment starts
    stored: Segments  # [B, C, L, ...] ring of completed segments
    count: jax.Array  # [B] completed segments per env (ring index = count % C)


def _zeros(lead, length, obs_size, action_size, num_features) -> Segments:
    z = lambda *s: jnp.zeros((*lead, length, *s), jnp.float32)  # noqa: E731
    return Segments(z(obs_size), z(action_size), z(), z(num_features), z())


def init_buffer(num_envs, capacity, length, obs_size, action_size, num_features) -> SegmentBuffer:
    return SegmentBuffer(
        current=_zeros((num_envs,), length, obs_size, action_size, num_features),
        pos=jnp.zeros(num_envs, jnp.int32),
        gap=jnp.zeros(num_envs, jnp.int32),
        stored=_zeros((num_envs, capacity), length, obs_size, action_size, num_features),
        count=jnp.zeros(num_envs, jnp.int32),
    )


def add_steps(buf: SegmentBuffer, rng: jax.Array, steps: Segments, max_gap: int) -> SegmentBuffer:
    """Adds a rollout to the segments in progress.

    Args:
      buf: the buffer.
      rng: key for the random gaps.
      steps: one ``Segments``-shaped batch of steps with leading ``[T, B]`` and no time axis
        (obs ``[T, B, O]``, true_reward ``[T, B]``, ...).
      max_gap: largest gap between consecutive segments of one env (static).
    """
    num_envs, capacity, length = buf.stored.true_reward.shape
    envs = jnp.arange(num_envs)

    def one(buf: SegmentBuffer, x):
        step, key = x
        writing = buf.gap == 0
        pos = buf.pos
        current = jax.tree.map(
            lambda cur, new: cur.at[envs, pos].set(
                jnp.where(writing.reshape((-1,) + (1,) * (new.ndim - 1)), new, cur[envs, pos])
            ),
            buf.current, step,
        )
        pos = jnp.where(writing, pos + 1, pos)
        complete = pos == length
        slot = buf.count % capacity
        stored = jax.tree.map(
            lambda st, cur: st.at[envs, slot].set(
                jnp.where(complete.reshape((-1,) + (1,) * (cur.ndim - 1)), cur, st[envs, slot])
            ),
            buf.stored, current,
        )
        new_gap = jax.random.randint(key, (num_envs,), 0, max_gap + 1)
        gap = jnp.where(complete, new_gap, jnp.maximum(buf.gap - 1, 0))
        return SegmentBuffer(
            current=current, pos=jnp.where(complete, 0, pos), gap=gap, stored=stored,
            count=buf.count + complete.astype(jnp.int32),
        ), None

    keys = jax.random.split(rng, steps.true_reward.shape[0])
    buf, _ = jax.lax.scan(one, buf, (steps, keys))
    return buf


def held(buf: SegmentBuffer) -> jax.Array:
    """``[B, C]``: which ring slots hold a completed segment."""
    capacity = buf.stored.true_reward.shape[1]
    return jnp.arange(capacity)[None, :] < buf.count[:, None]


def num_stored(buf: SegmentBuffer) -> jax.Array:
    """Number of completed segments held (summed over envs)."""
    capacity = buf.stored.true_reward.shape[1]
    return jnp.minimum(buf.count, capacity).sum()


def sample(buf: SegmentBuffer, rng: jax.Array, n: int,
           recent: jax.Array | int = 0) -> tuple[Segments, jax.Array]:
    """``n`` segments drawn uniformly from the completed ones; with ``recent`` > 0 (a per-run
    value), from each env's ``recent`` newest ones only.

    Returns the segments (leading ``[n]``) and ``valid`` ``[n]`` (False if the chosen env had
    no completed segment yet).
    """
    num_envs, capacity = buf.stored.true_reward.shape[:2]
    held = jnp.minimum(buf.count, capacity)  # [B]
    recent = jnp.asarray(recent).astype(jnp.int32)
    newest = recent > 0
    held = jnp.where(newest, jnp.minimum(held, recent), held)
    # draw a flat index over all held segments, weighting envs by how many they hold
    cum = jnp.cumsum(held)
    total = cum[-1]
    flat = jax.random.randint(jax.random.split(rng)[0], (n,), 0, jnp.maximum(total, 1))
    env = jnp.searchsorted(cum, flat, side="right")
    env = jnp.minimum(env, num_envs - 1)
    slot = flat - (cum[env] - held[env])  # the j-th held one
    # the newest first (count - 1, count - 2, ... in ring order) where only recent ones count
    slot = jnp.where(newest, (buf.count[env] - 1 - slot) % capacity, slot)
    segs = jax.tree.map(lambda x: x[env, slot], buf.stored)
    return segs, jnp.full((n,), total > 0)
