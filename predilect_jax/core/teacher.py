"""Simulated teacher: preferences from true segment returns (B-Pref style), all parameters dynamic.

Label convention everywhere: w = 1 means segment 1 is preferred, 0 segment 2, 0.5 a tie.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from predilect_jax.config import (EXPLAINER_MODES, EXPLAINER_NOISE,  # noqa: F401  (re-exported)
                                  mode_code)
from predilect_jax.core.highlights import Explanation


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
      mode: ``EXPLAINER_MODES`` code (dynamic scalar): 0 ``threshold``, 1 ``comparative``,
        2 ``oracle`` (see ``explain``).
    """

    threshold_high: jax.Array
    threshold_low: jax.Array
    omission: jax.Array
    hallucination: jax.Array
    sentiment_flip: jax.Array
    value_flip: jax.Array
    feature_mask: jax.Array
    mode: jax.Array

    @classmethod
    def create(cls, threshold_high, threshold_low, omission=0.0, hallucination=0.0,
               sentiment_flip=0.0, value_flip=0.0, feature_mask=None, mode="threshold"):
        f = lambda v: jnp.asarray(v, jnp.float32)  # noqa: E731
        high = f(threshold_high)
        mask = jnp.ones_like(high) if feature_mask is None else f(feature_mask)
        return cls(high, f(threshold_low), f(omission), f(hallucination),
                   f(sentiment_flip), f(value_flip), mask,
                   jnp.asarray(mode_code(mode) if isinstance(mode, str) else mode, jnp.int32))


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


def comparative_explanation(preferred: jax.Array, other: jax.Array, directions) -> Explanation:
    """Triples that say why the preferred segment beat the other: features ``[..., T, F]`` of
    both, compared by their means over the segment.

    A feature with a direction on which the preferred segment is better (mean higher where
    higher is better, lower where lower is better) gets a positive triple whose window is at the
    preferred segment's best extreme; one on which it is worse (the teacher chose it for another
    reason, or erred) gets a negative triple at its worst extreme. Equal means and features
    without a direction get none. Returns ``Explanation`` arrays ``[..., F]``.
    """
    d = jnp.asarray(directions, jnp.float32)
    diff = d * (preferred.mean(-2) - other.mean(-2))
    good, bad = (diff > 0) & (d != 0), (diff < 0) & (d != 0)
    up, down = d > 0, d < 0
    return Explanation(present=good | bad, sentiment=jnp.where(good, 1.0, -1.0),
                       high=jnp.where(good, up, down))


def explain(rng: jax.Array, features: jax.Array, directions, p: ExplainerParams,
            other_features: jax.Array | None = None) -> Explanation:
    """Triples about the preferred segment, features ``[..., T, F]`` (``other_features``: the
    segment it was preferred to, for the comparative mode), noise applied per triple.

    Modes (``p.mode``): ``threshold`` is the paper's appendix (``rule_explanation``: a feature
    is mentioned when the segment's extreme passes a threshold, whatever the other segment did);
    ``comparative`` mentions what separates the two (``comparative_explanation``); ``oracle``
    mentions no feature: its windows come from the true reward (``oracle_explanation``).
    """
    rule = rule_explanation(features, directions, p)
    if other_features is None:
        other_features = features
    comp = comparative_explanation(features, other_features, directions)
    is_comp = p.mode == 1
    e = jax.tree.map(lambda a, b: jnp.where(is_comp, b, a), rule, comp)
    e = e.replace(present=e.present & (p.mode != 2))
    k = jax.random.split(rng, 5)
    shape = e.present.shape
    u = lambda i: jax.random.uniform(k[i], shape)  # noqa: E731
    omit = u(0) < p.omission
    add = (u(1) < p.hallucination) & (p.mode != 2)
    rand_sent = jnp.where(jax.random.bernoulli(k[4], 0.5, shape), 1.0, -1.0)
    rand_high = jax.random.bernoulli(jax.random.fold_in(k[4], 1), 0.5, shape)
    flip_s = u(2) < p.sentiment_flip
    flip_v = u(3) < p.value_flip
    present = jnp.where(e.present, ~omit, add) & (p.feature_mask > 0)
    sentiment = jnp.where(e.present, jnp.where(flip_s, -e.sentiment, e.sentiment), rand_sent)
    high = jnp.where(e.present, e.high ^ flip_v, rand_high)
    return Explanation(present=present, sentiment=sentiment, high=high)


# --- oracle highlights ------------------------------------------------------------------------
def oracle_explanation(mode: jax.Array, lead: tuple[int, ...]) -> Explanation:
    """The oracle's two triples per query, ``[*lead, 2]``: a positive window where the true
    reward is highest and a negative one where it is lowest (``oracle_metrics``); present only
    in the ``oracle`` mode. No noise: it is the diagnostic of what perfect highlights give."""
    on = jnp.broadcast_to(mode == 2, (*lead, 2))
    return Explanation(present=on, sentiment=jnp.broadcast_to(jnp.array([1.0, -1.0]), on.shape),
                       high=jnp.broadcast_to(jnp.array([True, False]), on.shape))


def oracle_metrics(true_reward: jax.Array, length: int, lam: jax.Array) -> jax.Array:
    """Per-step metrics ``[..., T, 2]`` whose argmax (channel 0) / argmin (channel 1) is the end
    of the window with the highest / lowest discounted true return sum_l lambda^l r_{t-l}
    (l < ``length``). Steps before a whole window fits get -1e9 / +1e9, so a partial window at
    the segment start is never picked."""
    t = true_reward.shape[-1]
    s = jnp.zeros_like(true_reward)
    for l in range(length):
        shifted = jnp.pad(true_reward, [(0, 0)] * (true_reward.ndim - 1) + [(l, 0)])[..., :t]
        s = s + lam ** l * shifted
    full = jnp.arange(t) >= length - 1
    return jnp.stack([jnp.where(full, s, -1e9), jnp.where(full, s, 1e9)], axis=-1)
