"""The offline reward-learning bench and the effective query multiplier."""

from __future__ import annotations

import dataclasses
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from predilect_jax.analysis import multiplier as mult
from predilect_jax.core import segments
from predilect_jax.config import TrainConfig
from predilect_jax.analysis.reward_bench import (Pool, draw_pairs, held_out_pairs, score,
                                        train_on_pool, variant_params)
from predilect_jax.core.train import make_train


# --- multiplier ---------------------------------------------------------------------------

def test_baseline_budget_interpolates_on_log_budget():
    budgets = np.array([10, 100, 1000])
    scores = np.array([0.5, 0.7, 0.9])
    b, where = mult.baseline_budget(budgets, scores, 0.6)
    assert where == "inside" and b == pytest.approx(np.sqrt(10 * 100))  # halfway in log
    assert mult.baseline_budget(budgets, scores, 0.7) == (pytest.approx(100.0), "inside")
    assert mult.baseline_budget(budgets, scores, 0.95) == (1000.0, "above")
    assert mult.baseline_budget(budgets, scores, 0.4) == (10.0, "below")


def test_baseline_budget_uses_the_running_maximum_of_a_noisy_curve():
    # the dip at 100 must not make 0.65 "reached" only at 1000: 10 reached 0.6, 30 reached 0.7
    budgets = np.array([10, 30, 100, 1000])
    scores = np.array([0.6, 0.7, 0.55, 0.8])
    b, where = mult.baseline_budget(budgets, scores, 0.65)
    assert where == "inside" and 10 < b < 30


def test_multiplier_of_a_method_worth_twice_its_queries():
    budgets = np.array([10, 20, 40, 80])
    rng = np.random.default_rng(0)
    seeds = 30
    # score = log2(budget) + seed noise; PREDILECT at n scores what the baseline does at 2n
    noise = rng.normal(0, 0.05, seeds)
    base = np.log2(budgets)[:, None] + noise[None, :]
    pred = np.log2(2 * 20) + noise
    out = mult.multiplier_with_ci(budgets, base, pred, 20, boot=500)
    assert out["multiplier"] == pytest.approx(2.0, rel=1e-6)
    lo, hi = out["multiplier_ci95"]
    assert lo <= 2.0 <= hi and hi - lo < 0.1  # paired: the shared noise cancels
    worse = mult.multiplier_with_ci(budgets, base, np.log2(10) + noise, 20, boot=200)
    assert worse["multiplier"] == pytest.approx(0.5, rel=1e-6)


def test_multiplier_checks_shapes_and_drops_seeds_without_scores():
    with pytest.raises(ValueError, match="must be"):
        mult.multiplier_with_ci([10, 20], np.zeros((3, 4)), np.zeros(4), 10)
    base = np.array([[0.0, 0.0, np.nan], [1.0, 1.0, 1.0]])
    out = mult.multiplier_with_ci([10, 20], base, np.array([0.5, 0.5, 0.5]), 10, boot=50)
    assert out["seeds"] == 2


# --- the bench ----------------------------------------------------------------------------

def _planted_pool(n_levels=3, per=64, t=10, seed=0):
    """A target-shaped pool whose true reward is 1 - (a - c)^2 with obs (c, 0), as the env."""
    k1, k2 = jax.random.split(jax.random.PRNGKey(seed))
    c = jax.random.uniform(k1, (n_levels * per, t), minval=-1, maxval=1)
    spread = jnp.repeat(jnp.linspace(1.0, 0.1, n_levels), per)[:, None]  # better levels closer
    a = jnp.clip(c + spread * jax.random.normal(k2, c.shape), -1, 1)
    r = 1 - (a - c) ** 2
    segs = segments.Segments(jnp.stack([c, jnp.zeros_like(c)], -1), a[..., None], r,
                             jnp.abs(a - c)[..., None], jnp.zeros_like(c))
    return Pool(segs, jnp.repeat(jnp.arange(n_levels), per), n_levels)


def test_draw_pairs_stay_within_a_level_and_never_pair_a_segment_with_itself():
    level = jnp.repeat(jnp.arange(4), 25)
    ix = np.asarray(draw_pairs(jax.random.PRNGKey(0), 4, 25, 2000))
    lv = np.asarray(level)[ix]
    assert (lv[:, 0] == lv[:, 1]).all() and (ix[:, 0] != ix[:, 1]).all()
    assert set(lv[:, 0]) == {0, 1, 2, 3}


@pytest.fixture(scope="module")
def small_prog():
    cfg = TrainConfig.from_preset("target", "smoke", method="baseline")
    return make_train(cfg)


def test_a_trained_reward_model_orders_held_out_pairs_and_a_reversed_one_does_not(small_prog):
    prog = small_prog
    train, test = _planted_pool(seed=0), _planted_pool(seed=1)
    pairs, top = held_out_pairs(jax.random.PRNGKey(3), test, 500)
    dyn = variant_params(prog, "baseline", 40).replace(
        teacher=variant_params(prog, "baseline", 40).teacher.replace(error_rate=jnp.float32(0)))
    state = jax.jit(lambda k: train_on_pool(prog, k, train, dyn))(jax.random.PRNGKey(0))
    s = jax.device_get(score(prog, state, test, pairs, top))
    assert s["accuracy"] > 0.6 and s["spearman"] > 0.3 and s["return_distance"] < 0.6
    # the same model scored against the negated true reward: every score turns to the worse
    flipped = test.replace(segs=test.segs.replace(true_reward=-test.segs.true_reward))
    f = jax.device_get(score(prog, state, flipped, pairs, top))
    assert f["accuracy"] < 0.4 and f["spearman"] < -0.3 and f["return_distance"] > 0.8


def test_a_bench_run_spends_only_its_budget(small_prog):
    """Budget 4 trains on the first 4 pairs only: changing the labels of the others changes
    nothing, changing one of the first 4 changes the model."""
    from predilect_jax.analysis import reward_bench

    prog = small_prog
    train = _planted_pool(seed=0)
    dyn = variant_params(prog, "baseline", 4)
    run = jax.jit(lambda k: train_on_pool(prog, k, train, dyn).reward_params)
    ref = run(jax.random.PRNGKey(0))
    orig = reward_bench.label_queries

    def relabel(which):
        def f(prog_, rng, pool, dyn_, m):
            q, answered = orig(prog_, rng, pool, dyn_, m)
            return q.replace(label=q.label.at[which].set(1.0 - q.label[which])), answered
        return f

    reward_bench.label_queries = relabel(slice(4, None))
    try:
        same = jax.jit(lambda k: train_on_pool(prog, k, train, dyn).reward_params)(
            jax.random.PRNGKey(0))
        reward_bench.label_queries = relabel(slice(0, 1))
        other = jax.jit(lambda k: train_on_pool(prog, k, train, dyn).reward_params)(
            jax.random.PRNGKey(0))
    finally:
        reward_bench.label_queries = orig
    for a, b in zip(jax.tree.leaves(ref), jax.tree.leaves(same)):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)
    assert any(float(jnp.abs(a - b).max()) > 1e-4
               for a, b in zip(jax.tree.leaves(ref), jax.tree.leaves(other)))


@pytest.mark.slow
def test_reward_bench_command_writes_its_folder_and_continues(tmp_path, capsys):
    from predilect_jax.cli.main import main

    argv = ["reward-bench", "--env", "target", "--preset", "smoke", "--budgets", "5,20",
            "--seeds", "2", "--variants", "baseline,predilect,oracle", "--out", str(tmp_path),
            "--pools", str(tmp_path / "pools"), "--pool-capacity", "4", "--test-pairs", "200",
            "--quiet"]
    assert main(argv) == 0
    folder = tmp_path / "target-reward-bench"
    rows = [json.loads(x) for x in (folder / "runs.jsonl").read_text().splitlines()]
    assert len(rows) == 3 * 2 * 2
    summary = json.loads((folder / "summary.json").read_text())
    for r in summary:
        assert {"env", "method", "queries", "seeds", "score", "score_ci95"} <= set(r)
        assert 0.0 <= r["accuracy"] <= 1.0
    m = json.loads((folder / "multipliers.json").read_text())
    assert {r["method"] for r in m} == {"predilect", "oracle"}
    assert all(len(r["multiplier_ci95"]) == 2 and r["measure"] == "bench" for r in m)
    assert (folder / "plots" / "bench-target.png").exists()
    assert len(list((tmp_path / "pools").glob("target-*.npz"))) == 1
    # the same command again finds every run done and the pool cached: identical rows
    before = (folder / "runs.jsonl").read_text()
    assert main(argv) == 0
    assert (folder / "runs.jsonl").read_text() == before
    # a folder recorded before pref.eval_every (RL measurements only) continues too
    meta = json.loads((folder / "bench.json").read_text())
    del meta["train"]["pref"]["eval_every"]
    (folder / "bench.json").write_text(json.dumps(meta))
    assert main(argv) == 0
    assert (folder / "runs.jsonl").read_text() == before
    # another config into the same folder is refused in one line
    capsys.readouterr()
    assert main(argv + ["--error-rate", "0.3"]) == 2
    assert "another config" in capsys.readouterr().err


def test_describe_names_a_bound_as_a_bound():
    row = {"method": "predilect", "queries": 10, "multiplier": 4.0, "multiplier_ci95": [2.0, 4.0],
           "bound": "above", "seeds": 20, "baseline_budgets": [10, 20, 40]}
    text = mult.describe(row)
    assert "worth >= 4.00x" in text and "above the baseline at its largest budget (40)" in text
    inside = mult.describe({**row, "bound": "inside"})
    assert ">=" not in inside and "<=" not in inside and "largest budget" not in inside


def test_a_sweep_says_when_its_budget_cannot_be_spent():
    from predilect_jax.cli.commands import unspent_budget_note

    cfg = TrainConfig.from_preset("target", "paper")
    assert unspent_budget_note(cfg, ["baseline", "ppo-true"]) is None  # all 10 sessions fit
    short = cfg.__class__(**{**cfg.__dict__, "total_steps": 20_000})
    note = unspent_budget_note(short, ["predilect:50"])
    held = len(short.session_schedule())
    assert held < 10 and f"only {held} of the 10 feedback sessions" in note
    assert unspent_budget_note(short, ["ppo-true"]) is None  # nothing to spend


def test_default_variants_leave_the_paper_form_out_only_with_a_linear_head():
    from predilect_jax.analysis.reward_bench import default_variants

    tanh = TrainConfig.from_preset("reacher", "paper")
    assert default_variants(tanh) == ["baseline", "predilect", "paper-literal", "oracle"]
    linear = dataclasses.replace(tanh, pref=dataclasses.replace(tanh.pref,
                                                                reward_output="linear"))
    assert default_variants(linear) == ["baseline", "predilect", "oracle"]
