"""PREDILECT in JAX. ``predilect_jax.load(folder, run=...)`` returns a run's policy and reward
model (``runs.load``); importing the package itself loads nothing else."""


def __getattr__(name: str):
    if name in ("load", "export", "Run"):
        from predilect_jax import runs

        return getattr(runs, name)
    raise AttributeError(f"module 'predilect_jax' has no attribute {name!r}")
