"""The shape of the code: one module per concern, grouped by concern into packages, each of which
declares in its ``__init__`` what it may import (``MAY_IMPORT``); a config floor that imports no
training code; envs that stand alone and know nothing of language."""

import ast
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
    """Of the envs, the floor loads their settings and registry (``envs.config``), no more."""
    code = ("import sys, predilect_jax.config as c; c.TrainConfig(); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('jax', 'flax', 'envs', 'optax', 'mujoco', 'brax') and m not in ('envs', "
            "'envs.config') or "
            "(m.startswith('predilect_jax.') and not m.startswith('predilect_jax.config'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         check=True).stdout.strip()
    assert out == "[]"


def test_no_env_module_imports_the_language_layer():
    for p in (ROOT / "envs").glob("*.py"):
        assert "predilect_jax.language" not in p.read_text(), p.name


def test_a_sweep_builds_no_env_to_read_env_facts(monkeypatch):
    import envs
    from predilect_jax.config import TrainConfig
    from predilect_jax.config.experiment import env_feature_names
    from predilect_jax.core.state import DynamicParams

    env_feature_names.cache_clear()
    made = []
    real = envs.make
    monkeypatch.setattr(envs, "make", lambda *a, **k: made.append(a) or real(*a, **k))
    cfg = TrainConfig.from_preset("target", "smoke")
    for q in (10, 20, 30):
        DynamicParams.from_config(cfg, method="predilect", queries=q)
    assert made == []  # features, episode lengths: the registry (envs.config.ENVS)
    assert envs.make("target").feature_names == env_feature_names("target")


def test_every_config_dataclass_is_defined_in_the_floor():
    """The settings' dataclasses live in ``predilect_jax/config/``, the envs' in
    ``envs/config.py``."""
    import ast
    import dataclasses

    import envs

    for name in envs.names():
        assert envs.config_class(name).__module__ == "envs.config", name
    for d in ("predilect_jax", "envs"):
        for p in (ROOT / d).rglob("*.py"):
            rel = p.relative_to(ROOT)
            if rel.parts[:2] == ("predilect_jax", "config") or rel == Path("envs/config.py"):
                continue
            for node in ast.walk(ast.parse(p.read_text())):
                if isinstance(node, ast.ClassDef) and node.name.endswith("Config"):
                    raise AssertionError(f"{p.relative_to(ROOT)} defines {node.name}")
    assert dataclasses.is_dataclass(envs.config_class("social_nav"))


def _import_graph() -> dict[str, set[str]]:
    """module -> the project modules it imports, at load time or inside a function (``from
    pkg import mod`` counts as importing ``mod``; ``from pkg import name`` as ``pkg``)."""
    import ast

    mods = {}
    for d in ("predilect_jax", "envs"):
        for p in (ROOT / d).rglob("*.py"):
            parts = list(p.relative_to(ROOT).with_suffix("").parts)
            mods[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p

    def target(name):
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    edges = {m: set() for m in mods}
    for m, p in mods.items():
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                subs = [f"{node.module}.{a.name}" for a in node.names]
                names = [n for n in subs if n in mods] + (
                    [node.module] if any(n not in mods for n in subs) else [])
            else:
                continue
            edges[m] |= {t for n in names if (t := target(n)) and t != m}
    return edges


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return sorted(out)


def test_the_import_graph_has_no_circles():
    """No two modules import each other, directly or round a circle, at load time or inside a
    function: the envs stand alone (their settings and registry are ``envs.config``, which the
    config floor reads; no env module imports ``predilect_jax``), the parser lives below the
    entry point (nothing imports ``cli.main``), a task's words and their lookup live together
    (``language.tasks``), the backends' base class has its own module (``language.backend``)."""
    edges = _import_graph()
    assert {e for m in edges if m.startswith("predilect_jax.config") for e in edges[m]
            if e.startswith("envs")} == {"envs.config"}
    assert [m for m in edges if m.startswith("envs")
            and any(e.startswith("predilect_jax") for e in edges[m])] == []
    assert [m for m, e in edges.items() if "predilect_jax.cli.main" in e] == [
        "predilect_jax.cli.__main__"]  # ``python -m predilect_jax.cli``
    assert _cycles(edges) == []


def _package(module: str) -> str:
    """The package a module belongs to: ``envs``, a subpackage of ``predilect_jax`` by its name
    (``core``, ``runs``, ...), or ``predilect_jax`` for the package's own modules (the API)."""
    parts = module.split(".")
    if parts[0] == "envs":
        return "envs"
    if len(parts) > 1 and (ROOT / "predilect_jax" / parts[1] / "__init__.py").exists():
        return parts[1]
    return "predilect_jax"


def _may_import() -> dict[str, tuple[str, ...]]:
    """Per package, the ``MAY_IMPORT`` its ``__init__`` declares (read, not imported)."""
    out = {}
    for init in [ROOT / "envs" / "__init__.py", ROOT / "predilect_jax" / "__init__.py",
                 *sorted((ROOT / "predilect_jax").glob("*/__init__.py"))]:
        tree = ast.parse(init.read_text())
        doc = ast.get_docstring(tree) or ""
        assert "May import:" in doc, f"{init.relative_to(ROOT)}: no 'May import:' paragraph"
        rules = [ast.literal_eval(n.value) for n in tree.body if isinstance(n, ast.Assign)
                 and [getattr(t, "id", None) for t in n.targets] == ["MAY_IMPORT"]]
        assert len(rules) == 1, f"{init.relative_to(ROOT)}: no MAY_IMPORT"
        name = init.parent.name
        out[name] = tuple(rules[0])
    return out


def test_every_package_declares_what_it_may_import():
    may = _may_import()
    assert set(may) == {"envs", "predilect_jax", "config", "language", "core", "runs",
                        "feedback", "analysis", "cli"}
    for package, allowed in may.items():
        assert set(allowed) <= set(may) - {package, "predilect_jax"}, package
    assert _cycles({p: set(a) for p, a in may.items()}) == []  # the packages stack in layers


def test_every_import_is_one_its_package_may_make():
    """Each import across packages is one the importing package's ``MAY_IMPORT`` allows, at load
    time or inside a function: read from the packages, not restated here."""
    may = _may_import()
    bad = sorted(f"{m} imports {t}" for m, ts in _import_graph().items() for t in ts
                 if _package(t) != _package(m) and _package(t) not in may[_package(m)])
    assert bad == []


def test_the_rules_keep_the_floor_the_language_and_the_entry_point_apart():
    """What the rules say, in the words of docs/design.md: the config floor imports nothing of
    the project but the envs' registry, the envs nothing at all; the compiled core reads only
    the settings and the envs; the language layer never reads envs or training code; nothing
    imports the command line but the Python API, and nothing imports the API."""
    may = _may_import()
    assert may["envs"] == () and may["config"] == ("envs",)
    assert set(may["core"]) == {"config", "envs"}
    assert set(may["language"]) == {"config"}
    assert [p for p, a in may.items() if "cli" in a] == ["predilect_jax"]
    assert [p for p, a in may.items() if "predilect_jax" in a] == []


def test_the_cycle_finder_finds_a_circle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []
