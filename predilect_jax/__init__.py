"""PREDILECT in JAX. ``predilect_jax.load(folder, run=...)`` returns a run's policy and reward
model (``runs.run.load``); ``predilect_jax.sweep(...)`` and ``predilect_jax.train(...)`` run
what the command line's ``sweep`` and ``train`` do (plain functions: ``api.sweep``,
``api.train``); ``predilect_jax.register_env`` adds an env of one's own
(``core.external_envs``; docs/your-own-env.md). Importing the package itself loads nothing else.

The package's own modules are the Python API: ``api`` (whole runs from Python, through the
command line's parser and host loop) and ``presets`` (the presets' tables, from
``config.presets``). The code lives in subpackages, each of whose ``__init__`` says what it owns
and, in ``MAY_IMPORT``, which other packages of the project it may import
(``tests/test_layout.py`` checks every import against them): ``config`` (the floor), ``language``,
``core``, ``runs``, ``feedback``, ``analysis``, ``cli``; ``envs`` is a package of its own beside
this one.

May import: ``MAY_IMPORT``: every package; nothing of the project imports this package's own
modules.
"""

MAY_IMPORT = ("config", "envs", "language", "core", "runs", "feedback", "analysis", "cli")


def __getattr__(name: str):
    if name in ("load", "export", "Run"):
        from predilect_jax.runs import run

        return getattr(run, name)
    if name in ("Result", "train", "sweep"):
        from predilect_jax import api

        return getattr(api, name)
    if name in ("register_env", "check_env"):
        from predilect_jax.core import external_envs

        return getattr(external_envs, name)
    raise AttributeError(f"module 'predilect_jax' has no attribute {name!r}")
