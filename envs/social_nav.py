"""Social navigation in a corridor, in pure JAX (the paper's Unity scene, section 5.3, in 2D).

A holonomic robot in a closed corridor ``[0, length] x [0, width]`` collects stars (one at a time,
re-spawned once collected, ``num_goals`` per episode; collecting the last ends the episode) while
``num_humans`` humans walk to and fro between the corridor's ends under the social force model
(Helbing & Molnar 1995): relaxation towards their desired velocity plus exponential repulsion
from each other, from the walls and from the robot. The robot follows the same model: its
velocity is its motion command plus ``gain`` times the social force it feels, and its third
action raises or lowers that gain.

action ``[3]`` in [-1, 1]: desired velocity (x, y) as a fraction of ``robot_speed``; change of the
social-force gain (``gain_rate`` per second at +-1), the gain kept in ``[0, gain_max]``.
obs ``[5 + 4 * num_rays]``: goal offset / length (2), robot velocity / robot_speed (2),
gain / gain_max (1), then per lidar ray its distance / ray_range and a one-hot of what it hit
(wall, human, goal; all zero when nothing is in range).
reward: ``progress_weight`` x (decrease of the distance to the star) + ``goal_reward`` per star
- ``collision_cost`` per step touching a human - ``wall_cost`` per step touching a wall
- ``intrusion_cost`` x (depth into a human's personal space / personal_space) - ``time_cost``.
PPO on it reaches about 1.2 per episode in 500k steps (docs/design.md).
features: ``goal_distance``, ``human_distance`` (nearest human, surface to surface), ``speed``;
``info["social_gain"]`` logs the gain every step; ``info["goal_collected"]``,
``info["human_contacts"]`` and ``info["wall_contact"]`` what happened in that step (for reports:
stars and contacts per episode).
"""

from __future__ import annotations

import dataclasses

from envs.base import JaxEnv  # noqa: I001  (first: silences mjx's notice)
import jax
import jax.numpy as jnp
from brax.envs.base import State

from envs.config import ENVS, SocialNavConfig  # noqa: F401  (re-exported)


@jax.tree_util.register_pytree_node_class
@dataclasses.dataclass
class SocialNavPipeline:
    """Physical state: robot position/velocity/gain, humans, goal, counters, PRNG key."""

    robot: jax.Array  # [2]
    robot_vel: jax.Array  # [2]
    gain: jax.Array  # []
    humans: jax.Array  # [H, 2]
    human_vel: jax.Array  # [H, 2]
    human_goal: jax.Array  # [H, 2]
    goal: jax.Array  # [2]
    collected: jax.Array  # [] stars collected this episode
    rng: jax.Array

    def tree_flatten(self):
        return (self.robot, self.robot_vel, self.gain, self.humans, self.human_vel,
                self.human_goal, self.goal, self.collected, self.rng), None

    @classmethod
    def tree_unflatten(cls, aux, children):
        return cls(*children)


WALL, HUMAN, GOAL = 0, 1, 2


def ray_hits(origin, directions, walls_lo, walls_hi, circles, radii, kinds, max_range):
    """Distance and kind of the first hit of each ray.

    origin ``[2]``; directions ``[N, 2]`` unit vectors; the box ``[walls_lo, walls_hi]`` (``[2]``
    each) seen from inside; circles ``[C, 2]`` with radii ``[C]`` and kinds ``[C]``.
    Returns distance ``[N]`` (``max_range`` when nothing is closer) and kind ``[N]`` (-1 for none).
    """
    d = directions
    safe = jnp.where(jnp.abs(d) < 1e-9, 1e-9, d)
    t_lo = (walls_lo - origin) / safe
    t_hi = (walls_hi - origin) / safe
    t_wall = jnp.where(d > 0, t_hi, t_lo)  # [N, 2]: the wall each axis is heading to
    t_wall = jnp.where(jnp.abs(d) < 1e-9, jnp.inf, t_wall).min(-1)
    rel = origin[None, :] - circles  # [C, 2]
    b = d @ rel.T  # [N, C]
    c = (rel**2).sum(-1) - radii**2  # [C]
    disc = b**2 - c[None, :]
    t_c = -b - jnp.sqrt(jnp.maximum(disc, 0.0))
    t_c = jnp.where((disc >= 0) & (t_c >= 0), t_c, jnp.inf)
    t_c = jnp.where(c[None, :] < 0, 0.0, t_c)  # origin inside a circle: hit at 0
    all_t = jnp.concatenate([t_wall[:, None], t_c], axis=1)  # [N, 1 + C]
    all_k = jnp.concatenate([jnp.asarray([WALL]), kinds])
    i = jnp.argmin(all_t, axis=1)
    t = all_t[jnp.arange(d.shape[0]), i]
    hit = t < max_range
    return jnp.where(hit, t, max_range), jnp.where(hit, all_k[i], -1)


def social_force(pos, radius, others, other_radii, a, b):
    """Repulsion on a body at ``pos`` from bodies ``others`` ``[K, 2]``: sum of
    a exp((r + r_k - d_k) / b) along the unit vector from each other body (Helbing & Molnar)."""
    rel = pos[None, :] - others
    dist = jnp.sqrt((rel**2).sum(-1) + 1e-12)
    mag = a * jnp.exp((radius + other_radii - dist) / b)
    return (mag[:, None] * rel / dist[:, None]).sum(0)


def wall_force(pos, radius, length, width, a, b):
    """Repulsion from the four walls of the corridor box."""
    gaps = jnp.stack([pos[0], length - pos[0], pos[1], width - pos[1]]) - radius
    normals = jnp.asarray([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    return (a * jnp.exp(-gaps / b)[:, None] * normals).sum(0)


class SocialNav(JaxEnv):
    feature_names = ENVS["social_nav"].features  # the registry (envs.config.ENVS)
    feature_directions = ENVS["social_nav"].directions
    # per-step info entries the trainer logs (mean per update): the gain (Fig. 7a), stars
    # collected, humans touched and wall contact in that step
    logged_info = ("social_gain", "goal_collected", "human_contacts", "wall_contact")

    def __init__(self, config: SocialNavConfig = SocialNavConfig()):
        config.validate()
        self.config = config
        n = config.num_rays
        ang = jnp.arange(n) * (2 * jnp.pi / n)
        self._rays = jnp.stack([jnp.cos(ang), jnp.sin(ang)], axis=1)

    @property
    def observation_size(self) -> int:
        return 5 + 4 * self.config.num_rays

    @property
    def action_size(self) -> int:
        return 3


    # ------------------------------------------------------------------------------------------
    def _sample_goal(self, rng):
        c = self.config
        m = c.goal_radius + 0.2
        lo = jnp.asarray([c.length * 0.3, m])
        hi = jnp.asarray([c.length - m, c.width - m])
        return jax.random.uniform(rng, (2,), minval=lo, maxval=hi)

    def _human_targets(self, rng, h):
        c = self.config
        m = c.human_radius + 0.3
        ends = jnp.where(jax.random.bernoulli(rng, 0.5, (h,)), m, c.length - m)
        ys = jax.random.uniform(jax.random.fold_in(rng, 1), (h,), minval=m, maxval=c.width - m)
        return jnp.stack([ends, ys], axis=1)

    def reset(self, rng: jax.Array) -> State:
        c = self.config
        k_robot, k_h, k_hg, k_goal, k_next = jax.random.split(rng, 5)
        robot = jnp.asarray([0.8, c.width / 2]) + jax.random.uniform(
            k_robot, (2,), minval=-0.2, maxval=0.2)
        # humans on distinct cells of a grid (no overlap at the start), away from the robot
        cell = 4 * c.human_radius
        nx, ny = int(c.length // cell), int(c.width // cell)
        centres = jnp.stack(jnp.meshgrid((jnp.arange(nx) + 0.5) * (c.length / nx),
                                         (jnp.arange(ny) + 0.5) * (c.width / ny)),
                            -1).reshape(-1, 2)
        far = jnp.sqrt(((centres - robot) ** 2).sum(-1)) > 2.0
        score = jnp.where(far, jax.random.uniform(k_h, (nx * ny,)), -1.0)
        humans = centres[jnp.argsort(-score)[: c.num_humans]].astype(jnp.float32)
        p = SocialNavPipeline(
            robot=robot, robot_vel=jnp.zeros(2), gain=jnp.asarray(c.gain_init, jnp.float32),
            humans=humans, human_vel=jnp.zeros((c.num_humans, 2)),
            human_goal=self._human_targets(k_hg, c.num_humans), goal=self._sample_goal(k_goal),
            collected=jnp.zeros((), jnp.int32), rng=k_next)
        zero = jnp.zeros(())
        feats = self.features(p)
        metrics = {"goals": zero, "collisions": zero, "social_gain": p.gain}
        info = {"features": feats, "true_reward": zero, "termination": zero,
                "social_gain": p.gain, "goal_collected": zero, "human_contacts": zero,
                "wall_contact": zero}
        return State(pipeline_state=p, obs=self.observation(p), reward=zero, done=zero,
                     metrics=metrics, info=info)

    # ------------------------------------------------------------------------------------------
    def _gaps(self, p):
        """Surface distances robot-human ``[H]``."""
        c = self.config
        d = jnp.sqrt(((p.humans - p.robot) ** 2).sum(-1) + 1e-12)
        return d - c.robot_radius - c.human_radius

    def features(self, p) -> jax.Array:
        goal_d = jnp.sqrt(((p.goal - p.robot) ** 2).sum())
        gaps = self._gaps(p)
        human_d = jnp.maximum(gaps.min(), 0.0) if self.config.num_humans else jnp.asarray(
            self.config.length)
        return jnp.stack([goal_d, human_d, jnp.sqrt((p.robot_vel**2).sum())]).astype(jnp.float32)

    def lidar(self, p):
        c = self.config
        circles = jnp.concatenate([p.humans, p.goal[None]], axis=0)
        radii = jnp.concatenate([jnp.full((c.num_humans,), c.human_radius),
                                 jnp.asarray([c.goal_radius])])
        kinds = jnp.concatenate([jnp.full((c.num_humans,), HUMAN), jnp.asarray([GOAL])])
        return ray_hits(p.robot, self._rays, jnp.zeros(2), jnp.asarray([c.length, c.width]),
                        circles, radii, kinds, c.ray_range)

    def observation(self, p) -> jax.Array:
        c = self.config
        dist, kind = self.lidar(p)
        onehot = jax.nn.one_hot(kind, 3) * (kind >= 0)[:, None]
        rays = jnp.concatenate([(dist / c.ray_range)[:, None], onehot], axis=1).ravel()
        return jnp.concatenate([(p.goal - p.robot) / c.length, p.robot_vel / c.robot_speed,
                                (p.gain / c.gain_max)[None], rays]).astype(jnp.float32)

    def step(self, state: State, action: jax.Array) -> State:
        c = self.config
        p = state.pipeline_state
        a = jnp.clip(action, -1.0, 1.0)
        h = c.num_humans
        hr = jnp.full((h,), c.human_radius)

        # humans: social force model
        def human_accel(i):
            pos, vel = p.humans[i], p.human_vel[i]
            to_goal = p.human_goal[i] - pos
            e = to_goal / (jnp.sqrt((to_goal**2).sum()) + 1e-9)
            drive = (c.human_speed * e - vel) / c.human_tau
            others = jnp.where((jnp.arange(h) == i)[:, None], pos + 1e3, p.humans)
            rep = social_force(pos, c.human_radius, others, hr, c.social_a, c.social_b)
            rep_robot = social_force(pos, c.human_radius, p.robot[None],
                                     jnp.asarray([c.robot_radius]), c.social_a, c.social_b)
            walls = wall_force(pos, c.human_radius, c.length, c.width, c.wall_a, c.wall_b)
            return drive + rep + rep_robot + walls

        acc = jax.vmap(human_accel)(jnp.arange(h)) if h else jnp.zeros((0, 2))
        hv = p.human_vel + c.dt * acc
        speed = jnp.sqrt((hv**2).sum(-1, keepdims=True) + 1e-12)
        hv = hv * jnp.minimum(1.0, 1.3 * c.human_speed / speed)
        hp = jnp.clip(p.humans + c.dt * hv, c.human_radius, jnp.asarray(
            [c.length - c.human_radius, c.width - c.human_radius]))
        arrived = jnp.sqrt(((p.human_goal - hp) ** 2).sum(-1)) < 0.5
        flipped = p.human_goal.at[:, 0].set(c.length - p.human_goal[:, 0])
        hg = jnp.where(arrived[:, None], flipped, p.human_goal)

        # robot: command plus gain x the social force it feels
        gain = jnp.clip(p.gain + a[2] * c.gain_rate * c.dt, 0.0, c.gain_max)
        force = wall_force(p.robot, c.robot_radius, c.length, c.width, c.wall_a, c.wall_b)
        if h:
            force = force + social_force(p.robot, c.robot_radius, p.humans, hr, c.social_a,
                                         c.social_b)
        vel = c.robot_speed * a[:2] + gain * force * c.dt
        vmax = 1.5 * c.robot_speed
        vel = vel * jnp.minimum(1.0, vmax / jnp.sqrt((vel**2).sum() + 1e-12))
        raw = p.robot + c.dt * vel
        lo = jnp.full(2, c.robot_radius)
        hi = jnp.asarray([c.length - c.robot_radius, c.width - c.robot_radius])
        robot = jnp.clip(raw, lo, hi)
        wall_hit = jnp.any(raw != robot)
        vel = (robot - p.robot) / c.dt

        # goals
        old_d = jnp.sqrt(((p.goal - p.robot) ** 2).sum())
        new_d = jnp.sqrt(((p.goal - robot) ** 2).sum())
        got = new_d < c.goal_radius + c.robot_radius
        rng, k_goal = jax.random.split(p.rng)
        goal = jnp.where(got, self._sample_goal(k_goal), p.goal)
        collected = p.collected + got.astype(jnp.int32)
        q = SocialNavPipeline(robot=robot, robot_vel=vel, gain=gain, humans=hp, human_vel=hv,
                              human_goal=hg, goal=goal, collected=collected, rng=rng)

        gaps = self._gaps(q)
        collisions = (gaps < 0).sum().astype(jnp.float32)
        intrusion = jnp.clip((c.personal_space - gaps) / c.personal_space, 0.0, 1.0).sum()
        # progress is measured to the star chased this step (no jump when a new one spawns)
        reward = (c.progress_weight * (old_d - new_d) + c.goal_reward * got
                  - c.collision_cost * collisions - c.wall_cost * wall_hit
                  - c.intrusion_cost * intrusion - c.time_cost)
        done = (collected >= c.num_goals).astype(jnp.float32)
        feats = self.features(q)
        metrics = {**state.metrics, "goals": collected.astype(jnp.float32),
                   "collisions": state.metrics["collisions"] + collisions, "social_gain": gain}
        info = {**state.info, "features": feats, "true_reward": reward.astype(jnp.float32),
                "termination": done, "social_gain": gain,
                "goal_collected": got.astype(jnp.float32), "human_contacts": collisions,
                "wall_contact": wall_hit.astype(jnp.float32)}
        return state.replace(pipeline_state=q, obs=self.observation(q),
                             reward=reward.astype(jnp.float32), done=done, metrics=metrics,
                             info=info)
