"""The CLI: a tiny end-to-end run and one-line errors for bad values."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from predilect_jax.cli.main import main


@pytest.mark.slow
def test_train_smoke_run_writes_a_sweep_folder_that_plot_reads(tmp_path, capsys):
    rc = main(["train", "--env", "target", "--steps", "2048", "--seeds", "2", "--out",
               str(tmp_path), "--quiet"])
    assert rc == 0
    (run,) = list(tmp_path.iterdir())
    meta = json.loads((run / "sweep.json").read_text())
    assert meta["train"]["env"] == "target" and meta["env"] == "target"
    assert [(g["method"], g["seed"]) for g in meta["grid"]] == [("ppo-true", 0), ("ppo-true", 1)]
    updates = meta["steps_per_run"] // (16 * 16)
    for seed in (0, 1):
        rows = list(csv.DictReader(open(run / "runs" / f"ppo-true-q0-s{seed}" / "metrics.csv")))
        assert len(rows) == updates
        assert {"env_steps", "episode_return", "policy_loss", "value_loss"} <= set(rows[0])
    (row,) = json.loads((run / "summary.json").read_text())
    assert row["method"] == "ppo-true" and len(row["final_return_per_seed"]) == 2
    assert f"mean final true return {row['final_return_mean']:.2f} over 2 seed(s)" in (
        capsys.readouterr().out)
    assert main(["plot", str(run)]) == 0
    assert (run / "plots" / "curves.png").is_file()


@pytest.mark.slow
def test_train_baseline_spends_the_budget(tmp_path):
    rc = main(["train", "--env", "target", "--method", "baseline", "--queries", "30",
               "--steps", "4096", "--out", str(tmp_path), "--quiet"])
    assert rc == 0
    (run,) = list(tmp_path.iterdir())
    rows = list(csv.DictReader(open(run / "runs" / "baseline-q30-s0" / "metrics.csv")))
    assert int(float(rows[-1]["queries_used"])) == 30
    assert {"reward_accuracy", "reward_correlation", "learned_return"} <= set(rows[0])
    (row,) = json.loads((run / "summary.json").read_text())
    assert row["queries"] == 30


@pytest.mark.parametrize("argv,expected", [
    (["train", "--env", "pong"], "--env 'pong' is unknown; allowed: halfcheetah, reacher, social_nav, target, walker2d"),
    (["train", "--steps", "-5"], "--steps = -5: must be a positive integer"),
    (["train", "--preset", "fast"], "--preset 'fast' is unknown; allowed: paper, paper-literal, paper-no-explore, smoke"),
    (["train", "--highlight-form", "soft"], "unknown highlight form 'soft'; allowed: paper, bounded, bounded-scaled"),
    (["train", "--explainer", "gpt"], "unknown explainer mode 'gpt'; allowed: threshold, comparative, oracle"),
    (["train", "--method", "magic"], "--method 'magic' is unknown; allowed: ppo-true, baseline"),
    (["train", "--error-rate", "1.5"], "--error-rate = 1.5: must be a finite number in [0, 1]"),
    (["train", "--seeds", "0"], "--seeds = 0: must be a positive integer"),
    (["train", "--actor-out-scale", "-1"], "--actor-out-scale = -1: must be a finite number in (0, inf]"),
    (["train", "--env", "social_nav", "--ls-iterations", "4"],
     "--ls-iterations 4: social_nav is not an MJX env; allowed with: halfcheetah, reacher, walker2d"),
    (["train", "--ls-iterations", "-1"], "--ls-iterations = '-1': must be an integer in [0, 1000]"),
    (["train", "--steps", "100000000000000000000"],
     "--steps = 100000000000000000000: must be an integer in [1, 2147483647]"),
    (["train", "--alpha-plus", "inf"], "--alpha-plus = inf: must be a finite number in [0, inf]"),
    (["train", "--alpha-minus", "-0.5"], "--alpha-minus = -0.5: must be a finite number in [0, inf]"),
    (["train", "--error-rate", "nan"], "--error-rate = nan: must be a finite number in [0, 1]"),
    (["train", "--highlight-lambda", "0"], "--highlight-lambda = 0: must be a finite number in (0, 1]"),
    (["sweep", "--time-limit", "nan"], "--time-limit = nan: must be a finite number in (0, inf]"),
    (["sweep", "--time-limit", "-1"], "--time-limit = -1: must be a finite number in (0, inf]"),
    (["feedback", "serve", "--port", "70000"], "--port = '70000': must be an integer in [1, 65535]"),
    (["train", "--out", "pyproject.toml"], "--out 'pyproject.toml': exists and is not a folder"),
    (["plot", "experiments/results/social_nav-h2-confirm", "--out", "pyproject.toml"],
     "--out 'pyproject.toml': exists and is not a folder"),
])
def test_bad_values_give_one_line_errors(argv, expected):
    out = subprocess.run([sys.executable, "-m", "predilect_jax.cli", *argv],
                         capture_output=True, text=True, timeout=120,
                         cwd=Path(__file__).resolve().parents[1])  # the paths below are relative
    assert out.returncode == 2
    lines = [l for l in out.stderr.splitlines() if l.strip()]
    assert len(lines) == 1, out.stderr
    assert expected in lines[0]


def test_reward_options_reach_the_config():
    from predilect_jax.cli.parser import build_parser
    from predilect_jax.cli.commands import run_config

    args = build_parser().parse_args(["sweep", "--env", "reacher", "--session-interval",
                                      "100000", "--ensemble", "3"])
    cfg = run_config(args, "baseline", 400)
    assert cfg.pref.session_interval == 100_000 and cfg.pref.ensemble == 3
    other = run_config(build_parser().parse_args(
        ["sweep", "--env", "reacher", "--actor-out-scale", "0.01", "--reward-input", "obs"]),
        "baseline", 400)
    assert other.ppo.actor_out_scale == 0.01 and other.pref.reward_input == "obs"
    assert cfg.pref.reward_obs_norm is True  # the default
    raw = run_config(build_parser().parse_args(
        ["sweep", "--env", "reacher", "--no-reward-obs-norm"]), "baseline", 400)
    assert raw.pref.reward_obs_norm is False
    # sessions now spread over the whole run: 10 sessions, the last after 900k steps
    updates = [u for u, _ in cfg.session_schedule()]
    assert len(updates) == 10 and updates[-1] * cfg.ppo.batch_size >= 900_000
    default = run_config(build_parser().parse_args(["sweep", "--env", "reacher"]),
                           "baseline", 400)
    assert [u for u, _ in default.session_schedule()][-1] * default.ppo.batch_size < 200_000
    assert dict(default.env_overrides)["ls_iterations"] == 4  # the presets' cap
    own = run_config(build_parser().parse_args(
        ["sweep", "--env", "reacher", "--ls-iterations", "0"]), "baseline", 400)
    assert dict(own.env_overrides)["ls_iterations"] == 0  # the model's own
    import envs

    assert envs.make("reacher", **dict(own.env_overrides)).mj_model.opt.ls_iterations == 50
    capped = run_config(build_parser().parse_args(
        ["sweep", "--env", "halfcheetah", "--ls-iterations", "8"]), "baseline", 400)
    assert dict(capped.env_overrides)["ls_iterations"] == 8


def test_provenance_names_the_code_that_ran(tmp_path):
    """The source digest is the same for a byte-identical copy of the code, differs after a
    one-character edit, and is recorded with the git state in every run's environment."""
    import shutil

    from predilect_jax.runs import results

    for name in ("same", "edited"):
        for d in results.SOURCE_DIRS:
            shutil.copytree(results._PACKAGE_ROOT / d, tmp_path / name / d,
                            ignore=shutil.ignore_patterns("__pycache__"))
    target = tmp_path / "edited" / "envs" / "target.py"
    target.write_text(target.read_text() + "#")  # a one-character edit
    here = results.source_digest()
    assert results.source_digest(tmp_path / "same") == here
    assert results.source_digest(tmp_path / "edited") != here
    env = results.environment_info()
    assert env["source_sha256"] == here and len(here) == 64
    assert env["git_dirty"] in (True, False, None)


def test_explain_features_all_paper_and_names():
    from predilect_jax.cli.argtypes import UsageError
    from predilect_jax.cli.parser import build_parser
    from predilect_jax.cli.commands import run_config

    def feats(*opt):
        args = build_parser().parse_args(["sweep", "--env", "reacher", *opt])
        return run_config(args, "predilect", 200).explain_features

    assert feats() is None and feats("--explain-features", "all") is None
    assert feats("--explain-features", "paper") == ("fingertip_distance",)
    assert feats("--explain-features", "control_effort") == ("control_effort",)
    with pytest.raises(UsageError, match="unknown feature 'speed'; allowed: fingertip_distance"):
        feats("--explain-features", "speed")


@pytest.mark.slow
def test_compare_runs_both_methods_and_prints_them_side_by_side(tmp_path, capsys):
    rc = main(["compare", "--env", "target", "--steps", "2048", "--seeds", "2", "--queries", "10",
               "--out", str(tmp_path), "--quiet"])
    assert rc == 0
    (folder,) = list(tmp_path.iterdir())
    summary = json.loads((folder / "summary.json").read_text())
    assert sorted((r["method"], r["queries"], r["seeds"]) for r in summary) == [
        ("baseline", 10, 2), ("baseline", 20, 2), ("predilect", 10, 2)]  # --baseline-at 1,2
    rows = {(r["method"], r["queries"]): r for r in summary}
    out = capsys.readouterr().out.strip().splitlines()
    side, mult = out[-2], out[-1]
    p, b = rows[("predilect", 10)]["final_return_mean"], rows[("baseline", 10)]["final_return_mean"]
    assert side.startswith(f"PREDILECT {p:.2f} ± ") and f"vs baseline {b:.2f} ± " in side
    assert f"difference {p - b:+.2f}" in side and "(10 queries, 2 seeds)" in side
    assert mult.startswith("predilect at 10 queries is worth ") and "95% interval [" in mult
    assert "over 2 seeds paired (baseline budgets 10, 20)" in mult


@pytest.mark.slow
def test_compare_without_the_multiplier_runs_one_budget(tmp_path, capsys):
    rc = main(["compare", "--env", "target", "--preset", "smoke", "--seeds", "1", "--queries",
               "10", "--no-multiplier", "--out", str(tmp_path), "--quiet"])
    assert rc == 0
    (folder,) = list(tmp_path.iterdir())
    summary = json.loads((folder / "summary.json").read_text())
    assert sorted((r["method"], r["queries"]) for r in summary) == [
        ("baseline", 10), ("predilect", 10)]
    assert "worth" not in capsys.readouterr().out


def test_compare_line_says_which_way_and_whether_the_intervals_part():
    from predilect_jax.cli.compare import compare_line

    row = lambda m, ci: {"final_return_mean": m, "final_return_ci95": ci, "queries": 200,  # noqa: E731
                         "seeds": 5}
    assert "PREDILECT higher, the 95% intervals apart" in compare_line(row(10, 1), row(5, 1))
    assert "PREDILECT lower, the 95% intervals apart" in compare_line(row(-10, 1), row(5, 1))
    assert "the 95% intervals overlap" in compare_line(row(6, 1), row(5, 1))
    assert "difference -15.00" in compare_line(row(-10, 1), row(5, 1))
    assert "one seed, no intervals" in compare_line(row(6, None), row(5, None))
