"""experiments/compare_power.py: a candidate compare (budget N, K seeds) scored over disjoint
seed blocks of one many-seed sweep."""

import importlib.util
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _power():
    spec = importlib.util.spec_from_file_location("compare_power",
                                                  ROOT / "experiments/compare_power.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _finals(pred_shift: float, seeds: int = 20, n: int = 10) -> dict:
    rng = np.random.default_rng(0)
    curve = {n: 5.0, 2 * n: 6.0, 4 * n: 7.0}
    out = {("baseline", q): {s: m + 0.1 * rng.standard_normal() for s in range(seeds)}
           for q, m in curve.items()}
    out[("predilect", n)] = {s: 5.0 + pred_shift + 0.1 * rng.standard_normal()
                             for s in range(seeds)}
    return out


def test_blocks_are_disjoint_and_drop_the_rest():
    assert _power().blocks(list(range(11)), 5) == [[0, 1, 2, 3, 4], [5, 6, 7, 8, 9]]


def test_a_clear_gain_excludes_1_in_every_block_and_a_loss_in_none():
    p = _power()
    gain = p.score(_finals(1.5), 10, 5, boot=200)  # halfway between 2N and 4N
    assert gain["blocks"] == 4 and gain["excludes_1"] == 1.0 and gain["returns_apart"] == 1.0
    assert 2.0 < gain["median_multiplier"] < 4.0
    none = p.score(_finals(-0.5), 10, 5, boot=200)  # below the baseline at N
    assert none["excludes_1"] == 0.0 and none["median_multiplier"] < 1.5


def test_a_missing_budget_is_no_score():
    f = _finals(1.0)
    del f[("baseline", 40)]
    assert _power().score(f, 10, 5) is None


def test_subsets_and_fewer_baseline_budgets_score_the_same_gain():
    p = _power()
    f = _finals(0.5)  # halfway between N and 2N: a multiplier of 1.5 under either budget set
    full = p.score(f, 10, 5, boot=200, subsets=30)
    two = p.score(f, 10, 5, boot=200, factors=(1, 2), subsets=30)
    assert two["budgets"] == [10, 20] and full["budgets"] == [10, 20, 40]
    assert two["excludes_1"] == full["excludes_1"] == 1.0
    assert two["subsets"] == 30 and two["subsets_excludes_1"] == 1.0
    assert abs(two["median_multiplier"] - 1.5) < 0.1
    lost = p.score(_finals(-0.5), 10, 5, boot=200, factors=(1, 2), subsets=30)
    assert lost["subsets_excludes_1"] == 0.0


def test_bad_budgets_are_one_line(capsys):
    assert _power().main(["folder", "--budgets", "2,4"]) == 2
    assert capsys.readouterr().err.count("\n") == 1
