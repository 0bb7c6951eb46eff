"""Every env: jitted reset/step, shapes, dtypes, no NaN; rewards and features against an
independent computation with MuJoCo's C simulator; wrapper time limits and resets."""

import mujoco
import numpy as np
import jax
import jax.numpy as jnp
import pytest

import envs
from envs.base import ConfigError
from envs.wrappers import wrap

ALL = envs.names()
MJX = ["reacher", "halfcheetah", "walker2d"]


@pytest.fixture(scope="module", params=[pytest.param(n, marks=pytest.mark.slow) if n in MJX
                                        else n for n in ALL])
def rollout(request):
    """A jitted 12-step random rollout of 3 envs through the wrapper (episode length 5)."""
    name = request.param
    env = envs.make(name)
    w = wrap(env, episode_length=5)
    reset, step = jax.jit(w.reset), jax.jit(w.step)
    s = reset(jax.random.split(jax.random.PRNGKey(0), 3))
    states = [s]
    key = jax.random.PRNGKey(1)
    for _ in range(12):
        key, k = jax.random.split(key)
        a = jax.random.uniform(k, (3, env.action_size), minval=-1, maxval=1)
        s = step(s, a)
        states.append(s)
    return name, env, states


def test_reset_step_shapes_dtypes_finite(rollout):
    name, env, states = rollout
    for s in states:
        assert s.obs.shape == (3, env.observation_size), name
        assert s.obs.dtype == jnp.float32
        assert s.info["features"].shape == (3, len(env.feature_names))
        assert s.info["features"].dtype == jnp.float32
        assert s.reward.shape == (3,) and s.info["true_reward"].shape == (3,)
        for leaf in (s.obs, s.reward, s.info["features"]):
            assert np.all(np.isfinite(np.asarray(leaf))), name
        np.testing.assert_array_equal(s.reward, s.info["true_reward"])


def test_time_limit_truncates_and_resets(rollout):
    name, env, states = rollout
    trunc = np.stack([np.asarray(s.info["truncation"]) for s in states[1:]])
    term = np.stack([np.asarray(s.info["termination"]) for s in states[1:]])
    assert not np.any((trunc > 0) & (term > 0))
    if name != "walker2d":  # walker may terminate early under random actions
        np.testing.assert_array_equal(trunc[:, 0], [0, 0, 0, 0, 1] * 2 + [0, 0])
    for s, prev in zip(states[1:], states[:-1]):
        done = np.asarray(s.done) > 0
        # after a reset the env shows a new first observation, the old one is in last_obs
        if done.any():
            assert not np.allclose(np.asarray(s.obs)[done], np.asarray(s.info["last_obs"])[done])
        np.testing.assert_array_equal(np.asarray(s.info["steps"])[done], 0.0)


def test_episode_return_is_sum_of_true_rewards():
    env = envs.make("target")
    w = wrap(env, episode_length=4)
    s = jax.jit(w.reset)(jax.random.split(jax.random.PRNGKey(0), 2))
    step = jax.jit(w.step)
    total = np.zeros(2)
    for _ in range(4):
        s = step(s, jnp.zeros((2, 1)))
        total += np.asarray(s.info["true_reward"])
    np.testing.assert_allclose(s.info["episode_return"], total, rtol=1e-6)
    np.testing.assert_array_equal(s.info["episode_length"], [4, 4])


def test_target_optimal_policy_gets_optimal_return():
    env = envs.make("target")
    w = wrap(env)
    s = jax.jit(w.reset)(jax.random.split(jax.random.PRNGKey(3), 5))
    step = jax.jit(w.step)
    for _ in range(env.episode_length):
        s = step(s, s.obs[:, :1])  # a = c
    np.testing.assert_allclose(s.info["episode_return"], env.optimal_return(), rtol=1e-6)


def test_target_fail_error_terminates():
    env = envs.make("target", fail_error=0.1)
    w = wrap(env)
    s = jax.jit(w.reset)(jax.random.split(jax.random.PRNGKey(0), 2))
    s = jax.jit(w.step)(s, s.obs[:, :1] + 0.5)
    np.testing.assert_array_equal(s.info["termination"], [1, 1])
    np.testing.assert_array_equal(s.info["truncation"], [0, 0])


# --- independent check with MuJoCo's C simulator ------------------------------------------------

def _gym_step(name, env, m, d, action):
    """Gym's reward, features and termination, computed from MuJoCo C data."""
    x0 = d.qpos[0]
    d.ctrl[:] = np.clip(action, -1, 1)
    for _ in range(env.n_frames):
        mujoco.mj_step(m, d)
    dt = m.opt.timestep * env.n_frames
    ctrl = np.sum(np.square(action))
    effort = np.sum(np.square(d.ctrl))  # the control_effort feature: of the clipped action
    if name == "halfcheetah":
        xv = (d.qpos[0] - x0) / dt
        return xv - 0.1 * ctrl, [xv, effort], False
    if name == "reacher":
        vec = d.body("fingertip").xpos - d.body("target").xpos
        return -np.linalg.norm(vec) - ctrl, [np.linalg.norm(vec), effort], False
    xv = (d.qpos[0] - x0) / dt
    z, angle = d.body("torso").xpos[2], d.qpos[2]
    healthy = 0.8 < z < 2.0 and abs(angle) < 1.0
    return xv + 1.0 - 1e-3 * ctrl, [xv, z, effort], not healthy


@pytest.mark.parametrize("name", MJX)
@pytest.mark.slow
def test_reward_and_features_match_gym_formula(name):
    env = envs.make(name)
    state = jax.jit(env.reset)(jax.random.PRNGKey(7))
    step = jax.jit(env.step)
    m = env.mj_model
    d = mujoco.MjData(m)
    d.qpos[:] = np.asarray(state.pipeline_state.qpos)
    d.qvel[:] = np.asarray(state.pipeline_state.qvel)
    mujoco.mj_forward(m, d)
    rng = np.random.default_rng(0)
    for t in range(8):
        a = rng.uniform(-1, 1, env.action_size).astype(np.float32)
        state = step(state, jnp.asarray(a))
        reward, feats, term = _gym_step(name, env, m, d, a)
        # MJX and the C solver differ slightly; both start from the same state each step
        np.testing.assert_allclose(float(state.reward), reward, rtol=2e-2, atol=2e-2)
        np.testing.assert_allclose(np.asarray(state.info["features"]), feats, rtol=2e-2, atol=2e-2)
        assert bool(state.info["termination"]) == term
        d.qpos[:] = np.asarray(state.pipeline_state.qpos)
        d.qvel[:] = np.asarray(state.pipeline_state.qvel)
        mujoco.mj_forward(m, d)


@pytest.mark.parametrize("name", MJX)
@pytest.mark.slow
def test_control_effort_is_the_last_feature_sum_of_squared_clipped_actions(name):
    env = envs.make(name)
    assert env.feature_names[-1] == "control_effort" and env.feature_directions[-1] == -1
    s = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(0), 2))
    np.testing.assert_array_equal(s.info["features"][:, -1], [0.0, 0.0])
    step = jax.jit(jax.vmap(env.step))
    for k in range(2):  # partly outside [-1, 1]: the env applies (and the feature sees) a clip
        a = jax.random.uniform(jax.random.PRNGKey(k + 1), (2, env.action_size), minval=-1.5,
                               maxval=1.5)
        s = step(s, a)
        want = np.sum(np.square(np.clip(np.asarray(a), -1, 1)), -1)
        np.testing.assert_allclose(s.info["features"][:, -1], want, rtol=1e-6)


@pytest.mark.parametrize("name,obs_size", [("reacher", 11), ("halfcheetah", 17), ("walker2d", 17)])
def test_gym_observation_sizes_and_episode_lengths(name, obs_size):
    env = envs.make(name)
    assert env.observation_size == obs_size
    assert env.episode_length == {"reacher": 50, "halfcheetah": 1000, "walker2d": 1000}[name]


def test_registry_errors_name_value():
    with pytest.raises(ConfigError, match="unknown env 'nope'; allowed: halfcheetah"):
        envs.make("nope")
    with pytest.raises(ConfigError, match="'bogus'"):
        envs.make("target", bogus=1)
    with pytest.raises(ConfigError, match="episode_length = -1"):
        envs.make("target", episode_length=-1)


@pytest.mark.slow
def test_ls_iterations_caps_the_line_search_and_keeps_the_physics():
    """HalfCheetah's line search converges within 4 iterations on these steps (at 4 the MJX
    step is several times faster under vmap): capped and uncapped trajectories agree."""
    capped = envs.make("halfcheetah", ls_iterations=4)
    assert capped.mj_model.opt.ls_iterations == 4
    assert envs.make("halfcheetah").mj_model.opt.ls_iterations == 50  # brax's file: MuJoCo's
    obs = {}
    for name, env in (("default", envs.make("halfcheetah")), ("capped", capped)):
        acts = jax.random.uniform(jax.random.PRNGKey(1), (8, 2, 6), minval=-1, maxval=1)

        @jax.jit
        def roll(k, env=env):
            s = jax.vmap(env.reset)(jax.random.split(k, 2))
            return jax.lax.scan(lambda s, a: (jax.vmap(env.step)(s, a),) * 2, s, acts)[1].obs

        obs[name] = np.asarray(roll(jax.random.PRNGKey(0)))
    assert np.all(np.isfinite(obs["capped"]))
    np.testing.assert_allclose(obs["capped"], obs["default"], atol=1e-4)
    for bad in (-1, 2.5):
        with pytest.raises(ConfigError, match=f"ls_iterations = {bad}: must be an integer >= 0"):
            envs.make("halfcheetah", ls_iterations=bad)
