"""The training program: ``make_train(config)`` -> pure, jittable, vmappable functions.

``init(rng, dyn)`` builds the whole train state of one run; ``step_chunk(state, dyn)`` runs
``updates_per_chunk`` PPO updates inside one ``lax.scan`` and returns per-update metrics;
``train(rng, dyn)`` runs a whole experiment. All three take the run's dynamic values ``dyn`` as an
argument, so a sweep over them vmaps one compiled program (leading run axis) without recompiling.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import jax
import jax.numpy as jnp
from flax import struct

import envs
from envs.wrappers import wrap
from predilect_jax import presets
from predilect_jax.ppo import PPO, ConfigError, PPOConfig, PPOParams, PPOState

METHODS = ("ppo-true",)


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """Static description of an experiment (anything that changes shapes or loop counts).

    Attributes:
      env: registered env name.
      method: one of METHODS.
      ppo: PPO settings.
      total_steps: env steps per run (rounded up to whole chunks).
      updates_per_chunk: PPO updates per compiled chunk (host sees progress between chunks).
      env_overrides: env config fields to replace.
    """

    env: str = "reacher"
    method: str = "ppo-true"
    ppo: PPOConfig = PPOConfig()
    total_steps: int = 60_000
    updates_per_chunk: int = 10
    env_overrides: tuple[tuple[str, Any], ...] = ()

    @classmethod
    def from_preset(cls, env: str, preset: str = "smoke", **changes) -> TrainConfig:
        p = presets.get(preset, env)
        base = cls(env=env, ppo=p.ppo, total_steps=p.total_steps,
                   env_overrides=tuple(sorted(p.env_overrides.items())))
        return dataclasses.replace(base, **changes)

    @property
    def num_updates(self) -> int:
        return self.num_chunks * self.updates_per_chunk

    @property
    def num_chunks(self) -> int:
        per_chunk = self.updates_per_chunk * self.ppo.batch_size
        return max(1, math.ceil(self.total_steps / per_chunk))

    @property
    def steps_per_chunk(self) -> int:
        return self.updates_per_chunk * self.ppo.batch_size

    def validate(self) -> None:
        if self.env not in envs.names():
            raise ConfigError(f"unknown env {self.env!r}; allowed: {', '.join(envs.names())}")
        if self.method not in METHODS:
            raise ConfigError(f"unknown method {self.method!r}; allowed: {', '.join(METHODS)}")
        if not self.total_steps > 0:
            raise ConfigError(f"total_steps = {self.total_steps!r}: must be > 0")
        if not self.updates_per_chunk > 0:
            raise ConfigError(f"updates_per_chunk = {self.updates_per_chunk!r}: must be > 0")
        self.ppo.validate()


@struct.dataclass
class DynamicParams:
    """Per-run values; every leaf gets a leading run axis when runs are vmapped."""

    ppo: PPOParams

    @classmethod
    def from_config(cls, cfg: TrainConfig) -> DynamicParams:
        return cls(ppo=PPOParams.from_config(cfg.ppo))


@struct.dataclass
class TrainState:
    ppo: PPOState
    chunk: jax.Array


@dataclasses.dataclass(frozen=True)
class TrainProgram:
    config: TrainConfig
    env: Any
    ppo: PPO

    def init(self, rng: jax.Array, dyn: DynamicParams) -> TrainState:
        return TrainState(ppo=self.ppo.init(rng, dyn.ppo), chunk=jnp.zeros((), jnp.int32))

    def step_chunk(self, state: TrainState, dyn: DynamicParams) -> tuple[TrainState, dict]:
        def one(ppo_state, _):
            ppo_state, metrics, _ = self.ppo.update(ppo_state, dyn.ppo, None)
            return ppo_state, metrics

        ppo_state, metrics = jax.lax.scan(one, state.ppo, None,
                                          length=self.config.updates_per_chunk)
        return TrainState(ppo=ppo_state, chunk=state.chunk + 1), metrics

    def train(self, rng: jax.Array, dyn: DynamicParams) -> tuple[TrainState, dict]:
        state = self.init(rng, dyn)

        def body(s, _):
            return self.step_chunk(s, dyn)

        state, metrics = jax.lax.scan(body, state, None, length=self.config.num_chunks)
        return state, jax.tree.map(lambda x: x.reshape((-1,) + x.shape[2:]), metrics)


def make_train(config: TrainConfig) -> TrainProgram:
    """Validates ``config`` (before any compilation) and builds the training program."""
    config.validate()
    env = envs.make(config.env, **dict(config.env_overrides))
    batched = wrap(env)
    return TrainProgram(config=config, env=env, ppo=PPO(batched, config.ppo))


def stack_params(params: list[DynamicParams]) -> DynamicParams:
    """Stacks per-run params along a new leading run axis."""
    return jax.tree.map(lambda *xs: jnp.stack(xs), *params)
