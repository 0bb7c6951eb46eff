"""Static settings of PPO and of preference learning (shapes, loop counts, network sizes, and
the defaults of the dynamic values)."""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

from predilect_jax.config.base import ACTIVATION_NAMES, REWARD_INPUTS, REWARD_OUTPUTS, ConfigError


@dataclasses.dataclass(frozen=True)
class PPOConfig:
    """Static PPO settings, plus the defaults of the dynamic ones (``PPOParams``).

    Attributes:
      num_envs: parallel environments per run.
      unroll_length: steps per env per update; one update sees num_envs * unroll_length steps.
      minibatch_size: transitions per gradient step; must divide num_envs * unroll_length.
      update_epochs: passes over the batch per update.
      actor_hidden, critic_hidden: hidden layer sizes.
      activation: hidden activation, one of ACTIVATION_NAMES.
      actor_output: "tanh" squashes the action mean into [-1, 1]; "linear" leaves it.
      log_std_init: initial log standard deviation of the state-independent Gaussian.
      normalize_obs: running mean/std observation normalisation (clipped at 10).
      normalize_reward: scale rewards by the running std of the discounted return (SB3's
        VecNormalize); the value function then learns scaled returns.
      max_grad_norm: global gradient-norm clip.
      learning_rate, gamma, gae_lambda, clip_eps, ent_coef, vf_coef: defaults of PPOParams.
      sgd_unroll: minibatch steps unrolled per loop iteration of the SGD scan (1: none). Fewer
        loop iterations cut per-step launch latency on a GPU at the price of compile time;
        results are the same.
      actor_out_scale: scale of the actor's output-layer initial weights (1: flax's LeCun
        normal, whose initial action means are of order 1; 0.01 is close to SB3's default
        orthogonal init with gain 0.01, initial means near 0).
    """

    num_envs: int = 16
    unroll_length: int = 32
    minibatch_size: int = 64
    update_epochs: int = 10
    actor_hidden: Sequence[int] = (64, 64)
    critic_hidden: Sequence[int] = (64, 64)
    activation: str = "relu"
    actor_output: str = "tanh"
    log_std_init: float = 0.0
    normalize_obs: bool = True
    normalize_reward: bool = True
    max_grad_norm: float = 0.5
    learning_rate: float = 3e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_eps: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    sgd_unroll: int = 1
    actor_out_scale: float = 1.0

    @property
    def batch_size(self) -> int:
        return self.num_envs * self.unroll_length

    @property
    def num_minibatches(self) -> int:
        return self.batch_size // self.minibatch_size

    def validate(self) -> None:
        for name in ("num_envs", "unroll_length", "minibatch_size", "update_epochs",
                     "learning_rate", "max_grad_norm", "sgd_unroll", "actor_out_scale"):
            value = getattr(self, name)
            if not value > 0:
                raise ConfigError(f"ppo.{name} = {value!r}: must be > 0")
        if self.batch_size % self.minibatch_size:
            raise ConfigError(
                f"ppo.minibatch_size = {self.minibatch_size}: must divide num_envs * "
                f"unroll_length = {self.batch_size}"
            )
        if self.activation not in ACTIVATION_NAMES:
            raise ConfigError(
                f"ppo.activation = {self.activation!r}; allowed: {', '.join(ACTIVATION_NAMES)}"
            )
        if self.actor_output not in ("tanh", "linear"):
            raise ConfigError(f"ppo.actor_output = {self.actor_output!r}; allowed: tanh, linear")
        for name in ("gamma", "gae_lambda"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ConfigError(f"ppo.{name} = {value!r}: must be in [0, 1]")
        for name in ("clip_eps", "ent_coef", "vf_coef"):
            if getattr(self, name) < 0:
                raise ConfigError(f"ppo.{name} = {getattr(self, name)!r}: must be >= 0")
        if any(h <= 0 for h in (*self.actor_hidden, *self.critic_hidden)):
            raise ConfigError("ppo.actor_hidden / critic_hidden: layer sizes must be > 0")




@dataclasses.dataclass(frozen=True)
class PrefConfig:
    """Static preference-learning settings.

    The last ones (``reward_norm`` to ``session_spread``) are the field's few-label techniques
    (experiments/results/ceiling/README.md), each off by default; ``reward_norm``,
    ``label_noise``, ``bootstrap``, ``recent_segments`` and ``explore`` are defaults of dynamic
    values (``DynamicParams``; ``--grid`` axes of the same names), so one compiled sweep
    compares them.

    Attributes:
      segment_length: steps per segment (paper: 50).
      segment_capacity: completed segments kept per env (ring buffer).
      max_gap: largest random gap between consecutive segments of one env.
      max_queries: size of the query buffer; every run's budget must be <= this.
      num_sessions: feedback sessions the budget is split over (paper: 10, i.e. N/10 each).
      session_interval: env steps between sessions (paper: 20k).
      initial_epochs, epochs: reward-model epochs at the first / later sessions (200 / 50).
      batch_size: queries per reward-model gradient step (128).
      reward_hidden: reward MLP hidden sizes ((256, 256, 256)).
      ensemble: number of reward-model members.
      eval_pairs: fresh pairs on which accuracy and CE are measured.
      eval_every: updates from one such measurement (and of the learned reward's per-step
        correlations on the rollout) to the next; the updates between log NaN for them.
        Training does not depend on it. 10 (1 before the field existed): the measurement
        costs as much as the PPO update itself with the paper's reward MLP
        (benchmarks/update_profile.py).
      highlight_length: L, steps per highlight window (paper: not given; docs/design.md).
      reward_input: what the reward MLP sees: "obs-action" (the paper's appendix: state and
        action) or "obs" (the state alone).
      reward_output: "tanh" (the paper's appendix: rewards in (-1, 1)) or "linear" (unbounded;
        a diagnostic of the tanh head's flat top, docs/design.md).
      reward_obs_norm: standardise the reward model's observations by the mean and variance
        of the labelled segments' observations, renewed at every feedback session (clipped to
        +-10). Off, raw observations go in: Reacher's joint velocities (std about 30) then
        swamp the rest and the control cost is not learned (experiments/reacher_reward_check.py).
      reward_norm: after every session, each member's reward is shifted and scaled to mean 0
        and std 1 over the segments the buffer holds (the policy's recent behaviour), as PPO
        sees it (Christiano et al. 2017 normalise to a fixed std). The reward model's own
        loss and the logged correlations see the raw outputs.
      label_noise: share eps of random answers the preference likelihood allows for:
        P(1 > 2) = eps / 2 + (1 - eps) sigmoid(R1 - R2) (Christiano et al. 2017: 0.1). A
        confidently contradicted label then costs at most -log(eps / 2).
      bootstrap: each ensemble member weighs each labelled query by its own Poisson(1) draw
        (a bootstrap resample of the labels), drawn once per run; the highlight terms are not
        resampled.
      recent_segments: queries come from each env's newest N completed segments only (QPA's
        query-policy alignment); 0: from all it holds (``segment_capacity``).
      explore: weight beta of a state-entropy bonus on PPO's reward (PEBBLE's, on the
        rollout batch): each step's log(1 + distance to its ``explore_k``-th nearest
        neighbour) among the batch's standardised observations, z-scored over the batch,
        times beta, decaying linearly to 0 at the last feedback session. A dynamic value.
      explore_k: (static) the neighbour the bonus measures the distance to.
      session_spread: (static) the sessions spaced evenly from the first to 3/4 of the run
        instead of ``session_interval`` env steps apart (which ends them at 200k of 500k
        steps on social_nav).
    """

    segment_length: int = 50
    segment_capacity: int = 8
    max_gap: int = 25
    max_queries: int = 400
    num_sessions: int = 10
    session_interval: int = 20_000
    initial_epochs: int = 200
    epochs: int = 50
    batch_size: int = 128
    reward_hidden: Sequence[int] = (256, 256, 256)
    ensemble: int = 1
    eval_pairs: int = 64
    eval_every: int = 10
    highlight_length: int = 5
    reward_input: str = "obs-action"
    reward_output: str = "tanh"
    reward_obs_norm: bool = True
    reward_norm: bool = False
    label_noise: float = 0.0
    bootstrap: bool = False
    recent_segments: int = 0
    explore: float = 0.0
    explore_k: int = 5
    session_spread: bool = False

    @property
    def queries_per_session_max(self) -> int:
        return math.ceil(self.max_queries / self.num_sessions)

    def validate(self, episode_length: int) -> None:
        for name in ("segment_length", "segment_capacity", "max_queries", "num_sessions",
                     "session_interval", "initial_epochs", "epochs", "batch_size", "ensemble",
                     "eval_pairs", "eval_every", "highlight_length"):
            v = getattr(self, name)
            if not v > 0:
                raise ConfigError(f"pref.{name} = {v!r}: must be > 0")
        if self.max_gap < 0:
            raise ConfigError(f"pref.max_gap = {self.max_gap!r}: must be >= 0")
        check_label_noise(self.label_noise, "pref.label_noise")
        if not 0.0 <= self.explore < float("inf"):
            raise ConfigError(f"pref.explore = {self.explore!r}: must be finite and >= 0")
        if self.explore_k < 1:
            raise ConfigError(f"pref.explore_k = {self.explore_k!r}: must be >= 1")
        check_recent_segments(self.recent_segments, "pref.recent_segments")
        if self.segment_length > episode_length:
            raise ConfigError(
                f"pref.segment_length = {self.segment_length}: longer than an episode "
                f"({episode_length} steps)"
            )
        if self.highlight_length > self.segment_length:
            raise ConfigError(
                f"pref.highlight_length = {self.highlight_length}: longer than a segment "
                f"({self.segment_length} steps)"
            )
        if self.reward_input not in REWARD_INPUTS:
            raise ConfigError(f"pref.reward_input = {self.reward_input!r}: allowed: "
                              f"{', '.join(REWARD_INPUTS)}")
        if self.reward_output not in REWARD_OUTPUTS:
            raise ConfigError(f"pref.reward_output = {self.reward_output!r}: allowed: "
                              f"{', '.join(REWARD_OUTPUTS)}")
        if any(h <= 0 for h in self.reward_hidden):
            raise ConfigError("pref.reward_hidden: layer sizes must be > 0")


def check_label_noise(value, name: str = "label_noise") -> None:
    """``value`` must be in [0, 1): at 1 the likelihood no longer depends on the rewards."""
    if not 0.0 <= value < 1.0:
        raise ConfigError(f"{name} = {value!r}: must be in [0, 1)")


def check_recent_segments(value, name: str = "recent_segments") -> None:
    """``value``: a whole number of segments, >= 0 (0: all that are held)."""
    if not (float(value).is_integer() and value >= 0):
        raise ConfigError(f"{name} = {value!r}: must be a whole number >= 0 (0: every held "
                          "segment)")
