"""Highlights: windows of a segment picked by explanation triples (paper section 4.2).

For a triple (feature f, sentiment s, value v) on the preferred segment with per-step metrics
m[t, f]: j = argmax_t m[t, f] if v is high, argmin_t if low; the window is the L steps ending at
j, i.e. steps j, j-1, ..., j-L+1, clipped at the segment start, with weight lambda^l on step j-l
(eqs. 5-6). Positive sentiment makes it a positive highlight (H+), negative a negative one (H-).
A window that crosses an episode restart (a step after its first one starts a new episode) is
masked: its steps belong to two episodes.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from predilect_jax.config import FORMS, form_code  # noqa: F401  (re-exported)


@struct.dataclass
class Explanation:
    """Triples of one query as arrays over the env's F features.

    present ``[F]`` bool, sentiment ``[F]`` (+1 positive, -1 negative), high ``[F]`` bool
    (value high, else low).
    """

    present: jax.Array
    sentiment: jax.Array
    high: jax.Array


@struct.dataclass
class Highlights:
    """index ``[..., F, L]`` steps of each window (clipped to 0), weight ``[..., F, L]``
    (lambda^l, 0 outside the segment), positive / negative ``[..., F]`` masks."""

    index: jax.Array
    weight: jax.Array
    positive: jax.Array
    negative: jax.Array


def find(metrics: jax.Array, restart: jax.Array, expl: Explanation, length: int,
         lam: jax.Array) -> Highlights:
    """Highlights of one segment.

    Args:
      metrics: ``[T, F]`` per-step feature values of the preferred segment.
      restart: ``[T]`` 1.0 where a step begins a new episode.
      expl: the explanation (arrays ``[F]``).
      length: L, static window length.
      lam: discount lambda (dynamic scalar).
    """
    j = jnp.where(expl.high, jnp.argmax(metrics, axis=0), jnp.argmin(metrics, axis=0))  # [F]
    back = jnp.arange(length)
    raw = j[:, None] - back[None, :]  # [F, L]
    inside = raw >= 0
    index = jnp.maximum(raw, 0)
    weight = jnp.where(inside, lam ** back.astype(jnp.float32), 0.0)
    start = jnp.maximum(j - length + 1, 0)  # first step of the window
    # a restart at a window step after its first one means the window crosses an episode start
    crosses = jnp.any((restart[index] > 0) & inside & (index > start[:, None]), axis=1)
    keep = expl.present & ~crosses
    return Highlights(index, weight, keep & (expl.sentiment > 0), keep & (expl.sentiment < 0))


def find_batch(metrics, restart, expl, length, lam) -> Highlights:
    """``find`` vmapped over queries: metrics ``[Q, T, F]``, restart ``[Q, T]``, expl ``[Q, F]``."""
    return jax.vmap(find, in_axes=(0, 0, 0, None, None))(metrics, restart, expl, length, lam)


def window_sums(rewards: jax.Array, h: Highlights) -> jax.Array:
    """sum_l lambda^l r(s_{j-l}) per window: rewards ``[Q, T]`` -> ``[Q, F]``."""
    gathered = jnp.take_along_axis(rewards[:, None, :], h.index.reshape(h.index.shape[0], -1)[:, None, :], axis=2)
    gathered = gathered.reshape(h.index.shape)
    return (gathered * h.weight).sum(-1)


# Highlight loss forms (``config.FORMS``; a run's form is the dynamic code FORMS.index(name)):
#
# * ``paper``: eq. 7 as printed (with the stated sign): L+ = -mean over positive windows of
#   sum_l lambda^l r, L- = +mean over negative windows. It targets an absolute reward level: the
#   Bradley-Terry term is blind to a constant added to every reward, so L+ alone sets the level
#   and drives a tanh reward towards +1 everywhere the policy goes (docs/design.md).
# * ``bounded``: the window against the rest of its own segment. z = sum_l lambda^l (r_{j-l} -
#   mean_t r_t) over the preferred segment; L+ = mean softplus(-z), L- = mean softplus(z). Adding
#   a constant to every reward leaves it unchanged; each term is bounded below by 0.
# * ``bounded-scaled``: ``bounded`` with z multiplied by T / sum_l lambda^l, so that a per-step
#   reward gap between the window and its segment gives the same logit as the same gap between
#   two segments gives the Bradley-Terry term (whose logit sums T steps). Unscaled, a window of
#   L = 5 needs a per-step gap T / 4.1 = 12 times larger than the preference term for the same
#   loss, which pushes a tanh reward to its bounds.


def window_weight_sums(h: Highlights) -> jax.Array:
    """sum_l lambda^l over each window's steps inside the segment: ``[Q, F]``."""
    return h.weight.sum(-1)


def highlight_losses(rewards: jax.Array, h: Highlights,
                     form: jax.Array | int = 0) -> tuple[jax.Array, jax.Array]:
    """(L+, L-) with the paper's stated intent: minimising L+ raises the reward on positive
    windows, minimising L- lowers it on negative ones (relative to the rest of the segment in
    the bounded forms).

    Args:
      rewards: ``[Q, T]`` predicted per-step rewards of the preferred segments.
      h: their highlights (``find_batch``; already masked to labelled queries).
      form: ``FORMS`` code, a dynamic scalar.

    Both are means over the windows of their kind, 0 when there is none.
    """
    sums = window_sums(rewards, h)  # [Q, F]
    wsum = window_weight_sums(h)  # [Q, F]
    t = rewards.shape[-1]
    z = sums - wsum * rewards.mean(-1, keepdims=True)
    z = jnp.where(form == 2, z * t / jnp.maximum(wsum, 1e-6), z)
    plus = jnp.where(form == 0, -sums, jax.nn.softplus(-z))
    minus = jnp.where(form == 0, sums, jax.nn.softplus(z))
    pos, neg = h.positive.astype(sums.dtype), h.negative.astype(sums.dtype)
    l_plus = (plus * pos).sum() / jnp.maximum(pos.sum(), 1.0)
    l_minus = (minus * neg).sum() / jnp.maximum(neg.sum(), 1.0)
    return l_plus, l_minus
