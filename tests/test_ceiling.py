"""experiments/ceiling.py: normalised returns against their anchors, the declared selection
rule, and the committed summary being current."""

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _ceiling():
    spec = importlib.util.spec_from_file_location("ceiling", ROOT / "experiments/ceiling.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _row(method, queries, finals, **settings):
    return {"method": method, "queries": queries, "env": "target", "env_steps": 1000,
            "seeds": len(finals), "final_return_per_seed": finals,
            "final_return_mean": float(np.mean(finals)), "final_return_seeds": [0, 1, 2, 3],
            **settings}


def _folder(root: Path, name: str, rows: list[dict], random_mean: float,
            pref: dict | None = None) -> Path:
    f = root / "experiments/results/ceiling" / name
    f.mkdir(parents=True)
    (f / "summary.json").write_text(json.dumps(rows))
    (f / "random.json").write_text(json.dumps({"return_mean": random_mean}))
    (f / "sweep.json").write_text(json.dumps({"environment": {"git_commit": "abcdef123",
                                                              "git_dirty": False},
                                              "train": {"pref": pref or {}}}))
    return f


def test_normalised_return_maps_random_to_0_and_ppo_true_to_1(tmp_path):
    c = _ceiling()
    rows = [_row("ppo-true", 0, [10.0, 10.0, 10.0, 10.0]),
            _row("baseline", 25, [2.0, 2.0, 6.0, 6.0], reward_norm=0.0),
            _row("baseline", 25, [10.0, 10.0, 10.0, 10.0], reward_norm=1.0),
            _row("predilect", 25, [2.0, 2.0, 2.0, 2.0], reward_norm=0.0)]
    _folder(tmp_path, "sel-target", rows, random_mean=2.0)
    out, sel = c.collect(tmp_path)
    by = {(r["method"], r["setting"]): r for r in out}
    assert len(out) == 3  # ppo-true is the anchor, not a row
    assert by[("baseline", "defaults")]["normalised"] == pytest.approx(0.25)
    assert by[("baseline", "reward_norm=1")]["normalised"] == pytest.approx(1.0)
    assert by[("predilect", "defaults")]["normalised"] == pytest.approx(0.0)
    lo, hi = by[("baseline", "defaults")]["normalised_ci95"]
    assert 0.0 <= lo < 0.25 < hi <= 0.5
    r = by[("baseline", "defaults")]
    assert (r["random_return"], r["ppo_true_return"], r["commit"]) == (2.0, 10.0, "abcdef1")
    # the rule: reward_norm=1 scores 1.0 against the defaults' (0.25 + 0) / 2
    (s,) = sel
    assert s["scores"] == {"defaults": pytest.approx(0.125), "reward_norm=1": pytest.approx(1.0)}
    assert s["chosen"] == "reward_norm=1"


def test_selection_keeps_the_defaults_below_the_margin_and_confirms_on_the_interval(tmp_path):
    c = _ceiling()
    near = [_row("ppo-true", 0, [10.0] * 4), _row("baseline", 25, [5.0] * 4, label_noise=0.0),
            _row("baseline", 25, [5.2] * 4, label_noise=0.1)]  # +0.025: below the 0.05 margin
    _folder(tmp_path, "sel-target", near, random_mean=2.0)
    worse = [_row("ppo-true", 0, [10.0] * 4),
             _row("baseline", 25, [5.0, 6.0, 5.0, 6.0], label_noise=0.0),
             _row("baseline", 25, [4.0, 5.0, 6.0, 4.5], label_noise=0.1)]
    _folder(tmp_path, "confirm-target", worse, random_mean=2.0)
    _, sel = c.collect(tmp_path)
    by = {s["group"]: s for s in sel}
    assert by["sel-target"]["best"] == "label_noise=0.1"
    assert by["sel-target"]["chosen"] == "defaults"
    conf = by["confirm-target"]
    assert conf["candidate"] == "label_noise=0.1" and conf["confirmed"] is False
    assert conf["difference"] == pytest.approx((-1 - 1 + 1 - 1.5) / 4 / 8)


def test_committed_ceiling_files_are_current():
    c = _ceiling()
    if not any((ROOT / c.CEILING).glob("*/summary.json")):
        pytest.skip("no ceiling sweep folder is committed yet")
    assert c.main(["--check"]) == 0, "run python experiments/ceiling.py"


def test_a_static_settings_folder_is_scored_with_its_round(tmp_path):
    c = _ceiling()
    _folder(tmp_path, "sel2-target", [_row("ppo-true", 0, [10.0] * 4),
                                      _row("baseline", 25, [4.0] * 4, explore=0.0),
                                      _row("baseline", 25, [5.0] * 4, explore=1.0)], 2.0)
    _folder(tmp_path, "sel2-target-spread", [_row("ppo-true", 0, [10.0] * 4),
                                             _row("baseline", 25, [9.0] * 4, explore=0.0)], 2.0,
            pref={"session_spread": True})
    rows, sel = c.collect(tmp_path)
    assert {r["setting"] for r in rows} == {"defaults", "explore=1", "session_spread=1"}
    (s,) = sel
    assert s["group"] == "sel2-target"
    assert s["folders"] == ["sel2-target", "sel2-target-spread"]
    assert s["chosen"] == "session_spread=1"  # 7/8 against the defaults' 2/8
    _folder(tmp_path, "sel2-target-other", [_row("ppo-true", 0, [10.0] * 3)], 2.0)
    bad = json.loads((tmp_path / c.CEILING / "sel2-target-other/summary.json").read_text())
    bad.append({**_row("baseline", 25, [1.0, 2.0, 3.0]), "final_return_seeds": [7, 8, 9]})
    (tmp_path / c.CEILING / "sel2-target-other/summary.json").write_text(json.dumps(bad))
    with pytest.raises(SystemExit, match="different seeds"):
        c.collect(tmp_path)


def test_a_confirmed_setting_gets_its_multiplier_and_an_unconfirmed_one_none():
    c = _ceiling()
    seeds = list(range(20, 24))

    def row(method, q, values, setting="explore=0.3"):
        return {"folder": "confirm-social_nav", "setting": setting, "method": method,
                "queries": q, "seed_ids": seeds, "normalised_per_seed": values}
    rows = [row("baseline", 25, [0.1, 0.1, 0.1, 0.1]), row("baseline", 100, [0.3] * 4),
            row("baseline", 400, [0.5] * 4), row("predilect", 25, [0.3] * 4),
            row("baseline", 25, [0.9] * 4, "defaults")]  # another setting: not read
    sel = [{"group": "confirm-social_nav", "env": "social_nav", "confirmed": True,
            "candidate": "explore=0.3", "folders": ["confirm-social_nav"]}]
    (m,) = c.confirmed_multipliers(rows, sel)
    assert m["folder"] == "rl-social_nav-ceiling-s20" and m["queries"] == 25
    assert m["multiplier"] == pytest.approx(4.0)  # predilect-25 at baseline-100's level
    assert m["setting"] == "explore=0.3" and m["baseline_budgets"] == [25, 100, 400]
    assert c.confirmed_multipliers(rows, [{**sel[0], "confirmed": False}]) == []
