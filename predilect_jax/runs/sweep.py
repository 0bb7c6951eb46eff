"""Sweeps: a grid of runs (method x budget x seed) as one compiled, vmapped, sharded program.

Every run of the grid differs only in dynamic values (``DynamicParams``), so the whole grid is one
program with a leading run axis. The run axis is laid out over all devices with a ``Mesh`` and a
``NamedSharding`` (no ``pmap``); the grid is padded to a multiple of the device count with copies
of its last run, whose results are dropped. If the program for the whole grid does not fit the
device memory, the grid runs in as few batches as needed (each batch one compiled program of the
same shape), and the host says so.

Sweep folder::

  sweep.json                 resolved config, grid, batches, versions, devices, git commit
  runs/<run>/metrics.csv     one row per PPO update (metrics_log); metrics.jsonl the same rows
  runs/<run>/tensorboard/    the same scalars as TensorBoard event files (--tensorboard)
  checkpoints/batch-<b>/     orbax checkpoints of the batch's whole train state
  timing.json                wall time and env steps/s per batch
  summary.json, summary.md   final true return (mean, 95% CI) and AUC per (method, budget)

Multi-host: call ``jax.distributed.initialize()`` in every process before the sweep
(``predilect sweep --distributed``); ``jax.devices()`` is then every host's devices and the mesh
spans them; process 0 writes the folder.
"""

from __future__ import annotations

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

from predilect_jax.runs import results
from predilect_jax.runs.checkpoint import Checkpoints
from predilect_jax.runs.faults import DiskFullError, StopOnSignal, is_disk_full
from predilect_jax.runs.grid import RunSpec, grid_params
from predilect_jax.runs.metrics_log import RunMetrics
from predilect_jax.config import ConfigError
from predilect_jax.runs.summary import summarize
from predilect_jax.core.train import TrainConfig, TrainProgram, make_train, vmap_chunk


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



class Sweep:
    """A sweep folder and the host loop that fills it.

    ``progress(event, **info)`` is called for "start", "chunk", "batch_done" and "message".
    """

    def __init__(self, cfg: TrainConfig, specs: list[RunSpec], folder: Path, meta: dict[str, Any],
                 checkpoint_every: int = 10, max_batch: int | None = None,
                 progress: Callable[..., None] | None = None, time_limit: float | None = None,
                 prog: TrainProgram | None = None, tensorboard: bool = False):
        self.cfg, self.specs, self.folder = cfg, specs, Path(folder)
        self.meta = meta
        self.checkpoint_every = checkpoint_every
        self.max_batch = max_batch
        self.compile_seconds: float | None = None  # set by run(): the chunk's AOT compile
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
        self.tensorboard = tensorboard
        self._logs: dict[str, RunMetrics] = {}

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

    def _metrics(self, spec: RunSpec) -> RunMetrics:
        if spec.name not in self._logs:
            self._logs[spec.name] = RunMetrics(self._run_dir(spec), self.tensorboard,
                                               on_widen=self._tell_widened)
        return self._logs[spec.name]

    def _tell_widened(self, added: list[str]) -> None:
        if not self._told_widened:
            self._told_widened = True
            self.progress("message", text=f"{self.folder / 'runs'}: metrics.csv gains the "
                          f"columns {', '.join(added)} (blank in the rows written before this "
                          "resume)")

    def run(self) -> dict[str, Any]:
        """Runs every batch not finished yet; the metrics files are closed however it ends. The
        first SIGTERM or SIGINT stops it after the chunk in progress, with a checkpoint
        (``faults.StopOnSignal``); a disk that fills raises ``DiskFullError`` saying what is
        intact."""
        self._signals = StopOnSignal(lambda text: self.progress("message", text=text))
        try:
            with self._signals:
                return self._run()
        finally:
            for log in self._logs.values():
                log.close()

    def _write(self, what: str, write: Callable[[], None], saved: int, b: int) -> None:
        """Runs ``write``; a write refused for lack of space becomes one ``DiskFullError`` that
        names it, the checkpoint kept (after chunk ``saved`` of batch ``b``) and how to go on."""
        try:
            write()
        except Exception as e:
            if not is_disk_full(e):
                raise
            kept = (f"the checkpoint after chunk {saved} of batch {b} and every metrics row up "
                    "to it are intact" if saved else
                    f"batch {b} has no checkpoint yet and will start again")
            raise DiskFullError(f"{self.folder}: no space left on device while writing {what}; "
                                f"{kept}; free some space, then: {results.invoked_as()} sweep "
                                f"--resume {self.folder}") from None

    def _run(self) -> dict[str, Any]:
        cfg = self.cfg
        t0 = time.time()
        size, batches = self.plan_batches()
        self.compile_seconds = time.time() - t0  # the chunk's program, AOT
        if len(batches) > 1:
            self.progress("message", text=f"the grid of {len(self.specs)} runs does not fit in one "
                          f"program: {len(batches)} batches of up to {size} runs")
        timing = json.loads((self.folder / "timing.json").read_text()) if (
            self.folder / "timing.json").exists() else {}
        self.progress("start", specs=self.specs, batches=batches, batch_size=size,
                      steps_per_run=cfg.num_chunks * cfg.steps_per_chunk,
                      devices=self.num_devices, compile_seconds=self.compile_seconds)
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
                if self.writer:
                    self._metrics(s).truncate(start * cfg.updates_per_chunk)
            if start >= cfg.num_chunks:
                self.progress("batch_done", batch=b, skipped=True)
                continue
            t0 = time.time()
            saved = done = start

            def save(done):
                self._write(f"the checkpoint after chunk {done}", lambda: ckpt.save(
                    done, state, {"batch": b, "runs": [s.name for s in specs]}), saved, b)
                return done

            for c in range(start, cfg.num_chunks):
                if self._signals.requested:  # came after the last chunk's checkpoint decision
                    saved = save(done) if done > saved else saved
                    break
                state, metrics = self._chunk(state, dyn, jnp.int32(c))
                metrics = jax.device_get(metrics)
                if self.writer:
                    self._write("the metrics of the runs", lambda: [
                        self._metrics(s).append(metrics, r, c * cfg.updates_per_chunk)
                        for r, s in enumerate(specs)], saved, b)
                done = c + 1
                chunk_s = (time.time() - t0) / (done - start)
                stop = done < cfg.num_chunks and (self._signals.requested is not None or (
                    self.time_limit is not None and
                    time.time() - self.started + 2 * chunk_s > self.time_limit))
                if done % self.checkpoint_every == 0 or done == cfg.num_chunks or stop:
                    saved = save(done)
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
                why = (f"on {self._signals.requested}" if self._signals.requested
                       else "at the time limit")
                return {"summary": summarize(self.folder) if self.writer else [],
                        "timing": timing, "batches": batches, "complete": False,
                        "stopped": {"batch": b, "batches": len(batches), "chunk": done_chunks,
                                    "chunks": cfg.num_chunks, "why": why,
                                    "checkpoint": saved}}
            self.progress("batch_done", batch=b, skipped=False)
        summary = summarize(self.folder) if self.writer else []
        return {"summary": summary, "timing": timing, "batches": batches, "complete": True}



def load_run_state(folder: str | Path, run: str | None = None):
    """(program, train state) of one run of a sweep folder, from its newest good checkpoint.

    ``run``: a run name such as ``ppo-true-q0-s0`` (default: the grid's first run). The state
    is that run's slice of its batch, on the default device (``runs.run.restore_batches``)."""
    from predilect_jax.runs.run import check_runs, restore_batches, run_names

    run = run or run_names(folder)[0]
    check_runs(folder, [run])
    for prog, runs, _, state in restore_batches(folder, [run]):
        i = runs.index(run)
        return prog, jax.tree.map(lambda x: jnp.asarray(x[i]), state)
    raise ConfigError(f"{folder}: no checkpoint holds run {run!r}")
