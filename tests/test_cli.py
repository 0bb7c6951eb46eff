"""The CLI: a tiny end-to-end run and one-line errors for bad values."""

import csv
import json
import subprocess
import sys

import pytest

from predilect_jax.cli import main


def test_train_smoke_run_writes_run_folder(tmp_path, capsys):
    rc = main(["train", "--env", "target", "--steps", "2048", "--seeds", "2", "--out",
               str(tmp_path), "--quiet"])
    assert rc == 0
    (run,) = list(tmp_path.iterdir())
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["train"]["env"] == "target" and cfg["seeds"] == [0, 1]
    rows = list(csv.DictReader(open(run / "metrics.csv")))
    updates = cfg["env_steps_per_run"] // (16 * 16)
    assert len(rows) == 2 * updates
    assert {"env_steps", "episode_return", "policy_loss", "value_loss"} <= set(rows[0])
    summary = json.loads((run / "summary.json").read_text())
    assert summary["env_steps"] == cfg["env_steps_per_run"] and len(summary["final_return_per_seed"]) == 2
    assert "mean final true return" in capsys.readouterr().out


def test_train_baseline_spends_the_budget(tmp_path):
    rc = main(["train", "--env", "target", "--method", "baseline", "--queries", "30",
               "--steps", "4096", "--out", str(tmp_path), "--quiet"])
    assert rc == 0
    (run,) = list(tmp_path.iterdir())
    rows = list(csv.DictReader(open(run / "metrics.csv")))
    assert int(rows[-1]["queries_used"]) == 30
    assert {"reward_accuracy", "reward_correlation", "learned_return"} <= set(rows[0])
    assert json.loads((run / "summary.json").read_text())["queries"] == 30


@pytest.mark.parametrize("argv,expected", [
    (["train", "--env", "pong"], "--env 'pong' is unknown; allowed: halfcheetah, reacher, social_nav, target, walker2d"),
    (["train", "--steps", "-5"], "--steps = -5: must be a positive integer"),
    (["train", "--preset", "fast"], "--preset 'fast' is unknown; allowed: paper, paper-literal, smoke"),
    (["train", "--highlight-form", "soft"], "unknown highlight form 'soft'; allowed: paper, bounded, bounded-scaled"),
    (["train", "--explainer", "gpt"], "unknown explainer mode 'gpt'; allowed: threshold, comparative, oracle"),
    (["train", "--method", "magic"], "--method 'magic' is unknown; allowed: ppo-true, baseline"),
    (["train", "--error-rate", "1.5"], "error_rate = 1.5: must be in [0, 1]"),
    (["train", "--seeds", "0"], "--seeds = 0: must be a positive integer"),
    (["train", "--actor-out-scale", "-1"], "ppo.actor_out_scale = -1.0: must be > 0"),
    (["train", "--env", "social_nav", "--ls-iterations", "4"],
     "--ls-iterations 4: social_nav is not an MJX env; allowed with: halfcheetah, reacher, walker2d"),
    (["train", "--ls-iterations", "0"], "--ls-iterations = 0: must be a positive integer"),
])
def test_bad_values_give_one_line_errors(argv, expected):
    out = subprocess.run([sys.executable, "-m", "predilect_jax.cli", *argv],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    lines = [l for l in out.stderr.splitlines() if l.strip()]
    assert len(lines) == 1, out.stderr
    assert expected in lines[0]


def test_reward_options_reach_the_config():
    from predilect_jax.cli import build_config, build_parser

    args = build_parser().parse_args(["sweep", "--env", "reacher", "--session-interval",
                                      "100000", "--ensemble", "3"])
    cfg = build_config(args, "baseline", 400)
    assert cfg.pref.session_interval == 100_000 and cfg.pref.ensemble == 3
    other = build_config(build_parser().parse_args(
        ["sweep", "--env", "reacher", "--actor-out-scale", "0.01", "--reward-input", "obs"]),
        "baseline", 400)
    assert other.ppo.actor_out_scale == 0.01 and other.pref.reward_input == "obs"
    assert cfg.pref.reward_obs_norm is True  # the default
    raw = build_config(build_parser().parse_args(
        ["sweep", "--env", "reacher", "--no-reward-obs-norm"]), "baseline", 400)
    assert raw.pref.reward_obs_norm is False
    # sessions now spread over the whole run: 10 sessions, the last after 900k steps
    updates = [u for u, _ in cfg.session_schedule()]
    assert len(updates) == 10 and updates[-1] * cfg.ppo.batch_size >= 900_000
    default = build_config(build_parser().parse_args(["sweep", "--env", "reacher"]),
                           "baseline", 400)
    assert [u for u, _ in default.session_schedule()][-1] * default.ppo.batch_size < 200_000
    assert default.env_overrides == ()  # the model's line-search cap unless asked
    capped = build_config(build_parser().parse_args(
        ["sweep", "--env", "halfcheetah", "--ls-iterations", "4"]), "baseline", 400)
    assert dict(capped.env_overrides)["ls_iterations"] == 4


def test_provenance_names_the_code_that_ran(tmp_path):
    """The source digest is the same for a byte-identical copy of the code, differs after a
    one-character edit, and is recorded with the git state in every run's environment."""
    import shutil

    from predilect_jax import results

    for name in ("same", "edited"):
        for d in results.SOURCE_DIRS:
            shutil.copytree(results._PACKAGE_ROOT / d, tmp_path / name / d,
                            ignore=shutil.ignore_patterns("__pycache__"))
    target = tmp_path / "edited" / "envs" / "target.py"
    target.write_text(target.read_text().replace("0.", "1.", 1))
    here = results.source_digest()
    assert results.source_digest(tmp_path / "same") == here
    assert results.source_digest(tmp_path / "edited") != here
    env = results.environment_info()
    assert env["source_sha256"] == here and len(here) == 64
    assert env["git_dirty"] in (True, False, None)
