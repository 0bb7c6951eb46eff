"""The fields of the config dataclasses as data: name, type, default and the line of help their
docstring gives, so the command line can offer every field as a flag (``--ppo.learning-rate``,
``--pref.highlight-length``) without writing each one again."""

from __future__ import annotations

import dataclasses
import re
from typing import Any

from predilect_jax.config.learning import PPOConfig, PrefConfig

SECTIONS = {"ppo": PPOConfig, "pref": PrefConfig}


@dataclasses.dataclass(frozen=True)
class Field:
    section: str  # "ppo" | "pref"
    name: str
    kind: type  # bool, int, float, str or tuple (of ints)
    default: Any
    doc: str

    @property
    def flag(self) -> str:
        return f"--{self.section}.{self.name.replace('_', '-')}"

    @property
    def dest(self) -> str:
        return f"{self.section}.{self.name}"


def field_docs(cls: type) -> dict[str, str]:
    """``{field: text}`` from the "Attributes:" section of ``cls``'s docstring; a line
    ``a, b: text`` documents both fields."""
    doc = (cls.__doc__ or "").split("Attributes:", 1)[-1]
    out, current = {}, []
    for line in doc.splitlines():
        m = re.match(r"\s{4,6}([a-z_][a-z0-9_, ]*):\s(.*)", line)
        if m and all(re.fullmatch(r"[a-z_][a-z0-9_]*", n.strip()) for n in m[1].split(",")):
            current = [n.strip() for n in m[1].split(",")]
            for n in current:
                out[n] = m[2].strip()
        elif current and line.strip():
            for n in current:
                out[n] += " " + line.strip()
    return out


def config_fields() -> list[Field]:
    """Every field of ``PPOConfig`` and ``PrefConfig``, in declaration order."""
    out = []
    for section, cls in SECTIONS.items():
        docs = field_docs(cls)
        for f in dataclasses.fields(cls):
            kind = type(f.default)
            out.append(Field(section, f.name, tuple if kind in (tuple, list) else kind,
                             f.default, docs.get(f.name, "")))
    return out
