"""The ground floor: the error type of every bad setting (``ConfigError``, the envs' own from
``envs.config``), the methods table and the names of the dynamic settings (highlight forms,
explainer modes and noise profiles). Plain Python."""

from __future__ import annotations

import dataclasses
import json
from typing import Any


from envs.config import ConfigError, check_positive  # noqa: F401  (the envs' own, re-exported)


@dataclasses.dataclass(frozen=True)
class Method:
    """A training method as weights of one program (so methods share a compilation).

    Attributes:
      name: as on the command line and in run names.
      learns_reward: PPO trains on the learned reward (False: on the env's true reward).
      ce_weight: weight of the Bradley-Terry cross-entropy of the preferences.
      highlights: L+ and L- (eq. 7) on, with the run's alpha_plus / alpha_minus.
      about: one line for help texts.
    """

    name: str
    learns_reward: bool
    ce_weight: float
    highlights: bool
    about: str


TRUE_REWARD = "ppo-true"
METHOD_TABLE = {m.name: m for m in (
    Method(TRUE_REWARD, False, 0.0, False, "PPO on the true reward (the ceiling)"),
    Method("baseline", True, 1.0, False, "learned reward from preferences (Bradley-Terry)"),
    Method("predilect", True, 1.0, True, "preferences plus highlights from explanations (eq. 7)"),
    Method("llm-only", True, 0.0, True, "highlights alone, no preference term (paper Table 3)"),
)}
METHODS = tuple(METHOD_TABLE)
LEARNED_METHODS = tuple(m for m, row in METHOD_TABLE.items() if row.learns_reward)
HIGHLIGHT_METHODS = tuple(m for m, row in METHOD_TABLE.items() if row.highlights)


def method(name: str) -> Method:
    """The row of ``name``; ``ConfigError`` naming the allowed methods otherwise."""
    if name not in METHOD_TABLE:
        raise ConfigError(f"unknown method {name!r}; allowed: {', '.join(METHODS)}")
    return METHOD_TABLE[name]


REWARD_INPUTS = ("obs-action", "obs")  # what the reward MLP sees
REWARD_OUTPUTS = ("tanh", "linear")  # the reward MLP's output: bounded (the paper's) or not
ACTIVATION_NAMES = ("relu", "tanh", "elu", "swish")  # ppo.ACTIVATIONS has their functions


# --- names of the dynamic settings (their codes are per-run values) -------------------------

ALPHA = 1.0  # default weight of L+ and L- (docs/design.md)
LAMBDA = 0.9  # default discount of a highlight window

FORMS = ("paper", "bounded", "bounded-scaled")
"""Highlight loss forms; a run's form is the dynamic code ``FORMS.index(name)``
(``highlights.highlight_losses`` says what each computes)."""

EXPLAINER_MODES = ("threshold", "comparative", "oracle")
"""How the simulated teacher explains a preference (``teacher.explain``)."""

# Noise rates of the paper's LLM against a human labeller (Table 4): features missed
# 1 - 85.71%, feature false positives 11.54%, sentiment disagreement 13.04%, magnitude 8%.
EXPLAINER_NOISE = {
    "none": dict(omission=0.0, hallucination=0.0, sentiment_flip=0.0, value_flip=0.0),
    "llm": dict(omission=0.1429, hallucination=0.1154, sentiment_flip=0.1304, value_flip=0.08),
}


def form_code(name: str) -> int:
    """The dynamic code of highlight form ``name``."""
    if name not in FORMS:
        raise ConfigError(f"unknown highlight form {name!r}; allowed: {', '.join(FORMS)}")
    return FORMS.index(name)


def mode_code(name: str) -> int:
    """The dynamic code of explainer mode ``name``."""
    if name not in EXPLAINER_MODES:
        raise ConfigError(f"unknown explainer mode {name!r}; allowed: "
                          f"{', '.join(EXPLAINER_MODES)}")
    return EXPLAINER_MODES.index(name)


def _jsonable(x: Any) -> Any:
    if dataclasses.is_dataclass(x):
        return {f.name: _jsonable(getattr(x, f.name)) for f in dataclasses.fields(x)}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if hasattr(x, "item") and getattr(x, "shape", None) == ():  # a numpy scalar
        return x.item()
    return x


def json_form(x: Any) -> Any:
    """``x`` (dataclasses, tuples, numpy scalars) as it reads back from a JSON file (tuples
    become lists, keys strings)."""
    return json.loads(json.dumps(_jsonable(x)))
