"""Highlight forms, explainer modes and oracle windows: shift invariance, the direction of one
gradient step, comparative triples, and a planted pair through the whole labelling path."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from predilect_jax.core import highlights, segments, teacher
from predilect_jax.core.highlights import FORMS, Explanation, find_batch, highlight_losses
from predilect_jax.core.train import DynamicParams, TrainConfig, make_train, preferred, rejected


def _one_window(t=10, j=6, sentiment=1.0, length=3):
    """Highlights of one segment, one feature whose maximum is at step ``j``."""
    metrics = jnp.zeros((1, t, 1)).at[0, j, 0].set(1.0)
    e = Explanation(jnp.ones((1, 1), bool), jnp.full((1, 1), sentiment), jnp.ones((1, 1), bool))
    return find_batch(metrics, jnp.zeros((1, t)), e, length, jnp.float32(0.9))


@pytest.mark.parametrize("sentiment", [1.0, -1.0])
def test_bounded_forms_ignore_a_constant_and_the_paper_form_does_not(sentiment):
    h = _one_window(sentiment=sentiment)
    r = jax.random.uniform(jax.random.PRNGKey(0), (1, 10), minval=-0.5, maxval=0.5)
    for name in FORMS:
        code = highlights.form_code(name)
        before = highlight_losses(r, h, code)
        after = highlight_losses(r + 0.3, h, code)
        k = 0 if sentiment > 0 else 1
        if name == "paper":
            # L+ = -sum_l lambda^l r falls by 0.3 * (1 + 0.9 + 0.81); L- rises by as much
            np.testing.assert_allclose(after[k] - before[k], -sentiment * 0.3 * 2.71, rtol=1e-5)
        else:
            np.testing.assert_allclose(after[k], before[k], rtol=1e-5)
            assert float(before[k]) > 0  # bounded below by 0, not at it


@pytest.mark.parametrize("name", ["bounded", "bounded-scaled"])
@pytest.mark.parametrize("sentiment", [1.0, -1.0])
def test_one_step_moves_the_window_relative_to_its_segment(name, sentiment):
    """A gradient step on per-step reward logits: the positive (negative) window's discounted
    reward rises (falls) against the same weights times the segment's mean reward."""
    h = _one_window(sentiment=sentiment)
    code = highlights.form_code(name)
    x = jax.random.normal(jax.random.PRNGKey(1), (1, 10)) * 0.3

    def relative(x):
        r = jnp.tanh(x)
        w = h.weight[0, 0]
        return float((r[0, h.index[0, 0]] * w).sum() - w.sum() * r.mean())

    def loss(x):
        lp, lm = highlight_losses(jnp.tanh(x), h, code)
        return lp + lm

    x2 = x - 0.1 * jax.grad(loss)(x)
    assert np.sign(relative(x2) - relative(x)) == sentiment
    # and the segment's other steps move the other way: not a lift of every reward
    g = jax.grad(loss)(x)[0]
    outside = np.setdiff1d(np.arange(10), np.asarray(h.index[0, 0]))
    assert np.all(np.sign(-np.asarray(g)[outside]) == -sentiment)


def test_scaled_form_puts_the_window_gap_on_the_segment_logit_scale():
    h = _one_window(length=3)
    r = jnp.zeros((1, 10)).at[0, 4:7].set(0.1)  # window steps 4..6 are 0.1 above the rest
    z_scaled = -jnp.log(jnp.expm1(highlight_losses(r, h, 2)[0]))  # softplus^-1(L+) = z
    gap = 0.1 - r.mean()
    np.testing.assert_allclose(z_scaled, 10 * gap, rtol=1e-4)  # T * per-step gap


def test_comparative_explainer_says_what_separates_the_two_segments():
    t = 8
    # feature 0: higher is better, preferred faster; feature 1: lower is better, preferred
    # worse (higher); feature 2: no direction
    pref = jnp.stack([jnp.full(t, 2.0), jnp.full(t, 1.0), jnp.full(t, 5.0)], -1)[None]
    other = jnp.stack([jnp.full(t, 1.0), jnp.full(t, 0.5), jnp.full(t, 0.0)], -1)[None]
    p = teacher.ExplainerParams.create(jnp.full(3, 99.0), jnp.full(3, -99.0), mode="comparative")
    e = teacher.explain(jax.random.PRNGKey(0), pref, (1, -1, 0), p, other_features=other)
    np.testing.assert_array_equal(e.present[0], [True, True, False])
    np.testing.assert_array_equal(e.sentiment[0, :2], [1.0, -1.0])
    np.testing.assert_array_equal(e.high[0, :2], [True, True])  # fastest; the highest (worst)
    # the threshold mode with unreachable thresholds says nothing about the same pair
    thr = teacher.explain(jax.random.PRNGKey(0), pref, (1, -1, 0), p.replace(mode=jnp.int32(0)),
                          other_features=other)
    assert not bool(thr.present.any())
    orc = teacher.explain(jax.random.PRNGKey(0), pref, (1, -1, 0), p.replace(mode=jnp.int32(2)),
                          other_features=other)
    assert not bool(orc.present.any())  # the oracle speaks through the true reward only


def test_oracle_metrics_pick_the_best_and_worst_whole_windows():
    r = jnp.full((1, 12), -1.0).at[0, 5:8].set(2.0).at[0, 9].set(-9.0).at[0, 0].set(5.0)
    m = teacher.oracle_metrics(r, 3, jnp.float32(1.0))
    assert int(jnp.argmax(m[0, :, 0])) == 7  # steps 5..7: the best whole window
    assert int(jnp.argmin(m[0, :, 1])) in (9, 10, 11)  # windows holding step 9
    # step 0's reward of 5 ends no whole window, so the start is never picked
    assert int(jnp.argmax(m[0, :, 0])) != 0


@pytest.fixture(scope="module")
def target_program():
    cfg = TrainConfig.from_preset("target", "smoke", total_steps=2048, updates_per_chunk=4,
                                  method="predilect", queries=40)
    return cfg, make_train(cfg)


def _planted_state(prog, dyn, peaks, returns):
    """A train state whose stored segments (every slot of every env) are planted: segment i
    has true reward ``returns[i]`` per step plus a bump at step ``peaks[i]``; its feature's
    goodness (the feature times its direction) is 0.1 ``returns[i]`` plus the same bump; its
    time index is its observation and its action."""
    state = prog.init(jax.random.PRNGKey(0), dyn)
    st = state.segments.stored
    b, c, t = st.true_reward.shape
    d = float(prog.env.feature_directions[0])
    ids = jnp.arange(b * c).reshape(b, c)
    steps = jnp.arange(t, dtype=jnp.float32)
    bump = (steps[None, None] == jnp.asarray(peaks)[ids][..., None]).astype(jnp.float32)
    level = jnp.asarray(returns, jnp.float32)[ids][..., None]  # [B, C, 1]
    true_r = level + 0.5 * bump
    feats = jnp.broadcast_to((d * (0.1 * level + bump))[..., None], st.features.shape)
    obs = jnp.broadcast_to(steps[None, None, :, None], st.obs.shape)
    act = jnp.broadcast_to(steps[None, None, :, None], st.action.shape)
    stored = segments.Segments(obs, act, true_r, feats, jnp.zeros_like(true_r))
    return state.replace(segments=state.segments.replace(
        stored=stored, count=jnp.full((b,), c, jnp.int32)))


@pytest.mark.parametrize("mode", ["threshold", "comparative", "oracle"])
@pytest.mark.parametrize("error_rate", [0.0, 1.0])
@pytest.mark.slow
def test_planted_pairs_get_their_window_over_the_preferred_peak(target_program, mode,
                                                                error_rate):
    """Through ``feedback_session``: the preferred segment is the truly better one (error
    rate 0) or the worse one (error rate 1); each labelled query's feature window ends at the
    preferred segment's extreme that its triple names, a positive one at the planted peak; the
    oracle's positive window ends at the true-reward peak; observations and actions at a
    window's end carry the same time index; ties get no window."""
    cfg, prog = target_program
    dyn = DynamicParams.from_config(cfg, method="predilect", queries=40, error_rate=error_rate,
                                    explainer_mode=mode)
    # thresholds that every segment passes in the rewarded direction
    dyn = dyn.replace(explainer=dyn.explainer.replace(
        threshold_high=jnp.full_like(dyn.explainer.threshold_high, -1e9),
        threshold_low=jnp.full_like(dyn.explainer.threshold_low, 1e9)))
    b, c, t = prog.init(jax.random.PRNGKey(0), dyn).segments.stored.true_reward.shape
    n = b * c
    rng = np.random.default_rng(0)
    peaks = rng.integers(cfg.pref.highlight_length, t, n)
    returns = rng.permutation(n) // 2 * 1.0  # pairs of equal returns exist: ties
    state = _planted_state(prog, dyn, peaks, returns)
    for _ in range(5):  # 4 queries a session
        state = prog.feedback_session(state, dyn, 0)
    q = state.queries
    h = q.highlights(cfg.pref.highlight_length, dyn.highlight_lambda)
    pref, other = preferred(q.pairs, q.label), rejected(q.pairs, q.label)
    valid, label = np.asarray(q.valid), np.asarray(q.label)
    assert valid.sum() == 20
    strict = valid & (label != 0.5)
    assert strict.sum() >= 10
    better = np.asarray(pref.true_reward.sum(-1) > other.true_reward.sum(-1))
    assert np.all(better[strict] == (error_rate == 0.0))
    kept = np.asarray(h.positive | h.negative)  # [M, F + 2]
    assert not kept[valid & (label == 0.5)].any()  # ties: no window
    end = np.asarray(h.index[..., 0])  # [M, F + 2] last step of each window
    for arr in (pref.obs, pref.action):
        at_end = np.take_along_axis(np.asarray(arr[..., 0]), end, axis=1)
        np.testing.assert_array_equal(at_end[kept], end[kept])
    feat = np.asarray(pref.features[..., 0])
    d = prog.env.feature_directions[0]
    goodness_peak = np.argmax(d * feat, axis=1)
    nf = len(prog.env.feature_names)
    if mode == "oracle":
        assert not kept[:, :nf].any()
        assert np.asarray(h.positive[:, nf])[strict].all()
        np.testing.assert_array_equal(end[strict, nf], goodness_peak[strict])
        return
    assert not kept[:, nf:].any()
    assert kept[strict, 0].all()
    high = np.asarray(q.explanation.high[:, 0])
    extreme = np.where(high, np.argmax(feat, 1), np.argmin(feat, 1))
    np.testing.assert_array_equal(end[kept[:, 0], 0], extreme[kept[:, 0]])
    pos = np.asarray(h.positive[:, 0])
    np.testing.assert_array_equal(end[pos, 0], goodness_peak[pos])
    if mode == "comparative":  # positive where the preferred is better on it, else negative
        np.testing.assert_array_equal(pos[strict], better[strict])


def test_highlight_form_and_explainer_are_checked_before_compiling():
    from predilect_jax.config import ConfigError

    with pytest.raises(ConfigError, match="unknown highlight form 'soft'; allowed: paper"):
        TrainConfig.from_preset("target", "smoke", highlight_form="soft").validate()
    with pytest.raises(ConfigError, match="unknown explainer mode 'gpt'; allowed: threshold"):
        TrainConfig.from_preset("target", "smoke", explainer_mode="gpt").validate()


def test_paper_literal_preset_is_eq7_the_threshold_explainer_and_the_paper_features():
    from predilect_jax import presets

    for env in ("halfcheetah", "reacher"):
        lit = TrainConfig.from_preset(env, "paper-literal")
        assert (lit.highlight_form, lit.explainer_mode) == ("paper", "threshold")
        assert lit.explain_features == presets.PAPER_FEATURES[env]
        mask = lit.explainer_mask()
        assert mask[-1] == 0.0 and sum(mask) == 1.0  # control effort is not explained
        paper = TrainConfig.from_preset(env, "paper")
        assert (lit.ppo, lit.pref, lit.total_steps) == (paper.ppo, paper.pref, paper.total_steps)


def test_configs_recorded_before_highlight_forms_rebuild_as_the_literal_form():
    import json

    from predilect_jax.runs.results import _jsonable

    cfg = TrainConfig.from_preset("target", "smoke", highlight_form="bounded-scaled",
                                  explainer_mode="comparative")
    d = json.loads(json.dumps(_jsonable(cfg)))
    older = {k: v for k, v in d.items() if k not in ("highlight_form", "explainer_mode")}
    old = TrainConfig.from_json(older)
    assert (old.highlight_form, old.explainer_mode) == ("paper", "threshold")
    assert TrainConfig.from_json(d) == cfg


def test_explain_features_paper_on_the_command_line():
    from predilect_jax.cli import main as cli

    args = cli.build_parser().parse_args(["sweep", "--env", "reacher", "--preset", "smoke",
                                          "--explain-features", "paper"])
    from predilect_jax.cli.commands import run_config

    cfg = run_config(args, "baseline", 40)
    assert cfg.explain_features == ("fingertip_distance",)


@pytest.mark.parametrize("sentiment,sign", [(1.0, 1), (-1.0, -1)])
@pytest.mark.slow
def test_gradient_cosine_tells_highlights_that_agree_from_ones_that_fight(target_program,
                                                                          sentiment, sign):
    """With the paper form, a positive window in the preferred segment pulls the same way as
    the preference term (cosine > 0), a negative one against it (cosine < 0)."""
    from predilect_jax.core.train import QueryBuffer

    cfg, prog = target_program
    dyn = DynamicParams.from_config(cfg, method="predilect", highlight_form="paper")
    state = prog.init(jax.random.PRNGKey(0), dyn)
    m, t = cfg.pref.max_queries, cfg.pref.segment_length
    k = jax.random.split(jax.random.PRNGKey(3), 3)
    obs = jax.random.normal(k[0], (m, 2, t, prog.env.observation_size))
    obs = obs.at[:, 0].add(1.0)  # the preferred segments' states apart from the others
    feats = jax.random.normal(k[1], (m, 2, t, 1))
    pairs = segments.Segments(obs, jnp.zeros((m, 2, t, prog.env.action_size)),
                              jnp.zeros((m, 2, t)), feats, jnp.zeros((m, 2, t)))
    ones = jnp.ones((m, 1), bool)
    q = QueryBuffer.create(pairs, jnp.ones(m), jnp.ones(m, bool),
                           Explanation(ones, jnp.full((m, 1), sentiment), ones))
    d = prog.loss_diagnostics(state.replace(queries=q), dyn, jax.random.PRNGKey(4))
    assert np.sign(float(d["grad_cosine"])) == sign
    assert np.isfinite([float(d[k]) for k in ("loss_ce", "loss_plus", "loss_minus")]).all()
    empty = prog.loss_diagnostics(state, dyn, jax.random.PRNGKey(4))  # nothing labelled
    assert np.isnan(float(empty["grad_cosine"])) and np.isnan(float(empty["loss_ce"]))
