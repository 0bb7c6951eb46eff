"""TrainConfig.from_settings, the one place a run's settings become its config, and the command
line's path to it: every run option is declared with its config path, none is mapped by hand."""

import pytest

from predilect_jax.cli.parser import build_parser
from predilect_jax.cli.run_options import RUN_SETTINGS, run_settings
from predilect_jax.config import ConfigError, TrainConfig


def test_settings_go_to_their_paths():
    cfg = TrainConfig.from_settings("reacher", "smoke", {
        "total_steps": 4096, "pref.highlight_length": 3, "ppo.num_envs": 8,
        "env.ls_iterations": 4, "alpha_plus": 0.5, "explain_features": "paper"},
        method="predilect", queries=20)
    assert cfg.total_steps == 4096 and cfg.pref.highlight_length == 3
    assert cfg.ppo.num_envs == 8 and dict(cfg.env_overrides)["ls_iterations"] == 4
    assert cfg.alpha_plus == 0.5 and cfg.alpha_minus == TrainConfig().alpha_minus
    assert cfg.explain_features == ("fingertip_distance",) and cfg.method == "predilect"
    assert cfg.queries == 20


def test_defaults_queries_and_chunks():
    cfg = TrainConfig.from_settings("reacher", "paper", {})
    assert cfg.queries == min(400, cfg.pref.max_queries)
    assert cfg.num_chunks in range(18, 23)  # about 20 progress points a run
    given = TrainConfig.from_settings("reacher", "paper", {"updates_per_chunk": 7})
    assert given.updates_per_chunk == 7


@pytest.mark.parametrize("settings, message", [
    ({"pref.no_such_field": 1}, "'pref.no_such_field' is not a setting of PrefConfig"),
    ({"steps": 10}, "'steps' is not a setting of TrainConfig"),
    ({"total_steps.x": 1}, "'total_steps.x' is not a setting of TrainConfig"),
    ({"env.ls_iterations": 4}, "social_nav is not an MJX env"),
    ({"pref.highlight_length": 0}, "highlight_length"),
    ({"alpha_plus": -1.0}, "alpha_plus = -1.0: must be finite and >= 0"),
])
def test_bad_settings_are_one_config_error(settings, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(".", r"\.")):
        TrainConfig.from_settings("social_nav" if "env." in next(iter(settings)) else "reacher",
                                  "smoke", settings)


def test_a_budget_over_the_buffer_names_the_flag_that_raises_it():
    with pytest.raises(ConfigError, match="raise it with --max-queries"):
        TrainConfig.from_settings("reacher", "smoke", {"pref.max_queries": 50}, queries=60)


def test_every_run_option_names_a_real_config_path():
    build_parser()
    assert len(RUN_SETTINGS) >= 19
    base = TrainConfig.from_preset("halfcheetah", "smoke")
    for dest, path in RUN_SETTINGS.items():
        head, _, rest = path.partition(".")
        if head == "env":
            continue  # env config fields: checked by the env (ls_iterations above)
        part = getattr(base, head)  # AttributeError: a path that names nothing
        if rest:
            getattr(part, rest)


def test_short_and_generated_flags_reach_one_setting_and_the_short_one_wins():
    p = build_parser()
    args = p.parse_args(["sweep", "--pref.highlight-length", "7"])
    assert run_settings(args)["pref.highlight_length"] == 7
    args = p.parse_args(["sweep", "--pref.highlight-length", "7", "--highlight-length", "3"])
    assert run_settings(args)["pref.highlight_length"] == 3
    args = p.parse_args(["sweep", "--explainer", "threshold", "--steps", "2048"])
    assert run_settings(args)["explainer_mode"] == "threshold"
    assert run_settings(args)["total_steps"] == 2048
