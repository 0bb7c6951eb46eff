"""Environments with per-step features, and their registry: ``config`` (``ConfigError``, every
env's settings, the registry ``ENVS``: per env its config class, implementation module and
class, feature names and directions, key event), ``base`` (the MJX and plain-JAX base classes),
one module per env (``target``, ``reacher``, ``halfcheetah``, ``walker2d``, ``social_nav``:
physics, observations, rewards, the feature columns the registry names), ``wrappers`` (time
limits and auto-reset).

``make(name, **overrides)`` builds an env from its default config with fields replaced by
``overrides``; unknown names or fields raise ``ConfigError`` naming the value and what is allowed.
The envs' settings and the registry of what is known of each env without building it (config
class, module, features) are ``envs.config`` (``ENVS``), which imports no jax: importing this
package loads nothing more, ``make`` imports an env's module when it builds one. The package
stands alone: it imports nothing of ``predilect_jax``, whose config floor reads env facts from
``envs.config`` and re-exports them.

May import: ``MAY_IMPORT``: nothing of the project.
"""

from __future__ import annotations

import dataclasses
import importlib
from typing import Any

from envs.config import (ENVS, ConfigError, EnvFacts, MjxEnvConfig, env_facts,  # noqa: F401
                         mjx_names, require_mjx)
from envs.config import env_names as names  # noqa: F401


def register(name: str, facts: EnvFacts) -> None:
    """Adds an environment (its config class, implementation and features) to the registry."""
    ENVS[name] = facts


def module_name(name: str) -> str:
    """The module that defines environment ``name``."""
    return env_facts(name).module


def config_class(name: str) -> type:
    return env_facts(name).config


def is_mjx(name: str) -> bool:
    """Whether env ``name`` steps an MJX model (its config has the MJX fields)."""
    return env_facts(name).is_mjx


def make(name: str, **overrides: Any):
    """Builds environment ``name`` with its default config, fields replaced by ``overrides``."""
    facts = env_facts(name)
    cfg_cls, module, cls = facts.config, facts.module, facts.cls
    fields = {f.name for f in dataclasses.fields(cfg_cls)}
    bad = sorted(set(overrides) - fields)
    if bad:
        raise ConfigError(
            f"unknown {name} config field {bad[0]!r}; allowed: {', '.join(sorted(fields))}"
        )
    config = cfg_cls(**overrides)
    impl = facts.impl or getattr(importlib.import_module(module), cls)  # impl: one from outside
    env = impl(config)
    if facts.impl is not None:  # from outside: what the registry declares is what training reads
        declared = {"feature_names": facts.features, "feature_directions": facts.directions}
        if not hasattr(env, "episode_length"):
            declared["episode_length"] = config.episode_length
        for attr, value in declared.items():
            if getattr(env, attr, None) != value:
                setattr(env, attr, value)
    return env


MAY_IMPORT = ()  # see the docstring

__all__ = ["ConfigError", "make", "names", "register", "config_class", "module_name", "is_mjx",
           "mjx_names", "require_mjx", "EnvFacts", "ENVS"]
