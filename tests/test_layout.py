"""The shape of the code: one module per concern, a config floor that imports no training code,
envs that know nothing of language."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[1]


def test_no_module_is_over_400_lines():
    long = {str(p.relative_to(ROOT)): n for d in ("predilect_jax", "envs")
            for p in (ROOT / d).rglob("*.py")
            if (n := len(p.read_text().splitlines())) > 400}
    assert long == {}


def test_the_config_floor_imports_no_training_code_and_no_jax():
    code = ("import sys, predilect_jax.config as c; c.TrainConfig(); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('jax', 'flax', 'envs', 'optax', 'mujoco', 'brax') or "
            "(m.startswith('predilect_jax.') and not m.startswith('predilect_jax.config'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         check=True).stdout.strip()
    assert out == "[]"


def test_no_env_module_imports_the_language_layer():
    for p in (ROOT / "envs").glob("*.py"):
        assert "predilect_jax.language" not in p.read_text(), p.name


def test_a_sweep_builds_its_env_once(monkeypatch):
    import envs
    from predilect_jax.config import TrainConfig
    from predilect_jax.config.experiment import env_feature_names
    from predilect_jax.state import DynamicParams

    env_feature_names.cache_clear()
    made = []
    real = envs.make
    monkeypatch.setattr(envs, "make", lambda *a, **k: made.append(a) or real(*a, **k))
    cfg = TrainConfig.from_preset("target", "smoke")
    for q in (10, 20, 30):
        DynamicParams.from_config(cfg, method="predilect", queries=q)
    assert len(made) == 1


def test_every_config_dataclass_is_defined_in_the_floor():
    import ast
    import dataclasses

    import envs

    for name in envs.names():
        assert envs.config_class(name).__module__ == "predilect_jax.config.envs", name
    for d in ("predilect_jax", "envs"):
        for p in (ROOT / d).rglob("*.py"):
            if "config" in p.relative_to(ROOT).parts[:2]:
                continue
            for node in ast.walk(ast.parse(p.read_text())):
                if isinstance(node, ast.ClassDef) and node.name.endswith("Config"):
                    raise AssertionError(f"{p.relative_to(ROOT)} defines {node.name}")
    assert dataclasses.is_dataclass(envs.config_class("social_nav"))
