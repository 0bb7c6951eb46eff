"""The training program: ``make_train(config)`` -> pure, jittable, vmappable functions.

One PPO update = rollout on the current reward (learned, or true for ``ppo-true``), PPO SGD, the
rollout's steps added to the segment buffer and, when the static schedule says so, a feedback
session: new query pairs, teacher labels, reward-model epochs. ``step_chunk`` scans
``updates_per_chunk`` such updates in one compiled function; ``train`` scans all chunks.

The schedule depends only on the update index, which the host passes in (``chunk_index``) and
which is the same for every run, so under ``vmap`` the session ``lax.cond`` stays a real branch
(not a select that would run a session every update). Everything a sweep varies (seed, budget,
teacher noise, learning rates, method as a reward switch) is in ``DynamicParams``: changing it
never recompiles.

Query schedule (paper appendix): the budget N is split over ``num_sessions`` = 10 sessions of
ceil(N / 10) queries; the first session runs as soon as every env has completed one segment and
trains the reward model for 200 epochs; the next ones follow every 20k env steps with 50 epochs.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import jax
import jax.numpy as jnp
import optax

import envs
from envs.wrappers import wrap
from predilect_jax.core import highlights, reward_training, segments, teacher
from predilect_jax.core.highlights import Explanation
from predilect_jax.core.losses import (masked_mean, noisy_preference_cross_entropy,
                                  preference_cross_entropy)
from predilect_jax.config import (  # noqa: F401  (TrainConfig and its checks: re-exported)
    MAX_STEPS, RECORDED_BEFORE, ConfigError, PPOConfig, PrefConfig, TrainConfig, check_budget,
    check_error_rate)
from predilect_jax.core.ppo import PPO
from predilect_jax.core.normalize import RunningStats
from predilect_jax.core.reward_model import RewardMLP, init_ensemble, member_rewards
from predilect_jax.core.reward_training import reward_buckets  # noqa: F401  (re-exported)
from predilect_jax.config import env_facts
from predilect_jax.core.state import (DynamicParams, QueryBuffer, TrainState,  # noqa: F401  (re-exported)
                                 event_fractions, highlight_counts, labelled_obs_stats,
                                 mask_explanation, pearson, pick_preferred, preferred,
                                 query_metrics, ranks, rejected, saturation, stack_params)


@dataclasses.dataclass(frozen=True)
class TrainProgram:
    config: TrainConfig
    env: Any
    ppo: PPO
    reward_model: RewardMLP
    schedule: tuple[tuple[int, int], ...]
    run_axis: str | None = None  # vmap axis name of the runs, when vmapped with one

    def any_run(self, x: jax.Array) -> jax.Array:
        """``x`` (a per-run bool) made true for all runs if it is true for any.

        A ``lax.cond`` whose predicate differs between vmapped runs becomes a select that runs
        both branches for every run; with the predicate made the same for all runs, it stays a
        branch and the work is skipped when no run needs it.
        """
        if self.run_axis is None:
            return x
        return jax.lax.psum(x.astype(jnp.int32), self.run_axis) > 0

    def with_run_axis(self, name: str | None) -> TrainProgram:
        prog = dataclasses.replace(self, run_axis=name)
        ppo = PPO(wrap(self.env, run_axis=name), self.config.ppo, prog.learned_reward_fn,
                  prog.explore_bonus)
        return dataclasses.replace(prog, ppo=ppo)

    # ------------------------------------------------------------------------------------------
    def reward_optimizer(self, lr) -> optax.GradientTransformation:
        return optax.inject_hyperparams(optax.adam)(learning_rate=lr)

    def init(self, rng: jax.Array, dyn: DynamicParams) -> TrainState:
        cfg, p = self.config, self.config.pref
        k_ppo, k_rm, k_run = jax.random.split(rng, 3)
        obs_size, act_size = self.env.observation_size, self.env.action_size
        nf = len(self.env.feature_names)
        rparams = init_ensemble(self.reward_model, k_rm, obs_size, act_size, p.ensemble)
        empty = segments.init_buffer(1, p.max_queries * 2, p.segment_length, obs_size, act_size, nf)
        pairs = jax.tree.map(
            lambda x: x.reshape((p.max_queries, 2) + x.shape[2:]), empty.stored)
        b = cfg.ppo.num_envs
        return TrainState(
            ppo=self.ppo.init(k_ppo, dyn.ppo),
            reward_params=rparams,
            reward_obs_stats=RunningStats.create((obs_size,)),
            reward_opt_state=self.reward_optimizer(dyn.reward_lr).init(rparams),
            segments=segments.init_buffer(b, p.segment_capacity, p.segment_length, obs_size,
                                          act_size, nf),
            queries=QueryBuffer.create(pairs, jnp.zeros(p.max_queries),
                                       jnp.zeros(p.max_queries, bool),
                                       Explanation(jnp.zeros((p.max_queries, nf), bool),
                                                   jnp.zeros((p.max_queries, nf)),
                                                   jnp.zeros((p.max_queries, nf), bool))),
            queries_used=jnp.zeros((), jnp.int32),
            learned_running=jnp.zeros(b),
            learned_episode_return=jnp.zeros(b),
            loss_diagnostics={k: jnp.full((), jnp.nan) for k in LOSS_DIAGNOSTICS},
            rng=k_run,
            reward_shift=jnp.zeros(p.ensemble),
            reward_scale=jnp.ones(p.ensemble),
            # a key of its own (folded, not split), so the other draws stay as they were
            label_weight=jnp.where(
                dyn.bootstrap > 0,
                jax.random.poisson(jax.random.fold_in(rng, 7), 1.0,
                                   (p.ensemble, p.max_queries)).astype(jnp.float32),
                jnp.ones((p.ensemble, p.max_queries))),
        )

    # ------------------------------------------------------------------------------------------
    def rewards(self, params, obs_stats: RunningStats, obs: jax.Array,
                action: jax.Array) -> jax.Array:
        """Per-step rewards of every member, ``[K, ...]``, for obs ``[..., O]`` and action
        ``[..., A]``. With ``pref.reward_obs_norm`` the observations are standardised by
        ``obs_stats`` first (clipped to +-10)."""
        if self.config.pref.reward_obs_norm:
            obs = obs_stats.normalize(obs)
        return member_rewards(self.reward_model, params, obs, action)

    def segment_returns(self, params, obs_stats: RunningStats,
                        segs: segments.Segments) -> jax.Array:
        """Predicted returns ``[K, ...]`` of segments with leading axes ``[...]``."""
        return self.rewards(params, obs_stats, segs.obs, segs.action).sum(-1)

    def state_segment_returns(self, state: TrainState, segs: segments.Segments) -> jax.Array:
        """``segment_returns`` with the reward model of ``state``."""
        return self.segment_returns(state.reward_params, state.reward_obs_stats, segs)

    def reward_loss_parts(self, params, obs_stats: RunningStats, batch: QueryBuffer,
                          dyn: DynamicParams, weight: jax.Array | None = None,
                          ) -> tuple[jax.Array, jax.Array, jax.Array]:
        """(L_CE, L+, L-) of each ensemble member, ``[K]`` each, unweighted by alpha.
        ``weight`` ``[K, b]``: each member's weight on each query of L_CE (the bootstrap's;
        None: 1). L_CE allows for ``dyn.label_noise`` random answers."""
        rewards = self.rewards(params, obs_stats, batch.pairs.obs,
                               batch.pairs.action)  # [K, b, 2, T]
        h = batch.highlights(self.config.pref.highlight_length, dyn.highlight_lambda)
        if weight is None:
            weight = jnp.ones(rewards.shape[:2])

        def member(r, w):  # r [b, 2, T], w [b]
            per = noisy_preference_cross_entropy(r.sum(-1)[:, 0], r.sum(-1)[:, 1],
                                                 batch.label, dyn.label_noise)
            m = batch.valid * w
            ce = (per * m).sum() / jnp.maximum(m.sum(), 1.0)
            l_plus, l_minus = highlights.highlight_losses(pick_preferred(r, batch.label), h,
                                                          dyn.highlight_form)
            return ce, l_plus, l_minus

        return jax.vmap(member)(rewards, weight)

    def reward_loss(self, params, obs_stats: RunningStats, batch: QueryBuffer,
                    dyn: DynamicParams, weight: jax.Array | None = None) -> jax.Array:
        """eq. 7 summed over ensemble members: ce_weight L_CE + alpha+ L+ + alpha- L-."""
        ce, l_plus, l_minus = self.reward_loss_parts(params, obs_stats, batch, dyn, weight)
        return (dyn.ce_weight * ce + dyn.alpha_plus * l_plus + dyn.alpha_minus * l_minus).sum()

    def max_over_runs(self, x: jax.Array) -> jax.Array:
        """``x`` (a per-run integer) made the maximum over all vmapped runs."""
        return x if self.run_axis is None else jax.lax.pmax(x, self.run_axis)

    def train_reward(self, state: TrainState, dyn: DynamicParams, epochs) -> TrainState:
        """``epochs`` passes over the labelled queries (``reward_training.train_reward``)."""
        return reward_training.train_reward(self, state, dyn, epochs)

    def feedback_session(self, state: TrainState, dyn: DynamicParams, epochs) -> TrainState:
        """New queries (ceil(budget / num_sessions), within what is left), labels, training."""
        p = self.config.pref
        s = p.queries_per_session_max
        rng, k_seg, k_teach, k_expl = jax.random.split(state.rng, 4)
        segs, ok = segments.sample(state.segments, k_seg, 2 * s, dyn.recent_segments)
        pairs = jax.tree.map(lambda x: jnp.stack([x[:s], x[s:]], axis=1), segs)  # [S, 2, L, ...]
        label, answered = teacher.answer(k_teach, pairs.true_reward[:, 0],
                                         pairs.true_reward[:, 1], dyn.teacher)
        expl = teacher.explain(k_expl, preferred(pairs, label).features,
                               self.env.feature_directions, dyn.explainer,
                               other_features=rejected(pairs, label).features)
        expl = mask_explanation(expl, label != 0.5)  # a tie prefers no segment
        oracle = mask_explanation(teacher.oracle_explanation(dyn.explainer.mode, (s,)),
                                  label != 0.5)
        per_session = (dyn.budget + p.num_sessions - 1) // p.num_sessions
        n_new = jnp.clip(jnp.minimum(per_session, dyn.budget - state.queries_used), 0, s)
        i = jnp.arange(s)
        dest = jnp.where(i < n_new, state.queries_used + i, p.max_queries)  # out of range: dropped
        q = state.queries
        q = QueryBuffer(
            pairs=jax.tree.map(lambda buf, new: buf.at[dest].set(new, mode="drop"), q.pairs, pairs),
            label=q.label.at[dest].set(label, mode="drop"),
            valid=q.valid.at[dest].set(answered & ok[:s], mode="drop"),
            explanation=jax.tree.map(lambda buf, new: buf.at[dest].set(new, mode="drop"),
                                     q.explanation, expl),
            oracle=jax.tree.map(lambda buf, new: buf.at[dest].set(new, mode="drop"),
                                q.oracle, oracle),
        )
        new = (jnp.arange(p.max_queries) >= state.queries_used) & (
            jnp.arange(p.max_queries) < state.queries_used + n_new)
        state = state.replace(queries=q, queries_used=state.queries_used + n_new, rng=rng)
        rng, k_pre, k_post = jax.random.split(state.rng, 3)
        before = self.loss_diagnostics(state, dyn, k_pre, among=new)
        state = self.train_reward(state.replace(rng=rng), dyn, epochs)
        state = reward_training.normalise_reward(self, state, dyn)
        after = self.loss_diagnostics(state, dyn, k_post)
        return state.replace(loss_diagnostics={**after, "grad_cosine": before["grad_cosine"]})

    # ------------------------------------------------------------------------------------------
    def ppo_reward(self, state: TrainState, dyn: DynamicParams):
        """What ``learned_reward_fn`` and ``explore_bonus`` read as PPO's ``reward_params``:
        the exploration weight decays linearly from ``dyn.explore`` to 0 at the last session."""
        last = max([u for u, _ in self.schedule] or [0])
        fade = jnp.clip(1.0 - state.ppo.updates / max(last, 1), 0.0, 1.0)
        return (state.reward_params, state.reward_obs_stats, dyn.use_learned_reward,
                state.reward_shift, state.reward_scale,
                dyn.explore * fade * dyn.use_learned_reward)

    def explore_bonus(self, reward_params, obs: jax.Array) -> jax.Array:
        """``reward_training.explore_bonus``: PPO's ``bonus_fn``."""
        return reward_training.explore_bonus(self, reward_params, obs)

    def learned_reward_fn(self, reward_params, obs, action, next_obs, true_reward):
        """The mean over members of each member's reward, normalised by its shift and scale
        (``reward_training.normalise_reward``), or the true reward where ``use_learned`` is 0."""
        params, obs_stats, use_learned, shift, scale, _ = reward_params
        r = self.rewards(params, obs_stats, obs, action)  # [K, ...]
        lead = (-1,) + (1,) * (r.ndim - 1)
        learned = ((r - shift.reshape(lead)) / scale.reshape(lead)).mean(0)
        return jnp.where(use_learned > 0, learned, true_reward)

    def evaluate(self, state: TrainState, rng: jax.Array, traj,
                 dyn: DynamicParams) -> dict[str, jax.Array]:
        """Reward-model quality on fresh pairs labelled by a noiseless teacher, and the
        correlation of learned and true per-step reward on the latest rollout."""
        n = self.config.pref.eval_pairs
        segs, ok = segments.sample(state.segments, rng, 2 * n)
        pred = self.state_segment_returns(state, segs).mean(0)  # [2n]
        true = segs.true_reward.sum(-1)
        label = jnp.where(true[:n] > true[n:], 1.0, jnp.where(true[:n] < true[n:], 0.0, 0.5))
        strict = (label != 0.5) & ok[:n]
        correct = (pred[:n] > pred[n:]) == (true[:n] > true[n:])
        ce = preference_cross_entropy(pred[:n], pred[n:], label)
        learned = self.rewards(state.reward_params, state.reward_obs_stats, traj.obs,
                               traj.action).mean(0).ravel()
        true_r = traj.true_reward.ravel()
        return {
            "reward_accuracy": jnp.where(strict.any(), masked_mean(correct, strict), jnp.nan),
            "reward_ce": jnp.where(ok.any(), masked_mean(ce, ok[:n]), jnp.nan),
            "reward_correlation": pearson(learned, true_r),
            "reward_spearman": pearson(ranks(learned), ranks(true_r)),
            "reward_saturation": saturation(learned, self.config.pref.reward_output),
        }

    def evaluate_every(self, state: TrainState, rng: jax.Array, traj, dyn: DynamicParams,
                       u: jax.Array) -> dict[str, jax.Array]:
        """``evaluate`` at every ``pref.eval_every``-th update (``u`` is shared by all runs, so
        under vmap the ``lax.cond`` stays a branch), NaN for each of its metrics otherwise."""
        def skip():
            shapes = jax.eval_shape(lambda: self.evaluate(state, rng, traj, dyn))
            return {k: jnp.full(v.shape, jnp.nan, v.dtype) for k, v in shapes.items()}

        return jax.lax.cond(u % self.config.pref.eval_every == 0,
                            lambda: self.evaluate(state, rng, traj, dyn), skip)

    def loss_diagnostics(self, state: TrainState, dyn: DynamicParams, rng: jax.Array,
                         among: jax.Array | None = None) -> dict[str, jax.Array]:
        """On up to ``pref.eval_pairs`` labelled queries drawn at random (from ``among``
        ``[M]`` where given): L_CE, L+ and L- (unweighted, ensemble mean) and the cosine
        between the gradients of L_CE and of L+ + L- on the reward model's parameters. NaN
        where no query is labelled, and the cosine also where the batch has no window.

        ``feedback_session`` takes the cosine on the session's new queries *before* training
        on them (negative: on data the model has not fitted, the highlights pull against the
        preferences) and the losses on all labelled queries after training. After training
        the cosine says nothing: at a minimum of L_CE + alpha L_h the two gradients cancel,
        so it is near -1 by construction."""
        q = state.queries
        n = min(self.config.pref.eval_pairs, self.config.pref.max_queries)
        m = q.valid.shape[0]
        pool = q.valid if among is None else q.valid & among
        order = jnp.argsort(jnp.where(pool, jax.random.uniform(rng, (m,)), 2.0))[:n]
        batch = jax.tree.map(lambda a: a[order], q)
        batch = batch.replace(valid=pool[order])
        stats = state.reward_obs_stats
        if self.config.pref.reward_obs_norm:
            stats = labelled_obs_stats(q, stats)

        def parts(prm):
            return self.reward_loss_parts(prm, stats, batch, dyn)

        def ce_and_parts(prm):
            ce, lp, lm = parts(prm)
            return ce.sum(), (ce, lp, lm)

        g_ce, (ce, lp, lm) = jax.grad(ce_and_parts, has_aux=True)(state.reward_params)
        g_h = jax.grad(lambda prm: sum(x.sum() for x in parts(prm)[1:]))(state.reward_params)
        flat = lambda g: jnp.concatenate([x.ravel() for x in jax.tree.leaves(g)])  # noqa: E731
        a, b = flat(g_ce), flat(g_h)
        cos = (a * b).sum() / jnp.sqrt((a * a).sum() * (b * b).sum() + 1e-30)
        h = batch.highlights(self.config.pref.highlight_length, dyn.highlight_lambda)
        any_labelled = batch.valid.any()
        any_window = (h.positive | h.negative).any()
        nan = lambda x: jnp.where(any_labelled, x, jnp.nan)  # noqa: E731
        return {"loss_ce": nan(ce.mean()), "loss_plus": nan(lp.mean()),
                "loss_minus": nan(lm.mean()),
                "grad_cosine": jnp.where(any_labelled & any_window, cos, jnp.nan)}

    def update(self, state: TrainState, dyn: DynamicParams, u: jax.Array):
        """One PPO update (index ``u``, unbatched) and, if scheduled, a feedback session."""
        ppo_state, metrics, traj = self.ppo.update(state.ppo, dyn.ppo,
                                                   self.ppo_reward(state, dyn))
        rng, k_seg, k_eval = jax.random.split(state.rng, 3)
        steps = segments.Segments(traj.obs, traj.action, traj.true_reward, traj.features,
                                  traj.restart)
        seg_buf = segments.add_steps(state.segments, k_seg, steps, self.config.pref.max_gap)

        def learned_step(c, x):
            running, last = c
            r, done = x
            running = running + r
            return (jnp.where(done > 0, 0.0, running), jnp.where(done > 0, running, last)), None

        (running, last), _ = jax.lax.scan(
            learned_step, (state.learned_running, state.learned_episode_return),
            (traj.reward, traj.episode_done))
        state = state.replace(ppo=ppo_state, segments=seg_buf, learned_running=running,
                              learned_episode_return=last, rng=rng)

        sched_u = jnp.asarray([u_ for u_, _ in self.schedule] or [-1], jnp.int32)
        sched_e = jnp.asarray([e for _, e in self.schedule] or [0], jnp.int32)
        hit = sched_u == u
        epochs = jnp.sum(jnp.where(hit, sched_e, 0))
        state = jax.lax.cond(hit.any(), lambda s: self.feedback_session(s, dyn, epochs),
                             lambda s: s, state)
        metrics.update(self.evaluate_every(state, k_eval, traj, dyn, u))
        metrics.update(state.loss_diagnostics)
        metrics["learned_return"] = jnp.mean(state.learned_episode_return)
        metrics["queries_used"] = state.queries_used
        metrics["labelled_queries"] = state.queries.valid.sum()
        for i, name in enumerate(self.env.feature_names):
            metrics[f"feature_{name}"] = traj.features[..., i].mean()
        for name, v in traj.logged.items():
            metrics[name] = v.mean()
        metrics.update(query_metrics(state.queries, self.config.pref.highlight_length,
                                     dyn.highlight_lambda))
        metrics.update(event_fractions(env_facts(self.config.env).key_event,
                                       self.env.feature_names, state.queries, state.segments))
        return state, metrics

    # ------------------------------------------------------------------------------------------
    def step_chunk(self, state: TrainState, dyn: DynamicParams, chunk_index) -> tuple[TrainState, dict]:
        """``updates_per_chunk`` updates; ``chunk_index`` is a scalar shared by all runs."""
        k = self.config.updates_per_chunk
        us = chunk_index * k + jnp.arange(k, dtype=jnp.int32)

        def one(s, u):
            return self.update(s, dyn, u)

        return jax.lax.scan(one, state, us)

    def train(self, rng: jax.Array, dyn: DynamicParams) -> tuple[TrainState, dict]:
        state = self.init(rng, dyn)

        def body(s, c):
            return self.step_chunk(s, dyn, c)

        state, metrics = jax.lax.scan(body, state, jnp.arange(self.config.num_chunks))
        return state, jax.tree.map(lambda x: x.reshape((-1,) + x.shape[2:]), metrics)


def make_train(config: TrainConfig) -> TrainProgram:
    """Validates ``config`` (before any compilation) and builds the training program."""
    config.validate()
    env = envs.make(config.env, **dict(config.env_overrides))
    model = RewardMLP(tuple(config.pref.reward_hidden),
                      use_action=config.pref.reward_input == "obs-action",
                      linear_output=config.pref.reward_output == "linear")
    prog = TrainProgram(config=config, env=env, ppo=None, reward_model=model,
                        schedule=tuple(config.session_schedule()))
    ppo = PPO(wrap(env), config.ppo, prog.learned_reward_fn, prog.explore_bonus)
    return dataclasses.replace(prog, ppo=ppo)


LOSS_DIAGNOSTICS = ("loss_ce", "loss_plus", "loss_minus", "grad_cosine")
RUN_AXIS = "runs"


def vmap_chunk(prog: TrainProgram):
    """``step_chunk`` over a leading run axis; the chunk index stays shared (unbatched)."""
    p = prog.with_run_axis(RUN_AXIS)
    return jax.vmap(p.step_chunk, in_axes=(0, 0, None), axis_name=RUN_AXIS)


def vmap_train(prog: TrainProgram):
    """``train`` over a leading run axis of (rng, dyn)."""
    p = prog.with_run_axis(RUN_AXIS)
    return jax.vmap(p.train, axis_name=RUN_AXIS)
