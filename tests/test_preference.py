"""Preference-learning core: loss, teacher, segments, reward-model probe, compilation, vmap."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from predilect_jax.core import segments, teacher
from predilect_jax.core.losses import preference_cross_entropy
from predilect_jax.config import ConfigError
from predilect_jax.core.train import (DynamicParams, TrainConfig, make_train,
                                 stack_params, vmap_chunk, vmap_train)


# --- Bradley-Terry ---------------------------------------------------------------------------

def test_bradley_terry_cross_entropy_hand_values():
    r1 = jnp.array([2.0, 0.0, 1.0, 3.0])
    r2 = jnp.array([1.0, 0.0, 1.0, 1.0])
    w = jnp.array([1.0, 0.0, 0.5, 0.5])
    # P(1 > 2) = sigmoid(r1 - r2)
    p = 1 / (1 + np.exp(-np.array([1.0, 0.0, 0.0, 2.0])))
    expected = -(np.array(w) * np.log(p) + (1 - np.array(w)) * np.log(1 - p))
    np.testing.assert_allclose(preference_cross_entropy(r1, r2, w), expected, rtol=1e-6)
    np.testing.assert_allclose(expected[:3], [np.log(1 + np.exp(-1)), np.log(2), np.log(2)],
                               rtol=1e-6)


def test_bradley_terry_gradient_hand_values():
    # d/dr1 CE = sigmoid(r1 - r2) - w ; d/dr2 = -(sigmoid(r1 - r2) - w)
    for r1, r2, w in [(2.0, 1.0, 1.0), (0.5, 1.5, 0.0), (1.0, 1.0, 0.5), (3.0, 0.0, 0.5)]:
        g1, g2 = jax.grad(lambda a, b: preference_cross_entropy(a, b, w), argnums=(0, 1))(r1, r2)
        s = 1 / (1 + np.exp(-(r1 - r2)))
        np.testing.assert_allclose([g1, g2], [s - w, -(s - w)], rtol=1e-5, atol=1e-7)


def test_bradley_terry_is_stable_for_large_returns():
    ce = preference_cross_entropy(jnp.array([500.0, -500.0]), jnp.array([-500.0, 500.0]),
                                  jnp.array([0.0, 1.0]))
    np.testing.assert_allclose(ce, [1000.0, 1000.0], rtol=1e-5)


# --- teacher ---------------------------------------------------------------------------------

def test_teacher_error_rate_is_met_empirically():
    n = 40_000
    r1 = jax.random.normal(jax.random.PRNGKey(0), (n, 5))
    r2 = jax.random.normal(jax.random.PRNGKey(1), (n, 5))
    truth = (r1.sum(-1) > r2.sum(-1)).astype(jnp.float32)
    for rate in (0.0, 0.1, 0.3):
        label, answered = teacher.answer(jax.random.PRNGKey(2), r1, r2,
                                         teacher.TeacherParams.create(error_rate=rate))
        assert answered.all()
        flipped = float(jnp.mean(label != truth))
        assert abs(flipped - rate) < 0.01, (rate, flipped)


def test_teacher_ties_skip_and_myopic_discount():
    r1 = jnp.array([[1.0, 1.0], [0.0, 0.0], [-5.0, -5.0], [0.0, 2.0]])
    r2 = jnp.array([[1.0, 1.05], [1.0, 1.0], [-6.0, -6.0], [2.0, 0.0]])
    p = teacher.TeacherParams.create(error_rate=0.0, tie_tolerance=0.1, skip_threshold=-3.0)
    label, answered = teacher.answer(jax.random.PRNGKey(0), r1, r2, p)
    np.testing.assert_array_equal(label[:3], [0.5, 0.0, 1.0])
    np.testing.assert_array_equal(answered, [True, True, False, True])
    assert float(label[3]) == 0.5  # equal undiscounted returns
    # myopic: later steps weigh more, so [0, 2] beats [2, 0]
    p = teacher.TeacherParams.create(error_rate=0.0, myopic_gamma=0.5)
    label, _ = teacher.answer(jax.random.PRNGKey(0), r1[3:], r2[3:], p)
    assert float(label[0]) == 1.0


# --- segments --------------------------------------------------------------------------------

@pytest.mark.slow
def test_segments_continue_across_restarts_and_mark_them():
    """Target env with 4-step episodes, 10-step segments: every segment holds restarts."""
    cfg = TrainConfig.from_preset(
        "target", "smoke", env_overrides=(("episode_length", 4),), total_steps=2048,
        updates_per_chunk=2, method="baseline", queries=0)
    cfg = dataclasses.replace(cfg, pref=dataclasses.replace(cfg.pref, segment_length=4,
                                                          highlight_length=2))
    prog = make_train(cfg)
    dyn = DynamicParams.from_config(cfg)
    state = jax.jit(prog.init)(jax.random.PRNGKey(0), dyn)
    # 10-step segments on 4-step episodes, written straight into a buffer
    buf = segments.init_buffer(16, 4, 10, 2, 1, 1)
    ppo_state, _, traj = jax.jit(prog.ppo.update)(state.ppo, dyn.ppo,
                                                  prog.ppo_reward(state, dyn))
    steps = segments.Segments(traj.obs, traj.action, traj.true_reward, traj.features, traj.restart)
    buf = segments.add_steps(buf, jax.random.PRNGKey(1), steps, max_gap=0)
    assert int(buf.count.sum()) == 16  # 16 steps per env, one complete segment each
    seg = jax.tree.map(lambda x: np.asarray(x[:, 0]), buf.stored)
    # obs[1] = t / episode_length: 0 exactly at the first step of an episode
    first_step = seg.obs[..., 1] == 0.0
    np.testing.assert_array_equal(seg.restart[:, 1:], first_step[:, 1:])
    assert seg.restart[:, 1:].sum(axis=1).min() >= 2  # restarts inside, segment continues


def test_segment_gaps_and_sampling_validity():
    buf = segments.init_buffer(2, 3, 5, 1, 1, 1)
    t = 40
    obs = jnp.broadcast_to(jnp.arange(t, dtype=jnp.float32)[:, None, None], (t, 2, 1))
    steps = segments.Segments(obs, jnp.zeros((t, 2, 1)), obs[..., 0], jnp.zeros((t, 2, 1)),
                              jnp.zeros((t, 2)))
    buf = segments.add_steps(buf, jax.random.PRNGKey(0), steps, max_gap=3)
    stored = np.asarray(buf.stored.obs[..., 0])
    held = np.minimum(np.asarray(buf.count), 3)
    assert held.min() >= 1
    for b in range(2):
        for c in range(held[b]):
            np.testing.assert_array_equal(np.diff(stored[b, c]), 1)  # consecutive steps
    segs, valid = segments.sample(buf, jax.random.PRNGKey(1), 50)
    assert bool(valid.all())
    assert np.all(np.diff(np.asarray(segs.obs[..., 0]), axis=-1) == 1)


# --- reward model probe ----------------------------------------------------------------------

@pytest.mark.slow
def test_reward_model_recovers_linear_reward_on_probe():
    """Random segments with r = w . obs, noiseless labels: held-out pair accuracy > 0.9."""
    cfg = TrainConfig.from_preset("target", "smoke", method="baseline")
    cfg = dataclasses.replace(cfg, pref=dataclasses.replace(
        cfg.pref, max_queries=256, batch_size=64, segment_length=10, reward_hidden=(64, 64)))
    prog = make_train(cfg)
    dyn = DynamicParams.from_config(cfg, queries=256, error_rate=0.0)
    state = jax.jit(prog.init)(jax.random.PRNGKey(0), dyn)
    w = jnp.array([1.0, -0.5])

    def make_pairs(key, n):
        obs = jax.random.normal(key, (n, 2, 10, 2))
        act = jnp.zeros((n, 2, 10, 1))
        r = obs @ w
        return segments.Segments(obs, act, r, jnp.zeros((n, 2, 10, 1)), jnp.zeros((n, 2, 10)))

    train_pairs = make_pairs(jax.random.PRNGKey(1), 256)
    label, _ = teacher.answer(jax.random.PRNGKey(2), train_pairs.true_reward[:, 0],
                              train_pairs.true_reward[:, 1], dyn.teacher)
    state = state.replace(queries=state.queries.replace(pairs=train_pairs, label=label,
                                                        valid=jnp.ones(256, bool)))
    state = jax.jit(prog.train_reward, static_argnums=2)(state, dyn, 100)
    test = make_pairs(jax.random.PRNGKey(3), 500)
    pred = prog.state_segment_returns(state, test).mean(0)
    true = test.true_reward.sum(-1)
    acc = float(jnp.mean((pred[:, 0] > pred[:, 1]) == (true[:, 0] > true[:, 1])))
    assert acc > 0.9, acc


@pytest.mark.parametrize("reward_input,sees_action", [("obs-action", True), ("obs", False)])
def test_reward_input_decides_whether_actions_change_the_reward(reward_input, sees_action):
    cfg = TrainConfig.from_preset("target", "smoke", method="baseline")
    cfg = dataclasses.replace(cfg, pref=dataclasses.replace(cfg.pref, reward_input=reward_input))
    prog = make_train(cfg)
    dyn = DynamicParams.from_config(cfg)
    state = jax.jit(prog.init)(jax.random.PRNGKey(0), dyn)
    params = prog.ppo_reward(state, dyn)
    k1, k2, k3 = jax.random.split(jax.random.PRNGKey(1), 3)
    obs = jax.random.normal(k1, (64, prog.env.observation_size))
    a1, a2 = (jax.random.uniform(k, (64, prog.env.action_size), minval=-1, maxval=1)
              for k in (k2, k3))
    r1 = prog.learned_reward_fn(params, obs, a1, obs, jnp.zeros(64))
    r2 = prog.learned_reward_fn(params, obs, a2, obs, jnp.zeros(64))
    assert bool(jnp.any(r1 != r2)) == sees_action


def _query_buffer(obs, valid):
    """A QueryBuffer holding ``obs`` ``[M, 2, L, O]`` (zero actions and features)."""
    from predilect_jax.core.highlights import Explanation
    from predilect_jax.core.train import QueryBuffer

    m, _, t, _ = obs.shape
    z = jnp.zeros((m, 2, t))
    pairs = segments.Segments(obs, jnp.zeros((m, 2, t, 1)), z, z[..., None], z)
    none = jnp.zeros((m, 1), bool)
    return QueryBuffer.create(pairs, jnp.ones(m), valid, Explanation(none, jnp.zeros((m, 1)), none))


def test_reward_obs_stats_are_those_of_the_labelled_segments_only():
    from predilect_jax.core.normalize import RunningStats
    from predilect_jax.core.train import labelled_obs_stats

    obs = jax.random.normal(jax.random.PRNGKey(0), (6, 2, 5, 3)) * jnp.array([1.0, 30.0, 0.1])
    valid = jnp.array([True, False, True, True, False, False])
    obs = obs.at[~valid].set(1e3)  # unlabelled slots must not count
    prev = RunningStats.create((3,))
    got = labelled_obs_stats(_query_buffer(obs, valid), prev)
    ref = np.asarray(obs)[np.asarray(valid)].reshape(-1, 3)
    np.testing.assert_allclose(got.mean, ref.mean(0), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(got.var, ref.var(0), rtol=1e-4)
    # before any label: the previous statistics are kept
    kept = labelled_obs_stats(_query_buffer(obs, jnp.zeros(6, bool)), got)
    np.testing.assert_array_equal(kept.mean, got.mean)
    np.testing.assert_array_equal(kept.var, got.var)


@pytest.mark.parametrize("norm", [True, False])
def test_reward_obs_norm_makes_the_reward_blind_to_the_observations_scale(norm):
    """Standardised by the labelled segments' statistics, rescaling and shifting an observation
    dimension (as Reacher's raw joint velocities are ~30x the rest) leaves the reward unchanged;
    raw, it changes it."""
    from predilect_jax.core.normalize import RunningStats
    from predilect_jax.core.train import labelled_obs_stats

    cfg = TrainConfig.from_preset("target", "smoke", method="baseline")
    cfg = dataclasses.replace(cfg, pref=dataclasses.replace(cfg.pref, reward_obs_norm=norm))
    prog = make_train(cfg)
    state = prog.init(jax.random.PRNGKey(0), DynamicParams.from_config(cfg))
    obs = jax.random.normal(jax.random.PRNGKey(1), (8, 2, 10, prog.env.observation_size))
    scaled = obs * jnp.array([30.0, 1.0]) + jnp.array([5.0, 0.0])
    valid = jnp.ones(8, bool)
    prev = RunningStats.create((prog.env.observation_size,))
    action = jnp.zeros((8, 2, 10, prog.env.action_size))
    r = prog.rewards(state.reward_params, labelled_obs_stats(_query_buffer(obs, valid), prev),
                     obs, action)
    r_scaled = prog.rewards(state.reward_params,
                            labelled_obs_stats(_query_buffer(scaled, valid), prev), scaled, action)
    if norm:
        np.testing.assert_allclose(r, r_scaled, rtol=1e-4, atol=1e-5)
    else:
        assert float(jnp.abs(r - r_scaled).max()) > 1e-2


def test_configs_recorded_before_reward_obs_norm_rebuild_without_it():
    import json

    from predilect_jax.runs.results import _jsonable

    cfg = TrainConfig.from_preset("reacher", "paper")
    assert cfg.pref.reward_obs_norm  # the default now
    d = json.loads(json.dumps(_jsonable(cfg)))
    older = {**d, "pref": {k: v for k, v in d["pref"].items() if k != "reward_obs_norm"}}
    assert TrainConfig.from_json(older).pref.reward_obs_norm is False
    assert TrainConfig.from_json(d) == cfg


def test_eval_every_is_checked_and_recorded_configs_measured_every_update():
    import json

    from predilect_jax.runs.results import _jsonable

    cfg = TrainConfig.from_preset("target", "paper")
    assert cfg.pref.eval_every == 10
    with pytest.raises(ConfigError, match="pref.eval_every = 0: must be > 0"):
        dataclasses.replace(cfg, pref=dataclasses.replace(cfg.pref, eval_every=0)).validate()
    d = json.loads(json.dumps(_jsonable(cfg)))
    older = {**d, "pref": {k: v for k, v in d["pref"].items() if k != "eval_every"}}
    assert TrainConfig.from_json(older).pref.eval_every == 1
    assert TrainConfig.from_json(d) == cfg
    # a sweep begun before the field resumes measuring at every update, not refused
    resumed = cfg.measured_as(TrainConfig.from_json(older))
    assert resumed == TrainConfig.from_json(older) and resumed.pref.eval_every == 1


# --- the compiled program --------------------------------------------------------------------

@pytest.fixture(scope="module")
def small_program():
    cfg = TrainConfig.from_preset("target", "smoke", total_steps=3072, updates_per_chunk=4,
                                  method="baseline", queries=40)
    return cfg, make_train(cfg)


@pytest.mark.slow
def test_dynamic_values_do_not_recompile(small_program):
    cfg, prog = small_program
    chunk = jax.jit(vmap_chunk(prog))
    init = jax.jit(jax.vmap(prog.init))
    variants = [
        dict(queries=40, error_rate=0.1),
        dict(queries=10, error_rate=0.1),
        dict(queries=40, error_rate=0.3),
        dict(queries=0, error_rate=0.0, method="ppo-true"),
        dict(queries=20, method="predilect"),
        dict(queries=20, method="llm-only", explainer_noise="llm"),
        dict(queries=20, method="predilect", alpha_plus=0.5, highlight_lambda=0.5),
        dict(queries=20, reward_norm=1.0, label_noise=0.1, bootstrap=1.0, recent_segments=2,
             explore=0.5),
    ]
    for seed, v in enumerate(variants):
        dyn = stack_params([DynamicParams.from_config(cfg, **v)] * 2)
        state = init(jax.vmap(jax.random.PRNGKey)(jnp.arange(2) + seed), dyn)
        for c in range(2):
            state, m = chunk(state, dyn, jnp.int32(c))
    assert chunk._cache_size() == 1
    assert init._cache_size() == 1


@pytest.mark.slow
def test_budget_is_respected_and_sessions_follow_schedule(small_program):
    cfg, prog = small_program
    dyns = [DynamicParams.from_config(cfg, queries=q) for q in (40, 15, 0)]
    keys = jax.vmap(jax.random.PRNGKey)(jnp.arange(3))
    _, m = jax.jit(vmap_train(prog))(keys, stack_params(dyns))
    used = np.asarray(m["queries_used"])
    np.testing.assert_array_equal(used[:, -1], [40, 15, 0])
    first_u = prog.schedule[0][0]
    assert np.all(used[:, :first_u] == 0)
    assert used[0, first_u] == 4 and used[1, first_u] == 2  # ceil(N / 10) per session


@pytest.mark.slow
def test_vmapped_runs_equal_runs_one_by_one(small_program):
    cfg, prog = small_program
    dyns = [DynamicParams.from_config(cfg, queries=q, error_rate=e)
            for q, e in ((40, 0.1), (20, 0.0), (0, 0.1))]
    dyns[2] = DynamicParams.from_config(cfg, method="ppo-true")
    keys = jax.vmap(jax.random.PRNGKey)(jnp.arange(3))
    _, batched = jax.jit(vmap_train(prog))(keys, stack_params(dyns))
    train = jax.jit(prog.train)
    # Batched matmuls sum in another order than unbatched ones; over many SGD steps the float
    # differences grow (they show from about update 6 on here). Early updates must agree to
    # float precision, the budget bookkeeping exactly, and the end to within a few percent.
    for i in range(3):
        _, single = train(keys[i], dyns[i])
        np.testing.assert_array_equal(batched["queries_used"][i], single["queries_used"])
        for name in ("episode_return", "reward_accuracy", "learned_return", "value_loss"):
            np.testing.assert_allclose(batched[name][i][:5], single[name][:5], rtol=1e-4,
                                       atol=1e-4, err_msg=name)
        np.testing.assert_allclose(batched["episode_return"][i][-1],
                                   single["episode_return"][-1], rtol=0.03)


@pytest.mark.slow
def test_eval_every_thins_the_measurements_and_leaves_training_alone(small_program):
    """The reward model measured at every 3rd update: those updates' measurements and every
    training metric equal the every-update run's; the other updates log NaN for them."""
    cfg, prog = small_program
    thin = dataclasses.replace(cfg, pref=dataclasses.replace(cfg.pref, eval_every=3))
    dyns = stack_params([DynamicParams.from_config(cfg, queries=q) for q in (40, 10)])
    keys = jax.vmap(jax.random.PRNGKey)(jnp.arange(2))
    s1, every = jax.jit(vmap_train(prog))(keys, dyns)
    s3, third = jax.jit(vmap_train(make_train(thin)))(keys, dyns)
    for a, b in zip(jax.tree.leaves(s1.reward_params), jax.tree.leaves(s3.reward_params)):
        np.testing.assert_array_equal(a, b)
    u = np.arange(np.asarray(every["reward_accuracy"]).shape[1])
    for name in ("episode_return", "learned_return", "loss_ce", "queries_used"):
        np.testing.assert_array_equal(every[name], third[name], err_msg=name)
    for name in ("reward_accuracy", "reward_correlation", "reward_spearman",
                 "reward_saturation"):
        e, t = np.asarray(every[name]), np.asarray(third[name])
        np.testing.assert_array_equal(t[:, u % 3 == 0], e[:, u % 3 == 0], err_msg=name)
        assert np.isnan(t[:, u % 3 != 0]).all(), name
        assert np.isfinite(e[:, u % 3 != 0]).any(), name


@pytest.mark.parametrize("norm", [True, False])
@pytest.mark.slow
def test_learned_reward_run_improves_true_return(small_program, norm):
    """8 seeds vmapped (single tiny runs vary a lot: one seed in 8 ends below its start)."""
    cfg, _ = small_program
    cfg = dataclasses.replace(cfg, total_steps=8192,
                              pref=dataclasses.replace(cfg.pref, reward_obs_norm=norm))
    prog = make_train(cfg)
    n = 8
    dyn = stack_params([DynamicParams.from_config(cfg, queries=40)] * n)
    _, m = jax.jit(vmap_train(prog))(jax.random.split(jax.random.PRNGKey(0), n), dyn)
    ret = np.asarray(m["episode_return"])  # [n, updates]
    gain = np.nanmean(ret[:, -4:], 1) - np.nanmean(ret[:, :2], 1)
    assert np.median(gain) > 2.0, gain
    assert np.nanmean(np.asarray(m["reward_accuracy"])[:, -8:]) > 0.5


@pytest.mark.parametrize("change,match", [
    (dict(queries=500), "queries = 500: must be in \\[0, max_queries = 40\\]"),
    (dict(error_rate=1.5), "error_rate = 1.5: must be in \\[0, 1\\]"),
    (dict(env_overrides=(("episode_length", 5),)), "pref.segment_length = 10: longer than an episode"),
    (dict(total_steps=0), "total_steps = 0"),
    (dict(pref_batch_size=0), "pref.batch_size = 0"),
    (dict(pref_reward_input="action"), "pref.reward_input = 'action': allowed: obs-action, obs"),
])
def test_invalid_configs_are_refused_before_compiling(change, match):
    cfg = TrainConfig.from_preset("target", "smoke", method="baseline")
    pref = {k[5:]: v for k, v in change.items() if k.startswith("pref_")}
    if pref:
        cfg = dataclasses.replace(cfg, pref=dataclasses.replace(cfg.pref, **pref))
    else:
        cfg = dataclasses.replace(cfg, **change)
    with pytest.raises(ConfigError, match=match):
        make_train(cfg)


def test_dynamic_values_are_checked_on_the_host():
    cfg = TrainConfig.from_preset("target", "smoke", method="baseline")
    with pytest.raises(ConfigError, match="queries = 41"):
        DynamicParams.from_config(cfg, queries=41)
    with pytest.raises(ConfigError, match="error_rate = -0.1"):
        DynamicParams.from_config(cfg, error_rate=-0.1)
    with pytest.raises(ConfigError, match="unknown method 'dpo'"):
        DynamicParams.from_config(cfg, method="dpo")


# --- bucketed reward-model steps ----------------------------------------------------------

def test_reward_buckets_are_powers_of_two_up_to_the_batch():
    from predilect_jax.core.train import reward_buckets

    assert reward_buckets(128) == (8, 16, 32, 64, 128)
    assert reward_buckets(100) == (8, 16, 32, 64, 100)
    assert reward_buckets(8) == (8,)
    assert reward_buckets(5) == (5,)


def _labelled_state(prog, dyn, n_valid, key):
    """An initial state whose query buffer holds random pairs, the first ``n_valid`` labelled
    and explained (so the highlight terms act too)."""
    from predilect_jax.core.highlights import Explanation

    state = prog.init(key, dyn)
    m = prog.config.pref.max_queries
    t = prog.config.pref.segment_length
    k1, k2, k3, k4 = jax.random.split(key, 4)
    obs = jax.random.normal(k1, (m, 2, t, prog.env.observation_size))
    act = jax.random.uniform(k2, (m, 2, t, prog.env.action_size), minval=-1, maxval=1)
    feat = jax.random.uniform(k3, (m, 2, t, 1))
    pairs = segments.Segments(obs, act, -feat[..., 0], feat, jnp.zeros((m, 2, t)))
    label = (jax.random.uniform(k4, (m,)) < 0.5).astype(jnp.float32)
    expl = Explanation(jnp.ones((m, 1), bool), jnp.where(label[:, None] > 0, 1.0, -1.0),
                       jnp.zeros((m, 1), bool))
    valid = jnp.arange(m) < n_valid
    return state.replace(queries=state.queries.replace(pairs=pairs, label=label, valid=valid,
                                                       explanation=expl))


@pytest.mark.parametrize("n_valid", [3, 40, 150])
def test_bucketed_reward_steps_equal_full_batch_steps(monkeypatch, n_valid):
    """Computing only the rows that hold labelled queries gives the full batch's parameters."""
    from predilect_jax.core import reward_training, train as train_mod

    cfg = TrainConfig.from_preset("target", "smoke", method="predilect")
    cfg = dataclasses.replace(cfg, pref=dataclasses.replace(
        cfg.pref, max_queries=160, batch_size=64, segment_length=10, reward_hidden=(32, 32)))
    prog = make_train(cfg)
    dyn = DynamicParams.from_config(cfg, queries=160)
    state = _labelled_state(prog, dyn, n_valid, jax.random.PRNGKey(0))
    fast = jax.jit(prog.train_reward, static_argnums=2)(state, dyn, 5)
    monkeypatch.setattr(reward_training, "reward_buckets", lambda bs, smallest=8: (bs,))
    full = jax.jit(prog.train_reward, static_argnums=2)(state, dyn, 5)
    moved = jax.tree.map(lambda a, b: float(jnp.abs(a - b).max()), state.reward_params,
                         full.reward_params)
    assert max(jax.tree.leaves(moved)) > 1e-4  # the steps did train
    for a, b in zip(jax.tree.leaves(fast.reward_params), jax.tree.leaves(full.reward_params)):
        np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-5)


def test_bucketed_reward_steps_under_vmap_keep_each_runs_budget(monkeypatch):
    """Vmapped runs with 3 and 150 labelled queries: each run's parameters equal its own
    full-batch training (the shared bucket is the larger run's)."""
    from predilect_jax.core import reward_training, train as train_mod

    cfg = TrainConfig.from_preset("target", "smoke", method="baseline")
    cfg = dataclasses.replace(cfg, pref=dataclasses.replace(
        cfg.pref, max_queries=160, batch_size=64, segment_length=10, reward_hidden=(32, 32)))
    prog = make_train(cfg)
    dyn = DynamicParams.from_config(cfg, queries=160)
    states = [_labelled_state(prog, dyn, n, jax.random.PRNGKey(i)) for i, n in enumerate((3, 150))]
    stacked = jax.tree.map(lambda *x: jnp.stack(x), *states)
    dyns = jax.tree.map(lambda *x: jnp.stack(x), dyn, dyn)
    p = prog.with_run_axis(train_mod.RUN_AXIS)
    fast = jax.jit(jax.vmap(lambda s, d: p.train_reward(s, d, 5),
                            axis_name=train_mod.RUN_AXIS))(stacked, dyns)
    monkeypatch.setattr(reward_training, "reward_buckets", lambda bs, smallest=8: (bs,))
    for i, s in enumerate(states):
        full = jax.jit(prog.train_reward, static_argnums=2)(s, dyn, 5)
        for a, b in zip(jax.tree.leaves(fast.reward_params), jax.tree.leaves(full.reward_params)):
            np.testing.assert_allclose(a[i], b, rtol=1e-4, atol=1e-5)


def test_bucket_branch_takes_the_smallest_bucket_that_holds_the_batch():
    from predilect_jax.core.reward_training import bucket_branch

    sizes = (8, 16, 32, 64, 128)
    got = [int(bucket_branch(jnp.int32(n), sizes)) for n in (0, 1, 8, 9, 16, 17, 64, 65, 128)]
    assert got == [0, 1, 1, 2, 2, 3, 4, 5, 5]  # 0: no step; branch i computes sizes[i - 1]


def test_the_paper_form_is_refused_with_a_linear_reward_head():
    cfg = TrainConfig.from_preset("target", "smoke", method="predilect")
    cfg = dataclasses.replace(cfg, pref=dataclasses.replace(cfg.pref, reward_output="linear"))
    with pytest.raises(ConfigError, match="needs the tanh reward head"):
        DynamicParams.from_config(cfg, highlight_form="paper")
    DynamicParams.from_config(cfg, highlight_form="bounded-scaled")  # the bounded forms are fine
    DynamicParams.from_config(cfg, method="baseline", highlight_form="paper")  # no highlights


def test_a_linear_head_is_unbounded_and_has_no_saturation():
    from predilect_jax.core.train import saturation

    cfg = TrainConfig.from_preset("target", "smoke", method="baseline")
    lin = dataclasses.replace(cfg, pref=dataclasses.replace(cfg.pref, reward_output="linear"))
    prog = make_train(lin)
    state = prog.init(jax.random.PRNGKey(0), DynamicParams.from_config(lin))
    big = jnp.full((4, prog.env.observation_size), 50.0)
    r = prog.rewards(state.reward_params, state.reward_obs_stats, big, jnp.ones((4, 1)) * 50)
    r_tanh = make_train(cfg).rewards(state.reward_params, state.reward_obs_stats, big,
                                     jnp.ones((4, 1)) * 50)
    assert float(jnp.abs(r).max()) > 1.0  # the same parameters: tanh of the linear head
    np.testing.assert_allclose(r_tanh, jnp.tanh(r), rtol=1e-6)
    assert bool(jnp.isnan(saturation(r, "linear"))) and float(saturation(r_tanh, "tanh")) >= 0


def test_the_target_preset_has_the_selected_linear_head_and_paper_literal_the_papers():
    assert TrainConfig.from_preset("target", "paper").pref.reward_output == "linear"
    for env in ("target", "reacher", "social_nav", "halfcheetah"):
        assert TrainConfig.from_preset(env, "paper-literal").pref.reward_output == "tanh"
    for env in ("reacher", "social_nav", "halfcheetah", "walker2d"):
        assert TrainConfig.from_preset(env, "paper").pref.reward_output == "tanh"
