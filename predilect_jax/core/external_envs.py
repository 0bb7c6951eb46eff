"""Envs of one's own, checked before any work: ``register_env`` (``predilect_jax.register_env``)
and ``check_env``, one traced reset and step (``jax.eval_shape``: nothing runs, nothing compiles)
that finds, each as one line, a step that does not trace under jit and features that do not
match the declared names. The registry side (specs, entry points, declared facts) is the
floor's ``config.external``; docs/your-own-env.md is the protocol."""

from __future__ import annotations

from typing import Any

from predilect_jax.config import ConfigError
from predilect_jax.config import external
from predilect_jax.config import env_facts, is_external

_CHECKED: set[tuple[str, tuple]] = set()
INFO = ("features", "true_reward", "termination")  # what state.info must hold


def register_env(name: str, cls: type, *, features=None, directions=None, config=None,
                 words=None, description=None, thresholds=None, key_event=None,
                 check: bool = True):
    """Registers env class ``cls`` under ``name``, so that ``TrainConfig(env=name)``,
    ``predilect_jax.sweep`` and ``predilect_jax.train`` use it.

    Arguments (each replaces the class attribute of the same meaning, which it may declare
    instead; docs/your-own-env.md):
      features: names of the columns of ``state.info["features"]`` ``[F]`` (``feature_names``).
      directions: per feature 1 / "higher" (higher is better), -1 / "lower", 0 / "neither";
        a list in feature order or a dict by name (``feature_directions``).
      config: the env's settings, a dataclass with ``episode_length`` (``config_class``);
        ``cls(config())`` builds the env.
      words: per feature, words the language layer reads: ``{"gripper_force": {"synonyms":
        [...], "high": [...], "low": [...], "units": "N"}}`` (``feature_words``).
      description: the task in one sentence, opening the language model's prompt.
      thresholds: ((low per feature), (high per feature)) of the threshold explainer.
      key_event: (feature or "true_reward", "<" or ">", threshold, words) whose coverage the
        runs log.
      check: trace one reset and step now (``check_env``).
    Returns the registry's ``EnvFacts``. ConfigError (one line) for a name that clashes with a
    built-in env, a class that is not an env, a bad declaration or a failed check.
    """
    facts = external.register(name, cls, features=features, directions=directions,
                              config=config, words=words, description=description,
                              thresholds=thresholds, key_event=key_event)
    _CHECKED.difference_update({k for k in _CHECKED if k[0] == name})
    if check:
        try:
            check_env(name)
        except ConfigError:
            from predilect_jax.config import ENVS

            del ENVS[name]  # a failed check registers nothing
            raise
    return facts


def _first_line(e: BaseException) -> str:
    lines = [ln.strip() for ln in str(e).splitlines() if ln.strip()]
    return f"{type(e).__name__}: {lines[0] if lines else ''}"[:300]


def check_env(name: str, overrides: dict[str, Any] | None = None) -> None:
    """One traced reset and step of env ``name`` (built with ``overrides``): ConfigError naming
    what is wrong, the original error chained (``--debug`` shows its traceback). Envs of the
    package are not traced; each (name, overrides) is checked once per process."""
    overrides = dict(overrides or {})
    key = (name, tuple(sorted((k, repr(v)) for k, v in overrides.items())))
    if not is_external(name) or key in _CHECKED:
        return
    import jax
    import jax.numpy as jnp

    import envs

    facts = env_facts(name)
    label = facts.origin or name
    try:
        env = envs.make(name, **overrides)
    except ConfigError:
        raise
    except Exception as e:  # noqa: BLE001  (a user's constructor)
        raise ConfigError(f"env {label!r}: building it failed ({_first_line(e)}; rerun with "
                          "--debug for the traceback)") from e
    try:
        n_obs, n_act = int(env.observation_size), int(env.action_size)
    except Exception as e:  # noqa: BLE001
        raise ConfigError(f"env {label!r}: observation_size / action_size failed "
                          f"({_first_line(e)})") from e
    stage = "reset"
    try:
        s0 = jax.eval_shape(env.reset, jax.random.PRNGKey(0))
        _check_state(label, stage, s0, facts.features, n_obs)
        stage = "step"  # as the batching wrapper calls it: info holds the three entries only
        inner = s0.replace(info={k: s0.info[k] for k in INFO})
        s1 = jax.eval_shape(env.step, inner, jax.ShapeDtypeStruct((n_act,), jnp.float32))
    except Exception as e:  # noqa: BLE001  (tracer errors come in several types)
        what = ("does not trace under jit" if isinstance(e, jax.errors.JAXTypeError)
                or "Tracer" in type(e).__name__ else "fails when traced")
        raise ConfigError(f"env {label!r}: {stage} {what} ({_first_line(e)}); {stage} must be "
                          "a pure JAX function of its inputs (jax.lax.cond / jnp.where instead "
                          "of Python if on arrays); rerun with --debug for the traceback") from e
    _check_state(label, "step", s1, facts.features, n_obs)
    for part in ("pipeline_state", "metrics"):
        if jax.tree.structure(getattr(s0, part)) != jax.tree.structure(getattr(s1, part)):
            raise ConfigError(f"env {label!r}: reset and step return a state.{part} of "
                              "different structure; step must return what reset does")
    _CHECKED.add(key)


def _check_state(label: str, stage: str, s: Any, names: tuple[str, ...], n_obs: int) -> None:
    info = getattr(s, "info", None)
    if not isinstance(info, dict):
        raise ConfigError(f"env {label!r}: {stage} returns {type(s).__name__}, not a brax "
                          "State with an info dict")
    feats = info.get("features")
    if feats is None:
        raise ConfigError(f"env {label!r}: {stage} puts no 'features' in state.info; it needs "
                          f"one float per declared feature ({', '.join(names)})")
    if tuple(feats.shape) != (len(names),):
        raise ConfigError(f"env {label!r}: {stage} returns state.info['features'] of shape "
                          f"{tuple(feats.shape)}, but {len(names)} features are declared "
                          f"({', '.join(names)}): shape ({len(names)},) needed")
    for k, what in (("true_reward", "the task's reward, for the simulated teacher and "
                     "ppo-true"), ("termination", "1.0 where the episode ended")):
        if k not in info or tuple(getattr(info[k], "shape", (None,))) != ():
            raise ConfigError(f"env {label!r}: {stage} puts no scalar {k!r} in state.info "
                              f"({what})")
    if tuple(s.obs.shape) != (n_obs,):
        raise ConfigError(f"env {label!r}: {stage} returns obs of shape {tuple(s.obs.shape)}, "
                          f"but observation_size is {n_obs}")
    for k in ("reward", "done"):
        if tuple(getattr(s, k).shape) != ():
            raise ConfigError(f"env {label!r}: {stage} returns state.{k} of shape "
                              f"{tuple(getattr(s, k).shape)}; a scalar is needed")

