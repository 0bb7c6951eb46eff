"""Sweeps: a grid of runs (method x budget x seed) as one compiled, vmapped, sharded program.

Every run of the grid differs only in dynamic values (``DynamicParams``), so the whole grid is one
program with a leading run axis. The run axis is laid out over all devices with a ``Mesh`` and a
``NamedSharding`` (no ``pmap``); the grid is padded to a multiple of the device count with copies
of its last run, whose results are dropped. If the program for the whole grid does not fit the
device memory, the grid runs in as few batches as needed (each batch one compiled program of the
same shape), and the host says so.

Sweep folder::

  sweep.json                 resolved config, grid, batches, versions, devices, git commit
  runs/<run>/metrics.csv     one row per PPO update
  checkpoints/batch-<b>/     orbax checkpoints of the batch's whole train state
  timing.json                wall time and env steps/s per batch
  summary.json, summary.md   final true return (mean, 95% CI) and AUC per (method, budget)

Multi-host: call ``jax.distributed.initialize()`` in every process before the sweep
(``predilect sweep --distributed``); ``jax.devices()`` is then every host's devices and the mesh
spans them; process 0 writes the folder.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import os
import time
from pathlib import Path
from typing import Any, Callable

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from predilect_jax import results
from predilect_jax.checkpoint import Checkpoints
from predilect_jax.ppo import ConfigError
from predilect_jax.train import (METHODS, DynamicParams, TrainConfig, TrainProgram, make_train,
                                 stack_params, vmap_chunk)


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run of a grid. ``settings``: ((axis, value), ...) of the ``--grid`` axes that apply
    to its method (``GRID_AXES``), in the grid's axis order."""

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


# --- grid axes: dynamic settings a sweep may vary -----------------------------------------
_HIGHLIGHT_METHODS = ("predilect", "llm-only")
_LEARNED = ("baseline", "predilect", "llm-only")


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


def _grid_axes() -> dict[str, GridAxis]:
    from predilect_jax import highlights, teacher

    return {
        "alpha": GridAxis(_number(0.0, float("inf")), _HIGHLIGHT_METHODS,
                          lambda v: {"alpha_plus": v, "alpha_minus": v}),
        "alpha_plus": GridAxis(_number(0.0, float("inf")), _HIGHLIGHT_METHODS,
                               lambda v: {"alpha_plus": v}),
        "alpha_minus": GridAxis(_number(0.0, float("inf")), _HIGHLIGHT_METHODS,
                                lambda v: {"alpha_minus": v}),
        "lambda": GridAxis(_number(0.0, 1.0, lo_open=True), _HIGHLIGHT_METHODS,
                           lambda v: {"highlight_lambda": v}),
        "highlight_form": GridAxis(_choice(highlights.FORMS), _HIGHLIGHT_METHODS,
                                   lambda v: {"highlight_form": v}),
        "explainer": GridAxis(_choice(teacher.EXPLAINER_MODES), _HIGHLIGHT_METHODS,
                              lambda v: {"explainer_mode": v}),
        "explainer_noise": GridAxis(_choice(tuple(teacher.EXPLAINER_NOISE)), _HIGHLIGHT_METHODS,
                                    lambda v: {"explainer_noise": v}),
        "error_rate": GridAxis(_number(0.0, 1.0), _LEARNED, lambda v: {"error_rate": v}),
        "features": GridAxis(_features, _HIGHLIGHT_METHODS,
                             lambda v: {"explain_features": v}),
    }


GRID_AXIS_NAMES = ("alpha", "alpha_plus", "alpha_minus", "lambda", "highlight_form",
                   "explainer", "explainer_noise", "error_rate", "features")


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
        if m == "ppo-true" and q is not None:
            raise ConfigError(f"method entry {entry!r}: ppo-true asks no queries; write ppo-true")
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
    if any(m != "ppo-true" and q is None for m, q in entries) and not queries:
        raise ConfigError("queries: empty; give at least one budget")
    used = {q for m, q in entries if q is not None}
    if any(m != "ppo-true" and q is None for m, q in entries):
        used |= set(queries)
    for q in sorted(used):
        if not 0 < q <= max_queries:
            raise ConfigError(f"queries = {q}: must be in [1, max_queries = {max_queries}]")
    specs, seen = [], set()
    for m, q in entries:
        budgets = [0] if m == "ppo-true" else [q] if q is not None else sorted(set(queries))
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


# --- memory and batches ----------------------------------------------------------------------

def device_memory_bytes() -> int | None:
    d = jax.local_devices()[0]
    try:
        stats = d.memory_stats()
    except Exception:  # noqa: BLE001  (not every backend has it)
        stats = None
    if stats and "bytes_limit" in stats:
        return int(stats["bytes_limit"])
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // max(
            1, jax.local_device_count())
    except (ValueError, OSError):
        return None


def program_bytes(compiled) -> int | None:
    try:
        m = compiled.memory_analysis()
    except Exception:  # noqa: BLE001
        return None
    if m is None:
        return None
    return int(m.argument_size_in_bytes + m.output_size_in_bytes + m.temp_size_in_bytes
               - m.alias_size_in_bytes)


# --- the sweep --------------------------------------------------------------------------------

class Sweep:
    """A sweep folder and the host loop that fills it.

    ``progress(event, **info)`` is called for "start", "chunk", "batch_done" and "message".
    """

    def __init__(self, cfg: TrainConfig, specs: list[RunSpec], folder: Path, meta: dict[str, Any],
                 checkpoint_every: int = 10, max_batch: int | None = None,
                 progress: Callable[..., None] | None = None, time_limit: float | None = None,
                 prog: TrainProgram | None = None):
        self.cfg, self.specs, self.folder = cfg, specs, Path(folder)
        self.meta = meta
        self.checkpoint_every = checkpoint_every
        self.max_batch = max_batch
        self.time_limit = time_limit
        self.started = time.time()
        self.progress = progress or (lambda event, **info: None)
        self.prog = prog or make_train(cfg)
        devices = np.asarray(jax.devices())
        self.mesh = Mesh(devices, ("runs",))
        self.shard = NamedSharding(self.mesh, PartitionSpec("runs"))
        self.replicated = NamedSharding(self.mesh, PartitionSpec())
        self.writer = jax.process_index() == 0
        self._told_widened = False

    # ------------------------------------------------------------------------------------------
    @property
    def num_devices(self) -> int:
        return self.mesh.devices.size

    def _compile(self, n: int):
        dyn, keys = grid_params(self.cfg, self.specs[:1] * n)
        init = jax.jit(jax.vmap(self.prog.init), out_shardings=self.shard)
        chunk = jax.jit(vmap_chunk(self.prog), in_shardings=(self.shard, self.shard, self.replicated),
                        out_shardings=(self.shard, self.shard), donate_argnums=0)
        dyn = jax.device_put(dyn, self.shard)
        keys = jax.device_put(keys, self.shard)
        state_shape = jax.eval_shape(init, keys, dyn)
        compiled = chunk.lower(state_shape, dyn, jnp.int32(0)).compile()
        return init, compiled

    def plan_batches(self) -> tuple[int, list[list[int]]]:
        """Batch size (a multiple of the device count) and the run indices of each batch."""
        n, d = len(self.specs), self.num_devices
        size = math.ceil(n / d) * d
        if self.max_batch:
            size = min(size, max(d, self.max_batch // d * d))
        limit = device_memory_bytes()
        while True:
            init, compiled = self._compile(size)
            need = program_bytes(compiled)
            per_device = need / d if need is not None else None
            if limit is None or per_device is None or per_device <= 0.85 * limit or size <= d:
                break
            self.progress("message", text=f"a batch of {size} runs needs "
                          f"{per_device / 2**30:.1f} GiB per device of {limit / 2**30:.1f}; halving")
            size = max(d, size // 2 // d * d)
        self._init, self._chunk = init, compiled
        batches = [list(range(i, min(i + size, n))) for i in range(0, n, size)]
        return size, batches

    # ------------------------------------------------------------------------------------------
    def _run_dir(self, spec: RunSpec) -> Path:
        return self.folder / "runs" / spec.name

    def _truncate_metrics(self, spec: RunSpec, rows: int) -> None:
        path = self._run_dir(spec) / "metrics.csv"
        if not path.exists():
            return
        with open(path, newline="") as f:
            lines = list(csv.reader(f))
        with open(path.with_suffix(".tmp"), "w", newline="") as f:
            csv.writer(f).writerows(lines[: rows + 1])
        os.replace(path.with_suffix(".tmp"), path)

    def _append_metrics(self, spec: RunSpec, metrics: dict[str, np.ndarray], r: int,
                        first_update: int) -> None:
        """Appends run ``r``'s rows of a chunk, by the columns of the file's header.

        A folder resumed by code that logs other metrics keeps every column: new ones are added
        to the header (blank in the rows written before), and ones no longer logged stay blank
        in the new rows."""
        path = self._run_dir(spec) / "metrics.csv"
        path.parent.mkdir(parents=True, exist_ok=True)
        names = sorted(metrics)
        header = ["update", *names]
        if path.exists() and path.stat().st_size > 0:
            with open(path, newline="") as f:
                old = next(csv.reader(f))
            added = [n for n in header if n not in old]
            if added:
                self._widen_metrics(path, old + added)
                if not self._told_widened:
                    self._told_widened = True
                    self.progress("message", text=f"{self.folder / 'runs'}: metrics.csv gains "
                                  f"the columns {', '.join(added)} (blank in the rows written "
                                  "before this resume)")
            header = old + added
        else:
            with open(path, "w", newline="") as f:
                csv.writer(f).writerow(header)
        pos = {n: i for i, n in enumerate(header)}
        with open(path, "a", newline="") as f:
            w = csv.writer(f)
            k = np.asarray(metrics[names[0]]).shape[1]
            for i in range(k):
                row = [""] * len(header)
                row[0] = first_update + i
                for n in names:
                    v = float(np.asarray(metrics[n])[r, i])
                    row[pos[n]] = "" if math.isnan(v) else f"{v:.7g}"
                w.writerow(row)

    @staticmethod
    def _widen_metrics(path: Path, header: list[str]) -> None:
        """Rewrites ``path`` (atomically) under a longer ``header``; old rows get blanks."""
        with open(path, newline="") as f:
            lines = list(csv.reader(f))
        width = len(header)
        with open(path.with_suffix(".tmp"), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header)
            w.writerows(row + [""] * (width - len(row)) for row in lines[1:])
        os.replace(path.with_suffix(".tmp"), path)

    def run(self) -> dict[str, Any]:
        cfg = self.cfg
        size, batches = self.plan_batches()
        if len(batches) > 1:
            self.progress("message", text=f"the grid of {len(self.specs)} runs does not fit in one "
                          f"program: {len(batches)} batches of up to {size} runs")
        timing = json.loads((self.folder / "timing.json").read_text()) if (
            self.folder / "timing.json").exists() else {}
        self.progress("start", specs=self.specs, batches=batches, batch_size=size,
                      steps_per_run=cfg.num_chunks * cfg.steps_per_chunk,
                      devices=self.num_devices)
        session_steps = 0
        for b, idx in enumerate(batches):
            specs = [self.specs[i] for i in idx]
            padded = specs + [specs[-1]] * (size - len(specs))
            dyn, keys = grid_params(cfg, padded)
            dyn = jax.device_put(dyn, self.shard)
            keys = jax.device_put(keys, self.shard)
            ckpt = Checkpoints(self.folder / "checkpoints" / f"batch-{b:03d}",
                               report=lambda t: self.progress("message", text=t))
            state = self._init(keys, dyn)
            start = 0
            restored = ckpt.restore_latest(state)
            if restored is not None:
                start, state = restored
                self.progress("message", text=f"batch {b}: resuming after chunk {start} "
                              f"of {cfg.num_chunks}")
            for s in specs:  # rows written after the checkpoint are dropped and recomputed
                if start == 0:
                    path = self._run_dir(s) / "metrics.csv"
                    if path.exists():
                        path.unlink()
                else:
                    self._truncate_metrics(s, start * cfg.updates_per_chunk)
            if start >= cfg.num_chunks:
                self.progress("batch_done", batch=b, skipped=True)
                continue
            t0 = time.time()
            for c in range(start, cfg.num_chunks):
                state, metrics = self._chunk(state, dyn, jnp.int32(c))
                metrics = jax.device_get(metrics)
                if self.writer:
                    for r, s in enumerate(specs):
                        self._append_metrics(s, metrics, r, c * cfg.updates_per_chunk)
                done = c + 1
                chunk_s = (time.time() - t0) / (done - start)
                stop = (self.time_limit is not None and done < cfg.num_chunks and
                        time.time() - self.started + 2 * chunk_s > self.time_limit)
                if done % self.checkpoint_every == 0 or done == cfg.num_chunks or stop:
                    ckpt.save(done, state, {"batch": b, "runs": [s.name for s in specs]})
                session_steps += cfg.steps_per_chunk * len(specs)
                self.progress("chunk", batch=b, chunk=done, specs=specs,
                              metrics={k: np.asarray(v)[: len(specs)] for k, v in metrics.items()},
                              steps_done=(idx[0] * cfg.num_chunks + done * len(specs))
                              * cfg.steps_per_chunk,
                              steps_this_session=session_steps)
                if stop:
                    break
            wall = time.time() - t0
            done_chunks = done
            steps = (done_chunks - start) * cfg.steps_per_chunk * len(specs)
            key = f"batch-{b:03d}"
            parts = timing.get(key, {}).get("parts", []) + [{
                "chunks": done_chunks - start, "wall_seconds": wall, "env_steps": steps,
                "device": jax.devices()[0].device_kind, "devices": self.num_devices}]
            total_wall = sum(p["wall_seconds"] for p in parts)
            total_steps = sum(p["env_steps"] for p in parts)
            timing[key] = {
                "runs": len(specs), "padded_to": size, "chunks": sum(p["chunks"] for p in parts),
                "wall_seconds": total_wall, "env_steps": total_steps,
                "env_steps_per_second": total_steps / max(total_wall, 1e-9),
                "device": jax.devices()[0].device_kind, "devices": self.num_devices,
                "parts": parts}
            if self.writer:
                results.write_json(self.folder / "timing.json", timing)
            if done_chunks < cfg.num_chunks:
                self.progress("message", text=f"stopped after chunk {done_chunks} of "
                              f"{cfg.num_chunks} of batch {b} at the time limit; continue with "
                              f"predilect sweep --resume {self.folder}")
                return {"summary": summarize(self.folder) if self.writer else [],
                        "timing": timing, "batches": batches, "complete": False}
            self.progress("batch_done", batch=b, skipped=False)
        summary = summarize(self.folder) if self.writer else []
        return {"summary": summary, "timing": timing, "batches": batches, "complete": True}


# --- results ---------------------------------------------------------------------------------

def read_run(path: Path) -> dict[str, np.ndarray]:
    """A run's metrics.csv as columns ``{name: [rows]}`` (blank cells NaN); a ConfigError
    naming the file and line when a row is not numbers under the header. A last row without
    its newline is one a running sweep is still writing, and is left out."""
    try:
        text = Path(path).read_text(encoding="utf-8")
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except (csv.Error, UnicodeDecodeError) as e:
        raise ConfigError(f"{path}: not a metrics table ({e})") from None
    if text and not text.endswith("\n"):
        rows = rows[:-1]  # a row still being written by a running sweep
    if len(rows) < 2:
        return {}
    header, cols = rows[0], [[] for _ in rows[0]]
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ConfigError(f"{path}:{line}: {len(row)} cells under a header of "
                              f"{len(header)} (the file is garbled or cut short)")
        for col, cell in zip(cols, row):
            try:
                col.append(float(cell) if cell != "" else np.nan)
            except ValueError:
                raise ConfigError(f"{path}:{line}: {cell[:40]!r} is not a number") from None
    return {k: np.asarray(c) for k, c in zip(header, cols)}


def ci95_columns(x: np.ndarray) -> np.ndarray:
    """Half-width of the 95% confidence interval of the mean (Student t) of each column of
    ``x`` ``[N, ...]`` over its finite entries; 0 where fewer than 2."""
    from scipy import stats

    x = np.asarray(x, float)
    n = np.isfinite(x).sum(0)
    with np.errstate(invalid="ignore", divide="ignore"):
        sd = np.nan_to_num(np.nanstd(x, axis=0, ddof=1)) if x.shape[0] > 1 else np.zeros(
            x.shape[1:])
    t = np.where(n > 1, stats.t.ppf(0.975, np.maximum(n - 1, 1)), 0.0)
    return t * sd / np.sqrt(np.maximum(n, 1))


def ci95(values: np.ndarray) -> float | None:
    """Half-width of the 95% confidence interval of the mean (Student t); None for n < 2."""
    v = np.asarray(values, float).ravel()
    if np.isfinite(v).sum() < 2:
        return None
    return float(ci95_columns(v[:, None])[0])


def auc(env_steps: np.ndarray, returns: np.ndarray) -> float:
    """Area under the true-return curve over env steps divided by the steps spanned (the mean
    return over training, in return units); updates before the first finished episode count
    as that episode's return."""
    r = np.asarray(returns, float)
    ok = np.isfinite(r)
    if not ok.any():
        return float("nan")
    r = np.where(ok, r, r[ok][0])
    x = np.asarray(env_steps, float)
    if x.size < 2 or x[-1] == x[0]:
        return float(r.mean())
    return float(np.trapezoid(r, x) / (x[-1] - x[0]))


_META_TYPES = {"train": dict, "env": str, "grid": list}


def read_meta(folder: str | Path) -> dict[str, Any]:
    """A sweep folder's ``sweep.json``, checked: a ConfigError naming the file and what is
    wrong when it is missing, not JSON, or lacks a field every sweep folder has (``train``,
    ``env``, ``grid`` of runs with method, queries and seed; ``args``, the options a resume
    reads, is checked where it is needed)."""
    path = Path(folder) / "sweep.json"
    if not path.is_file():
        raise ConfigError(f"{folder}: no sweep.json there (not a sweep folder)")
    try:
        meta = json.loads(path.read_text())
    except (ValueError, RecursionError) as e:
        raise ConfigError(f"{path}: unreadable ({type(e).__name__}: {str(e)[:200]})") from None
    if not isinstance(meta, dict):
        raise ConfigError(f"{path}: holds a {type(meta).__name__}, not a sweep's JSON object")
    for k, t in _META_TYPES.items():
        if k not in meta:
            raise ConfigError(f"{path}: no {k!r} field (not written by predilect sweep, or cut "
                              "short)")
    for k, t in {**_META_TYPES, "args": dict}.items():
        if k in meta and not isinstance(meta[k], t):
            raise ConfigError(f"{path}: {k!r} is a {type(meta[k]).__name__}, expected a "
                              f"{t.__name__}")
    for i, s in enumerate(meta["grid"]):
        try:
            spec = RunSpec(**s)
            ok = (isinstance(spec.method, str) and isinstance(spec.queries, int)
                  and isinstance(spec.seed, int))
        except (TypeError, ValueError):
            ok = False
        if not ok:
            raise ConfigError(f"{path}: grid entry {i} is not a run (method, queries, seed): "
                              f"{str(s)[:120]}")
    return meta


def load_run_state(folder: str | Path, run: str | None = None):
    """(program, train state) of one run of a sweep folder, from its newest good checkpoint.

    ``run``: a run name such as ``ppo-true-q0-s0`` (default: the grid's first run). The state
    is that run's slice of its batch, on the default device.
    """
    folder = Path(folder)
    meta = read_meta(folder)
    cfg = TrainConfig.from_json(meta["train"])
    specs = [RunSpec(**s) for s in meta["grid"]]
    names = [s.name for s in specs]
    run = run or names[0]
    if run not in names:
        raise ConfigError(f"run {run!r} is not in {folder}; runs: {', '.join(names)}")
    timing = json.loads((folder / "timing.json").read_text()) if (
        folder / "timing.json").exists() else {}
    for bdir in sorted((folder / "checkpoints").glob("batch-*")):
        ck = Checkpoints(bdir)
        steps = ck.steps()
        if not steps:
            continue
        runs = json.loads((ck.manifests / f"{steps[-1]}.json").read_text())["meta"]["runs"]
        if run not in runs:
            continue
        size = timing.get(bdir.name, {}).get("padded_to", len(runs))
        batch = [specs[names.index(r)] for r in runs]
        dyn, keys = grid_params(cfg, batch + [batch[-1]] * (size - len(batch)))
        prog = make_train(cfg)
        template = jax.eval_shape(jax.vmap(prog.init), keys, dyn)
        restored = ck.restore_latest(template)
        if restored is None:
            continue
        _, state = restored
        i = runs.index(run)
        return prog, jax.tree.map(lambda x: jnp.asarray(x[i]), state)
    raise ConfigError(f"{folder}: no checkpoint holds run {run!r}")


def load(folder: Path) -> tuple[dict[str, Any], list[RunSpec], dict[str, dict[str, np.ndarray]]]:
    """The sweep's metadata, grid and the metrics written so far (runs without rows omitted)."""
    meta = read_meta(folder)
    specs = [RunSpec(**s) for s in meta["grid"]]
    data = {}
    for s in specs:
        p = folder / "runs" / s.name / "metrics.csv"
        if p.exists():
            d = read_run(p)
            if d:
                data[s.name] = d
    return meta, specs, data


def summarize(folder: Path) -> list[dict[str, Any]]:
    """Writes summary.json and summary.md from the runs' metrics; returns the summary rows."""
    folder = Path(folder)
    meta, specs, data = load(folder)
    groups: dict[tuple, list[RunSpec]] = {}
    for s in specs:
        groups.setdefault(s.group, []).append(s)
    axes = list(dict.fromkeys(k for s in specs for k, _ in s.settings))
    rows = []
    for (method, q, settings), members in groups.items():
        runs = [data[s.name] for s in members if s.name in data]
        finals = np.asarray([results.last_returns(r["episode_return"][None])[0] for r in runs])
        aucs = np.asarray([auc(r["env_steps"], r["episode_return"]) for r in runs])
        steps = int(min(r["env_steps"][-1] for r in runs)) if runs else 0
        ok = finals[np.isfinite(finals)] if runs else np.asarray([])
        given = dict(settings)
        rows.append({
            "env": meta["env"], "method": method, "queries": q,
            **{k: given.get(k) for k in axes}, "seeds": len(runs),
            "env_steps": steps,
            "final_return_mean": float(ok.mean()) if ok.size else None,
            "final_return_ci95": ci95(finals) if runs else None,
            "final_return_per_seed": [None if not np.isfinite(x) else float(x) for x in finals],
            "auc": float(np.nanmean(aucs)) if np.isfinite(aucs).any() else None,
            "auc_ci95": ci95(aucs) if runs else None,
            **{f"{k}_last10": _last_tenth_mean(runs, k) for k in SUMMARY_DIAGNOSTICS},
        })
    results.write_json(folder / "summary.json", rows)
    _write_summary_csv(folder / "summary.csv", rows)
    fmt = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
    lines = [f"# Sweep summary: {meta['env']}", "",
             f"{len(specs)} runs, {meta.get('steps_per_run', 0):,} env steps per run; final "
             "return = mean true episode return over the last 10% of updates; CI = 95% "
             "confidence half-width over seeds (Student t); AUC = mean true return over "
             "training.", "",
             "| method | queries | " + "".join(f"{k} | " for k in axes)
             + "seeds | env steps | final return | 95% CI | AUC | accuracy | saturated |",
             "|---|---|" + "---|" * len(axes) + "---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['method']} | {r['queries'] or '-'} | "
                     + "".join(f"{'-' if r[k] is None else r[k]} | " for k in axes)
                     + f"{r['seeds']} | {r['env_steps']:,} | {fmt(r['final_return_mean'])} | "
                     f"± {fmt(r['final_return_ci95'])} | {fmt(r['auc'])} | "
                     f"{fmt(r['reward_accuracy_last10'])} | "
                     f"{fmt(r['reward_saturation_last10'])} |")
    lines += ["", "accuracy, saturated: reward-model accuracy on fresh pairs and the fraction "
              "of policy steps with learned |r| > 0.95, means over the last 10% of updates."]
    (folder / "summary.md").write_text("\n".join(lines) + "\n")
    return rows


SUMMARY_DIAGNOSTICS = ("reward_accuracy", "reward_correlation", "reward_spearman",
                       "reward_saturation", "grad_cosine", "explained_fraction")


def _last_tenth_mean(runs: list[dict[str, np.ndarray]], column: str) -> float | None:
    """Mean over runs of a metrics column's mean over the last 10% of updates (NaNs skipped);
    None where no run logs it."""
    vals = []
    for r in runs:
        x = r.get(column)
        if x is None or not len(x):
            continue
        tail = x[-max(1, len(x) // 10):]
        if np.isfinite(tail).any():
            vals.append(float(np.nanmean(tail)))
    return float(np.mean(vals)) if vals else None


def _write_summary_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    cols = [k for k in rows[0] if k != "final_return_per_seed"] if rows else []
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow(["" if r[k] is None else r[k] for k in cols])


# --- merging the parts of a grid -------------------------------------------------------------

def merge(out: Path, parts: list[Path]) -> list[dict[str, Any]]:
    """Joins sweep folders that ran parts of one grid (same config, disjoint runs, e.g. seeds
    0-4 and 5-9 in two device sessions) into a new sweep folder ``out``: the runs' metrics
    copied, ``sweep.json`` with the union of the grids and where each part came from,
    ``timing.json`` with every part's timing, and a fresh summary. The parts are only read.
    Checkpoints are not copied, so the merged folder cannot be resumed (its parts can).

    Raises ``ConfigError`` (naming the folder or run) if a part is not a sweep folder, ran
    another config, repeats a run of another part, or has a run that has not finished.
    """
    import shutil

    out, parts = Path(out), [Path(p) for p in parts]
    if len(parts) < 2:
        raise ConfigError(f"merge needs at least 2 sweep folders, got {len(parts)}")
    if out.exists() and any(out.iterdir()):
        raise ConfigError(f"{out}: exists and is not empty (merge writes a new folder)")
    metas = []
    for p in parts:
        metas.append(read_meta(p))
    base = metas[0]
    base_train = results.json_form(TrainConfig.from_json(base["train"]))
    owner: dict[str, Path] = {}
    grid: list[dict[str, Any]] = []
    for p, m in zip(parts, metas):
        train = results.json_form(TrainConfig.from_json(m["train"]))
        if m["env"] != base["env"] or train != base_train:
            diff = sorted(k for k in set(train) | set(base_train)
                          if train.get(k) != base_train.get(k))
            raise ConfigError(f"{p}: ran another config than {parts[0]} (differs in: "
                              f"{', '.join(diff)}); only parts of one grid can be merged")
        for s in m["grid"]:
            spec = RunSpec(**s)
            if spec.name in owner:
                raise ConfigError(f"run {spec.name} is in both {owner[spec.name]} and {p}")
            owner[spec.name] = p
            rows = p / "runs" / spec.name / "metrics.csv"
            done = read_run(rows) if rows.exists() else {}
            steps = int(done["env_steps"][-1]) if done else 0
            if steps < m["steps_per_run"]:
                raise ConfigError(f"run {spec.name} in {p} has {steps:,} of "
                                  f"{m['steps_per_run']:,} env steps; finish it first "
                                  f"(predilect sweep --resume {p})")
            grid.append(s)
    order = {m: i for i, m in enumerate(dict.fromkeys(s["method"] for s in grid))}
    grid.sort(key=lambda s: (order[s["method"]], s["queries"], str(s.get("settings", ())),
                             s["seed"]))
    out.mkdir(parents=True, exist_ok=True)
    for s in grid:
        name = RunSpec(**s).name
        shutil.copytree(owner[name] / "runs" / name, out / "runs" / name)
    timing = {}
    for i, p in enumerate(parts):
        t = p / "timing.json"
        for k, v in (json.loads(t.read_text()) if t.exists() else {}).items():
            timing[f"part-{i}/{k}"] = v
    results.write_json(out / "timing.json", timing)
    meta = {"args": base["args"], "train": base["train"], "env": base["env"], "grid": grid,
            "steps_per_run": base["steps_per_run"], "environment": results.environment_info(),
            "merged_from": [{"folder": str(p), "runs": len(m["grid"]), "args": m["args"],
                             "environment": m.get("environment")}
                            for p, m in zip(parts, metas)]}
    results.write_json(out / "sweep.json", meta)
    return summarize(out)
