"""PREDILECT in JAX. ``predilect_jax.load(folder, run=...)`` returns a run's policy and reward
model (``runs.load``); ``predilect_jax.sweep(...)`` and ``predilect_jax.train(...)`` run what the
command line's ``sweep`` and ``train`` do (``api.sweep``, ``api.train``);
``predilect_jax.register_env`` adds an env of one's own (``core.external_envs``;
docs/your-own-env.md). Importing the package itself loads nothing else.

``predilect_jax.sweep`` is also the module of that name (the host loop): calling the module
runs ``api.sweep``, so ``from predilect_jax import sweep as sweep_mod`` keeps giving the module.
"""

import importlib
import sys
import types

_RUNS = ("sweep",)  # modules that are also the calls of the same name in ``api``


class _Runnable(types.ModuleType):
    """A module whose call is ``api``'s function of the module's name."""

    def __call__(self, *args, **kwargs):
        from predilect_jax import api

        return getattr(api, self.__name__.rpartition(".")[2])(*args, **kwargs)


class _Package(types.ModuleType):
    def __setattr__(self, name, value):
        # the import system sets each submodule on the package as it is imported
        if name in _RUNS and type(value) is types.ModuleType:
            value.__class__ = _Runnable
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


def __getattr__(name: str):
    if name in ("load", "export", "Run"):
        from predilect_jax import runs

        return getattr(runs, name)
    if name in _RUNS:
        return importlib.import_module(f"predilect_jax.{name}")
    if name in ("Result", "train"):
        from predilect_jax import api

        return getattr(api, name)
    if name in ("register_env", "check_env"):
        from predilect_jax.core import external_envs

        return getattr(external_envs, name)
    raise AttributeError(f"module 'predilect_jax' has no attribute {name!r}")
