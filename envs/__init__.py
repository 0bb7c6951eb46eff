"""Environments with per-step features, and their registry.

``make(name, **overrides)`` builds an env from its default config with fields replaced by
``overrides``; unknown names or fields raise ``ConfigError`` naming the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import importlib
from typing import Any

from envs.base import ConfigError, MjxEnvConfig  # noqa: I001  (first: silences mjx's notice)

# name -> (module, class, config class)
_REGISTRY: dict[str, tuple[str, str, str]] = {
    "target": ("envs.target", "Target", "TargetConfig"),
    "reacher": ("envs.reacher", "Reacher", "ReacherConfig"),
    "halfcheetah": ("envs.halfcheetah", "HalfCheetah", "HalfCheetahConfig"),
    "walker2d": ("envs.walker2d", "Walker2d", "Walker2dConfig"),
    "social_nav": ("envs.social_nav", "SocialNav", "SocialNavConfig"),
}


def names() -> list[str]:
    """Registered environment names."""
    return sorted(_REGISTRY)


def register(name: str, module: str, cls: str, config_cls: str) -> None:
    """Adds an environment defined in ``module`` to the registry."""
    _REGISTRY[name] = (module, cls, config_cls)


def module_name(name: str) -> str:
    """The module that defines environment ``name``."""
    if name not in _REGISTRY:
        raise ConfigError(f"unknown env {name!r}; allowed: {', '.join(names())}")
    return _REGISTRY[name][0]


def config_class(name: str) -> type:
    if name not in _REGISTRY:
        raise ConfigError(f"unknown env {name!r}; allowed: {', '.join(names())}")
    module, _, cfg = _REGISTRY[name]
    return getattr(importlib.import_module(module), cfg)


def is_mjx(name: str) -> bool:
    """Whether env ``name`` steps an MJX model (its config has the MJX fields)."""
    return issubclass(config_class(name), MjxEnvConfig)


def mjx_names() -> list[str]:
    """Registered names of the MJX environments."""
    return [n for n in names() if is_mjx(n)]


def require_mjx(name: str, option: str) -> None:
    """Raises ``ConfigError`` naming ``option`` (e.g. ``"--ls-iterations 4"``) and the MJX envs
    when ``name`` is not one: for options that only MJX envs have."""
    if not is_mjx(name):
        raise ConfigError(f"{option}: {name} is not an MJX env; allowed with: "
                          f"{', '.join(mjx_names())}")


def make(name: str, **overrides: Any):
    """Builds environment ``name`` with its default config, fields replaced by ``overrides``."""
    cfg_cls = config_class(name)
    module, cls, _ = _REGISTRY[name]
    fields = {f.name for f in dataclasses.fields(cfg_cls)}
    bad = sorted(set(overrides) - fields)
    if bad:
        raise ConfigError(
            f"unknown {name} config field {bad[0]!r}; allowed: {', '.join(sorted(fields))}"
        )
    config = cfg_cls(**overrides)
    return getattr(importlib.import_module(module), cls)(config)


__all__ = ["ConfigError", "make", "names", "register", "config_class", "module_name", "is_mjx",
           "mjx_names", "require_mjx"]
