"""The config floor: every setting of an experiment and the error a bad one raises.

``base`` (the error type, the methods table, the names of the dynamic settings), ``learning``
(PPO and preference learning), ``experiment`` (``TrainConfig``); each environment's settings
and the env registry are the envs' own (``envs.config``), read and re-exported here. Nothing
here imports the training code or jax; every other module may import it. Import from the package:
``from predilect_jax.config import ConfigError, TrainConfig``.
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

__all__ = ["ACTIVATION_NAMES", "ALPHA", "EXPLAINER_MODES", "EXPLAINER_NOISE", "FORMS",
           "HIGHLIGHT_METHODS", "LAMBDA", "LEARNED_METHODS", "MAX_STEPS", "MEASUREMENT_ONLY",
           "METHOD_TABLE",
           "METHODS", "RECORDED_BEFORE", "REWARD_INPUTS", "REWARD_OUTPUTS", "TRUE_REWARD", "ConfigError", "Method",
           "PPOConfig", "PrefConfig", "TrainConfig", "check_budget", "check_error_rate",
           "check_label_noise", "check_positive", "check_recent_segments", "form_code", "method", "mode_code", "training_form", "HalfCheetahConfig",
           "MjxEnvConfig", "ReacherConfig", "SocialNavConfig", "TargetConfig", "Walker2dConfig",
           "BUILTIN", "ENVS", "OUTSIDE", "PHYSICS", "EnvFacts", "env_facts", "env_names",
           "is_external", "mjx_names", "require_mjx"]
