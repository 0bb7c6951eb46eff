"""Preference losses: Bradley-Terry cross-entropy with ties (paper eqs. 1-2) and the PREDILECT
objective with highlight terms (eq. 7)."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from predilect_jax.core.highlights import Highlights, highlight_losses


def bradley_terry_logit(return_1: jax.Array, return_2: jax.Array) -> jax.Array:
    """Logit of P(segment 1 > segment 2) = exp(R1) / (exp(R1) + exp(R2)) (eq. 1): R1 - R2."""
    return return_1 - return_2


def preference_cross_entropy(return_1: jax.Array, return_2: jax.Array, label: jax.Array) -> jax.Array:
    """Cross-entropy of eq. 2, per query, in the stable log-sigmoid form.

    Args:
      return_1, return_2: ``[...]`` summed predicted rewards of the two segments.
      label: ``[...]`` w = 1 if segment 1 is preferred, 0 if segment 2, 0.5 for a tie.

    Returns:
      ``[...]`` -(w log P(1 > 2) + (1 - w) log P(2 > 1)).
    """
    z = bradley_terry_logit(return_1, return_2)
    return -(label * jax.nn.log_sigmoid(z) + (1.0 - label) * jax.nn.log_sigmoid(-z))


def noisy_preference_cross_entropy(return_1: jax.Array, return_2: jax.Array, label: jax.Array,
                                   noise: jax.Array | float) -> jax.Array:
    """``preference_cross_entropy`` under a teacher who answers at random with probability
    ``noise`` (eps, in [0, 1)): P(1 > 2) = eps / 2 + (1 - eps) sigmoid(z) (Christiano et al.
    2017). At eps = 0 it is ``preference_cross_entropy`` exactly (values and gradients); for
    eps > 0 a contradicted label costs at most -log(eps / 2), so a wrong answer cannot pull the
    reward model without bound.

    Args:
      return_1, return_2, label: as ``preference_cross_entropy``, ``[...]``.
      noise: eps, a scalar or broadcastable to ``[...]``.
    """
    z = bradley_terry_logit(return_1, return_2)
    plain = -(label * jax.nn.log_sigmoid(z) + (1.0 - label) * jax.nn.log_sigmoid(-z))
    eps = jnp.asarray(noise, z.dtype)
    some = eps > 0
    safe = jnp.where(some, eps, 0.5)  # no log(0) on the branch not taken
    floor = jnp.log(safe / 2.0)
    keep = jnp.log1p(-safe)
    log_p1 = jnp.logaddexp(floor, keep + jax.nn.log_sigmoid(z))
    log_p2 = jnp.logaddexp(floor, keep + jax.nn.log_sigmoid(-z))
    noisy = -(label * log_p1 + (1.0 - label) * log_p2)
    return jnp.where(some, noisy, plain)


def masked_mean(x: jax.Array, mask: jax.Array) -> jax.Array:
    """Mean of ``x`` over entries where ``mask`` is true (0 if none)."""
    mask = mask.astype(x.dtype)
    return (x * mask).sum() / jnp.maximum(mask.sum(), 1.0)


def predilect_loss(return_1: jax.Array, return_2: jax.Array, label: jax.Array, valid: jax.Array,
                   preferred_rewards: jax.Array, h: Highlights, ce_weight: jax.Array,
                   alpha_plus: jax.Array, alpha_minus: jax.Array,
                   form: jax.Array | int = 0) -> jax.Array:
    """L = ce_weight * L_CE + alpha_plus * L+ + alpha_minus * L- (eq. 7), one reward model.

    L+ and L- follow the paper's stated intent (``highlights.highlight_losses``): minimising
    raises the predicted reward on positive highlights and lowers it on negative ones.
    ``baseline`` is alpha = 0, ``llm-only`` is ce_weight = 0.

    Args:
      return_1, return_2: ``[Q]`` predicted segment returns. label: ``[Q]`` in {0, 0.5, 1}.
      valid: ``[Q]`` labelled queries. preferred_rewards: ``[Q, T]`` predicted per-step rewards
      of the preferred segments. h: their highlights (already masked to valid queries).
      form: ``highlights.FORMS`` code of L+ and L-.
    """
    ce = masked_mean(preference_cross_entropy(return_1, return_2, label), valid)
    l_plus, l_minus = highlight_losses(preferred_rewards, h, form)
    return ce_weight * ce + alpha_plus * l_plus + alpha_minus * l_minus
