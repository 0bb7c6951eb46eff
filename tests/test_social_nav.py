"""The social-navigation corridor: stepping, lidar, social force, goals, features, rendering and
config validation."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs
from envs.base import ConfigError
from envs.social_nav import GOAL, HUMAN, WALL, SocialNav, SocialNavConfig, ray_hits, social_force
from predilect_jax.feedback.render import save_video, social_nav_frames
from envs.wrappers import wrap


@pytest.mark.slow
def test_jit_reset_step_shapes_and_no_nan_over_long_random_rollouts():
    env = envs.make("social_nav")
    w = wrap(env)
    s = jax.jit(w.reset)(jax.random.split(jax.random.PRNGKey(0), 16))
    assert s.obs.shape == (16, env.observation_size)
    assert s.info["features"].shape == (16, 3)

    @jax.jit
    def roll(s, k):
        def one(s, k):
            s = w.step(s, jax.random.uniform(k, (16, 3), minval=-1, maxval=1))
            return s, (s.obs, s.reward, s.info["features"], s.info["social_gain"])
        return jax.lax.scan(one, s, jax.random.split(k, 700))

    s, (obs, rew, feats, gain) = roll(s, jax.random.PRNGKey(1))
    for x in (obs, rew, feats, gain):
        assert np.isfinite(np.asarray(x)).all()
    g = np.asarray(gain)
    assert (g >= 0).all() and (g <= env.config.gain_max).all() and g.std() > 0
    p = s.pipeline_state
    c = env.config
    assert (np.asarray(p.robot) >= c.robot_radius - 1e-5).all()
    assert (np.asarray(p.robot[:, 0]) <= c.length - c.robot_radius + 1e-5).all()


def test_lidar_against_hand_computed_cases():
    up, right = jnp.array([[0.0, 1.0]]), jnp.array([[1.0, 0.0]])
    lo, hi = jnp.zeros(2), jnp.array([12.0, 4.0])
    origin = jnp.array([1.0, 2.0])
    no_circle = (jnp.array([[50.0, 50.0]]), jnp.array([0.1]), jnp.array([HUMAN]))
    d, k = ray_hits(origin, up, lo, hi, *no_circle, 5.0)
    np.testing.assert_allclose(d, [2.0], atol=1e-5)  # the wall at y = 4
    assert int(k[0]) == WALL
    human = (jnp.array([[3.0, 2.0]]), jnp.array([0.25]), jnp.array([HUMAN]))
    d, k = ray_hits(origin, right, lo, hi, *human, 5.0)
    np.testing.assert_allclose(d, [1.75], atol=1e-5)  # 2 m to the centre, minus the radius
    assert int(k[0]) == HUMAN
    goal_offset = (jnp.array([[1.0 + 0.6, 2.0 + 0.8]]), jnp.array([0.4]), jnp.array([GOAL]))
    d, k = ray_hits(origin, jnp.array([[0.6, 0.8]]), lo, hi, *goal_offset, 5.0)
    np.testing.assert_allclose(d, [0.6], atol=1e-5)  # 1 m away along the ray, radius 0.4
    assert int(k[0]) == GOAL
    d, k = ray_hits(origin, right, lo, hi, *no_circle, 5.0)  # wall at x = 12 is 11 m away
    np.testing.assert_allclose(d, [5.0])
    assert int(k[0]) == -1


def test_social_force_pushes_apart_and_is_symmetric():
    p1, p2 = jnp.array([1.0, 1.0]), jnp.array([1.5, 1.2])
    f12 = social_force(p1, 0.25, p2[None], jnp.array([0.25]), 2.0, 0.3)
    f21 = social_force(p2, 0.25, p1[None], jnp.array([0.25]), 2.0, 0.3)
    np.testing.assert_allclose(f12, -f21, rtol=1e-6)
    assert float(jnp.dot(f12, p1 - p2)) > 0  # along the line from the other body, outwards
    far = social_force(p1, 0.25, jnp.array([[4.0, 3.0]]), jnp.array([0.25]), 2.0, 0.3)
    assert float(jnp.linalg.norm(far)) < 1e-3 * float(jnp.linalg.norm(f12))


@pytest.mark.slow
def test_humans_repel_each_other_in_the_simulation():
    env = SocialNav(SocialNavConfig(num_humans=2, human_speed=0.0))
    s = env.reset(jax.random.PRNGKey(0))
    p = s.pipeline_state
    p = dataclasses.replace(p, humans=jnp.array([[6.0, 2.0], [6.4, 2.0]]),
                            robot=jnp.array([1.0, 1.0]), human_goal=jnp.array([[6.0, 2.0],
                                                                               [6.4, 2.0]]))
    s = s.replace(pipeline_state=p)
    for _ in range(5):
        s = env.step(s, jnp.zeros(3))
    h = np.asarray(s.pipeline_state.humans)
    assert h[1, 0] - h[0, 0] > 0.4  # pushed apart
    np.testing.assert_allclose(h[0, 0] + h[1, 0], 12.4, atol=1e-4)  # symmetrically


def test_goal_is_collected_when_reached_and_the_last_one_ends_the_episode():
    env = SocialNav(SocialNavConfig(num_goals=1))
    s = env.reset(jax.random.PRNGKey(0))
    p = s.pipeline_state
    goal = jnp.array([5.0, 2.0])
    s = s.replace(pipeline_state=dataclasses.replace(
        p, goal=goal, robot=goal - jnp.array([0.75, 0.0]),
        humans=jnp.array([[11.5, 0.5], [11.5, 3.5], [0.5, 0.5]])))
    s = env.step(s, jnp.array([1.0, 0.0, 0.0]))  # 0.12 m closer: within 0.7 of the star
    assert int(s.pipeline_state.collected) == 1
    assert float(s.done) == 1.0 and float(s.info["termination"]) == 1.0
    assert float(s.reward) > env.config.goal_reward * 0.9
    assert float(s.info["goal_collected"]) == 1.0
    assert not np.allclose(s.pipeline_state.goal, goal)  # a new star


def test_contacts_are_logged_in_the_step_they_happen():
    env = SocialNav(SocialNavConfig(human_speed=0.0))
    s = env.reset(jax.random.PRNGKey(0))
    p = s.pipeline_state
    # the robot overlaps the first human; the others are far away
    s = s.replace(pipeline_state=dataclasses.replace(
        p, robot=jnp.array([6.0, 2.0]), humans=jnp.array([[6.3, 2.0], [11.5, 0.5], [0.5, 3.5]]),
        human_goal=jnp.array([[6.3, 2.0], [11.5, 0.5], [0.5, 3.5]])))
    s = env.step(s, jnp.zeros(3))
    assert float(s.info["human_contacts"]) == 1.0 and float(s.info["goal_collected"]) == 0.0
    assert float(s.info["wall_contact"]) == 0.0
    s = env.reset(jax.random.PRNGKey(0))
    s = s.replace(pipeline_state=dataclasses.replace(s.pipeline_state, robot=jnp.array([6.0, 0.3])))
    s = env.step(s, jnp.array([0.0, -1.0, 0.0]))  # pushed into the lower wall
    assert float(s.info["wall_contact"]) == 1.0


def test_features_against_an_independent_computation():
    env = envs.make("social_nav")
    s = env.reset(jax.random.PRNGKey(3))
    for i in range(30):
        s = env.step(s, jnp.array([0.8, 0.3 * np.sin(i), 0.5]))
    p = jax.tree.map(np.asarray, s.pipeline_state)
    c = env.config
    goal = np.hypot(*(p.goal - p.robot))
    human = min(np.hypot(*(h - p.robot)) for h in p.humans) - c.robot_radius - c.human_radius
    speed = np.hypot(*p.robot_vel)
    np.testing.assert_allclose(s.info["features"], [goal, max(human, 0.0), speed], rtol=1e-5)
    assert float(s.info["social_gain"]) == pytest.approx(float(p.gain))


def test_render_frames_and_video_file(tmp_path):
    env = SocialNav()
    s = env.reset(jax.random.PRNGKey(0))
    states = []
    for _ in range(4):
        s = env.step(s, jnp.array([1.0, 0.0, 0.0]))
        states.append(s.pipeline_state)
    frames = social_nav_frames(states, env.config, scale=20)
    assert frames.shape == (4, 4 * 20 + 16, 12 * 20 + 16, 3) and frames.dtype == np.uint8
    assert len(np.unique(frames.reshape(-1, 3), axis=0)) > 4  # drawn, not blank
    from PIL import Image

    path = tmp_path / "q.gif"
    save_video(frames, path)
    with Image.open(path) as im:
        assert im.n_frames == 4 and im.size == (frames.shape[2], frames.shape[1])
    with pytest.raises(ValueError, match="unknown extension '.avi'"):
        save_video(frames, tmp_path / "q.avi")


@pytest.mark.parametrize("change,field", [
    (dict(length=-1.0), "length"), (dict(width=0.0), "width"), (dict(num_rays=0), "num_rays"),
    (dict(num_humans=500), "num_humans"), (dict(robot_radius=-0.1), "robot_radius"),
    (dict(gain_init=5.0), "gain_init"), (dict(collision_cost=-1.0), "collision_cost"),
])
def test_invalid_config_is_refused_naming_the_field(change, field):
    with pytest.raises(ConfigError, match=rf"SocialNavConfig\.{field} = "):
        envs.make("social_nav", **change)


@pytest.mark.slow
def test_ppo_program_builds_and_runs_on_social_nav():
    from predilect_jax.core.train import DynamicParams, TrainConfig, make_train

    cfg = TrainConfig.from_preset("social_nav", "smoke", method="predilect", total_steps=512,
                                  updates_per_chunk=2)
    prog = make_train(cfg)
    dyn = DynamicParams.from_config(cfg)
    # the state keeps its types across a chunk (one compilation, and a sweep's compiled chunk
    # accepts its own output)
    state = jax.jit(prog.init)(jax.random.PRNGKey(0), dyn)
    after, _ = jax.jit(prog.step_chunk)(state, dyn, jnp.int32(0))
    assert jax.tree.map(lambda x: (x.shape, x.dtype, x.weak_type), state) == jax.tree.map(
        lambda x: (x.shape, x.dtype, x.weak_type), after)
    _, m = jax.jit(prog.train)(jax.random.PRNGKey(0), dyn)
    assert np.isfinite(np.asarray(m["policy_loss"])).all()
    g = np.asarray(m["social_gain"])
    assert g.shape == (cfg.num_updates,) and ((g >= 0) & (g <= 2.0)).all()
    assert np.isfinite(np.asarray(m["feature_human_distance"])).all()
