"""The grid of a sweep: its runs (method x budget x seed x ``--grid`` settings), checked, and
their per-run dynamic values.

A run is a ``RunSpec``; a setting a sweep may vary without recompiling is a grid axis
(``GRID_AXIS_NAMES``: alpha, lambda, highlight form, explainer mode, teacher noise, features);
``grid_params`` turns specs into the stacked ``DynamicParams`` of one program.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

import jax
import jax.numpy as jnp

from predilect_jax.config import ConfigError
from predilect_jax.config import HIGHLIGHT_METHODS, LEARNED_METHODS, METHOD_TABLE, METHODS
from predilect_jax.core.train import DynamicParams, TrainConfig, stack_params


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run of a grid. ``settings``: ((axis, value), ...) of the ``--grid`` axes that apply
    to its method (``axis_names``), in the grid's axis order."""

    method: str
    queries: int
    seed: int
    settings: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self):  # sweep.json stores the settings as lists
        object.__setattr__(self, "settings", tuple((str(k), v) for k, v in self.settings))

    @property
    def name(self) -> str:
        return f"{self.method}-q{self.queries}-s{self.seed}" + "".join(
            f"-{k}={v}" for k, v in self.settings)

    @property
    def label(self) -> str:
        """The method and its settings, without budget and seed: what a curve is drawn for."""
        if not self.settings:
            return self.method
        return f"{self.method} " + " ".join(f"{k}={v}" for k, v in self.settings)

    @property
    def group(self) -> tuple:
        """The runs that differ only in their seed share it."""
        return (self.method, self.queries, self.settings)




def _number(lo, hi, lo_open=False):
    def parse(axis, text):
        try:
            v = float(text)
        except ValueError:
            raise ConfigError(f"--grid {axis}: {text!r} is not a number") from None
        if not ((lo < v if lo_open else lo <= v) and v <= hi):
            left = "(" if lo_open else "["
            raise ConfigError(f"--grid {axis}={text}: must be in {left}{lo}, {hi}]")
        return v
    return parse


def _choice(options):
    def parse(axis, text):
        if text not in options:
            raise ConfigError(f"--grid {axis}={text}: unknown; allowed: {', '.join(options)}")
        return text
    return parse


def _switch(axis, text):
    """``0``/``1`` (also ``off``/``on``) -> 0.0 / 1.0."""
    table = {"0": 0.0, "off": 0.0, "1": 1.0, "on": 1.0}
    if text not in table:
        raise ConfigError(f"--grid {axis}={text}: allowed: 0, 1 (or off, on)")
    return table[text]


def _whole(axis, text):
    """A whole number >= 0."""
    if not text.isdigit():
        raise ConfigError(f"--grid {axis}={text}: must be a whole number >= 0")
    return int(text)


def _features(axis, text):
    """``paper``, ``all`` or env feature names joined by ``+`` (checked against the env when
    the grid's params are built: ``check_settings``)."""
    names = text.split("+")
    if text not in ("paper", "all") and not all(n.isidentifier() for n in names):
        raise ConfigError(f"--grid {axis}={text}: must be paper, all or feature names joined "
                          "by +, e.g. human_distance+goal_distance")
    return text


@dataclasses.dataclass(frozen=True)
class GridAxis:
    """A dynamic setting: its parser, the methods it applies to, and the keyword arguments of
    ``DynamicParams.from_config`` it becomes."""

    parse: Callable[[str, str], Any]
    methods: tuple[str, ...]
    params: Callable[[Any], dict[str, Any]]


def axis_names() -> tuple[str, ...]:
    """The ``--grid`` axes' names (the columns a sweep summary gives them)."""
    return tuple(_grid_axes())


def _grid_axes() -> dict[str, GridAxis]:
    from predilect_jax.core import highlights, teacher

    return {
        "alpha": GridAxis(_number(0.0, float("inf")), HIGHLIGHT_METHODS,
                          lambda v: {"alpha_plus": v, "alpha_minus": v}),
        "alpha_plus": GridAxis(_number(0.0, float("inf")), HIGHLIGHT_METHODS,
                               lambda v: {"alpha_plus": v}),
        "alpha_minus": GridAxis(_number(0.0, float("inf")), HIGHLIGHT_METHODS,
                                lambda v: {"alpha_minus": v}),
        "lambda": GridAxis(_number(0.0, 1.0, lo_open=True), HIGHLIGHT_METHODS,
                           lambda v: {"highlight_lambda": v}),
        "highlight_form": GridAxis(_choice(highlights.FORMS), HIGHLIGHT_METHODS,
                                   lambda v: {"highlight_form": v}),
        "explainer": GridAxis(_choice(teacher.EXPLAINER_MODES), HIGHLIGHT_METHODS,
                              lambda v: {"explainer_mode": v}),
        "explainer_noise": GridAxis(_choice(tuple(teacher.EXPLAINER_NOISE)), HIGHLIGHT_METHODS,
                                    lambda v: {"explainer_noise": v}),
        "error_rate": GridAxis(_number(0.0, 1.0), LEARNED_METHODS, lambda v: {"error_rate": v}),
        "features": GridAxis(_features, HIGHLIGHT_METHODS,
                             lambda v: {"explain_features": v}),
        # the few-label techniques (PrefConfig says what each does)
        "reward_norm": GridAxis(_switch, LEARNED_METHODS, lambda v: {"reward_norm": v}),
        "label_noise": GridAxis(_number(0.0, 0.99), LEARNED_METHODS,
                                lambda v: {"label_noise": v}),
        "bootstrap": GridAxis(_switch, LEARNED_METHODS, lambda v: {"bootstrap": v}),
        "recent_segments": GridAxis(_whole, LEARNED_METHODS,
                                    lambda v: {"recent_segments": v}),
        "explore": GridAxis(_number(0.0, float("inf")), LEARNED_METHODS,
                            lambda v: {"explore": v}),
    }


GRID_AXIS_NAMES = ("alpha", "alpha_plus", "alpha_minus", "lambda", "highlight_form",
                   "explainer", "explainer_noise", "error_rate", "features", "reward_norm",
                   "label_noise", "bootstrap", "recent_segments", "explore")


def parse_grid(entries: list[str] | None) -> dict[str, list[Any]]:
    """``["alpha=0.1,1", "highlight_form=paper,bounded"]`` -> ``{"alpha": [0.1, 1.0], ...}``,
    each value checked; one ConfigError line naming the bad entry and what is allowed."""
    axes = _grid_axes()
    out: dict[str, list[Any]] = {}
    for entry in entries or []:
        name, sep, values = entry.partition("=")
        name = name.strip().replace("-", "_")
        if not sep or not values.strip():
            raise ConfigError(f"--grid {entry!r}: write NAME=v1,v2,... with NAME one of "
                              f"{', '.join(GRID_AXIS_NAMES)}")
        if name not in axes:
            raise ConfigError(f"--grid {name!r}: unknown setting; allowed: "
                              f"{', '.join(GRID_AXIS_NAMES)}")
        if name in out:
            raise ConfigError(f"--grid {name}: given twice")
        vals = [axes[name].parse(name, v.strip()) for v in values.split(",")]
        if len(set(vals)) != len(vals):
            raise ConfigError(f"--grid {entry!r}: a value is listed twice")
        out[name] = vals
    if "alpha" in out and ({"alpha_plus", "alpha_minus"} & set(out)):
        raise ConfigError("--grid alpha sets alpha_plus and alpha_minus both; give alpha or "
                          "alpha_plus / alpha_minus, not both")
    return out


def row_label(row: dict[str, Any]) -> str:
    """A summary row's method and grid settings, as ``RunSpec.label`` writes them."""
    given = [(k, row[k]) for k in GRID_AXIS_NAMES if row.get(k) is not None]
    return row["method"] + "".join(f" {k}={v}" for k, v in given)


def settings_params(settings) -> dict[str, Any]:
    """``DynamicParams.from_config`` keyword arguments of a run's settings."""
    axes = _grid_axes()
    kw: dict[str, Any] = {}
    for k, v in settings:
        kw.update(axes[k].params(v))
    return kw


def split_method(entry: str) -> tuple[str, int | None]:
    """``"predilect:200"`` -> ``("predilect", 200)``; ``"baseline"`` -> ``("baseline", None)``."""
    name, sep, budget = entry.partition(":")
    if not sep:
        return name, None
    try:
        return name, int(budget)
    except ValueError:
        raise ConfigError(f"method entry {entry!r}: budget {budget!r} is not an integer; write "
                          "METHOD or METHOD:QUERIES, e.g. predilect:200") from None


def check_methods(methods: list[str]) -> None:
    """Entries are ``METHOD`` (every budget of ``--queries``) or ``METHOD:QUERIES`` (that one)."""
    if not methods:
        raise ConfigError("methods: empty; allowed: " + ", ".join(METHODS))
    for entry in methods:
        m, q = split_method(entry)
        if m not in METHODS:
            raise ConfigError(f"unknown method {m!r}; allowed: {', '.join(METHODS)}")
        if not METHOD_TABLE[m].learns_reward and q is not None:
            raise ConfigError(f"method entry {entry!r}: {m} asks no queries; write {m}")
    if len(set(methods)) != len(methods):
        raise ConfigError(f"methods = {','.join(methods)}: a method is listed twice")


def pinned_budgets(methods: list[str]) -> list[int]:
    """The budgets named in ``METHOD:QUERIES`` entries."""
    return [q for m, q in map(split_method, methods) if q is not None]


def build_grid(methods: list[str], queries: list[int], seeds: int, max_queries: int,
               first_seed: int = 0, grid: dict[str, list[Any]] | None = None) -> list[RunSpec]:
    """Runs of the grid, in the order of ``methods``.

    An entry ``METHOD`` runs every budget of ``queries``; ``METHOD:QUERIES`` runs that budget
    only (so a grid need not be a full product, e.g. ``predilect:200,baseline:400``);
    ``ppo-true`` does not use queries and runs once per seed (queries 0). ``grid``
    (``parse_grid``) crosses each method with every combination of the axes that apply to it
    (``GridAxis.methods``); a method no axis applies to runs once per budget and seed.
    """
    import itertools

    grid = grid or {}
    axes = _grid_axes()
    check_methods(methods)
    if not seeds > 0:
        raise ConfigError(f"seeds = {seeds!r}: must be > 0")
    entries = [split_method(e) for e in methods]
    learns = lambda m: METHOD_TABLE[m].learns_reward  # noqa: E731
    if any(learns(m) and q is None for m, q in entries) and not queries:
        raise ConfigError("queries: empty; give at least one budget")
    used = {q for m, q in entries if q is not None}
    if any(learns(m) and q is None for m, q in entries):
        used |= set(queries)
    for q in sorted(used):
        if not 0 < q <= max_queries:
            raise ConfigError(f"queries = {q}: must be in [1, max_queries = {max_queries}]")
    specs, seen = [], set()
    for m, q in entries:
        budgets = [0] if not learns(m) else [q] if q is not None else sorted(set(queries))
        mine = [k for k in grid if m in axes[k].methods]
        combos = list(itertools.product(*(grid[k] for k in mine)))
        for b in budgets:
            if (m, b) in seen:
                raise ConfigError(f"methods: {m} with {b} queries is listed twice")
            seen.add((m, b))
            for combo in combos:
                settings = tuple(zip(mine, combo))
                specs += [RunSpec(m, b, first_seed + s, settings) for s in range(seeds)]
    return specs


def check_settings(cfg: TrainConfig, specs: list[RunSpec]) -> None:
    """Raise ConfigError for a run whose settings this env rejects (e.g. an unknown feature
    name), before anything compiles; each distinct (method, settings) is built once."""
    for method, settings in dict.fromkeys((s.method, s.settings) for s in specs):
        DynamicParams.from_config(cfg, method=method, **settings_params(settings))


def grid_params(cfg: TrainConfig, specs: list[RunSpec]) -> tuple[DynamicParams, jax.Array]:
    dyn = stack_params([DynamicParams.from_config(cfg, method=s.method, queries=s.queries,
                                                  **settings_params(s.settings))
                        for s in specs])
    keys = jax.vmap(jax.random.PRNGKey)(jnp.asarray([s.seed for s in specs], jnp.uint32))
    return dyn, keys
