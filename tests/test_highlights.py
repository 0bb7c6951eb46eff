"""Highlight windows on hand-made feature tensors, a Python reference, restart masking and the
direction of the highlight losses."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from predilect_jax.core.highlights import (Explanation, find, find_batch, highlight_losses,
                                      window_sums)
from predilect_jax.core.reward_model import RewardMLP


def expl(present, sentiment, high):
    return Explanation(jnp.array(present), jnp.array(sentiment, jnp.float32), jnp.array(high))


def test_window_high_and_low_positions_lengths_weights():
    m = jnp.array([[0.0, 5.0], [1.0, 4.0], [9.0, 3.0], [2.0, 0.5], [3.0, 2.0], [4.0, 1.0]])
    h = find(m, jnp.zeros(6), expl([True, True], [1, -1], [True, False]), 3, 0.5)
    np.testing.assert_array_equal(h.index[0], [2, 1, 0])  # argmax of f0 is step 2
    np.testing.assert_array_equal(h.index[1], [3, 2, 1])  # argmin of f1 is step 3
    np.testing.assert_allclose(h.weight, [[1, 0.5, 0.25], [1, 0.5, 0.25]])
    np.testing.assert_array_equal(h.positive, [True, False])
    np.testing.assert_array_equal(h.negative, [False, True])
    # rewards r_t = 10 t: window sums 20 + 0.5 * 10 + 0.25 * 0 and 30 + 0.5 * 20 + 0.25 * 10
    sums = window_sums(10.0 * jnp.arange(6.0)[None], jax.tree.map(lambda x: x[None], h))
    np.testing.assert_allclose(sums, [[25.0, 42.5]])
    l_plus, l_minus = highlight_losses(10.0 * jnp.arange(6.0)[None], jax.tree.map(lambda x: x[None], h))
    np.testing.assert_allclose([l_plus, l_minus], [-25.0, 42.5])


def test_window_is_clipped_at_segment_start():
    m = jnp.array([[7.0], [1.0], [2.0], [3.0]])
    h = find(m, jnp.zeros(4), expl([True], [1], [True]), 3, 0.9)
    np.testing.assert_array_equal(h.index[0], [0, 0, 0])
    np.testing.assert_allclose(h.weight[0], [1.0, 0.0, 0.0])


def test_absent_features_give_no_highlight():
    m = jnp.arange(8.0).reshape(4, 2)
    h = find(m, jnp.zeros(4), expl([False, True], [1, 1], [True, True]), 2, 1.0)
    np.testing.assert_array_equal(h.positive, [False, True])
    assert not h.negative.any()


def test_window_crossing_a_restart_is_masked():
    m = jnp.array([[0.0], [1.0], [2.0], [9.0], [0.0]])
    e = expl([True], [1], [True])
    crossed = find(m, jnp.array([0.0, 0.0, 1.0, 0.0, 0.0]), e, 3, 1.0)  # restart at step 2
    assert not crossed.positive.any()
    at_start = find(m, jnp.array([0.0, 1.0, 0.0, 0.0, 0.0]), e, 3, 1.0)  # window is 1..3
    assert bool(at_start.positive[0])


def reference(metrics, restart, present, sentiment, high, length, lam):
    t, f = metrics.shape
    out = []
    for k in range(f):
        j = int(np.argmax(metrics[:, k]) if high[k] else np.argmin(metrics[:, k]))
        steps = [j - l for l in range(length)]
        weights = [lam**l if s >= 0 else 0.0 for l, s in enumerate(steps)]
        inside = [s for s in steps if s >= 0]
        first = min(inside)
        crosses = any(restart[s] > 0 for s in inside if s > first)
        keep = present[k] and not crosses
        out.append(([max(s, 0) for s in steps], weights, keep and sentiment[k] > 0,
                    keep and sentiment[k] < 0))
    return out


def test_vmapped_highlights_equal_python_reference():
    rng = np.random.default_rng(0)
    q, t, f, length = 20, 12, 3, 4
    metrics = rng.normal(size=(q, t, f)).astype(np.float32)
    restart = (rng.uniform(size=(q, t)) < 0.1).astype(np.float32)
    present = rng.uniform(size=(q, f)) < 0.7
    sentiment = np.where(rng.uniform(size=(q, f)) < 0.5, 1.0, -1.0)
    high = rng.uniform(size=(q, f)) < 0.5
    h = find_batch(jnp.asarray(metrics), jnp.asarray(restart),
                   Explanation(jnp.asarray(present), jnp.asarray(sentiment), jnp.asarray(high)),
                   length, 0.8)
    for i in range(q):
        for k, (idx, w, pos, neg) in enumerate(
                reference(metrics[i], restart[i], present[i], sentiment[i], high[i], length, 0.8)):
            np.testing.assert_array_equal(h.index[i, k], idx)
            np.testing.assert_allclose(h.weight[i, k], w, rtol=1e-6)
            assert bool(h.positive[i, k]) == pos and bool(h.negative[i, k]) == neg


@pytest.mark.parametrize("sentiment,loss_index,direction", [(1, 0, +1), (-1, 1, -1)])
def test_one_gradient_step_moves_window_reward_in_the_stated_direction(sentiment, loss_index,
                                                                      direction):
    """L+ raises the reward summed over a positive window; L- lowers it over a negative one."""
    model = RewardMLP((16, 16))
    obs = jax.random.normal(jax.random.PRNGKey(0), (1, 10, 3))
    act = jnp.zeros((1, 10, 1))
    params = model.init(jax.random.PRNGKey(1), obs[0, 0], act[0, 0])
    metrics = obs[..., :1]
    h = find_batch(metrics, jnp.zeros((1, 10)), Explanation(
        jnp.array([[True]]), jnp.array([[float(sentiment)]]), jnp.array([[True]])), 4, 0.9)

    def window_reward(p):
        r = model.apply(p, obs, act)
        return jnp.take(r[0], h.index[0, 0]).dot(h.weight[0, 0])

    def loss(p):
        return highlight_losses(model.apply(p, obs, act), h)[loss_index]

    before = window_reward(params)
    grads = jax.grad(loss)(params)
    after = window_reward(jax.tree.map(lambda p, g: p - 1e-2 * g, params, grads))
    assert direction * (after - before) > 0
