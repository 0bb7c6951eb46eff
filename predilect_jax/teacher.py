"""Simulated teacher: preferences from true segment returns (B-Pref style), all parameters dynamic.

Label convention everywhere: w = 1 means segment 1 is preferred, 0 segment 2, 0.5 a tie.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from predilect_jax.highlights import Explanation


@struct.dataclass
class TeacherParams:
    """Dynamic teacher settings (scalars, or ``[R]`` over runs).

    Attributes:
      error_rate: probability that a strict preference is flipped (paper: 0.1).
      tie_tolerance: |R1 - R2| at or below which the answer is a tie (0.5).
      myopic_gamma: returns are sum_t gamma^(T-1-t) r_t, weighting later steps more; 1 = none.
      skip_threshold: a query is skipped when both returns are below it (-inf = never).
    """

    error_rate: jax.Array
    tie_tolerance: jax.Array
    myopic_gamma: jax.Array
    skip_threshold: jax.Array

    @classmethod
    def create(cls, error_rate=0.1, tie_tolerance=0.0, myopic_gamma=1.0, skip_threshold=-jnp.inf):
        f = lambda v: jnp.asarray(v, jnp.float32)  # noqa: E731
        return cls(f(error_rate), f(tie_tolerance), f(myopic_gamma), f(skip_threshold))


def segment_return(rewards: jax.Array, gamma: jax.Array) -> jax.Array:
    """``rewards`` ``[..., T]`` -> myopic return ``[...]`` = sum_t gamma^(T-1-t) r_t."""
    t = rewards.shape[-1]
    weights = gamma ** jnp.arange(t - 1, -1, -1, dtype=jnp.float32)
    return (rewards * weights).sum(-1)


def answer(rng: jax.Array, rewards_1: jax.Array, rewards_2: jax.Array, p: TeacherParams):
    """Answers queries.

    Args:
      rng: PRNG key.
      rewards_1, rewards_2: ``[Q, T]`` true per-step rewards of the two segments.
      p: teacher parameters.

    Returns:
      label ``[Q]`` in {0, 0.5, 1} and answered ``[Q]`` (False where skipped).
    """
    r1 = segment_return(rewards_1, p.myopic_gamma)
    r2 = segment_return(rewards_2, p.myopic_gamma)
    tie = jnp.abs(r1 - r2) <= p.tie_tolerance
    strict = (r1 > r2).astype(jnp.float32)
    flip = jax.random.uniform(rng, r1.shape) < p.error_rate
    label = jnp.where(tie, 0.5, jnp.where(flip, 1.0 - strict, strict))
    answered = jnp.maximum(r1, r2) >= p.skip_threshold
    return label, answered


# --- explanations ---------------------------------------------------------------------------
@struct.dataclass
class ExplainerParams:
    """Dynamic settings of the simulated explainer (``[F]`` thresholds; rates are scalars).

    Attributes:
      threshold_high: a feature whose maximum over the preferred segment exceeds this is
        explained with value high.
      threshold_low: a feature whose minimum falls below this is explained with value low.
      omission: probability that a triple the rules produce is left out.
      hallucination: probability that a feature the rules leave out gets a triple anyway, with
        random sentiment and value.
      sentiment_flip, value_flip: probabilities that a produced triple's sentiment / value is
        inverted.
      feature_mask: ``[F]``, 1 where the explainer may mention the feature (0 silences it,
        hallucinations included).
    """

    threshold_high: jax.Array
    threshold_low: jax.Array
    omission: jax.Array
    hallucination: jax.Array
    sentiment_flip: jax.Array
    value_flip: jax.Array
    feature_mask: jax.Array

    @classmethod
    def create(cls, threshold_high, threshold_low, omission=0.0, hallucination=0.0,
               sentiment_flip=0.0, value_flip=0.0, feature_mask=None):
        f = lambda v: jnp.asarray(v, jnp.float32)  # noqa: E731
        high = f(threshold_high)
        mask = jnp.ones_like(high) if feature_mask is None else f(feature_mask)
        return cls(high, f(threshold_low), f(omission), f(hallucination),
                   f(sentiment_flip), f(value_flip), mask)


# Noise rates of the paper's LLM against a human labeller (Table 4): features missed
# 1 - 85.71%, feature false positives 11.54%, sentiment disagreement 13.04%, magnitude 8%.
EXPLAINER_NOISE = {
    "none": dict(omission=0.0, hallucination=0.0, sentiment_flip=0.0, value_flip=0.0),
    "llm": dict(omission=0.1429, hallucination=0.1154, sentiment_flip=0.1304, value_flip=0.08),
}


def rule_explanation(features: jax.Array, directions, p: ExplainerParams):
    """Noiseless triples of segments ``features`` ``[..., T, F]`` for the env's static
    ``directions`` ``[F]`` (+1 higher is better, -1 lower is better, 0 neither).

    For a feature where higher is better: max > threshold_high gives (positive, high), else
    min < threshold_low gives (negative, low); mirrored where lower is better. A positive
    triple wins when both hold. Features without a direction are never explained.

    Returns ``Explanation`` arrays ``[..., F]``.
    """
    d = jnp.asarray(directions, jnp.float32)
    hi = features.max(-2) > p.threshold_high
    lo = features.min(-2) < p.threshold_low
    up, down = d > 0, d < 0
    good = jnp.where(up, hi, lo) & (up | down)  # the preferred extreme was reached
    bad = jnp.where(up, lo, hi) & (up | down) & ~good  # the unwanted extreme was reached
    high = jnp.where(good, up, down)  # good: high iff higher is better; bad: the opposite
    sentiment = jnp.where(good, 1.0, -1.0)
    return Explanation(present=good | bad, sentiment=sentiment, high=high)


def explain(rng: jax.Array, features: jax.Array, directions, p: ExplainerParams):
    """``rule_explanation`` with the noise model applied independently per triple."""
    e = rule_explanation(features, directions, p)
    k = jax.random.split(rng, 5)
    shape = e.present.shape
    u = lambda i: jax.random.uniform(k[i], shape)  # noqa: E731
    omit = u(0) < p.omission
    add = u(1) < p.hallucination
    rand_sent = jnp.where(jax.random.bernoulli(k[4], 0.5, shape), 1.0, -1.0)
    rand_high = jax.random.bernoulli(jax.random.fold_in(k[4], 1), 0.5, shape)
    flip_s = u(2) < p.sentiment_flip
    flip_v = u(3) < p.value_flip
    present = jnp.where(e.present, ~omit, add) & (p.feature_mask > 0)
    sentiment = jnp.where(e.present, jnp.where(flip_s, -e.sentiment, e.sentiment), rand_sent)
    high = jnp.where(e.present, e.high ^ flip_v, rand_high)
    return Explanation(present=present, sentiment=sentiment, high=high)
