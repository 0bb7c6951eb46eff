"""The config floor: every setting of an experiment and the error a bad one raises.
``ConfigError`` (the envs' own), the methods table, names and codes of highlight forms,
explainer modes and noise, ``json_form`` (``base``); ``PPOConfig``, ``PrefConfig``
(``learning``); the presets' tables, explainer thresholds and the paper's features
(``presets``, also importable as ``predilect_jax.presets``); ``TrainConfig``, its checks and
``from_settings``, settings by path, e.g. ``pref.highlight_length`` (``experiment``); the
``PPOConfig`` and ``PrefConfig`` fields as data (name, type, default, help line) for the
``--ppo.*`` / ``--pref.*`` flags (``fields``); envs from outside the package: specs, entry
points, ``register`` (``external``); every env's settings and the env registry (``ENVS``: per
env its config class, implementation module and class, feature names and directions), read from
the envs' ``envs.config`` and re-exported.

Nothing here imports the training code or jax; every other package may import it. Import from
the package: ``from predilect_jax.config import ConfigError, TrainConfig``.

May import: ``MAY_IMPORT``: of the envs only their settings and registry (``envs.config``,
which imports no jax); nothing else of the project.
"""

from predilect_jax.config.base import (ACTIVATION_NAMES, ALPHA, EXPLAINER_MODES, EXPLAINER_NOISE,
                                       FORMS, HIGHLIGHT_METHODS, LAMBDA, LEARNED_METHODS,
                                       METHOD_TABLE, METHODS, REWARD_INPUTS, REWARD_OUTPUTS, TRUE_REWARD,
                                       ConfigError, Method, check_positive, form_code, method,
                                       mode_code)
from envs.config import (BUILTIN, ENVS, OUTSIDE, PHYSICS, EnvFacts,  # noqa: I001
                         HalfCheetahConfig, MjxEnvConfig, ReacherConfig, SocialNavConfig,
                         TargetConfig, Walker2dConfig, env_facts, env_names, is_external,
                         mjx_names, require_mjx)
from predilect_jax.config import external as _external  # noqa: F401,E402 (envs from outside)
from predilect_jax.config.experiment import (MAX_STEPS, MEASUREMENT_ONLY, RECORDED_BEFORE,
                                             TrainConfig, check_budget, check_error_rate,
                                             training_form)
from predilect_jax.config.learning import (PPOConfig, PrefConfig, check_label_noise,
                                           check_recent_segments)

MAY_IMPORT = ("envs",)  # see the docstring

__all__ = ["ACTIVATION_NAMES", "ALPHA", "EXPLAINER_MODES", "EXPLAINER_NOISE", "FORMS",
           "HIGHLIGHT_METHODS", "LAMBDA", "LEARNED_METHODS", "MAX_STEPS", "MEASUREMENT_ONLY",
           "METHOD_TABLE",
           "METHODS", "RECORDED_BEFORE", "REWARD_INPUTS", "REWARD_OUTPUTS", "TRUE_REWARD", "ConfigError", "Method",
           "PPOConfig", "PrefConfig", "TrainConfig", "check_budget", "check_error_rate",
           "check_label_noise", "check_positive", "check_recent_segments", "form_code", "method", "mode_code", "training_form", "HalfCheetahConfig",
           "MjxEnvConfig", "ReacherConfig", "SocialNavConfig", "TargetConfig", "Walker2dConfig",
           "BUILTIN", "ENVS", "OUTSIDE", "PHYSICS", "EnvFacts", "env_facts", "env_names",
           "is_external", "mjx_names", "require_mjx"]
