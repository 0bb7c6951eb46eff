"""Running mean and variance (parallel Welford), for observation and return normalisation."""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct


@struct.dataclass
class RunningStats:
    """Mean and variance of everything seen so far, per feature.

    Attributes:
      mean: ``[D]`` (or ``[]``).
      var: same shape as ``mean``.
      count: scalar, number of samples seen (starts at a tiny epsilon, as in SB3's VecNormalize).
    """

    mean: jax.Array
    var: jax.Array
    count: jax.Array

    @classmethod
    def create(cls, shape: tuple[int, ...] = ()) -> RunningStats:
        return cls(jnp.zeros(shape), jnp.ones(shape), jnp.asarray(1e-4))

    def update(self, x: jax.Array) -> RunningStats:
        """Adds the samples ``x`` of shape ``[..., *shape]`` (leading axes are samples)."""
        x = x.reshape((-1,) + self.mean.shape)
        n = x.shape[0]
        b_mean, b_var = jnp.mean(x, axis=0), jnp.var(x, axis=0)
        total = self.count + n
        delta = b_mean - self.mean
        mean = self.mean + delta * n / total
        m2 = self.var * self.count + b_var * n + delta**2 * self.count * n / total
        return RunningStats(mean, m2 / total, total)

    def normalize(self, x: jax.Array, clip: float = 10.0) -> jax.Array:
        return jnp.clip((x - self.mean) / jnp.sqrt(self.var + 1e-8), -clip, clip)
