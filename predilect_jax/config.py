"""Static configuration shared by the training program and the presets."""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

from predilect_jax.ppo import ConfigError

REWARD_INPUTS = ("obs-action", "obs")  # what the reward MLP sees


@dataclasses.dataclass(frozen=True)
class PrefConfig:
    """Static preference-learning settings.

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
      eval_pairs: fresh pairs per update on which accuracy and CE are measured.
      highlight_length: L, steps per highlight window (paper: not given; docs/design.md).
      reward_input: what the reward MLP sees: "obs-action" (the paper's appendix: state and
        action) or "obs" (the state alone).
      reward_obs_norm: standardise the reward model's observations by the mean and variance
        of the labelled segments' observations, renewed at every feedback session (clipped to
        +-10). Off, raw observations go in: Reacher's joint velocities (std about 30) then
        swamp the rest and the control cost is not learned (experiments/reacher_reward_check.py).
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
    highlight_length: int = 5
    reward_input: str = "obs-action"
    reward_obs_norm: bool = True

    @property
    def queries_per_session_max(self) -> int:
        return math.ceil(self.max_queries / self.num_sessions)

    def validate(self, episode_length: int) -> None:
        for name in ("segment_length", "segment_capacity", "max_queries", "num_sessions",
                     "session_interval", "initial_epochs", "epochs", "batch_size", "ensemble",
                     "eval_pairs", "highlight_length"):
            v = getattr(self, name)
            if not v > 0:
                raise ConfigError(f"pref.{name} = {v!r}: must be > 0")
        if self.max_gap < 0:
            raise ConfigError(f"pref.max_gap = {self.max_gap!r}: must be >= 0")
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
        if any(h <= 0 for h in self.reward_hidden):
            raise ConfigError("pref.reward_hidden: layer sizes must be > 0")


