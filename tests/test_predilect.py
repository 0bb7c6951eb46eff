"""PREDILECT wiring: the simulated explainer, its noise, the eq. 7 objective inside the training
program (preferred segment, direction, method weights) and an end-to-end run."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from predilect_jax.core import segments, teacher
from predilect_jax.core.highlights import Explanation, find_batch
from predilect_jax.core.losses import masked_mean, predilect_loss, preference_cross_entropy
from predilect_jax.core.train import (DynamicParams, QueryBuffer, TrainConfig, make_train,
                                 mask_explanation, preferred)


def params(high, low, **noise):
    return teacher.ExplainerParams.create(jnp.array(high), jnp.array(low), **noise)


def test_rule_explanation_follows_thresholds_and_directions():
    # features [Q=4, T=3, F=3]: f0 higher is better, f1 lower is better, f2 no direction
    feats = jnp.array([
        [[0.0, 0.0, 9.0], [2.0, 0.0, 9.0], [0.0, 0.0, 9.0]],  # f0 max 2 > 1: (+, high)
        [[-2.0, 5.0, 0.0], [0.0, 5.0, 0.0], [0.0, 5.0, 0.0]],  # f0 min -2 < -1: (-, low); f1 max 5 > 3: (-, high)
        [[0.0, -2.0, 0.0], [0.0, 0.0, 0.0], [0.0, 4.0, 0.0]],  # f1 min -2 < -1 (good) and max 4 > 3: (+, low)
        [[0.5, 0.5, 0.0], [0.0, 0.0, 0.0], [-0.5, 2.0, 0.0]],  # nothing crosses
    ])
    e = teacher.rule_explanation(feats, (1, -1, 0), params([1.0, 3.0, 1.0], [-1.0, -1.0, -1.0]))
    np.testing.assert_array_equal(e.present, [[1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 0]])
    np.testing.assert_array_equal(np.where(e.present, e.sentiment, 0),
                                  [[1, 0, 0], [-1, -1, 0], [0, 1, 0], [0, 0, 0]])
    np.testing.assert_array_equal(e.high[e.present], [True, False, True, False])


def test_explainer_noise_rates_are_met_empirically():
    n, f = 40_000, 2
    rng = np.random.default_rng(0)
    # half the queries cross the high threshold of both features, half cross nothing
    feats = np.zeros((n, 4, f), np.float32)
    feats[: n // 2, 1] = 5.0
    p = params([1.0, 1.0], [-1.0, -1.0], omission=0.2, hallucination=0.1, sentiment_flip=0.3,
               value_flip=0.15)
    clean = teacher.rule_explanation(jnp.asarray(feats), (1, 1), p)
    noisy = teacher.explain(jax.random.PRNGKey(int(rng.integers(1 << 30))), jnp.asarray(feats),
                            (1, 1), p)
    gold, pred = np.asarray(clean.present), np.asarray(noisy.present)
    both = gold & pred

    def close(observed, expected, count):
        assert abs(observed - expected) < 4 * np.sqrt(expected * (1 - expected) / count)

    close(1 - pred[gold].mean(), 0.2, gold.sum())  # omission
    close(pred[~gold].mean(), 0.1, (~gold).sum())  # hallucination
    close((np.asarray(noisy.sentiment) != np.asarray(clean.sentiment))[both].mean(), 0.3,
          both.sum())
    close((np.asarray(noisy.high) != np.asarray(clean.high))[both].mean(), 0.15, both.sum())
    # hallucinated triples have random sentiment and value
    extra = pred & ~gold
    close((np.asarray(noisy.sentiment)[extra] > 0).mean(), 0.5, extra.sum())
    close(np.asarray(noisy.high)[extra].mean(), 0.5, extra.sum())


def test_llm_noise_profile_is_the_papers_table_4():
    llm = teacher.EXPLAINER_NOISE["llm"]
    assert llm == dict(omission=0.1429, hallucination=0.1154, sentiment_flip=0.1304,
                       value_flip=0.08)


def test_preferred_segment_follows_the_label():
    feats = jnp.arange(3 * 2 * 4 * 1, dtype=jnp.float32).reshape(3, 2, 4, 1)
    zeros = lambda *s: jnp.zeros(s)  # noqa: E731
    pairs = segments.Segments(zeros(3, 2, 4, 2), zeros(3, 2, 4, 1), zeros(3, 2, 4), feats,
                              zeros(3, 2, 4))
    p = preferred(pairs, jnp.array([1.0, 0.0, 0.5]))
    np.testing.assert_array_equal(p.features[0], feats[0, 0])
    np.testing.assert_array_equal(p.features[1], feats[1, 1])
    np.testing.assert_array_equal(p.features[2], feats[2, 0])


def test_predilect_loss_with_zero_alphas_is_the_cross_entropy():
    k = jax.random.split(jax.random.PRNGKey(0), 3)
    r1, r2 = jax.random.normal(k[0], (8,)), jax.random.normal(k[1], (8,))
    label = jnp.array([1, 0, 0.5, 1, 1, 0, 1, 0], jnp.float32)
    valid = jnp.array([1, 1, 1, 1, 0, 1, 1, 0], bool)
    feats = jnp.broadcast_to(jnp.arange(6.0)[None, :, None], (8, 6, 1))  # argmax at t = 5
    h = find_batch(feats, jnp.zeros((8, 6)), Explanation(jnp.ones((8, 1), bool),
                                                       jnp.ones((8, 1)), jnp.ones((8, 1), bool)),
                   3, 0.9)
    rewards = jnp.ones((8, 6))
    ce = masked_mean(preference_cross_entropy(r1, r2, label), valid)
    np.testing.assert_allclose(predilect_loss(r1, r2, label, valid, rewards, h, 1.0, 0.0, 0.0), ce)
    # llm-only: no CE term, only -alpha+ * mean positive window sum (all windows sum 1+.9+.81)
    np.testing.assert_allclose(predilect_loss(r1, r2, label, valid, rewards, h, 0.0, 2.0, 0.0),
                               -2.0 * 2.71, rtol=1e-5)


def test_methods_are_weights():
    cfg = TrainConfig.from_preset("target", "smoke")
    w = {m: DynamicParams.from_config(cfg, method=m) for m in
         ("ppo-true", "baseline", "predilect", "llm-only")}
    assert float(w["baseline"].alpha_plus) == float(w["baseline"].alpha_minus) == 0.0
    assert float(w["baseline"].ce_weight) == 1.0 == float(w["predilect"].ce_weight)
    assert float(w["predilect"].alpha_plus) > 0 and float(w["predilect"].alpha_minus) > 0
    assert float(w["llm-only"].ce_weight) == 0.0 and float(w["llm-only"].alpha_plus) > 0
    assert float(w["ppo-true"].use_learned_reward) == 0.0


@pytest.fixture(scope="module")
def program():
    cfg = TrainConfig.from_preset("target", "smoke", total_steps=2048, updates_per_chunk=4,
                                  method="predilect", queries=40)
    return cfg, make_train(cfg)


@pytest.mark.parametrize("label,sentiment,sign", [(1.0, 1.0, +1), (0.0, 1.0, +1),
                                                  (1.0, -1.0, -1), (0.0, -1.0, -1)])
@pytest.mark.slow
def test_program_reward_loss_moves_preferred_window(program, label, sentiment, sign):
    """Through the program's own loss: one step with alpha+ (alpha-) raises (lowers) the reward
    summed over the highlight window of the *preferred* segment, whichever of the pair it is."""
    cfg, prog = program
    dyn = DynamicParams.from_config(cfg, method="llm-only", alpha_plus=1.0, alpha_minus=1.0)
    state = prog.init(jax.random.PRNGKey(0), dyn)
    t, nf = cfg.pref.segment_length, len(prog.env.feature_names)
    k = jax.random.split(jax.random.PRNGKey(1), 3)
    obs = jax.random.normal(k[0], (1, 2, t, prog.env.observation_size))
    feats = jax.random.normal(k[1], (1, 2, t, nf))
    pairs = segments.Segments(obs, jnp.zeros((1, 2, t, prog.env.action_size)), jnp.zeros((1, 2, t)),
                              feats, jnp.zeros((1, 2, t)))
    batch = QueryBuffer.create(pairs, jnp.array([label]), jnp.array([True]),
                        Explanation(jnp.ones((1, nf), bool), jnp.full((1, nf), sentiment),
                                    jnp.ones((1, nf), bool)))
    which = 0 if label >= 0.5 else 1
    j = int(jnp.argmax(feats[0, which, :, 0]))
    lo = max(0, j - cfg.pref.highlight_length + 1)

    def window_reward(prm, seg):
        rr = prog.rewards(prm, state.reward_obs_stats, obs[0, seg], pairs.action[0, seg])[0]
        lam = dyn.highlight_lambda ** jnp.arange(j - lo + 1)[::-1]
        return float((rr[lo:j + 1] * lam).sum())

    before = window_reward(state.reward_params, which)
    g = jax.grad(prog.reward_loss)(state.reward_params, state.reward_obs_stats, batch, dyn)
    stepped = jax.tree.map(lambda p, d: p - 1e-3 * d, state.reward_params, g)
    assert sign * (window_reward(stepped, which) - before) > 0
    # the other segment of the pair has no highlight: its loss gradient is only indirect, and
    # the loss with the roles swapped (explanation on the other segment) differs
    swapped = batch.replace(label=1.0 - batch.label)
    assert float(prog.reward_loss(state.reward_params, state.reward_obs_stats, batch, dyn)) != pytest.approx(
        float(prog.reward_loss(state.reward_params, state.reward_obs_stats, swapped, dyn)))


def test_highlight_counts_split_by_kind_over_labelled_queries_only():
    from predilect_jax.core.train import highlight_counts

    m, t, f = 4, 6, 2
    feats = jnp.zeros((m, 2, t, f)).at[:, :, 3, :].set(1.0)  # every maximum at step 3
    restart = jnp.zeros((m, 2, t)).at[3, 0, 2].set(1.0)  # query 3: window 1..3 crosses a restart
    pairs = segments.Segments(jnp.zeros((m, 2, t, 1)), jnp.zeros((m, 2, t, 1)),
                              jnp.zeros((m, 2, t)), feats, restart)
    # q0: both features, one positive and one negative; q1: positive; q2: not labelled;
    # q3: positive, but its window crosses a restart
    expl = Explanation(jnp.array([[1, 1], [1, 0], [1, 1], [1, 0]], bool),
                       jnp.array([[1.0, -1.0], [1.0, 1.0], [1.0, 1.0], [1.0, 1.0]]),
                       jnp.ones((m, f), bool))
    q = QueryBuffer.create(pairs, jnp.array([1.0, 0.0, 1.0, 1.0]), jnp.array([True, True, False, True]),
                    expl)
    pos, neg = highlight_counts(q, 3, jnp.float32(0.9))
    assert (int(pos), int(neg)) == (2, 1)


def test_ties_get_no_explanation():
    e = Explanation(jnp.ones((3, 2), bool), jnp.ones((3, 2)), jnp.ones((3, 2), bool))
    m = mask_explanation(e, jnp.array([1.0, 0.5, 0.0]) != 0.5)
    np.testing.assert_array_equal(m.present, [[1, 1], [0, 0], [1, 1]])


@pytest.mark.slow
def test_predilect_run_explains_queries_and_llm_only_trains_without_ce(program):
    cfg, prog = program
    train = jax.jit(prog.train)
    out = {}
    for method in ("baseline", "predilect", "llm-only"):
        _, m = train(jax.random.PRNGKey(0), DynamicParams.from_config(cfg, method=method))
        out[method] = jax.tree.map(np.asarray, m)
        assert np.isfinite(out[method]["reward_ce"][-1])
        assert out[method]["explained_queries"][-1] > 0  # explanations are stored either way
        windows = out[method]["positive_highlights"][-1] + out[method]["negative_highlights"][-1]
        assert 0 < windows <= out[method]["explained_queries"][-1] * len(prog.env.feature_names)
    # the highlight terms change the learned reward: same seed, different reward CE
    assert out["predilect"]["reward_ce"][-1] != out["baseline"]["reward_ce"][-1]
    assert out["llm-only"]["reward_ce"][-1] != out["predilect"]["reward_ce"][-1]


def test_explainer_feature_mask_silences_features_hallucinations_included():
    feats = jnp.full((500, 4, 2), 5.0)  # both features cross their high threshold
    p = params([1.0, 1.0], [-1.0, -1.0], hallucination=1.0, feature_mask=[0.0, 1.0])
    e = teacher.explain(jax.random.PRNGKey(0), feats, (1, 1), p)
    assert not np.asarray(e.present[:, 0]).any() and np.asarray(e.present[:, 1]).all()
    cfg = TrainConfig.from_preset("social_nav", "smoke", explain_features=("human_distance",))
    assert cfg.explainer_mask() == (0.0, 1.0, 0.0)
    np.testing.assert_array_equal(
        DynamicParams.from_config(cfg, method="predilect").explainer.feature_mask, [0, 1, 0])
    with pytest.raises(Exception, match="unknown feature 'wall'"):
        TrainConfig.from_preset("social_nav", "smoke", explain_features=("wall",)).explainer_mask()
