"""The physics option (``physics = "jax" | "warp"``): its errors without MuJoCo Warp or a GPU,
what the presets record, and, where warp-lang is installed, that MuJoCo Warp steps the same
physics as MJX in JAX."""

import sys
import types

import jax
import numpy as np
import pytest

import envs
from predilect_jax.cli.main import main
from predilect_jax.config import ConfigError, TrainConfig
from predilect_jax.config import HalfCheetahConfig


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("predilect: error: "), err
    return err[0]


def test_an_unknown_physics_names_the_allowed_ones():
    with pytest.raises(ConfigError, match=r"physics = 'cuda': allowed: jax, warp"):
        HalfCheetahConfig(physics="cuda").validate()


def test_warp_without_warp_lang_says_how_to_install_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "warp", None)
    with pytest.raises(ConfigError, match=r"needs the warp-lang package .*'\.\[warp\]'"):
        envs.make("reacher", physics="warp")


def test_the_command_line_refuses_warp_without_the_package(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "warp", None)
    assert main(["train", "--env", "reacher", "--physics", "warp", "--out", str(tmp_path)]) == 2
    assert "needs the warp-lang package" in _one_line(capsys)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(jax.default_backend() == "gpu", reason="checks the refusal off a GPU")
def test_the_command_line_refuses_warp_off_a_gpu(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "warp", types.ModuleType("warp"))  # as if installed
    assert main(["train", "--env", "reacher", "--physics", "warp", "--out", str(tmp_path)]) == 2
    line = _one_line(capsys)
    assert "--physics warp needs a GPU" in line and "'cpu'" in line


def test_physics_is_for_mjx_envs_and_takes_only_its_names(capsys, tmp_path):
    assert main(["train", "--env", "social_nav", "--physics", "jax", "--out", str(tmp_path)]) == 2
    assert "--physics jax: social_nav is not an MJX env" in _one_line(capsys)
    assert main(["train", "--physics", "cuda", "--out", str(tmp_path)]) == 2
    assert "invalid choice: 'cuda'" in _one_line(capsys)


@pytest.mark.parametrize("env", ["halfcheetah", "walker2d", "reacher"])
def test_every_preset_records_the_physics_it_runs(env):
    for preset in ("paper", "paper-literal", "smoke"):
        overrides = dict(TrainConfig.from_preset(env, preset).env_overrides)
        assert overrides["physics"] == "jax" and overrides["ls_iterations"] == 4


def _rollout(env, steps: int = 10, batch: int = 4) -> np.ndarray:
    acts = jax.random.uniform(jax.random.PRNGKey(1), (steps, batch, env.action_size),
                              minval=-1, maxval=1)

    @jax.jit
    def roll(k):
        s = jax.vmap(env.reset)(jax.random.split(k, batch))
        return jax.lax.scan(lambda s, a: (jax.vmap(env.step)(s, a),) * 2, s, acts)[1]

    out = roll(jax.random.PRNGKey(0))
    return np.asarray(out.obs), np.asarray(out.reward), np.asarray(out.info["features"])


@pytest.mark.slow
@pytest.mark.parametrize("name", ["reacher", "halfcheetah"])
def test_warp_steps_the_same_physics_as_jax(name):
    """Vmapped rollouts under the same random actions: MuJoCo Warp (its CPU kernels here, the
    GPU ones on a GPU) and MJX in JAX agree. The first call compiles Warp's kernels (minutes on
    2 cores; cached under ~/.cache/warp)."""
    pytest.importorskip("warp", reason="warp-lang is not installed (pip install -e '.[warp]')")
    ref = _rollout(envs.make(name, ls_iterations=4))
    got = _rollout(envs.make(name, ls_iterations=4, physics="warp"))
    for a, b in zip(got, ref):
        assert np.all(np.isfinite(a))
        np.testing.assert_allclose(a, b, atol=2e-4, rtol=1e-4)
