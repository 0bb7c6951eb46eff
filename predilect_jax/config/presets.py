"""Named presets: PPO settings, run length and env overrides per environment.

``paper``: the PPO table of the paper's appendix (columns Walker2D, Cheetah, Social Nav.), which
matches RL Baselines3 Zoo's PPO settings for 1M-step MuJoCo runs. Where the paper is silent we
take the Zoo's value and say so:

* HalfCheetah: log_std_init = -2, max_grad_norm = 0.8, observation and reward normalisation
  (Zoo ``normalize: true``). Reacher has no column; the text gives it a (128, 128) policy, so it
  uses the Cheetah column with (128, 128) networks.
* The paper (SB3) collects 512 steps per update from one env. We keep 512 steps per update but
  spread them over 32 envs x 16 steps, because an MJX step is latency-bound on a GPU (one env
  would need 1M sequential physics steps); documented in docs/design.md.

``smoke``: tiny networks and run lengths for CPU checks; every env and command accepts it.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from predilect_jax.config.base import ConfigError
from predilect_jax.config.learning import PPOConfig, PrefConfig

PRESETS = ("paper", "paper-literal", "paper-no-explore", "smoke")


@dataclasses.dataclass(frozen=True)
class Preset:
    ppo: PPOConfig
    total_steps: int
    env_overrides: dict[str, Any] = dataclasses.field(default_factory=dict)
    pref: PrefConfig = PrefConfig()
    train: dict[str, Any] = dataclasses.field(default_factory=dict)  # TrainConfig fields


_CHEETAH = PPOConfig(
    num_envs=32, unroll_length=16, minibatch_size=64, update_epochs=20,
    actor_hidden=(256, 256), critic_hidden=(256, 256), activation="relu", actor_output="tanh",
    log_std_init=-2.0, normalize_obs=True, normalize_reward=True, max_grad_norm=0.8,
    learning_rate=2e-5, gamma=0.98, gae_lambda=0.92, clip_eps=0.2, ent_coef=4e-4, vf_coef=0.5,
)
_WALKER = PPOConfig(
    num_envs=32, unroll_length=16, minibatch_size=32, update_epochs=20,
    actor_hidden=(64, 64), critic_hidden=(64, 64), activation="tanh", actor_output="tanh",
    log_std_init=-2.0, normalize_obs=True, normalize_reward=True, max_grad_norm=0.5,
    learning_rate=5e-5, gamma=0.99, gae_lambda=0.95, clip_eps=0.1, ent_coef=6e-4, vf_coef=0.87,
)
# Social Nav.: the paper's column but gamma 0.95 (paper: 0.99). On our corridor PPO on the true
# reward learns in 500k steps with 0.95 and not with 0.99 (3 seeds, with the progress weight
# and initial log std: experiments/results/social_nav-tuning-cpu/output.json; docs/design.md).
_SOCIAL = PPOConfig(
    num_envs=32, unroll_length=32, minibatch_size=128, update_epochs=10,
    actor_hidden=(128, 128), critic_hidden=(128, 128), activation="relu", actor_output="tanh",
    log_std_init=0.0, normalize_obs=True, normalize_reward=True, max_grad_norm=0.5,
    learning_rate=3e-4, gamma=0.95, gae_lambda=0.99, clip_eps=0.2, ent_coef=5e-4, vf_coef=0.5,
)

# The MJX envs' line search capped at 4 iterations per solver iteration (the models' own: 50):
# under vmap the batch waits for its slowest env, and the cap makes the HalfCheetah paper grid
# 2.5x faster on a GPU while its rollouts agree with the uncapped ones to within what a 1e-6
# change of the initial state does; Reacher's agree exactly (docs/benchmarks.md, "The
# line-search cap"). Every preset records it, and the physics implementation (MJX in JAX), in
# its env overrides; --ls-iterations 0 runs the model's own, --physics warp MuJoCo Warp.
MJX_PHYSICS = {"ls_iterations": 4, "physics": "jax"}

_PAPER = {
    "halfcheetah": Preset(_CHEETAH, 1_000_000, MJX_PHYSICS),
    "reacher": Preset(dataclasses.replace(_CHEETAH, actor_hidden=(128, 128),
                                          critic_hidden=(128, 128)), 1_000_000, MJX_PHYSICS),
    "walker2d": Preset(_WALKER, 1_000_000, MJX_PHYSICS),
    "social_nav": Preset(_SOCIAL, 500_000, {}, PrefConfig(explore=0.3)),
    "target": Preset(dataclasses.replace(_SOCIAL, num_envs=16, unroll_length=16,
                                         minibatch_size=64, gamma=0.9, gae_lambda=0.9,
                                         learning_rate=1e-3, ent_coef=0.0), 100_000, {},
                     PrefConfig(segment_length=10, session_interval=5_000,
                                reward_output="linear")),
}

# target: sessions 5k env steps apart, so all 10 fall in the first half of its 100k steps (the
# paper's 20k apart put them in the first fifth of 1M); 20k apart, only 6 fitted and 40% of
# every budget was never asked. Its reward model has a linear output head (the paper's: tanh):
# the selection declared in experiments/results/query-efficiency/README.md chose it on the
# reward bench and RL on fresh seeds confirmed it there; the other envs keep tanh until a
# second env confirms it.

_SMOKE_PPO = PPOConfig(
    num_envs=8, unroll_length=16, minibatch_size=32, update_epochs=2,
    actor_hidden=(32, 32), critic_hidden=(32, 32), learning_rate=3e-4,
)
_SMOKE_PREF = PrefConfig(
    segment_length=16, segment_capacity=4, max_gap=4, max_queries=40, session_interval=256,
    initial_epochs=20, epochs=5, batch_size=16, reward_hidden=(32, 32), eval_pairs=16,
    eval_every=1,
)
_SMOKE = {
    "halfcheetah": Preset(_SMOKE_PPO, 1024, {"episode_length": 64, **MJX_PHYSICS}, _SMOKE_PREF),
    "walker2d": Preset(_SMOKE_PPO, 1024, {"episode_length": 64, **MJX_PHYSICS}, _SMOKE_PREF),
    "reacher": Preset(dataclasses.replace(_SMOKE_PPO, num_envs=32, unroll_length=25,
                                          minibatch_size=200, update_epochs=4,
                                          actor_hidden=(64, 64), critic_hidden=(64, 64),
                                          learning_rate=1e-3, log_std_init=-0.5, gamma=0.95),
                      100_000, MJX_PHYSICS, dataclasses.replace(_SMOKE_PREF, segment_length=25,
                                                       session_interval=8000, max_queries=100)),
    "social_nav": Preset(_SMOKE_PPO, 2048, {}, _SMOKE_PREF),
    "target": Preset(dataclasses.replace(_SMOKE_PPO, num_envs=16, update_epochs=4,
                                         learning_rate=3e-3, gamma=0.9, gae_lambda=0.9),
                     2048, {}, dataclasses.replace(_SMOKE_PREF, segment_length=10)),
}

# The features the paper's simulated teacher explains (its appendix: Cheetah the x-axis
# velocity, Reacher the fingertip-goal distance); the envs expose more (control effort).
PAPER_FEATURES: dict[str, tuple[str, ...]] = {
    "halfcheetah": ("x_velocity",),
    "reacher": ("fingertip_distance",),
    "walker2d": ("x_velocity", "torso_height"),
    "social_nav": ("goal_distance", "human_distance", "speed"),
    "target": ("target_error",),
}

# ``paper-literal``: the paper preset with highlights exactly as the paper states them: eq. 7's
# form (with its stated sign), the appendix's threshold explainer, the paper's features only,
# and the paper's tanh reward head.
LITERAL_HIGHLIGHTS = {"highlight_form": "paper", "explainer_mode": "threshold"}
_LITERAL = {env: dataclasses.replace(p, train={**LITERAL_HIGHLIGHTS,
                                               "explain_features": PAPER_FEATURES[env]},
                                     pref=dataclasses.replace(p.pref, reward_output="tanh",
                                                              explore=0.0))
            for env, p in _PAPER.items()}  # the paper's reward head too: eq. 7 needs its bound

# social_nav: PEBBLE's state-entropy bonus at 0.3 on PPO's reward, fading out by the last
# session: chosen on seeds 0-19 and confirmed on seeds 20-39 by the declared rule
# (experiments/results/ceiling/README.md, round 2; +0.08 [0.02, 0.14] normalised return).
# ``paper-no-explore`` keeps the paper preset as it was before (the bonus off everywhere).
_NO_EXPLORE = {env: dataclasses.replace(p, pref=dataclasses.replace(p.pref, explore=0.0))
               for env, p in _PAPER.items()}

_TABLES = {"paper": _PAPER, "paper-literal": _LITERAL, "paper-no-explore": _NO_EXPLORE,
           "smoke": _SMOKE}

# Highlight defaults (the paper gives none): weight of L+ and L-, and window discount.
from predilect_jax.config.base import ALPHA, LAMBDA  # noqa: E402,F401  (the defaults' home)

# Explainer thresholds per env: ((low per feature), (high per feature)), in feature units.
# A segment's minimum below "low" / maximum above "high" makes the simulated teacher mention
# that feature (docs/design.md says how they were chosen).
THRESHOLDS: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = {
    # control_effort (sum(a^2), last): from 50-step segments of actions uniform in [-1, 1]
    # ("flailing") and clip(N(0, 0.3)) ("calm"), 96 segments each; the explainer compares a
    # segment's min with low and its max with high, and a min below low (praise) wins.
    # 6 actions: high 2.0 = uniform per-step median 1.97 (calm per-step p95 1.13; max > 2.0 in
    # 5% of calm, 100% of uniform segments); low 0.2 = calm per-step p10 (min < 0.2 in 100% of
    # calm, 3% of uniform segments; the calm median 0.48 would praise 44% of uniform ones).
    # Reacher, 2 actions: high 1.0 = uniform per-step p75 0.96 (uniform mean 0.67 is exceeded
    # by the max of 71% of calm segments; 1.0 by 21%, uniform 100%); low 0.005 ~ calm per-step
    # p5 0.009 (a 2-d min is near 0 under any policy: min < 0.005 in 74% of calm, 15% of
    # uniform segments).
    "halfcheetah": ((-0.5, 0.2), (1.0, 2.0)),  # x_velocity m/s, control_effort
    "reacher": ((0.05, 0.005), (0.3, 1.0)),  # fingertip_distance m, control_effort
    "walker2d": ((-0.5, 0.9, 0.2), (1.0, 1.3, 2.0)),  # x_velocity m/s, torso_height m, effort
    "social_nav": ((0.7, 0.3, 0.0), (6.0, 3.0, 0.0)),  # goal m, human m, speed (never)
    "target": ((0.1,), (0.5,)),  # target_error
}


# Envs from outside the package (docs/your-own-env.md): smoke is the tiny networks and runs of
# the CPU checks; paper is the paper's Cheetah column (RL Zoo's MuJoCo settings) for 1M steps,
# paper-literal the same with the paper's highlights and tanh reward head.
EXTERNAL: dict[str, Preset] = {
    "smoke": Preset(_SMOKE_PPO, 2048, {}, _SMOKE_PREF),
    "paper": Preset(_CHEETAH, 1_000_000),
    "paper-literal": Preset(_CHEETAH, 1_000_000, {}, PrefConfig(reward_output="tanh"),
                            dict(LITERAL_HIGHLIGHTS)),
}


def explain_features(env: str, spec) -> tuple[str, ...] | None:
    """The explainer's feature names for ``spec``: "paper" (``PAPER_FEATURES``), "all" or None
    (every feature: None), or names, as a sequence or one string joined by "+" (a ``--grid
    features=`` value); ["paper"] and ["all"] (a comma list of one) are the words."""
    if spec is None:
        return None
    names = spec.split("+") if isinstance(spec, str) else list(spec)
    if names == ["all"]:
        return None
    if names == ["paper"]:
        return PAPER_FEATURES.get(env)  # an env from outside the package: all of its own
    return tuple(names)


def get(preset: str, env: str) -> Preset:
    """The preset ``preset`` for environment ``env``."""
    if preset not in _TABLES:
        raise ConfigError(f"unknown preset {preset!r}; allowed: {', '.join(PRESETS)}")
    table = _TABLES[preset]
    if env not in table and env not in _SMOKE:
        from envs.config import env_facts

        env_facts(env)  # resolves an env from outside the package, or names the known ones
        return EXTERNAL[preset]
    if env not in table:
        raise ConfigError(
            f"preset {preset!r} has no entry for env {env!r}; allowed: {', '.join(sorted(table))}"
        )
    return table[env]
