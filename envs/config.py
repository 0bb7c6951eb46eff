"""The environments' settings and their registry, importing no jax: the fields every MJX env
shares and each env's own, with their checks (plain dataclasses: the env modules build their
physics from them); ``ConfigError``, the error of a bad setting; ``ENVS``, what is known of each
env without building it. ``predilect_jax.config`` reads env facts from here and re-exports them;
this module imports nothing of ``predilect_jax``."""

from __future__ import annotations

import dataclasses
from typing import Any


class ConfigError(ValueError):
    """A configuration value is out of range; the message names the field and what is allowed."""


def check_positive(cls_name: str, **fields: Any) -> None:
    """Raises ``ConfigError`` for the first field that is not > 0."""
    for name, value in fields.items():
        if not value > 0:
            raise ConfigError(f"{cls_name}.{name} = {value!r}: must be > 0")


PHYSICS = ("jax", "warp")  # MjxEnvConfig.physics: mjx.put_model's impl


@dataclasses.dataclass(frozen=True)
class MjxEnvConfig:
    """Fields every MJX environment shares.

    Attributes:
      episode_length: steps before truncation (applied by ``envs.wrappers.wrap``).
      reset_noise_scale: scale of the noise added to the initial state (Gym's meaning per env).
      ls_iterations: cap on the MJX solver's line-search iterations per solver iteration; 0
        keeps the model's own (brax's HalfCheetah, Walker2d and Reacher files leave MuJoCo's
        default, 50). Under vmap a batch runs as many iterations as its slowest member needs.
      physics: MJX implementation that steps the model: "jax" (MJX in JAX, every device) or
        "warp" (MuJoCo Warp's kernels called from JAX; needs the warp-lang package, built for
        GPUs: the command line refuses it elsewhere).
    """

    episode_length: int = 1000
    reset_noise_scale: float = 0.1
    ls_iterations: int = 0
    physics: str = "jax"

    def validate(self) -> None:
        check_positive(type(self).__name__, episode_length=self.episode_length)
        if not (isinstance(self.ls_iterations, int) and self.ls_iterations >= 0):
            raise ConfigError(
                f"{type(self).__name__}.ls_iterations = {self.ls_iterations!r}: must be an "
                "integer >= 0 (0 keeps the model's own)"
            )
        if self.physics not in PHYSICS:
            raise ConfigError(f"{type(self).__name__}.physics = {self.physics!r}: allowed: "
                              f"{', '.join(PHYSICS)}")
        if self.reset_noise_scale < 0:
            raise ConfigError(
                f"{type(self).__name__}.reset_noise_scale = {self.reset_noise_scale!r}: must be >= 0"
            )


@dataclasses.dataclass(frozen=True)
class ReacherConfig(MjxEnvConfig):
    """Gym's Reacher defaults."""

    episode_length: int = 50
    reset_noise_scale: float = 0.1
    reward_dist_weight: float = 1.0
    reward_control_weight: float = 1.0
    target_radius: float = 0.2


@dataclasses.dataclass(frozen=True)
class HalfCheetahConfig(MjxEnvConfig):
    """Gym's HalfCheetah defaults."""

    episode_length: int = 1000
    reset_noise_scale: float = 0.1
    forward_reward_weight: float = 1.0
    ctrl_cost_weight: float = 0.1


@dataclasses.dataclass(frozen=True)
class Walker2dConfig(MjxEnvConfig):
    """Gym's Walker2d defaults."""

    episode_length: int = 1000
    reset_noise_scale: float = 5e-3
    forward_reward_weight: float = 1.0
    ctrl_cost_weight: float = 1e-3
    healthy_reward: float = 1.0
    healthy_z_min: float = 0.8
    healthy_z_max: float = 2.0
    healthy_angle_max: float = 1.0


@dataclasses.dataclass(frozen=True)
class SocialNavConfig:
    episode_length: int = 300
    length: float = 12.0  # corridor, m
    width: float = 4.0
    num_humans: int = 3
    num_goals: int = 2
    num_rays: int = 16
    ray_range: float = 5.0
    dt: float = 0.1
    robot_radius: float = 0.3
    human_radius: float = 0.25
    goal_radius: float = 0.4
    robot_speed: float = 1.2  # m/s at full command
    human_speed: float = 1.0  # desired walking speed
    human_tau: float = 0.5  # relaxation time, s
    social_a: float = 2.0  # repulsion strength between bodies, m/s^2
    social_b: float = 0.3  # repulsion range, m
    wall_a: float = 5.0
    wall_b: float = 0.1
    gain_max: float = 2.0
    gain_rate: float = 2.0
    gain_init: float = 0.5
    personal_space: float = 0.8  # m, surface to surface
    progress_weight: float = 0.1  # 0.04 left PPO without a signal (docs/design.md)
    goal_reward: float = 0.3
    collision_cost: float = 0.05
    wall_cost: float = 0.01
    intrusion_cost: float = 0.01
    time_cost: float = 0.0005

    def validate(self) -> None:
        name = type(self).__name__
        check_positive(name, episode_length=self.episode_length, length=self.length,
                       width=self.width, num_goals=self.num_goals, num_rays=self.num_rays,
                       ray_range=self.ray_range, dt=self.dt, robot_radius=self.robot_radius,
                       human_radius=self.human_radius, goal_radius=self.goal_radius,
                       robot_speed=self.robot_speed, human_tau=self.human_tau, social_b=self.social_b, wall_b=self.wall_b,
                       gain_max=self.gain_max)
        for field in ("num_humans", "human_speed", "social_a", "wall_a", "gain_rate", "personal_space",
                      "progress_weight", "goal_reward", "collision_cost", "wall_cost",
                      "intrusion_cost", "time_cost"):
            if getattr(self, field) < 0:
                raise ConfigError(f"{name}.{field} = {getattr(self, field)!r}: must be >= 0")
        if not 0 <= self.gain_init <= self.gain_max:
            raise ConfigError(f"{name}.gain_init = {self.gain_init!r}: must be in "
                              f"[0, gain_max = {self.gain_max}]")
        body = 2 * max(self.robot_radius, self.human_radius, self.goal_radius)
        if self.width <= body:
            raise ConfigError(f"{name}.width = {self.width!r}: must exceed {body} (the largest "
                              "body's diameter)")
        # humans are spawned on a grid of cells of 4 radii, one per cell, robot cell excluded
        cell = 4 * self.human_radius
        capacity = int(self.length // cell) * int(self.width // cell) - 2
        if self.num_humans > capacity:
            raise ConfigError(f"{name}.num_humans = {self.num_humans}: the corridor holds at "
                              f"most {max(capacity, 0)} humans of radius {self.human_radius}")


@dataclasses.dataclass(frozen=True)
class TargetConfig:
    episode_length: int = 10
    target_range: float = 0.5
    fail_error: float = 0.0

    def validate(self) -> None:
        check_positive("TargetConfig", episode_length=self.episode_length,
                       target_range=self.target_range)
        if self.target_range > 1.0:
            raise ConfigError(f"TargetConfig.target_range = {self.target_range!r}: must be <= 1")
        if self.fail_error < 0:
            raise ConfigError(f"TargetConfig.fail_error = {self.fail_error!r}: must be >= 0")


# --- the registry of env facts ---------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class EnvFacts:
    """What the rest of the code knows of an env without building it.

    config: its config class (defined in this module). module, cls: where its implementation
    lives (``envs.make`` imports it). features: the per-step metrics it exposes, in order;
    directions: per feature, +1 higher is better, -1 lower, 0 neither. key_event: the step
    the task is about, as (a feature name or "true_reward", "<" or ">", threshold, words):
    how often labelled segments contain one is the coverage the runs log
    (``state.event_fractions``); None: not defined.

    Declared by envs from outside the package (``predilect_jax.config.external``): words, per feature
    ``(feature, {"synonyms", "high", "low", "units"})`` for the language layer; description,
    the task as the prompt states it; thresholds, the threshold explainer's ((low per feature),
    (high per feature)); impl, the class itself; origin, where it came from (for messages)."""

    config: type
    module: str
    cls: str
    features: tuple[str, ...]
    directions: tuple[int, ...]
    key_event: tuple[str, str, float, str] | None = None
    words: tuple[tuple[str, dict], ...] = ()
    description: str | None = None
    thresholds: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    impl: type | None = None
    origin: str | None = None

    @property
    def is_mjx(self) -> bool:
        return issubclass(self.config, MjxEnvConfig)


ENVS: dict[str, EnvFacts] = {
    "target": EnvFacts(TargetConfig, "envs.target", "Target", ("target_error",), (-1,),
                       ("target_error", "<", 0.05, "an action within 0.05 of the target")),
    # closer is better; less effort is better
    "reacher": EnvFacts(ReacherConfig, "envs.reacher", "Reacher",
                        ("fingertip_distance", "control_effort"), (-1, -1),
                        ("fingertip_distance", "<", 0.02, "the fingertip within 2 cm")),
    # faster forward is better; less effort is better
    "halfcheetah": EnvFacts(HalfCheetahConfig, "envs.halfcheetah", "HalfCheetah",
                            ("x_velocity", "control_effort"), (1, -1),
                            ("x_velocity", ">", 4.0, "running faster than 4 m/s")),
    # faster; upright (a low torso means falling); less effort
    "walker2d": EnvFacts(Walker2dConfig, "envs.walker2d", "Walker2d",
                         ("x_velocity", "torso_height", "control_effort"), (1, 1, -1),
                         ("x_velocity", ">", 2.0, "walking faster than 2 m/s")),
    # closer to the star is better; farther from humans; speed: neither
    "social_nav": EnvFacts(SocialNavConfig, "envs.social_nav", "SocialNav",
                           ("goal_distance", "human_distance", "speed"), (-1, 1, 0),
                           ("true_reward", ">", 0.2, "a star collected (worth 0.3)")),
}


BUILTIN = frozenset(ENVS)  # the package's own envs; names from outside may not reuse them
# envs from outside the package: "resolve" (name -> EnvFacts or None) and "entry_points" (->
# {name: (value, package)}), set by ``predilect_jax.config.external``, which the config package
# imports; unset (this package alone), only the registered envs are known
OUTSIDE: dict[str, Any] = {}


def env_names() -> list[str]:
    """Registered environment names, with the installed entry points'
    (``predilect_jax.config.external``; read from package metadata, nothing imported). Specs
    (``pkg.module:Class``) once used are left out."""
    outside = OUTSIDE.get("entry_points", dict)()
    return sorted({*(n for n in ENVS if ":" not in n), *outside})


def is_external(name: str) -> bool:
    """Whether env ``name`` comes from outside the package (a spec, an entry point, or
    ``register_env``)."""
    return name not in BUILTIN


def env_facts(name: str) -> EnvFacts:
    """The facts of env ``name``: a registered one, or one from outside resolved now (a spec
    ``pkg.module:Class`` or an installed entry point's name, ``predilect_jax.config.external``);
    ConfigError naming the registered ones if it is unknown."""
    if name not in ENVS:
        resolve = OUTSIDE.get("resolve")
        if not isinstance(name, str) or resolve is None or resolve(name) is None:
            raise ConfigError(f"unknown env {name!r}; allowed: {', '.join(env_names())}, or "
                              "pkg.module:ClassName of your own (docs/your-own-env.md)")
    return ENVS[name]


def mjx_names() -> list[str]:
    """Registered names of the MJX environments."""
    return [n for n in env_names() if ENVS[n].is_mjx]


def require_mjx_field(name: str, field: str, option: str) -> None:
    """``require_mjx`` for an env setting ``field`` that only MJX envs have (``physics``,
    ``ls_iterations``) and env ``name``'s own config lacks; any other field is the env's to
    accept or refuse (``config.external.env_setting`` names its fields)."""
    if field in ("physics", "ls_iterations") and \
            field not in {f.name for f in dataclasses.fields(env_facts(name).config)}:
        require_mjx(name, option)


def require_mjx(name: str, option: str) -> None:
    """Raises ``ConfigError`` naming ``option`` (e.g. ``"--ls-iterations 4"``) and the MJX envs
    when ``name`` is not one: for options that only MJX envs have. An env from outside the
    package passes: its config's own fields are checked by ``TrainConfig.from_settings``."""
    if not env_facts(name).is_mjx and not is_external(name):
        raise ConfigError(f"{option}: {name} is not an MJX env; allowed with: "
                          f"{', '.join(mjx_names())}")
