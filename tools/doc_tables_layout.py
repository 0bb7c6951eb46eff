"""docs/design.md's map of modules, one row per package, from the packages themselves (loaded by
``tools/doc_tables.py``): what each owns (its ``__init__`` docstring's first paragraph),
its modules (the files in it) and what it may import (its ``MAY_IMPORT`` and the docstring's
"May import:" paragraph), read without importing anything. ``tests/test_layout.py`` checks the
imports against the same rules."""

from __future__ import annotations

import ast
from pathlib import Path

DOCS = ("docs/design.md",)
MAY = "May import: ``MAY_IMPORT``: "


def _md(text: str) -> str:
    """A docstring's text as one line of markdown: ``code`` in single backticks."""
    return " ".join(text.split()).replace("``", "`").replace("|", "\\|")


def packages(root: Path) -> dict[str, dict]:
    """Per package (``envs``, ``predilect_jax`` and its subpackages): its ``path`` as the table
    names it, ``modules``, ``owns``, ``rule`` (the "May import:" paragraph) and ``may`` (its
    ``MAY_IMPORT``)."""
    inits = [root / "envs" / "__init__.py", root / "predilect_jax" / "__init__.py",
             *sorted((root / "predilect_jax").glob("*/__init__.py"))]
    out = {}
    for init in inits:
        tree = ast.parse(init.read_text())
        paras = (ast.get_docstring(tree) or "").split("\n\n")
        (rule,) = [p for p in paras if p.startswith(MAY)]
        (may,) = [ast.literal_eval(n.value) for n in tree.body if isinstance(n, ast.Assign)
                  and [getattr(t, "id", None) for t in n.targets] == ["MAY_IMPORT"]]
        name = init.parent.name
        top = name == "predilect_jax"
        mods = sorted(p.stem for p in init.parent.glob("*.py") if p.stem != "__init__")
        if not top:
            mods += sorted(p.name for p in init.parent.iterdir() if (p / "__init__.py").exists())
        out[name] = {"path": f"{name}/" if name in ("envs", "predilect_jax") else
                     f"predilect_jax/{name}/", "modules": mods, "owns": paras[0],
                     "rule": rule[len(MAY):], "may": tuple(may)}
    return out


def _depth(pkgs: dict[str, dict], name: str) -> int:
    """How many packages ``name`` stands on, directly or through others."""
    seen, todo = set(), list(pkgs[name]["may"])
    while todo:
        p = todo.pop()
        if p not in seen:
            seen.add(p)
            todo += pkgs[p]["may"]
    return len(seen)


def module_map(root: Path) -> str:
    """The packages from the floor up: path, modules, what each owns, what it may import."""
    pkgs = packages(root)
    lines = ["| package | modules | owns | may import |", "|---|---|---|---|"]
    for name in sorted(pkgs, key=lambda n: (_depth(pkgs, n), n)):
        p = pkgs[name]
        listed = ", ".join(f"`{m}`" for m in p["may"])
        rule = _md(p["rule"])
        lines.append(f"| `{p['path']}` | {', '.join(f'`{m}`' for m in p['modules'])} | "
                     f"{_md(p['owns'])} | {f'{listed}: {rule}' if listed else rule} |")
    return "\n".join(lines)


TABLES = {"module-map": module_map}
