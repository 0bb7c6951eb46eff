"""PREDILECT in JAX. ``predilect_jax.load(folder, run=...)`` returns a run's policy and reward
model (``runs.load``); ``predilect_jax.sweep`` and ``predilect_jax.train`` run what the command
line's ``sweep`` and ``train`` do (``api``); ``predilect_jax.register_env`` adds an env of one's
own (``external_envs``; docs/your-own-env.md). Importing the package itself loads nothing else."""


def __getattr__(name: str):
    if name in ("load", "export", "Run"):
        from predilect_jax import runs

        return getattr(runs, name)
    if name in ("sweep", "train", "Result"):
        from predilect_jax import api

        return getattr(api, name)
    if name in ("register_env", "check_env"):
        from predilect_jax import external_envs

        return getattr(external_envs, name)
    raise AttributeError(f"module 'predilect_jax' has no attribute {name!r}")
