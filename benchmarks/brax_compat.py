"""Lets brax 0.14.2's trainers run on jax >= 0.10, which removed ``jax.device_put_replicated``.

Used only by the benchmarks that run brax's PPO as the baseline.
"""

import jax
import jax.numpy as jnp


def install() -> None:
    if hasattr(jax, "device_put_replicated"):
        return

    def device_put_replicated(x, devices):
        n = len(devices)
        return jax.tree.map(lambda a: jnp.stack([jnp.asarray(a)] * n), x)

    jax.device_put_replicated = device_put_replicated
