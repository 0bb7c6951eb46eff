"""The few-label techniques of ``PrefConfig`` (reward normalisation, the noisy-teacher
likelihood, bootstrapped members, recent-segment queries, spread sessions): each does what it
says, in the direction it says, and is a no-op when off."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from predilect_jax.core import segments
from predilect_jax.config import ConfigError
from predilect_jax.runs.grid import build_grid, parse_grid, settings_params
from predilect_jax.core.losses import noisy_preference_cross_entropy, preference_cross_entropy
from predilect_jax.core.train import DynamicParams, TrainConfig, make_train


# --- the noisy-teacher likelihood ----------------------------------------------------------

def test_noisy_likelihood_at_zero_noise_is_the_plain_cross_entropy_exactly():
    r1 = jnp.array([2.0, -1.0, 0.3, 40.0])
    r2 = jnp.array([0.0, 1.0, 0.3, -40.0])
    w = jnp.array([1.0, 1.0, 0.5, 0.0])
    np.testing.assert_array_equal(noisy_preference_cross_entropy(r1, r2, w, 0.0),
                                  preference_cross_entropy(r1, r2, w))
    g0 = jax.grad(lambda a: noisy_preference_cross_entropy(a, r2, w, 0.0).sum())(r1)
    g1 = jax.grad(lambda a: preference_cross_entropy(a, r2, w).sum())(r1)
    np.testing.assert_array_equal(g0, g1)
    assert bool(jnp.isfinite(g0).all())


def test_noisy_likelihood_hand_value_and_bounded_cost_of_a_wrong_label():
    eps = 0.1
    # P(1 > 2) = eps/2 + (1 - eps) sigmoid(1) for returns 1 and 0, label 1
    p = eps / 2 + (1 - eps) / (1 + np.exp(-1.0))
    got = noisy_preference_cross_entropy(jnp.array(1.0), jnp.array(0.0), jnp.array(1.0), eps)
    np.testing.assert_allclose(got, -np.log(p), rtol=1e-6)
    # a label that contradicts a confident model costs at most -log(eps / 2) ...
    wrong = noisy_preference_cross_entropy(jnp.array(0.0), jnp.array(50.0), jnp.array(1.0), eps)
    assert float(wrong) <= -np.log(eps / 2) + 1e-5
    assert float(preference_cross_entropy(jnp.array(0.0), jnp.array(50.0), jnp.array(1.0))) > 49
    # ... its gradient still points towards the label (raise r1), and fades where the plain
    # one does not
    g = jax.grad(lambda a: noisy_preference_cross_entropy(a, jnp.array(50.0), jnp.array(1.0),
                                                          eps))(jnp.array(0.0))
    g_plain = jax.grad(lambda a: preference_cross_entropy(a, jnp.array(50.0),
                                                          jnp.array(1.0)))(jnp.array(0.0))
    assert float(g) < 0 and float(g_plain) < 0
    assert abs(float(g)) < 1e-3 * abs(float(g_plain))
    # near a tie it still learns: the gradient towards the label is (1 - eps)-ish of the plain
    g_near = jax.grad(lambda a: noisy_preference_cross_entropy(a, jnp.array(0.0),
                                                               jnp.array(1.0), eps))(jnp.array(0.0))
    assert -0.5 < float(g_near) < -0.4


# --- recent-segment queries ----------------------------------------------------------------

def _numbered_buffer(num_envs=3, capacity=4, length=5, segments_per_env=7):
    """A buffer whose segments' observations hold their completion index per env (0, 1, ...)."""
    buf = segments.init_buffer(num_envs, capacity, length, 1, 1, 1)
    t = length * segments_per_env
    seg_index = (jnp.arange(t) // length).astype(jnp.float32)
    obs = jnp.broadcast_to(seg_index[:, None, None], (t, num_envs, 1))
    steps = segments.Segments(obs, jnp.zeros((t, num_envs, 1)), obs[..., 0],
                              jnp.zeros((t, num_envs, 1)), jnp.zeros((t, num_envs)))
    return segments.add_steps(buf, jax.random.PRNGKey(0), steps, max_gap=0)


@pytest.mark.parametrize("recent", [1, 2])
def test_recent_segments_draws_only_each_envs_newest(recent):
    buf = _numbered_buffer()
    assert np.all(np.asarray(buf.count) == 7)  # 7 completed, the ring holds the last 4 (3..6)
    segs, ok = segments.sample(buf, jax.random.PRNGKey(1), 400, recent=recent)
    got = np.unique(np.asarray(segs.obs[:, 0, 0]))
    assert bool(ok.all())
    np.testing.assert_array_equal(got, np.arange(7 - recent, 7))


def test_recent_segments_off_draws_from_every_held_one():
    buf = _numbered_buffer()
    segs, _ = segments.sample(buf, jax.random.PRNGKey(1), 400, recent=0)
    np.testing.assert_array_equal(np.unique(np.asarray(segs.obs[:, 0, 0])), [3, 4, 5, 6])
    # more than the ring holds: all of them, and the same draws as with no argument
    more, _ = segments.sample(buf, jax.random.PRNGKey(1), 400, recent=9)
    np.testing.assert_array_equal(np.unique(np.asarray(more.obs[:, 0, 0])), [3, 4, 5, 6])
    plain, _ = segments.sample(buf, jax.random.PRNGKey(1), 400)
    np.testing.assert_array_equal(plain.obs, segs.obs)


# --- reward normalisation and bootstrap, on the compiled program ----------------------------

@pytest.fixture(scope="module")
def filled():
    """A smoke target program, its params with every technique on and off, and a state whose
    segment buffer holds the policy's segments."""
    cfg = TrainConfig.from_preset("target", "smoke", method="baseline", queries=40)
    cfg = dataclasses.replace(cfg, pref=dataclasses.replace(cfg.pref, ensemble=2))
    prog = make_train(cfg)
    off = DynamicParams.from_config(cfg)
    on = DynamicParams.from_config(cfg, reward_norm=1.0, bootstrap=1.0)
    update = jax.jit(lambda s, d: prog.update(s, d, jnp.int32(10_000))[0])  # no session
    state = jax.jit(prog.init)(jax.random.PRNGKey(0), off)
    for _ in range(6):
        state = update(state, off)
    return cfg, prog, off, on, state


def test_reward_norm_gives_each_member_mean_0_std_1_on_the_buffer(filled):
    cfg, prog, off, on, state = filled
    session = jax.jit(lambda s, d: prog.feedback_session(s, d, jnp.int32(5)))
    normed = session(state, on)
    buf = normed.segments
    held = np.arange(buf.stored.obs.shape[1])[None, :] < np.asarray(buf.count)[:, None]
    r = np.asarray(prog.rewards(normed.reward_params, normed.reward_obs_stats, buf.stored.obs,
                                buf.stored.action))  # [K, B, C, L]
    for k in range(cfg.pref.ensemble):
        z = (r[k][held] - float(normed.reward_shift[k])) / float(normed.reward_scale[k])
        np.testing.assert_allclose(z.mean(), 0.0, atol=1e-4)
        np.testing.assert_allclose(z.std(), 1.0, rtol=1e-3)
    assert np.all(np.asarray(normed.reward_scale) > 0)  # a positive scale keeps the order
    # what PPO sees is the members' normalised mean
    obs, act = buf.stored.obs[0, 0], buf.stored.action[0, 0]
    seen = prog.learned_reward_fn(prog.ppo_reward(normed, on), obs, act, obs, jnp.zeros(len(obs)))
    want = ((r[:, 0, 0] - np.asarray(normed.reward_shift)[:, None])
            / np.asarray(normed.reward_scale)[:, None]).mean(0)
    np.testing.assert_allclose(seen, want, rtol=1e-4, atol=1e-5)
    # off: shift 0, scale 1, and PPO sees the raw members' mean
    plain = session(state, off)
    np.testing.assert_array_equal(plain.reward_shift, np.zeros(cfg.pref.ensemble))
    np.testing.assert_array_equal(plain.reward_scale, np.ones(cfg.pref.ensemble))
    raw = prog.rewards(plain.reward_params, plain.reward_obs_stats, obs, act).mean(0)
    np.testing.assert_array_equal(
        prog.learned_reward_fn(prog.ppo_reward(plain, off), obs, act, obs, jnp.zeros(len(obs))),
        raw)


def test_bootstrap_weights_are_poisson_per_member_and_one_when_off(filled):
    cfg, prog, off, on, _ = filled
    w_on = np.asarray(jax.jit(prog.init)(jax.random.PRNGKey(3), on).label_weight)
    w_off = np.asarray(jax.jit(prog.init)(jax.random.PRNGKey(3), off).label_weight)
    assert w_on.shape == (cfg.pref.ensemble, cfg.pref.max_queries)
    np.testing.assert_array_equal(w_off, 1.0)
    assert (w_on == 0).any() and (w_on >= 2).any()  # some dropped, some counted twice
    assert not np.array_equal(w_on[0], w_on[1])  # each member its own resample
    assert np.all(w_on == np.round(w_on))


def test_a_query_a_member_drew_zero_times_does_not_move_it(filled):
    cfg, prog, off, on, state = filled
    state = jax.jit(lambda s, d: prog.feedback_session(s, d, jnp.int32(1)))(state, off)
    q = state.queries
    n = int(q.valid.sum())
    assert n >= 2
    batch = jax.tree.map(lambda a: a[:n], q)
    weight = jnp.ones((cfg.pref.ensemble, n)).at[0, 0].set(0.0)
    grad = jax.grad(lambda p, b, w: prog.reward_loss(p, state.reward_obs_stats, b, off, w))
    g_w = grad(state.reward_params, batch, weight)
    without = jax.tree.map(lambda a: a[1:n], q)
    g_drop = grad(state.reward_params, without, jnp.ones((cfg.pref.ensemble, n - 1)))
    member = lambda g, k: jnp.concatenate([x[k].ravel() for x in jax.tree.leaves(g)])  # noqa: E731
    # member 0 ignores query 0; member 1 still counts it
    np.testing.assert_allclose(member(g_w, 0), member(g_drop, 0), rtol=1e-4, atol=1e-7)
    assert not np.allclose(member(g_w, 1), member(g_drop, 1), rtol=1e-4, atol=1e-7)


# --- spread sessions -----------------------------------------------------------------------

def test_session_spread_reaches_three_quarters_of_the_run():
    cfg = TrainConfig.from_preset("social_nav", "paper")
    paper = cfg.session_schedule()
    spread = dataclasses.replace(cfg, pref=dataclasses.replace(cfg.pref, session_spread=True))
    sched = spread.session_schedule()
    batch, total = cfg.ppo.batch_size, cfg.num_updates * cfg.ppo.batch_size
    assert len(paper) == len(sched) == cfg.pref.num_sessions
    assert sched[0] == paper[0]  # the first as soon as every env has a segment
    assert paper[-1][0] * batch < 0.45 * total  # 20k apart: over by 200k of 500k steps
    assert abs(sched[-1][0] * batch - 0.75 * total) <= 2 * batch
    assert len({u for u, _ in sched}) == len(sched)  # distinct updates
    assert [e for _, e in sched] == [e for _, e in paper]


# --- settings and their errors -------------------------------------------------------------

def test_grid_axes_of_the_techniques_apply_to_learned_methods_only():
    grid = parse_grid(["reward_norm=0,1", "label_noise=0,0.1", "recent_segments=0,2",
                       "bootstrap=off,on"])
    assert grid == {"reward_norm": [0.0, 1.0], "label_noise": [0.0, 0.1],
                    "recent_segments": [0, 2], "bootstrap": [0.0, 1.0]}
    specs = build_grid(["baseline", "ppo-true"], [10], 1, 40, grid=grid)
    assert sum(s.method == "baseline" for s in specs) == 16
    assert sum(s.method == "ppo-true" for s in specs) == 1
    kw = settings_params(specs[-2].settings)
    assert kw == {"reward_norm": 1.0, "label_noise": 0.1, "bootstrap": 1.0, "recent_segments": 2}
    cfg = TrainConfig.from_preset("target", "smoke", method="baseline", queries=10)
    d = DynamicParams.from_config(cfg, **kw)
    assert (float(d.reward_norm), float(d.label_noise), float(d.bootstrap),
            float(d.recent_segments)) == (1.0, pytest.approx(0.1), 1.0, 2.0)


@pytest.mark.parametrize("entry,match", [
    ("reward_norm=2", r"--grid reward_norm=2: allowed: 0, 1"),
    ("label_noise=1", r"--grid label_noise=1: must be in \[0.0, 0.99\]"),
    ("recent_segments=1.5", r"--grid recent_segments=1.5: must be a whole number"),
    ("bootstrap=yes", r"--grid bootstrap=yes: allowed"),
])
def test_bad_grid_values_get_one_line(entry, match):
    with pytest.raises(ConfigError, match=match):
        parse_grid([entry])


@pytest.mark.parametrize("field,value,match", [
    ("label_noise", 1.0, r"pref.label_noise = 1.0: must be in \[0, 1\)"),
    ("label_noise", -0.1, r"pref.label_noise = -0.1"),
    ("recent_segments", -1, r"pref.recent_segments = -1: must be a whole number >= 0"),
])
def test_bad_pref_settings_are_refused(field, value, match):
    with pytest.raises(ConfigError, match=match):
        TrainConfig.from_settings("target", "smoke", {f"pref.{field}": value})


# --- coverage of the key event ---------------------------------------------------------------

def test_event_fractions_count_segments_with_one_step_of_the_event():
    from predilect_jax.config import ENVS
    from predilect_jax.core.state import event_fractions

    # four labelled queries of 3-step segments; a star (true reward 0.3) in two segments
    r = jnp.zeros((4, 2, 3)).at[0, 0, 1].set(0.3).at[2, 1, 2].set(0.3).at[3, 0, 0].set(0.3)
    valid = jnp.array([True, True, True, False])  # the last one's star must not count
    obs = jnp.zeros((4, 2, 3, 1))
    from tests.test_preference import _query_buffer
    q = _query_buffer(obs, valid)
    q = q.replace(pairs=q.pairs.replace(true_reward=r))
    buf = segments.init_buffer(2, 2, 3, 1, 1, 3)
    buf = buf.replace(count=jnp.array([1, 0]),
                      stored=buf.stored.replace(true_reward=buf.stored.true_reward.at[0, 0, 1]
                                                .set(0.5).at[1, 0, 1].set(0.5)))
    got = event_fractions(ENVS["social_nav"].key_event, ENVS["social_nav"].features, q, buf)
    assert float(got["labelled_event_fraction"]) == pytest.approx(2 / 6)
    assert float(got["segment_event_fraction"]) == 1.0  # env 1's slot is not held yet
    # a feature below its threshold (target: an action within 0.05), and none labelled: NaN
    feats = jnp.full((4, 2, 3, 1), 0.5).at[1, 1, 0, 0].set(0.01)
    q2 = q.replace(pairs=q.pairs.replace(features=feats))
    got = event_fractions(ENVS["target"].key_event, ENVS["target"].features, q2, buf)
    assert float(got["labelled_event_fraction"]) == pytest.approx(1 / 6)
    none = event_fractions(ENVS["target"].key_event, ENVS["target"].features,
                           q2.replace(valid=jnp.zeros(4, bool)), buf)
    assert np.isnan(float(none["labelled_event_fraction"]))


# --- the state-entropy exploration bonus ---------------------------------------------------

def test_state_entropy_bonus_pays_most_for_the_rarest_state():
    from predilect_jax.core.reward_training import state_entropy_bonus

    rng = np.random.default_rng(0)
    crowd = rng.normal(0.0, 0.1, (4, 8, 3))  # [T, B, O], every step near the origin
    obs = jnp.asarray(crowd).at[2, 5].set(jnp.array([3.0, -3.0, 3.0]))  # one far away
    bonus = np.asarray(state_entropy_bonus(obs, k=3))
    assert bonus.shape == (4, 8)
    assert np.unravel_index(bonus.argmax(), bonus.shape) == (2, 5)
    np.testing.assert_allclose(bonus.mean(), 0.0, atol=1e-5)
    assert np.isfinite(bonus).all()


def test_explore_weight_fades_to_zero_at_the_last_session_and_is_off_for_ppo_true(filled):
    cfg, prog, off, _, state = filled
    on = DynamicParams.from_config(cfg, explore=0.5)
    last = prog.schedule[-1][0]
    w = lambda s, d: float(prog.ppo_reward(s, d)[-1])  # noqa: E731
    at = lambda u: state.replace(ppo=state.ppo.replace(updates=jnp.int32(u)))  # noqa: E731
    assert w(at(0), on) == pytest.approx(0.5)
    assert w(at(last // 2), on) == pytest.approx(0.5 * (1 - (last // 2) / last))
    assert w(at(last), on) == 0.0 and w(at(last + 5), on) == 0.0
    assert w(at(0), off) == 0.0
    true = DynamicParams.from_config(cfg, method="ppo-true", explore=0.5)
    assert w(at(0), true) == 0.0
    obs = jax.random.normal(jax.random.PRNGKey(0), (4, 8, prog.env.observation_size))
    zero = prog.explore_bonus(prog.ppo_reward(at(0), off), obs)
    np.testing.assert_array_equal(zero, np.zeros((4, 8)))


def test_explore_changes_the_ppo_update_only_when_on(filled):
    cfg, prog, off, _, state = filled
    on = DynamicParams.from_config(cfg, explore=1.0)
    start = state.replace(ppo=state.ppo.replace(updates=jnp.int32(0)))
    step = jax.jit(lambda s, d: prog.ppo.update(s.ppo, d.ppo, prog.ppo_reward(s, d))[0].params)
    p_off, p_on = step(start, off), step(start, on)
    flat = lambda p: np.concatenate([np.ravel(x) for x in jax.tree.leaves(p)])  # noqa: E731
    assert not np.allclose(flat(p_off), flat(p_on))
    again = step(start, DynamicParams.from_config(cfg, explore=0.0))
    np.testing.assert_array_equal(flat(p_off), flat(again))
