"""``TrainConfig``: the static description of an experiment, its checks, and how a recorded one
is rebuilt. Env facts (names, episode lengths, features) come from the floor's registry
(``envs.config.ENVS``) and the presets' tables from ``config.presets``: the floor imports
nothing above it, and the envs import the floor."""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any

import numpy as np

from predilect_jax.config.base import (ALPHA, EXPLAINER_NOISE, LAMBDA, METHODS, TRUE_REWARD,
                                       ConfigError, form_code, mode_code)
from envs.config import env_facts, is_external, require_mjx_field
from predilect_jax.config.learning import PPOConfig, PrefConfig


@functools.lru_cache(maxsize=64)
def env_feature_names(env: str, overrides: tuple[tuple[str, Any], ...] = ()) -> tuple[str, ...]:
    """The feature columns of env ``env``, from the floor's registry (``envs.config.ENVS``):
    no env is built to read them."""
    del overrides  # an env's features do not depend on its settings
    return env_facts(env).features


MAX_STEPS = 2**31 - 1  # env steps per run; the update and session counters inside are int32
# (section, field) of the settings a run's training does not depend on: how often an RL run
# measures its reward model. Two configs that differ only in these train the same.
MEASUREMENT_ONLY = (("pref", "eval_every"),)


def training_form(train: dict) -> dict:
    """A config's JSON form (``results.json_form``) without the ``MEASUREMENT_ONLY`` fields:
    what to compare when asking whether two recorded configs train the same."""
    out = dict(train)
    for section, name in MEASUREMENT_ONLY:
        if isinstance(out.get(section), dict):
            out[section] = {k: v for k, v in out[section].items() if k != name}
    return out
RECORDED_BEFORE = {("pref", "reward_obs_norm"): False, (None, "highlight_form"): "paper",
                   (None, "explainer_mode"): "threshold", ("pref", "eval_every"): 1}
"""Fields whose default is not what runs recorded before the field existed did: the reward
model saw raw observations until ``pref.reward_obs_norm`` came (default on); highlights took
eq. 7's literal form from the threshold explainer until ``highlight_form`` and
``explainer_mode`` came; the reward model was measured at every update until
``pref.eval_every`` came. ``(None, name)`` is a top-level field."""


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """Static description of an experiment (anything that changes shapes or loop counts).

    Attributes:
      env: registered env name.
      method: default method of the runs built by ``DynamicParams.from_config``.
      ppo: PPO settings. pref: preference-learning settings.
      total_steps: env steps per run (rounded up to whole chunks).
      updates_per_chunk: PPO updates per compiled chunk (host sees progress between chunks).
      env_overrides: env config fields to replace.
      queries: default budget of ``DynamicParams.from_config``.
      error_rate: default teacher error rate.
      alpha_plus, alpha_minus, highlight_lambda: default weights of L+ and L- and window
        discount for the methods that use highlights.
      explainer_noise: default noise profile of the simulated explainer
        (``teacher.EXPLAINER_NOISE``: "none" or "llm").
      thresholds: explainer thresholds ((low per feature), (high per feature)); None takes
        ``presets.THRESHOLDS`` of the env.
      explain_features: env features the explainer may mention (None: all), e.g. only the
        safety feature ``("human_distance",)`` for the paper's H2 experiment.
      highlight_form: default form of L+ and L- (``highlights.FORMS``); "bounded-scaled", the
        selected setting (``experiments/results/selection/README.md``); the paper's literal
        form is ``--preset paper-literal``.
      explainer_mode: default mode of the simulated explainer (``teacher.EXPLAINER_MODES``);
        "comparative", selected with the form.
    """

    env: str = "reacher"
    method: str = TRUE_REWARD
    ppo: PPOConfig = PPOConfig()
    pref: PrefConfig = PrefConfig()
    total_steps: int = 60_000
    updates_per_chunk: int = 10
    env_overrides: tuple[tuple[str, Any], ...] = ()
    queries: int = 400
    error_rate: float = 0.1
    alpha_plus: float = ALPHA
    alpha_minus: float = ALPHA
    highlight_lambda: float = LAMBDA
    explainer_noise: str = "none"
    thresholds: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    explain_features: tuple[str, ...] | None = None
    highlight_form: str = "bounded-scaled"
    explainer_mode: str = "comparative"

    def explainer_mask(self) -> tuple[float, ...]:
        """1.0 for each env feature the explainer may mention (``explain_features``; all if None)."""
        names = env_feature_names(self.env, self.env_overrides)
        if self.explain_features is None:
            return tuple(1.0 for _ in names)
        bad = [n for n in self.explain_features if n not in names]
        if bad:
            raise ConfigError(f"explain_features: unknown feature {bad[0]!r}; allowed: "
                              f"{', '.join(names)}")
        return tuple(1.0 if n in self.explain_features else 0.0 for n in names)

    def with_env(self, **fields: Any) -> TrainConfig:
        """This config with env config ``fields`` added to (or replacing) ``env_overrides``."""
        merged = {**dict(self.env_overrides), **fields}
        return dataclasses.replace(self, env_overrides=tuple(sorted(merged.items())))

    @classmethod
    def from_preset(cls, env: str, preset: str = "smoke", **changes) -> TrainConfig:
        import predilect_jax.config.presets as presets

        p = presets.get(preset, env)
        base = cls(env=env, ppo=p.ppo, pref=p.pref, total_steps=p.total_steps,
                   env_overrides=tuple(sorted(p.env_overrides.items())),
                   queries=min(400, p.pref.max_queries), **p.train)
        return dataclasses.replace(base, **changes)

    @classmethod
    def from_settings(cls, env: str, preset: str, settings: dict[str, Any], *,
                      method: str = TRUE_REWARD, queries: int | None = None) -> TrainConfig:
        """The validated config of ``preset`` for ``env`` with ``settings`` applied, each by its
        path in the config: a field (``"total_steps"``), a field of a part (``"ppo.num_envs"``,
        ``"pref.highlight_length"``) or an env config field (``"env.ls_iterations"``, added to
        ``env_overrides``). ``explain_features`` takes names, "paper" or "all"
        (``presets.explain_features``). ``queries`` defaults to 400 or ``max_queries`` if
        smaller; ``updates_per_chunk``, unless set, gives about 20 chunks a run."""
        import predilect_jax.config.presets as presets

        cfg = cls.from_preset(env, preset, method=method)
        for path, value in settings.items():
            if path == "explain_features":
                value = presets.explain_features(env, value)
            if path.startswith("env."):
                require_mjx_field(env, path.removeprefix("env."),
                                  f"{path.removeprefix('env.')} = {value}")
                if is_external(env) or isinstance(value, str):  # --env-kwargs: as text
                    from predilect_jax.config.external import env_setting

                    value = env_setting(env, path.removeprefix("env."), value)
            cfg = _with_path(cfg, path, value)
        if queries is not None and queries > cfg.pref.max_queries:
            raise ConfigError(f"queries = {queries}: must be in [1, max_queries = "
                              f"{cfg.pref.max_queries}] (raise it with --max-queries)")
        cfg = dataclasses.replace(cfg, queries=queries or min(400, cfg.pref.max_queries))
        if "updates_per_chunk" not in settings:
            per_update = max(1, cfg.ppo.batch_size)  # 0 is refused by validate() below
            cfg = dataclasses.replace(
                cfg, updates_per_chunk=max(1, cfg.total_steps // (20 * per_update)))
        cfg.explainer_mask()
        cfg.validate()
        return cfg

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> TrainConfig:
        """The config a sweep folder recorded (``sweep.json``'s "train"), rebuilt exactly; fields
        added since it was recorded take their defaults, or, where the default changed how a
        run behaves (``RECORDED_BEFORE``), what runs did before the field existed."""
        from predilect_jax.config.base import json_form

        d = {k: dict(v) if isinstance(v, dict) else v for k, v in d.items()}
        for (part, name), before in RECORDED_BEFORE.items():
            if part is None:
                d.setdefault(name, before)
            elif isinstance(d.get(part), dict) and name not in d[part]:
                d[part][name] = before

        def tup(x):
            return tuple(tup(v) for v in x) if isinstance(x, list) else x

        nested = {"ppo": PPOConfig, "pref": PrefConfig}
        try:
            kw = {k: nested[k](**{n: tup(v) for n, v in d[k].items()}) if k in nested else tup(d[k])
                  for k in d}
            cfg = cls(**kw)
        except TypeError as e:
            raise ConfigError(f"recorded config does not match this version's TrainConfig ({e})"
                              ) from None
        def recorded_part(built, rec):
            if isinstance(built, dict) and isinstance(rec, dict):
                return {k: recorded_part(built[k], rec[k]) for k in rec if k in built}
            return built

        if recorded_part(json_form(cfg), d) != d:
            raise ConfigError("recorded config does not round-trip through this version's "
                              "TrainConfig (the code changed since it was recorded)")
        return cfg

    @property
    def num_chunks(self) -> int:
        return max(1, math.ceil(self.total_steps / self.steps_per_chunk))

    @property
    def num_updates(self) -> int:
        return self.num_chunks * self.updates_per_chunk

    @property
    def steps_per_chunk(self) -> int:
        return self.updates_per_chunk * self.ppo.batch_size

    def session_schedule(self) -> list[tuple[int, int]]:
        """(update index, epochs) of each feedback session that falls inside the run: the first
        once every env has completed a segment, the next ``pref.session_interval`` env steps
        apart, or with ``pref.session_spread`` evenly up to 3/4 of the run (at least one
        update apart)."""
        p, batch = self.pref, self.ppo.batch_size
        first = (p.segment_length + p.max_gap) * self.ppo.num_envs
        interval = p.session_interval
        if p.session_spread:
            interval = max(batch, (0.75 * self.num_updates * batch - first)
                           / max(1, p.num_sessions - 1))
        out = []
        for s in range(p.num_sessions):
            u = max(0, math.ceil((first + s * interval) / batch) - 1)
            if u < self.num_updates:
                out.append((u, p.initial_epochs if s == 0 else p.epochs))
        return out

    def measured_as(self, recorded: TrainConfig) -> TrainConfig:
        """This config measuring its reward model as often as ``recorded`` (the config of the
        sweep it resumes; ``pref.eval_every``, which training does not depend on): a folder
        begun before that field existed goes on measuring at every update."""
        return dataclasses.replace(self, pref=dataclasses.replace(
            self.pref, eval_every=recorded.pref.eval_every))

    def validate(self) -> None:
        env_facts(self.env)  # a ConfigError naming the registered envs if unknown
        if self.method not in METHODS:
            raise ConfigError(f"unknown method {self.method!r}; allowed: {', '.join(METHODS)}")
        if not 0 < self.total_steps <= MAX_STEPS:
            raise ConfigError(f"total_steps = {self.total_steps!r}: must be in [1, {MAX_STEPS}]")
        if not self.updates_per_chunk > 0:
            raise ConfigError(f"updates_per_chunk = {self.updates_per_chunk!r}: must be > 0")
        self.ppo.validate()
        episode_length = dict(self.env_overrides).get(
            "episode_length", env_facts(self.env).config().episode_length)
        self.pref.validate(episode_length)
        check_budget(self.queries, self.pref.max_queries)
        check_error_rate(self.error_rate)
        if self.explainer_noise not in EXPLAINER_NOISE:
            raise ConfigError(f"unknown explainer_noise {self.explainer_noise!r}; allowed: "
                              f"{', '.join(EXPLAINER_NOISE)}")
        form_code(self.highlight_form)
        mode_code(self.explainer_mode)
        for name in ("alpha_plus", "alpha_minus"):
            if not 0 <= getattr(self, name) < float("inf"):
                raise ConfigError(f"{name} = {getattr(self, name)!r}: must be finite and >= 0")
        if not 0 < self.highlight_lambda <= 1:
            raise ConfigError(f"highlight_lambda = {self.highlight_lambda!r}: must be in (0, 1]")
        low, high = self.resolved_thresholds()
        nf = len(env_feature_names(self.env, self.env_overrides))
        if len(low) != nf or len(high) != nf:
            raise ConfigError(f"thresholds = {self.thresholds!r}: need {nf} low and {nf} high "
                              f"values for env {self.env!r}")

    def resolved_thresholds(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        import predilect_jax.config.presets as presets

        if self.thresholds is not None:
            return self.thresholds
        facts = env_facts(self.env)
        if facts.thresholds is not None:
            return facts.thresholds
        if is_external(self.env) and self.explainer_mode != "threshold":
            # declared none: the threshold explainer would never speak (the others use none)
            n = len(facts.features)
            return (-math.inf,) * n, (math.inf,) * n
        if self.env not in presets.THRESHOLDS:
            raise ConfigError(f"env {self.env!r} has no default explainer thresholds; "
                              "set TrainConfig.thresholds (an env of your own: declare "
                              "thresholds on its class or in register_env)")
        return presets.THRESHOLDS[self.env]


def _with_path(cfg, path: str, value: Any, whole: str | None = None):
    """``cfg`` (a config dataclass) with the field at dotted ``path`` replaced by ``value``
    (``whole``: the full path, for the message)."""
    whole = whole or path
    head, _, rest = path.partition(".")
    if head == "env" and rest and isinstance(cfg, TrainConfig):
        return cfg.with_env(**{rest: value})
    names = {f.name for f in dataclasses.fields(cfg)}
    if head not in names or (rest and not dataclasses.is_dataclass(getattr(cfg, head))):
        raise ConfigError(f"{whole!r} is not a setting of {type(cfg).__name__}; allowed: "
                          f"{', '.join(sorted(names))}")
    if rest:
        value = _with_path(getattr(cfg, head), rest, value, whole)
    return dataclasses.replace(cfg, **{head: value})


def check_budget(queries, max_queries: int) -> None:
    q = np.asarray(queries)
    if np.any(q < 0) or np.any(q > max_queries):
        bad = q[(q < 0) | (q > max_queries)].ravel()[0]
        raise ConfigError(f"queries = {bad}: must be in [0, max_queries = {max_queries}]")


def check_error_rate(rate) -> None:
    r = np.asarray(rate)
    if np.any(~((r >= 0) & (r <= 1))):
        bad = r[~((r >= 0) & (r <= 1))].ravel()[0]
        raise ConfigError(f"error_rate = {bad}: must be in [0, 1]")
