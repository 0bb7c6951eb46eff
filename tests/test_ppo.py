"""GAE against a Python loop; PPO reaches the known optimum of the tiny env; obs statistics."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from predilect_jax.core.normalize import RunningStats
from predilect_jax.config import ConfigError, PPOConfig
from predilect_jax.core.ppo import compute_gae
from predilect_jax.core.train import DynamicParams, TrainConfig, make_train, stack_params, vmap_train


def gae_reference(r, v, nv, term, trunc, gamma, lam):
    T, B = r.shape
    adv = np.zeros((T, B))
    for b in range(B):
        nxt = 0.0
        for t in reversed(range(T)):
            delta = r[t, b] + gamma * (1 - term[t, b]) * nv[t, b] - v[t, b]
            done = max(term[t, b], trunc[t, b])
            nxt = delta + gamma * lam * (1 - done) * nxt
            adv[t, b] = nxt
    return adv, adv + v


def test_gae_matches_python_loop_with_terminations_and_truncations():
    rng = np.random.default_rng(0)
    T, B = 17, 5
    r, v, nv = (rng.normal(size=(T, B)).astype(np.float32) for _ in range(3))
    term = (rng.uniform(size=(T, B)) < 0.15).astype(np.float32)
    trunc = ((rng.uniform(size=(T, B)) < 0.15) & (term == 0)).astype(np.float32)
    assert term.any() and trunc.any()
    adv, ret = compute_gae(*map(jnp.asarray, (r, v, nv, term, trunc)), 0.97, 0.9)
    ref_adv, ref_ret = gae_reference(r, v, nv, term, trunc, 0.97, 0.9)
    np.testing.assert_allclose(adv, ref_adv, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(ret, ref_ret, rtol=1e-5, atol=1e-5)


def test_gae_truncation_bootstraps_but_termination_does_not():
    ones = jnp.ones((1, 1))
    zero = jnp.zeros((1, 1))
    adv_trunc, _ = compute_gae(ones, zero, 10 * ones, zero, ones, 0.5, 1.0)
    adv_term, _ = compute_gae(ones, zero, 10 * ones, ones, zero, 0.5, 1.0)
    np.testing.assert_allclose(adv_trunc, [[6.0]])  # 1 + 0.5 * 10
    np.testing.assert_allclose(adv_term, [[1.0]])


def test_running_stats_match_numpy():
    rng = np.random.default_rng(1)
    xs = [rng.normal(3.0, 2.0, size=(n, 4)) for n in (5, 50, 7)]
    s = RunningStats.create((4,))
    for x in xs:
        s = s.update(jnp.asarray(x))
    allx = np.concatenate(xs)
    np.testing.assert_allclose(s.mean, allx.mean(0), rtol=1e-3)
    np.testing.assert_allclose(s.var, allx.var(0), rtol=1e-3)


@pytest.mark.slow
def test_ppo_reaches_known_optimum_on_tiny_env():
    cfg = TrainConfig.from_preset("target", "smoke", total_steps=20_000, updates_per_chunk=10)
    prog = make_train(cfg)
    dyn = DynamicParams.from_config(cfg)
    _, metrics = jax.jit(prog.train)(jax.random.PRNGKey(0), dyn)
    ret = np.asarray(metrics["episode_return"])
    optimum = prog.env.optimal_return()
    assert np.nanmean(ret[:3]) < 0.9 * optimum  # it had something to learn
    assert np.nanmean(ret[-5:]) > 0.97 * optimum


@pytest.mark.slow
def test_policy_evaluation_counts_one_episode_and_finds_the_trained_optimum():
    cfg = TrainConfig.from_preset("target", "smoke", total_steps=20_000, updates_per_chunk=10)
    prog = make_train(cfg)
    state, _ = jax.jit(prog.train)(jax.random.PRNGKey(0), DynamicParams.from_config(cfg))
    untrained = prog.init(jax.random.PRNGKey(0), DynamicParams.from_config(cfg))
    ev = jax.jit(prog.ppo.evaluate, static_argnums=(2, 3))
    length = prog.env.episode_length  # 10; each step earns at most 1
    k = jax.random.PRNGKey(3)
    one = np.asarray(ev(state.ppo, k, 64, length))
    assert one.shape == (64,)
    # steps after the first episode ends are not counted: 3 episodes' worth of steps, same sum
    np.testing.assert_array_equal(np.asarray(ev(state.ppo, k, 64, 3 * length)), one)
    assert np.all(one <= length) and one.mean() > 0.97 * prog.env.optimal_return()
    # a shorter cut counts fewer steps, and the untrained policy is well below the optimum
    assert float(np.asarray(ev(state.ppo, k, 64, length // 2)).mean()) < 0.6 * length
    assert float(np.asarray(ev(untrained.ppo, k, 64, length)).mean()) < 0.9 * length


@pytest.mark.slow
def test_vmapped_seeds_equal_single_runs():
    cfg = TrainConfig.from_preset("target", "smoke", total_steps=1024, updates_per_chunk=2)
    prog = make_train(cfg)
    dyn = DynamicParams.from_config(cfg)
    keys = jax.vmap(jax.random.PRNGKey)(jnp.arange(3))
    _, batched = jax.jit(vmap_train(prog))(keys, stack_params([dyn] * 3))
    for i in range(3):
        _, single = jax.jit(prog.train)(keys[i], dyn)
        np.testing.assert_allclose(batched["episode_return"][i], single["episode_return"],
                                   rtol=1e-4, atol=1e-4)


@pytest.mark.parametrize("field,value,match", [
    ("num_envs", 0, "ppo.num_envs = 0"),
    ("minibatch_size", 7, "ppo.minibatch_size = 7: must divide"),
    ("activation", "sigmoid", "ppo.activation = 'sigmoid'"),
    ("gamma", 1.5, "ppo.gamma = 1.5"),
    ("actor_out_scale", 0.0, "ppo.actor_out_scale = 0.0: must be > 0"),
])
def test_bad_ppo_config_is_refused(field, value, match):
    cfg = TrainConfig.from_preset("target", "smoke")
    cfg = dataclasses.replace(cfg, ppo=dataclasses.replace(cfg.ppo, **{field: value}))
    with pytest.raises(ConfigError, match=match):
        make_train(cfg)


def test_actor_out_scale_scales_the_initial_action_means():
    """Same keys, so the hidden layers are the same draw: scale 0.01 scales the pre-tanh action
    means by 0.01 exactly; at scale 1 they are of order 1 (why Reacher starts with large
    actions), at 0.01 near 0."""
    from predilect_jax.core.ppo import ActorCritic

    cfg = TrainConfig.from_preset("reacher", "paper").ppo
    obs = jax.random.normal(jax.random.PRNGKey(0), (256, 11))
    means = {}
    for scale in (1.0, 0.01):
        net = ActorCritic(2, dataclasses.replace(cfg, actor_out_scale=scale, actor_output="linear"))
        means[scale] = net.apply(net.init(jax.random.PRNGKey(1), obs[:1]), obs)[0]
    np.testing.assert_allclose(means[0.01], 0.01 * means[1.0], rtol=1e-4, atol=1e-7)
    assert float(jnp.abs(means[1.0]).mean()) > 0.3 > 30 * float(jnp.abs(means[0.01]).mean())


@pytest.mark.slow
def test_learned_reward_params_are_an_argument_not_a_constant():
    """A reward function with parameters: changing them changes rewards without recompiling."""
    from envs.wrappers import wrap
    import envs
    from predilect_jax.core.ppo import PPO, PPOParams

    def reward_fn(w, obs, action, next_obs, true_reward):
        return w * jnp.ones_like(true_reward)

    cfg = TrainConfig.from_preset("target", "smoke").ppo
    ppo = PPO(wrap(envs.make("target")), cfg, reward_fn)
    hp = PPOParams.from_config(cfg)
    state = ppo.init(jax.random.PRNGKey(0), hp)
    update = jax.jit(ppo.update)
    _, m1, _ = update(state, hp, jnp.float32(2.0))
    _, m2, _ = update(state, hp, jnp.float32(-3.0))
    assert float(m1["reward_mean"]) == 2.0 and float(m2["reward_mean"]) == -3.0
    assert update._cache_size() == 1


@pytest.mark.slow
def test_unrolled_sgd_loop_gives_the_same_run():
    cfg = TrainConfig.from_preset("target", "smoke", total_steps=1024, updates_per_chunk=2)
    out = []
    for unroll in (1, 4):
        c = dataclasses.replace(cfg, ppo=dataclasses.replace(cfg.ppo, sgd_unroll=unroll))
        prog = make_train(c)
        _, m = jax.jit(prog.train)(jax.random.PRNGKey(0), DynamicParams.from_config(c))
        out.append(np.asarray(m["policy_loss"]))
    np.testing.assert_allclose(out[0], out[1], rtol=1e-4, atol=1e-6)
