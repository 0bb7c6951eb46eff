"""The offline reward-learning bench: reward models trained on fixed segment pools, scored on
held-out pairs, with no RL in the loop.

A pool holds segments from policies of graded quality: actions uniform in [-1, 1] (level 0),
then PPO on the true reward at several points of its training (levels 1..), each collected
through the training program's own segment buffer (``segments.add_steps``: the same length,
gaps and restart marks). Half the envs of each level give training segments, the other half
held-out ones.

A bench run is one reward model: ``max_queries`` pairs, each drawn within one level (as a
training run's buffer holds one policy's segments), labelled by the simulated teacher and
explained by the simulated explainer exactly as ``TrainProgram.feedback_session`` does, then
trained by ``TrainProgram.train_reward`` on the same schedule as in training: the budget split
over ``pref.num_sessions`` sessions, ``initial_epochs`` after the first and ``epochs`` after
each other. Everything a run varies (seed, budget, method, highlight form, explainer) is in
``DynamicParams``: all runs of a bench share one compiled program.

Scores on held-out data (``score``):

* ``accuracy``: pairs of held-out segments of one level, ordered by the noiseless teacher
  (strict pairs only): the fraction the learned returns order the same way;
* ``accuracy_top``: the same within the best level only (near-optimal behaviour, where a
  policy's last gains are decided);
* ``pearson`` / ``spearman``: per-step learned against true reward over every held-out step;
* ``return_distance``: sqrt((1 - rho) / 2), rho the Pearson correlation of the learned and the
  true return *difference* over held-out pairs. A simplification of EPIC (Gleave et al.,
  2021): it ignores scale and a constant shift, like EPIC, and potential shaping (with
  discount 1) changes a segment's return only by the potential at its two ends, so a pair's
  difference moves by boundary terms alone; it is 0 for a perfect reward and about 0.71 for
  one unrelated to the true reward.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from predilect_jax.core import segments, teacher
from predilect_jax.config import ConfigError
from predilect_jax.core.highlights import Explanation
from predilect_jax.core.normalize import RunningStats
from predilect_jax.core.state import (DynamicParams, QueryBuffer, TrainState, mask_explanation,
                                 pearson, preferred, ranks, rejected)
from predilect_jax.core.train import RUN_AXIS, TrainProgram, saturation

SCORES = ("accuracy", "accuracy_top", "pearson", "spearman", "return_distance")
HIGHER_IS_BETTER = {"accuracy": True, "accuracy_top": True, "pearson": True, "spearman": True,
                    "return_distance": False}

# Variants of a bench: a method and the highlight settings it runs with (None: the config's
# defaults). ``paper-literal`` is the paper's own setting; ``oracle`` the diagnostic of what
# perfect windows give (teacher.oracle_explanation).
VARIANTS = {
    "baseline": {"method": "baseline"},
    "predilect": {"method": "predilect"},
    "paper-literal": {"method": "predilect", "highlight_form": "paper",
                      "explainer_mode": "threshold", "explain_features": "paper"},
    "oracle": {"method": "predilect", "explainer_mode": "oracle"},
    "llm-only": {"method": "llm-only"},
}


def default_variants(cfg) -> list[str]:
    """baseline, predilect, paper-literal and oracle; paper-literal only with the tanh reward
    head, since the paper's highlight form has no lower bound without it."""
    literal = ["paper-literal"] if cfg.pref.reward_output == "tanh" else []
    return ["baseline", "predilect", *literal, "oracle"]


@struct.dataclass
class Pool:
    """Segments ``[N, T, ...]`` and the level ``[N]`` (int) of the policy that made each."""

    segs: segments.Segments
    level: jax.Array
    n_levels: int = struct.field(pytree_node=False, default=1)


# --- pools ------------------------------------------------------------------------------------
def _collect(prog: TrainProgram, rng: jax.Array, ppo_state, capacity: int,
             random_actions: bool) -> segments.Segments:
    """``capacity`` segments per env of one policy (the PPO state's, or uniform actions):
    ``[B, C, T, ...]``, gathered by the training program's segment buffer."""
    p, c = prog.config.pref, prog.config.ppo
    env = prog.ppo.env
    nf = len(prog.env.feature_names)
    buf = segments.init_buffer(c.num_envs, capacity, p.segment_length, prog.env.observation_size,
                               prog.env.action_size, nf)
    per_segment = p.segment_length + p.max_gap
    n_rollouts = math.ceil(capacity * per_segment / c.unroll_length) + 1

    def rollout(carry, key):
        es, buf = carry
        k_act, k_gap = jax.random.split(key)

        def step(es, k):
            if random_actions:
                action = jax.random.uniform(k, (c.num_envs, prog.env.action_size), minval=-1,
                                            maxval=1)
            else:
                action = prog.ppo.policy(ppo_state, es.obs).sample(seed=k)
            ns = env.step(es, jnp.clip(action, -1.0, 1.0))
            out = segments.Segments(es.obs, action, ns.info["true_reward"], ns.info["features"],
                                    es.done)
            return ns, out

        es, steps = jax.lax.scan(step, es, jax.random.split(k_act, c.unroll_length))
        return (es, segments.add_steps(buf, k_gap, steps, p.max_gap)), None

    k_reset, k_run = jax.random.split(rng)
    es = env.reset(jax.random.split(k_reset, c.num_envs))
    (_, buf), _ = jax.lax.scan(rollout, (es, buf), jax.random.split(k_run, n_rollouts))
    return buf.stored


def make_pools(prog: TrainProgram, rng: jax.Array, fractions=(0.0, 0.1, 0.25, 0.5, 1.0),
               capacity: int = 16, progress=None) -> tuple[Pool, Pool, dict]:
    """Training and held-out pools: level 0 uniform random actions, level i the PPO policy
    (true reward, ``prog.config``'s PPO and length) after ``fractions[i - 1]`` of its updates.
    Envs ``[0, B/2)`` of each level give training segments, ``[B/2, B)`` held-out ones.

    Returns (train pool, held-out pool, info: the updates and mean true returns per level)."""
    cfg = prog.config
    if cfg.ppo.num_envs < 2:
        raise ConfigError(f"ppo.num_envs = {cfg.ppo.num_envs}: the bench needs at least 2 envs "
                          "(half give training segments, half held-out ones)")
    dyn = DynamicParams.from_config(cfg, method="ppo-true")
    k_init, k_levels = jax.random.split(rng)
    state = jax.jit(prog.init)(k_init, dyn)
    rp = prog.ppo_reward(state, dyn)
    update = jax.jit(lambda s: prog.ppo.update(s, dyn.ppo, rp)[0])
    collect = jax.jit(lambda k, s, rnd: _collect(prog, k, s, capacity, rnd),
                      static_argnums=2)
    ppo, done = state.ppo, 0
    targets = sorted({round(f * cfg.num_updates) for f in fractions})
    levels = [collect(jax.random.fold_in(k_levels, 0), ppo, True)]
    info = {"levels": ["random"], "updates": [None]}
    for i, u in enumerate(targets):
        while done < u:
            ppo = update(ppo)
            done += 1
        levels.append(collect(jax.random.fold_in(k_levels, i + 1), ppo, False))
        info["levels"].append(f"ppo-true after {u} updates ({u * cfg.ppo.batch_size:,} steps)")
        info["updates"].append(u)
        if progress:
            progress(f"pool level {i + 1}/{len(targets)}: {u} PPO updates")
    half = cfg.ppo.num_envs // 2

    def flat(part):  # [levels][B, C, T, ...] -> [N, T, ...] and levels [N]
        segs = jax.tree.map(lambda *x: jnp.concatenate([a[part].reshape((-1,) + a.shape[2:])
                                                        for a in x]), *levels)
        n = levels[0].true_reward[part].shape[0] * capacity
        return Pool(segs, jnp.repeat(jnp.arange(len(levels)), n), len(levels))

    train, test = flat(slice(0, half)), flat(slice(half, None))
    info["mean_segment_return"] = [float(x) for x in np.asarray(
        [test.segs.true_reward[np.asarray(test.level) == i].sum(-1).mean()
         for i in range(len(levels))])]
    return train, test, info


def draw_pairs(rng: jax.Array, n_levels: int, per: int, n: int) -> jax.Array:
    """``n`` pairs of distinct segment indices ``[n, 2]`` of a pool of ``n_levels`` levels of
    ``per`` segments each (level-major), each pair within one level, the level uniform."""
    k1, k2, k3 = jax.random.split(rng, 3)
    lv = jax.random.randint(k1, (n,), 0, n_levels)
    a = jax.random.randint(k2, (n,), 0, per)
    b = (a + jax.random.randint(k3, (n,), 1, per)) % per  # never the same segment
    return jnp.stack([lv * per + a, lv * per + b], axis=1)


def pool_pairs(rng: jax.Array, pool: Pool, n: int) -> jax.Array:
    """``draw_pairs`` over ``pool``'s levels."""
    return draw_pairs(rng, pool.n_levels, pool.level.shape[0] // pool.n_levels, n)


# --- one bench run --------------------------------------------------------------------------
def label_queries(prog: TrainProgram, rng: jax.Array, pool: Pool, dyn: DynamicParams,
                  m: int) -> tuple[QueryBuffer, jax.Array]:
    """``m`` pairs of ``pool`` labelled and explained as ``feedback_session`` does; none valid
    yet. Returns the buffer and ``answered`` ``[m]``."""
    k_pairs, k_teach, k_expl = jax.random.split(rng, 3)
    idx = pool_pairs(k_pairs, pool, m)
    pairs = jax.tree.map(lambda x: x[idx], pool.segs)  # [m, 2, T, ...]
    label, answered = teacher.answer(k_teach, pairs.true_reward[:, 0], pairs.true_reward[:, 1],
                                     dyn.teacher)
    expl = teacher.explain(k_expl, preferred(pairs, label).features, prog.env.feature_directions,
                           dyn.explainer, other_features=rejected(pairs, label).features)
    expl = mask_explanation(expl, label != 0.5)
    oracle = mask_explanation(teacher.oracle_explanation(dyn.explainer.mode, (m,)), label != 0.5)
    q = QueryBuffer(pairs, label, jnp.zeros(m, bool), expl, oracle)
    return q, answered


def reward_state(prog: TrainProgram, rng: jax.Array, dyn: DynamicParams,
                 q: QueryBuffer) -> TrainState:
    """A train state holding only what ``train_reward`` reads: a fresh reward model (the same
    initialisation as ``TrainProgram.init``), its optimiser and the query buffer."""
    p = prog.config.pref
    from predilect_jax.core.reward_model import init_ensemble

    params = init_ensemble(prog.reward_model, rng, prog.env.observation_size,
                           prog.env.action_size, p.ensemble)
    return TrainState(
        ppo=None, reward_params=params,
        reward_obs_stats=RunningStats.create((prog.env.observation_size,)),
        reward_opt_state=prog.reward_optimizer(dyn.reward_lr).init(params), segments=None,
        queries=q, queries_used=jnp.zeros((), jnp.int32), learned_running=None,
        learned_episode_return=None, loss_diagnostics={}, rng=jax.random.fold_in(rng, 1))


def train_on_pool(prog: TrainProgram, rng: jax.Array, pool: Pool, dyn: DynamicParams):
    """One reward model trained on ``dyn.budget`` queries of ``pool`` with the training
    schedule; returns its train state (``reward_params``, ``reward_obs_stats``)."""
    p = prog.config.pref
    m = p.max_queries
    k_q, k_init = jax.random.split(rng)
    q, answered = label_queries(prog, k_q, pool, dyn, m)
    state = reward_state(prog, k_init, dyn, q)
    per_session = (dyn.budget + p.num_sessions - 1) // p.num_sessions
    epochs = jnp.asarray([p.initial_epochs] + [p.epochs] * (p.num_sessions - 1), jnp.int32)
    i = jnp.arange(m)

    def session(s, x):
        k, e = x
        n = jnp.minimum(dyn.budget, per_session * (k + 1))
        s = s.replace(queries=s.queries.replace(valid=(i < n) & answered), queries_used=n)
        return prog.train_reward(s, dyn, e), None

    state, _ = jax.lax.scan(session, state, (jnp.arange(p.num_sessions), epochs))
    return state


def score(prog: TrainProgram, state: TrainState, test: Pool, pairs: jax.Array,
          top_pairs: jax.Array) -> dict[str, jax.Array]:
    """``SCORES`` of a trained reward model on the held-out pool; ``pairs`` ``[P, 2]`` and
    ``top_pairs`` ``[P', 2]`` index it (within a level; within the best level)."""
    learned = prog.rewards(state.reward_params, state.reward_obs_stats, test.segs.obs,
                           test.segs.action).mean(0)  # [N, T]
    true = test.segs.true_reward
    ret_l, ret_t = learned.sum(-1), true.sum(-1)

    def accuracy(ix):
        tl, tt = ret_l[ix], ret_t[ix]
        strict = tt[:, 0] != tt[:, 1]
        right = (tl[:, 0] > tl[:, 1]) == (tt[:, 0] > tt[:, 1])
        return (right & strict).sum() / jnp.maximum(strict.sum(), 1)

    rho = pearson(ret_l[pairs[:, 0]] - ret_l[pairs[:, 1]], ret_t[pairs[:, 0]] - ret_t[pairs[:, 1]])
    return {"accuracy": accuracy(pairs), "accuracy_top": accuracy(top_pairs),
            "pearson": pearson(learned.ravel(), true.ravel()),
            "spearman": pearson(ranks(learned.ravel()), ranks(true.ravel())),
            "return_distance": jnp.sqrt(jnp.maximum(1.0 - rho, 0.0) / 2.0),
            "saturation": saturation(learned, prog.config.pref.reward_output)}


def bench_fn(prog: TrainProgram):
    """The compiled bench over a leading run axis: (keys ``[R, 2]``, dyn ``[R]``, train pool,
    held-out pool, pairs, top pairs) -> scores ``{name: [R]}``. One compilation serves every
    budget, method and seed of that ``R``; the pools are arguments, not constants."""
    p = prog.with_run_axis(RUN_AXIS)

    def one(key, dyn, train, test, pairs, top_pairs):
        return score(p, train_on_pool(p, key, train, dyn), test, pairs, top_pairs)

    return jax.jit(jax.vmap(one, in_axes=(0, 0, None, None, None, None), axis_name=RUN_AXIS))


def variant_params(prog: TrainProgram, name: str, budget: int) -> DynamicParams:
    """``DynamicParams`` of bench variant ``name`` (``VARIANTS``) at ``budget``."""
    return DynamicParams.from_config(prog.config, queries=budget, **VARIANTS[name])


def held_out_pairs(rng: jax.Array, test: Pool, n: int) -> tuple[jax.Array, jax.Array]:
    """Held-out pairs within a level and within the best level (fixed for a bench)."""
    per = test.level.shape[0] // test.n_levels
    k1, k2 = jax.random.split(rng)
    top_pairs = draw_pairs(k2, 1, per, n) + (test.n_levels - 1) * per
    return pool_pairs(k1, test, n), top_pairs
