"""The pytrees a training run carries: per-run dynamic values (``DynamicParams``), the query
buffer of labelled pairs (``QueryBuffer``), the whole run state (``TrainState``), and the pure
functions on them the training program and the feedback path share.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
from flax import struct

from predilect_jax.core import highlights, segments, teacher
from predilect_jax.config import presets
from predilect_jax.config import (ConfigError, TrainConfig, check_budget, check_error_rate,
                                  check_label_noise, check_recent_segments, method as method_row)
from predilect_jax.core.highlights import Explanation
from predilect_jax.core.normalize import RunningStats
from predilect_jax.core.ppo import PPOParams, PPOState


@struct.dataclass
class DynamicParams:
    """Per-run values; every leaf gets a leading run axis when runs are vmapped.

    use_learned_reward: 1.0 trains PPO on the learned reward, 0.0 on the true one (ppo-true).
    ce_weight, alpha_plus, alpha_minus: weights of L_CE, L+ and L- (eq. 7); a method is a
      choice of these, so methods share one compiled program.
    highlight_lambda: discount of highlight windows.
    highlight_form: ``highlights.FORMS`` code of L+ and L-.
    reward_norm, label_noise, bootstrap, recent_segments, explore: the few-label techniques
      of ``PrefConfig`` (1.0 / 0.0 for the switches; ``recent_segments`` a whole number).
    """

    ppo: PPOParams
    teacher: teacher.TeacherParams
    explainer: teacher.ExplainerParams
    budget: jax.Array
    reward_lr: jax.Array
    use_learned_reward: jax.Array
    ce_weight: jax.Array
    alpha_plus: jax.Array
    alpha_minus: jax.Array
    highlight_lambda: jax.Array
    highlight_form: jax.Array
    reward_norm: jax.Array
    label_noise: jax.Array
    bootstrap: jax.Array
    recent_segments: jax.Array
    explore: jax.Array

    @classmethod
    def from_config(cls, cfg: TrainConfig, method: str | None = None, queries: int | None = None,
                    error_rate: float | None = None, explainer_noise: str | None = None,
                    highlight_form: str | None = None, explainer_mode: str | None = None,
                    explain_features: str | tuple[str, ...] | None = None,
                    **changes) -> DynamicParams:
        """Params of one run. ``changes`` replace top-level fields (e.g. ``alpha_plus=0.5``).
        ``explain_features``: the features the explainer may mention, as names, or "paper"
        (``presets.PAPER_FEATURES``) or "all"; a mask, so it never recompiles."""
        method = method or cfg.method
        row = method_row(method)
        queries = cfg.queries if queries is None else queries
        error_rate = cfg.error_rate if error_rate is None else error_rate
        check_budget(queries, cfg.pref.max_queries)
        check_error_rate(error_rate)
        noise = explainer_noise or cfg.explainer_noise
        if noise not in teacher.EXPLAINER_NOISE:
            raise ConfigError(f"unknown explainer noise {noise!r}; allowed: "
                              f"{', '.join(teacher.EXPLAINER_NOISE)}")
        form = highlight_form or cfg.highlight_form
        if form == "paper" and row.highlights and cfg.pref.reward_output == "linear":
            raise ConfigError("highlight form 'paper' needs the tanh reward head (pref."
                              "reward_output = 'tanh'): with a linear head its L+ has no lower "
                              "bound; allowed with linear: bounded, bounded-scaled (or give "
                              "--pref.reward-output tanh)")
        low, high = cfg.resolved_thresholds()
        if explain_features is not None:
            cfg = dataclasses.replace(
                cfg, explain_features=presets.explain_features(cfg.env, explain_features))
        mask = cfg.explainer_mask()
        f = lambda v: jnp.asarray(v, jnp.float32)  # noqa: E731
        out = cls(
            ppo=PPOParams.from_config(cfg.ppo),
            teacher=teacher.TeacherParams.create(error_rate=error_rate),
            explainer=teacher.ExplainerParams.create(
                high, low, feature_mask=mask, mode=explainer_mode or cfg.explainer_mode,
                **teacher.EXPLAINER_NOISE[noise]),
            budget=jnp.asarray(queries if row.learns_reward else 0, jnp.int32),
            reward_lr=f(3e-4),
            use_learned_reward=f(1.0 if row.learns_reward else 0.0),
            ce_weight=f(row.ce_weight),
            alpha_plus=f(cfg.alpha_plus if row.highlights else 0.0),
            alpha_minus=f(cfg.alpha_minus if row.highlights else 0.0),
            highlight_lambda=f(cfg.highlight_lambda),
            highlight_form=jnp.asarray(highlights.form_code(highlight_form or cfg.highlight_form),
                                       jnp.int32),
            reward_norm=f(float(cfg.pref.reward_norm)),
            label_noise=f(cfg.pref.label_noise),
            bootstrap=f(float(cfg.pref.bootstrap)),
            recent_segments=f(cfg.pref.recent_segments),
            explore=f(cfg.pref.explore),
        )
        if "label_noise" in changes:
            check_label_noise(changes["label_noise"])
        if "recent_segments" in changes:
            check_recent_segments(changes["recent_segments"])
        return out.replace(**{k: jax.tree.map(f, v) for k, v in changes.items()})


@struct.dataclass
class QueryBuffer:
    pairs: segments.Segments  # [M, 2, L, ...]
    label: jax.Array  # [M] 1 = first segment preferred, 0 = second, 0.5 = tie
    valid: jax.Array  # [M] labelled and not skipped
    explanation: Explanation  # [M, F] triples about the preferred segment (none for ties)
    oracle: Explanation  # [M, 2] the oracle's triples (teacher.oracle_explanation)

    @classmethod
    def create(cls, pairs: segments.Segments, label, valid, explanation: Explanation,
               oracle: Explanation | None = None) -> QueryBuffer:
        """A buffer; ``oracle`` defaults to no oracle triples (a human's or an LLM's labels)."""
        if oracle is None:
            lead = label.shape
            oracle = Explanation(jnp.zeros((*lead, 2), bool), jnp.zeros((*lead, 2)),
                                 jnp.zeros((*lead, 2), bool))
        return cls(pairs, label, valid, explanation, oracle)

    def highlights(self, length: int, lam: jax.Array) -> highlights.Highlights:
        """Windows ``[M, F + 2]`` of the labelled queries' preferred segments: the
        explanation's over the env features, then the oracle's two over the true reward."""
        pref = preferred(self.pairs, self.label)
        h = highlights.find_batch(pref.features, pref.restart,
                                  mask_explanation(self.explanation, self.valid), length, lam)
        ho = highlights.find_batch(teacher.oracle_metrics(pref.true_reward, length, lam),
                                   pref.restart, mask_explanation(self.oracle, self.valid),
                                   length, lam)
        return jax.tree.map(lambda a, b: jnp.concatenate([a, b], axis=1), h, ho)


@struct.dataclass
class TrainState:
    ppo: PPOState
    reward_params: Any  # [K, ...] ensemble parameters
    reward_obs_stats: RunningStats  # [O] how the reward model's observations are standardised
    reward_opt_state: Any
    segments: segments.SegmentBuffer
    queries: QueryBuffer
    queries_used: jax.Array  # budget spent so far (skipped queries included)
    learned_running: jax.Array  # [B] learned-reward return of the episode in progress
    learned_episode_return: jax.Array  # [B] learned-reward return of the last finished episode
    loss_diagnostics: dict[str, jax.Array]  # TrainProgram.loss_diagnostics after the last session
    rng: jax.Array
    # [K] per member: the shift and scale PPO's reward is normalised by (pref.reward_norm;
    # 0 and 1 when off), renewed at every session. None where only the reward model is
    # trained (the reward bench).
    reward_shift: Any = None
    reward_scale: Any = None
    # [K, M] bootstrap weight of each member on each query slot (pref.bootstrap; 1 when off);
    # None: every query weighs 1.
    label_weight: Any = None


def pick_preferred(x: jax.Array, label: jax.Array) -> jax.Array:
    """``x`` ``[Q, 2, ...]`` -> ``[Q, ...]``: the preferred one of each pair (the first for a
    tie)."""
    first = label >= 0.5
    return jnp.where(first.reshape(first.shape + (1,) * (x.ndim - 2)), x[:, 0], x[:, 1])


def preferred(pairs: segments.Segments, label: jax.Array) -> segments.Segments:
    """The preferred segment of each pair: pairs ``[Q, 2, T, ...]`` -> ``[Q, T, ...]``."""
    return jax.tree.map(lambda x: pick_preferred(x, label), pairs)


def rejected(pairs: segments.Segments, label: jax.Array) -> segments.Segments:
    """The other segment of each pair (the second for a tie)."""
    return jax.tree.map(lambda x: pick_preferred(x[:, ::-1], label), pairs)


def labelled_obs_stats(q: QueryBuffer, previous: RunningStats) -> RunningStats:
    """Mean and variance ``[O]`` of the observations of all labelled query segments (the
    reward model's training data); ``previous`` where none is labelled yet."""
    w = q.valid.astype(jnp.float32)[:, None, None, None]  # [M, 1, 1, 1]
    n = w.sum() * q.pairs.obs.shape[1] * q.pairs.obs.shape[2]
    denom = jnp.maximum(n, 1.0)
    mean = (w * q.pairs.obs).sum((0, 1, 2)) / denom
    var = (w * (q.pairs.obs - mean) ** 2).sum((0, 1, 2)) / denom
    some = n > 0
    return RunningStats(jnp.where(some, mean, previous.mean), jnp.where(some, var, previous.var),
                        jnp.where(some, n, previous.count))


def highlight_counts(q: QueryBuffer, length: int, lam: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Numbers of positive and negative highlight windows over the labelled queries: what L+
    and L- act on where alpha+ and alpha- are not 0. Windows across an episode restart are
    masked by ``highlights.find`` and not counted."""
    h = q.highlights(length, lam)
    return h.positive.sum(), h.negative.sum()


def query_metrics(q: QueryBuffer, length: int, lam: jax.Array) -> dict[str, jax.Array]:
    """The labelled queries with an explanation (count and fraction) and their positive and
    negative highlight windows (``highlight_counts``)."""
    labelled = q.valid.sum()
    explained = (q.valid & (q.explanation.present.any(-1) | q.oracle.present.any(-1))).sum()
    plus, minus = highlight_counts(q, length, lam)
    return {"explained_queries": explained,
            "explained_fraction": jnp.where(labelled > 0, explained / jnp.maximum(labelled, 1),
                                            jnp.nan),
            "positive_highlights": plus, "negative_highlights": minus}


def event_fractions(key_event, feature_names, q: QueryBuffer,
                    buf: segments.SegmentBuffer) -> dict[str, jax.Array]:
    """Coverage of the env's key event (``envs.config.EnvFacts.key_event``): the fraction of
    labelled query segments (``labelled_event_fraction``) and of the segments the buffer
    holds, the policy's recent ones (``segment_event_fraction``), with at least one step of
    it. Empty where the env defines none; NaN where there is no segment to count."""
    if key_event is None:
        return {}
    name, op, threshold = key_event[:3]

    def hit(segs: segments.Segments) -> jax.Array:  # [..., T] per step -> [...] any
        x = segs.true_reward if name == "true_reward" else \
            segs.features[..., list(feature_names).index(name)]
        return ((x > threshold) if op == ">" else (x < threshold)).any(-1)

    def frac(h, mask):
        return jnp.where(mask.any(), (h * mask).sum() / jnp.maximum(mask.sum(), 1), jnp.nan)

    held = segments.held(buf)
    labelled = jnp.broadcast_to(q.valid[:, None], q.label.shape + (2,))
    return {"labelled_event_fraction": frac(hit(q.pairs), labelled),
            "segment_event_fraction": frac(hit(buf.stored), held)}


def saturation(rewards: jax.Array, output: str) -> jax.Array:
    """Fraction of ``rewards`` at the tanh head's flat ends (|r| > 0.95); NaN for a linear
    head, which has none."""
    return (jnp.abs(rewards) > 0.95).mean() if output == "tanh" else jnp.float32(jnp.nan)


def pearson(x: jax.Array, y: jax.Array) -> jax.Array:
    """Pearson correlation of two flat arrays (0 where one is constant)."""
    xc, yc = x - x.mean(), y - y.mean()
    return (xc * yc).sum() / jnp.sqrt((xc**2).sum() * (yc**2).sum() + 1e-12)


def ranks(x: jax.Array) -> jax.Array:
    """Ranks 0..n-1 of a flat array (ties broken by position), for Spearman correlation."""
    return jnp.argsort(jnp.argsort(x)).astype(jnp.float32)


def mask_explanation(e: Explanation, keep: jax.Array) -> Explanation:
    """Drops all triples of queries where ``keep`` ``[Q]`` is False."""
    return e.replace(present=e.present & keep[:, None])


def stack_params(params: list[DynamicParams]) -> DynamicParams:
    """Stacks per-run params along a new leading run axis."""
    return jax.tree.map(lambda *xs: jnp.stack(xs), *params)
