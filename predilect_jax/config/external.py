"""Environments from outside the package, as the floor's registry knows them.

Three ways in, all ending in ``envs.config.ENVS``:

* a spec ``"pkg.module:ClassName"`` given as an env name (``--env pkg.module:ClassName``): the
  module is imported and the class read when the name is first looked up, and the env stays
  registered under the spec itself, so a recorded config names where its env lives;
* an entry point of the group ``predilect_jax.envs`` of an installed package (``name =
  "pkg.module:ClassName"``): its name is listed by ``env_names`` without importing anything, and
  resolved like a spec when it is looked up;
* ``register(name, cls, ...)``: from Python (``predilect_jax.register_env``).

What is read of the class (``facts_of``): ``feature_names``, ``feature_directions``,
``config_class`` (a dataclass with an ``episode_length`` field), and optionally
``feature_words`` (per feature: ``synonyms``, ``high``, ``low``, ``units``), ``description``
(the task as the prompt states it), ``thresholds`` ((low per feature), (high per feature)) and
``key_event``. ``register``'s arguments replace the class's. Every problem is a one-line
``ConfigError`` naming the env and what is allowed. Nothing here traces the env: the one-step
check of its features and its jittability is ``predilect_jax.core.external_envs.check_env``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import io
import os
import sys
from typing import Any

from predilect_jax.config.base import ConfigError
from envs.config import BUILTIN, ENVS, OUTSIDE, EnvFacts, env_facts

GROUP = "predilect_jax.envs"  # the entry-point group of installed envs
DIRECTION_WORDS = {"higher": 1, "higher is better": 1, "lower": -1, "lower is better": -1,
                   "neither": 0}
WORD_KEYS = ("synonyms", "high", "low", "units")
ENV_API = ("reset", "step", "observation_size", "action_size")


def is_spec(name: str) -> bool:
    """Whether ``name`` has the form ``pkg.module:ClassName``."""
    mod, sep, cls = name.partition(":")
    return bool(sep and mod and cls and all(p.isidentifier() for p in mod.split("."))
                and all(p.isidentifier() for p in cls.split(".")))


def entry_points() -> dict[str, tuple[str, str]]:
    """``{name: (value, distribution)}`` of the installed envs (group ``predilect_jax.envs``);
    reads package metadata only, imports nothing."""
    from importlib import metadata

    out = {}
    for ep in metadata.entry_points(group=GROUP):
        dist = getattr(getattr(ep, "dist", None), "name", None) or "?"
        out.setdefault(ep.name, (ep.value, dist))
    return out


def load_class(spec: str, name: str | None = None) -> type:
    """The class that ``spec`` (``pkg.module:ClassName``) names; ConfigError naming the import
    error or what is missing. The working directory is searched too, as ``python -m`` does."""
    label = name or spec
    if not is_spec(spec):
        raise ConfigError(f"env {label!r}: {spec!r} is not of the form pkg.module:ClassName")
    mod_name, _, attr = spec.partition(":")
    if os.getcwd() not in sys.path and "" not in sys.path:
        sys.path.append(os.getcwd())
    try:  # stdout kept clean: mujoco's notice of a missing warp, if the module imports brax
        with contextlib.redirect_stdout(io.StringIO()):
            module = importlib.import_module(mod_name)
    except Exception as e:  # noqa: BLE001  (a user module may fail in any way)
        detail = " ".join(f"{type(e).__name__}: {e}".split())
        raise ConfigError(f"env {label!r}: module {mod_name!r} does not import ({detail[:300]})"
                          ) from e
    obj = module
    for part in attr.split("."):
        if not hasattr(obj, part):
            raise ConfigError(f"env {label!r}: module {mod_name!r} has no {attr!r}")
        obj = getattr(obj, part)
    return obj


def check_env_class(cls: Any, label: str) -> None:
    """ConfigError unless ``cls`` is a class with brax's Env API."""
    if not isinstance(cls, type):
        raise ConfigError(f"env {label!r}: {cls!r} is a {type(cls).__name__}, not an env class "
                          f"(a class with {', '.join(ENV_API)}: brax's Env API)")
    missing = [a for a in ENV_API if not hasattr(cls, a)]
    if missing:
        raise ConfigError(f"env {label!r}: {cls.__name__} is not an env: it has no "
                          f"{', '.join(missing)} (an env has {', '.join(ENV_API)}: brax's Env "
                          "API)")


def direction(value: Any, feature: str, label: str) -> int:
    """+1, -1 or 0 of a declared direction (an int or "higher" / "lower" / "neither")."""
    if isinstance(value, str) and value.strip().lower() in DIRECTION_WORDS:
        return DIRECTION_WORDS[value.strip().lower()]
    if not isinstance(value, bool) and value in (1, -1, 0):
        return int(value)
    raise ConfigError(f"env {label!r}: direction {value!r} of feature {feature!r}; allowed: 1 "
                      "or 'higher' (higher is better), -1 or 'lower' (lower is better), 0 or "
                      "'neither'")


def _features(names: Any, dirs: Any, label: str) -> tuple[tuple[str, ...], tuple[int, ...]]:
    if isinstance(names, str) or not names or not all(isinstance(n, str) and n.isidentifier()
                                                      for n in names):
        raise ConfigError(f"env {label!r}: features = {names!r}: a non-empty list of names "
                          "(identifiers, e.g. 'gripper_force'), one per column of "
                          "state.info['features']")
    names = tuple(names)
    if len(set(names)) != len(names):
        raise ConfigError(f"env {label!r}: features = {names!r} names a feature twice")
    if isinstance(dirs, dict):
        unknown = sorted(set(dirs) - set(names))
        if unknown:
            raise ConfigError(f"env {label!r}: directions name {unknown[0]!r}, not a feature; "
                              f"allowed: {', '.join(names)}")
        dirs = [dirs.get(n) for n in names]
    if dirs is None or isinstance(dirs, str) or len(tuple(dirs)) != len(names):
        raise ConfigError(f"env {label!r}: directions = {dirs!r}: one per feature "
                          f"({len(names)}: {', '.join(names)})")
    return names, tuple(direction(d, n, label) for n, d in zip(names, dirs))


def _words(words: Any, names: tuple[str, ...], label: str) -> tuple[tuple[str, dict], ...]:
    if not words:
        return ()
    if not isinstance(words, dict):
        raise ConfigError(f"env {label!r}: words: a dict {{feature: {{key: ...}}}} with keys "
                          f"{', '.join(WORD_KEYS)}")
    out = []
    for feat, spec in words.items():
        if feat not in names:
            raise ConfigError(f"env {label!r}: words for {feat!r}, not a feature; allowed: "
                              f"{', '.join(names)}")
        if not isinstance(spec, dict) or set(spec) - set(WORD_KEYS):
            bad = sorted(set(spec) - set(WORD_KEYS)) if isinstance(spec, dict) else [spec]
            raise ConfigError(f"env {label!r}: words of {feat!r}: unknown key {bad[0]!r}; "
                              f"allowed: {', '.join(WORD_KEYS)}")
        clean = {}
        for k, v in spec.items():
            v = (v,) if isinstance(v, str) else v
            if not all(isinstance(w, str) and w.strip() for w in v):
                raise ConfigError(f"env {label!r}: words of {feat!r}.{k}: strings")
            clean[k] = tuple(w.strip().lower() if k != "units" else w.strip() for w in v)
        out.append((feat, clean))
    return tuple(out)


def _thresholds(th: Any, n: int, label: str):
    if th is None:
        return None
    try:
        low, high = (tuple(float(x) for x in part) for part in th)
    except (TypeError, ValueError):
        low = high = ()
    if len(low) != n or len(high) != n:
        raise ConfigError(f"env {label!r}: thresholds = {th!r}: ((low per feature), (high per "
                          f"feature)), {n} numbers each")
    return low, high


def _config_class(config: Any, cls: type, label: str) -> type:
    if config is None:
        raise ConfigError(f"env {label!r}: {cls.__name__} declares no config_class (a "
                          "dataclass of its settings with an episode_length field; pass "
                          "config= to register_env)")
    fields = {f.name: f for f in dataclasses.fields(config)} if (
        isinstance(config, type) and dataclasses.is_dataclass(config)) else None
    if fields is None or "episode_length" not in fields:
        raise ConfigError(f"env {label!r}: config {config!r} must be a dataclass with an "
                          "episode_length field (steps before truncation)")
    try:
        config()
    except TypeError as e:
        raise ConfigError(f"env {label!r}: config {config.__name__} needs a default for every "
                          f"field ({e})") from None
    return config


def facts_of(cls: Any, label: str, *, features=None, directions=None, config=None, words=None,
             description=None, thresholds=None, key_event=None):
    """The ``EnvFacts`` of env class ``cls`` (arguments given replace the class's)."""
    check_env_class(cls, label)
    pick = lambda given, attr: getattr(cls, attr, None) if given is None else given  # noqa: E731
    names, dirs = _features(pick(features, "feature_names"), pick(directions,
                                                                  "feature_directions"), label)
    desc = pick(description, "description")
    if desc is not None and not (isinstance(desc, str) and desc.strip()):
        raise ConfigError(f"env {label!r}: description = {desc!r}: a sentence describing the task")
    event = pick(key_event, "key_event")
    if event is not None:
        event = tuple(event)
        if len(event) != 4 or event[0] not in (*names, "true_reward") or event[1] not in "<>":
            raise ConfigError(f"env {label!r}: key_event = {event!r}: (feature or "
                              "'true_reward', '<' or '>', threshold, words)")
    return EnvFacts(_config_class(pick(config, "config_class"), cls, label), cls.__module__,
                    cls.__qualname__, names, dirs, event, words=_words(pick(
                        words, "feature_words"), names, label), description=desc,
                    thresholds=_thresholds(pick(thresholds, "thresholds"), len(names), label),
                    impl=cls, origin=label)


def resolve(name: str):
    """The facts of an env not in the registry yet: a spec or an installed entry point's
    name, registered under ``name``; None when ``name`` is neither."""
    if is_spec(name):
        facts = facts_of(load_class(name), name)
    else:
        eps = entry_points()
        if name not in eps:
            return None
        value, dist = eps[name]
        label = f"{name} (entry point {value} of package {dist})"
        if name in BUILTIN:
            raise ConfigError(f"env {label!r} clashes with the built-in env {name!r}; rename "
                              "the entry point")
        facts = facts_of(load_class(value, label), label)
    ENVS[name] = facts
    return facts


def register(name: str, cls: Any, **declared) -> Any:
    """Registers env class ``cls`` under ``name`` (``predilect_jax.register_env``)."""
    if not (isinstance(name, str) and name.strip() and ":" not in name and name == name.strip()):
        raise ConfigError(f"register_env: name {name!r}: a non-empty name without ':' or "
                          "surrounding spaces")
    if name in BUILTIN:
        raise ConfigError(f"register_env: name {name!r} clashes with the built-in env "
                          f"{name!r}; built-in: {', '.join(sorted(BUILTIN))}")
    facts = facts_of(cls, name, **declared)
    ENVS[name] = facts
    return facts


def env_setting(name: str, field: str, value: Any) -> Any:
    """``value`` for field ``field`` of env ``name``'s config, converted to the type of the
    field's default (an ``--env-kwargs`` value comes as text); ConfigError naming the fields
    for an unknown one or a value of the wrong kind."""
    config = env_facts(name).config
    fields = {f.name: f for f in dataclasses.fields(config)}
    if field not in fields:
        raise ConfigError(f"env {name!r} has no setting {field!r}; allowed: "
                          f"{', '.join(sorted(fields))}")
    default = getattr(config(), field)
    kind = type(default)
    if kind is bool:
        text = str(value).strip().lower()
        if text in ("true", "1", "yes", "on", "false", "0", "no", "off"):
            return text in ("true", "1", "yes", "on")
    elif kind in (int, float, str):
        try:
            out = kind(value)
            if kind is int and isinstance(value, float) and out != value:
                raise ValueError
            return out
        except (TypeError, ValueError):
            pass
    else:
        return value
    what = {bool: "true or false", int: "an integer", float: "a number"}.get(kind, "a string")
    raise ConfigError(f"env {name!r}: {field} = {value!r}: must be {what} (its default is "
                      f"{default!r})")


def parse_kwargs(text: str) -> dict[str, str]:
    """``{key: value}`` of ``--env-kwargs key=value,key=value`` (values as text; ``env_setting``
    converts them); ConfigError naming a bad item."""
    out = {}
    for item in (text or "").split(","):
        if not item.strip():
            continue
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key.isidentifier():
            raise ConfigError(f"--env-kwargs {text!r}: {item.strip()!r} is not key=value (e.g. "
                              "--env-kwargs episode_length=200,gain=0.5)")
        if key in out:
            raise ConfigError(f"--env-kwargs {text!r}: {key!r} is given twice")
        out[key] = value.strip()
    return out


OUTSIDE.update(resolve=resolve, entry_points=entry_points)
