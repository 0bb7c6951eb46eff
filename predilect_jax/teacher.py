"""Simulated teacher: preferences from true segment returns (B-Pref style), all parameters dynamic.

Label convention everywhere: w = 1 means segment 1 is preferred, 0 segment 2, 0.5 a tie.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class TeacherParams:
    """Dynamic teacher settings (scalars, or ``[R]`` over runs).

    Attributes:
      error_rate: probability that a strict preference is flipped (paper: 0.1).
      tie_tolerance: |R1 - R2| at or below which the answer is a tie (0.5).
      myopic_gamma: returns are sum_t gamma^(T-1-t) r_t, weighting later steps more; 1 = none.
      skip_threshold: a query is skipped when both returns are below it (-inf = never).
    """

    error_rate: jax.Array
    tie_tolerance: jax.Array
    myopic_gamma: jax.Array
    skip_threshold: jax.Array

    @classmethod
    def create(cls, error_rate=0.1, tie_tolerance=0.0, myopic_gamma=1.0, skip_threshold=-jnp.inf):
        f = lambda v: jnp.asarray(v, jnp.float32)  # noqa: E731
        return cls(f(error_rate), f(tie_tolerance), f(myopic_gamma), f(skip_threshold))


def segment_return(rewards: jax.Array, gamma: jax.Array) -> jax.Array:
    """``rewards`` ``[..., T]`` -> myopic return ``[...]`` = sum_t gamma^(T-1-t) r_t."""
    t = rewards.shape[-1]
    weights = gamma ** jnp.arange(t - 1, -1, -1, dtype=jnp.float32)
    return (rewards * weights).sum(-1)


def answer(rng: jax.Array, rewards_1: jax.Array, rewards_2: jax.Array, p: TeacherParams):
    """Answers queries.

    Args:
      rng: PRNG key.
      rewards_1, rewards_2: ``[Q, T]`` true per-step rewards of the two segments.
      p: teacher parameters.

    Returns:
      label ``[Q]`` in {0, 0.5, 1} and answered ``[Q]`` (False where skipped).
    """
    r1 = segment_return(rewards_1, p.myopic_gamma)
    r2 = segment_return(rewards_2, p.myopic_gamma)
    tie = jnp.abs(r1 - r2) <= p.tie_tolerance
    strict = (r1 > r2).astype(jnp.float32)
    flip = jax.random.uniform(rng, r1.shape) < p.error_rate
    label = jnp.where(tie, 0.5, jnp.where(flip, 1.0 - strict, strict))
    answered = jnp.maximum(r1, r2) >= p.skip_threshold
    return label, answered
