"""The options of a run (``train``, ``sweep``, ``compare``): each one a setting of the run's
config, declared with its path in ``TrainConfig`` (``TrainConfig.from_settings``), plus every
field of ``PPOConfig`` and ``PrefConfig`` as a generated ``--ppo.*`` / ``--pref.*`` flag."""

from __future__ import annotations

import argparse

from predilect_jax.cli.argtypes import (_MAX_STEPS, _csv, _float, _int, _nonnegative_int,
                                    _positive_int, _sizes)
from predilect_jax.config import env_names

# dest of a run option -> its path in TrainConfig (TrainConfig.from_settings), filled as the
# options are declared; the generated --ppo.* / --pref.* flags' dests are their paths already
RUN_SETTINGS: dict[str, str] = {}


def _setting(t, flag: str, path: str, **kw) -> None:
    """Declares run option ``flag`` as the setting at ``path`` of the run's config."""
    action = t.add_argument(flag, **kw)
    RUN_SETTINGS[action.dest] = path


def run_settings(args) -> dict[str, object]:
    """``{path: value}`` of every run setting ``args`` gives (TrainConfig.from_settings): the
    generated ``--ppo.*`` / ``--pref.*`` flags, then the short flags, which win when both are
    given."""
    from predilect_jax.config.fields import config_fields

    out = {f.dest: getattr(args, f.dest) for f in config_fields()
           if getattr(args, f.dest, None) is not None}
    for dest, path in RUN_SETTINGS.items():
        if getattr(args, dest, None) is not None:
            out[path] = getattr(args, dest)
    if getattr(args, "env_kwargs", None):  # an env's own settings, by its config's field names
        from predilect_jax.cli.argtypes import UsageError
        from predilect_jax.config import ConfigError
        from predilect_jax.config.external import parse_kwargs

        try:
            out.update({f"env.{k}": v for k, v in parse_kwargs(args.env_kwargs).items()})
        except ConfigError as e:
            raise UsageError(str(e)) from None
    return out


def setting_flag(path: str) -> str:
    """The short flag of the run setting at ``path`` (for messages), else its generated one."""
    dest = next((d for d, p in RUN_SETTINGS.items() if p == path), path)
    return "--" + dest.replace("_", "-")


def _preset_defaults(env: str, preset: str) -> dict[str, object]:
    """``{"ppo.FIELD": value, "pref.FIELD": value}`` of ``preset`` for ``env`` (empty where the
    preset has no entry for it)."""
    import dataclasses

    from predilect_jax.config import ConfigError
    from predilect_jax.config.presets import get

    try:
        p = get(preset, env)
    except ConfigError:
        return {}
    return {f"{part}.{k}": v for part, cfg in (("ppo", p.ppo), ("pref", p.pref))
            for k, v in dataclasses.asdict(cfg).items()}


def _add_config_flags(t, env: str, preset: str) -> None:
    """Every field of PPOConfig and PrefConfig as ``--ppo.FIELD`` / ``--pref.FIELD``, its help
    from the field's docstring and its default under the command's default env and preset;
    each overrides the preset (a short flag such as --num-envs, given too, wins). A field with
    a short flag is accepted under both names and listed once, under its short flag."""
    from predilect_jax.config.fields import config_fields

    short = {path: flag for flag, path in RUN_SETTINGS.items()}
    defaults = _preset_defaults(env, preset)
    g = t.add_argument_group(
        f"every PPO and preference-learning setting (default: the preset's; shown for --env "
        f"{env} --preset {preset}; a setting with a short flag above is listed there only)")
    for f in config_fields():
        value = defaults.get(f.dest, f.default)
        if isinstance(value, list):
            value = tuple(value)
        default = (f"default with --env {env} --preset {preset}: {value!r}; the code's: "
                   f"{f.default!r}" if value != f.default else f"default: {value!r}")
        text = argparse.SUPPRESS if f.dest in short else f"{f.doc} ({default})".replace("%", "%%")
        kw = dict(dest=f.dest, default=None, help=text)
        if f.kind is bool:
            g.add_argument(f.flag, action=argparse.BooleanOptionalAction, **kw)
        else:
            kind = {int: _int, float: _float, tuple: _sizes}.get(f.kind)
            g.add_argument(f.flag, type=kind(f.flag) if kind else str,
                           metavar=f.kind.__name__.upper() if f.kind is not tuple else "SIZES",
                           **kw)


def _add_run_options(t, multi: bool, preset: str | None = None, seeds: int | None = None,
                     env: str = "reacher", plots: bool = True) -> None:
    """Options shared by ``train``, ``sweep`` and ``compare`` (``plots``: the command draws
    the folder's plots at its end, and takes ``--no-plot``)."""
    preset = preset or ("paper" if multi else "smoke")
    t.add_argument("--env", default=env, help=f"environment: {', '.join(env_names())} "
                                              f"or pkg.module:ClassName (default: {env})")
    t.add_argument("--env-kwargs", default=None, metavar="KEY=VALUE,...",
                   help="settings of the env's config, e.g. episode_length=200,gain=0.5 (an "
                        "env of your own: pkg.module:ClassName; docs/your-own-env.md)")
    t.add_argument("--preset", default=preset,
                   help=f"paper | paper-literal | smoke (default: {preset})")
    _setting(t, "--steps", "total_steps", type=_positive_int("--steps", _MAX_STEPS), default=None,
                   help="env steps per run (default: the preset's)")
    _setting(t, "--error-rate", "error_rate", type=_float("--error-rate", 0.0, 1.0), default=0.1,
                   help="simulated teacher's error rate, in [0, 1] (default: 0.1)")
    _setting(t, "--explainer-noise", "explainer_noise", default="none",
                   help="simulated explainer noise: none | llm (the paper's Table 4 rates)")
    _setting(t, "--alpha-plus", "alpha_plus", type=_float("--alpha-plus", 0.0), default=None, help="weight of L+ (predilect, llm-only)")
    _setting(t, "--alpha-minus", "alpha_minus", type=_float("--alpha-minus", 0.0), default=None, help="weight of L- (predilect, llm-only)")
    _setting(t, "--highlight-lambda", "highlight_lambda", type=_float("--highlight-lambda", 0.0, 1.0, lo_open=True),
                   default=None, help="highlight window discount")
    _setting(t, "--highlight-form", "highlight_form", default=None,
                   help="form of L+ and L-: paper (eq. 7 as printed), bounded (window against "
                        "its segment, softplus), bounded-scaled (the same on the preference "
                        "term's logit scale); docs/design.md")
    _setting(t, "--explainer", "explainer_mode", default=None,
                   help="simulated explainer: threshold (the paper's), comparative (what "
                        "separates the two segments), oracle (windows on the true reward)")
    _setting(t, "--highlight-length", "pref.highlight_length", type=_positive_int("--highlight-length", 1_000_000),
                   default=None,
                   help="highlight window length L (steps)")
    t.add_argument("--seeds", type=_positive_int("--seeds", 10_000),
                   default=seeds or (5 if multi else 1),
                   help="number of seeds, run together as one vmapped program")
    t.add_argument("--seed", type=int, default=0, help="first seed")
    _setting(t, "--num-envs", "ppo.num_envs", type=_positive_int("--num-envs", 1 << 20), default=None,
                   help="parallel envs per run (default: the preset's)")
    _setting(t, "--chunk", "updates_per_chunk", type=_positive_int("--chunk", 1 << 20), default=None,
                   help="PPO updates per compiled chunk (progress is drawn between chunks)")
    _setting(t, "--explain-features", "explain_features", type=_csv(str, "--explain-features"), default=None,
                   help="env features the simulated explainer may mention, comma-separated, "
                        "'paper' for the paper's or 'all' (default: all)")
    _setting(t, "--max-queries", "pref.max_queries", type=_positive_int("--max-queries", 1_000_000),
                   default=None,
                   help="size of the query buffer, the largest allowed budget (default: the "
                        "preset's)")
    _setting(t, "--session-interval", "pref.session_interval", type=_positive_int("--session-interval", _MAX_STEPS),
                   default=None,
                   help="env steps between feedback sessions (default: the preset's: 20k, the "
                        "paper's, or 5k on target; the budget is spread over 10 sessions)")
    _setting(t, "--ensemble", "pref.ensemble", type=_positive_int("--ensemble", 64), default=None,
                   help="reward-model ensemble members (default: the preset's, 1); an "
                        "ensemble lets `feedback queries --select disagreement` pick pairs")
    _setting(t, "--actor-out-scale", "ppo.actor_out_scale", type=_float("--actor-out-scale", 0.0, lo_open=True),
                   default=None, metavar="S",
                   help="scale of the policy output layer's initial weights (default 1: "
                        "flax's init; 0.01 starts with action means near 0, like SB3)")
    # the choices are config.REWARD_INPUTS, spelled out so that building the parser imports no jax
    _setting(t, "--reward-input", "pref.reward_input", choices=("obs-action", "obs"), default=None,
                   help="what the reward model sees (default: obs-action, the paper's)")
    _setting(t, "--reward-obs-norm", "pref.reward_obs_norm", action=argparse.BooleanOptionalAction, default=None,
                   help="standardise the reward model's observations by the mean and std of "
                        "the labelled segments, renewed at every session (default: on; "
                        "--no-reward-obs-norm feeds them raw)")
    _setting(t, "--physics", "env.physics", choices=("jax", "warp"), default=None,
             help="MJX envs: what steps the physics: jax (MJX in JAX, the default) or warp "
                  "(MuJoCo Warp, GPU only; needs the warp extra: pip install -e '.[warp]'); "
                  "docs/benchmarks.md")
    _setting(t, "--ls-iterations", "env.ls_iterations",
             type=_nonnegative_int("--ls-iterations", 1000), default=None, metavar="N",
             help="MJX envs: cap the solver's line search at N iterations per solver "
                  "iteration (default: the preset's, 4; 0: the model's own, 50); the cap makes "
                  "a vmapped HalfCheetah grid 2.5x faster on a GPU and changes its rollouts "
                  "less than a 1e-6 nudge of the initial state does (docs/benchmarks.md)")
    t.add_argument("--out", default="runs", help="parent folder of the run folder")
    t.add_argument("--quiet", action="store_true", help="no progress display")
    if plots:
        t.add_argument("--no-plot", action="store_true",
                       help="do not draw the folder's plots at the end (FOLDER/plots/; "
                            "`predilect plot FOLDER` draws them later)")
    t.add_argument("--tensorboard", action="store_true",
                   help="also write each run's metrics as TensorBoard event files "
                        "(runs/RUN/tensorboard/; needs tensorboardX); metrics.csv and "
                        "metrics.jsonl are always written")
    _add_config_flags(t, env, preset)
