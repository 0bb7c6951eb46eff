"""Reward model: an MLP on (observation, action), or on the observation alone, with a tanh
output; optional ensemble.

Paper appendix: hidden (256, 256, 256), ReLU, tanh output so rewards lie in (-1, 1). An ensemble
of K members keeps parameters stacked along a leading ``[K]`` axis and is evaluated with vmap.
The training program (``TrainProgram.rewards``) standardises the observations before they come
here (``pref.reward_obs_norm``) and averages the members for PPO.
"""

from __future__ import annotations

from typing import Sequence

import flax.linen as nn
import jax
import jax.numpy as jnp


class RewardMLP(nn.Module):
    """``use_action=False`` ignores the action: a state-only reward, which a policy cannot raise
    by changing its actions alone (the action cost of the true reward is then not learned)."""

    hidden: Sequence[int] = (256, 256, 256)
    use_action: bool = True
    linear_output: bool = False  # True: no tanh, rewards unbounded (pref.reward_output)

    @nn.compact
    def __call__(self, obs: jax.Array, action: jax.Array) -> jax.Array:
        """obs ``[..., O]``, action ``[..., A]`` -> reward ``[...]`` in (-1, 1) (any real with
        ``linear_output``)."""
        x = jnp.concatenate([obs, action], axis=-1) if self.use_action else obs
        for h in self.hidden:
            x = nn.relu(nn.Dense(h)(x))
        out = nn.Dense(1)(x)[..., 0]
        return out if self.linear_output else jnp.tanh(out)


def init_ensemble(model: RewardMLP, rng: jax.Array, obs_size: int, action_size: int, k: int):
    """Parameters of ``k`` independently initialised members, stacked along axis 0."""
    keys = jax.random.split(rng, k)
    return jax.vmap(lambda key: model.init(key, jnp.zeros((obs_size,)), jnp.zeros((action_size,))))(keys)


def member_rewards(model: RewardMLP, params, obs: jax.Array, action: jax.Array) -> jax.Array:
    """Rewards of every member: ``[K, ...]``."""
    return jax.vmap(lambda p: model.apply(p, obs, action))(params)
