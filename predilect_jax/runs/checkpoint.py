"""Checkpoints of the whole train state with orbax, verified on restore.

``Checkpoints(dir)`` keeps the last ``keep`` steps (a step = chunks completed). Each save is
orbax's atomic write (a temporary folder renamed when complete) followed by a manifest with the
SHA-256 of every file of that step, itself written atomically. On restore the newest step whose
manifest exists and matches, and which orbax can read, is used; every step skipped is reported
with the file at fault, so a partial or corrupt checkpoint never goes unnoticed and never stops a
resume while an older good one exists.
"""

from __future__ import annotations

import hashlib

import json
import math
import os
import shutil
import time
from pathlib import Path
from typing import Any, Callable

import jax
import numpy as np
import orbax.checkpoint as ocp


def _digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _without_empty(tree: Any) -> Any:
    """``tree`` with its zero-size leaves replaced by ``None`` (an empty node)."""
    return jax.tree.map(lambda x: None if math.prod(x.shape) == 0 else x, tree)


def _with_empty(stored: Any, abstract: Any) -> Any:
    """Puts back the zero-size leaves of ``abstract`` (shape, dtype, sharding) into ``stored``."""
    leaves = jax.tree.leaves(stored)[::-1]

    def leaf(a):
        if math.prod(a.shape) == 0:
            return jax.device_put(np.zeros(a.shape, a.dtype), a.sharding)
        return leaves.pop()
    return jax.tree.map(leaf, abstract)


def _files(step_dir: Path) -> dict[str, str]:
    return {str(p.relative_to(step_dir)): _digest(p)
            for p in sorted(step_dir.rglob("*")) if p.is_file()}


class CheckpointError(RuntimeError):
    """No usable checkpoint; the message names the files at fault."""


class Checkpoints:
    def __init__(self, directory: str | os.PathLike, keep: int = 3,
                 report: Callable[[str], None] = print, writer: bool = True):
        """``writer``: this process owns the folder (holds its lock). Only a writer removes
        unfinished saves and sets unusable steps aside; a reader leaves the folder as it is."""
        self.dir = Path(directory).absolute()
        self.writer = writer
        self.dir.mkdir(parents=True, exist_ok=True)
        self.manifests = self.dir / "manifests"
        self.manifests.mkdir(exist_ok=True)
        self.report = report
        for tmp in sorted((self.dir / "steps").glob("*.orbax-checkpoint-tmp*")) if writer else ():
            shutil.rmtree(tmp, ignore_errors=True)  # a save that never finished (a crash, a
            self.report(f"removed the unfinished save {tmp}")  # full disk): nothing to keep
        self._mngr = ocp.CheckpointManager(
            self.dir / "steps",
            options=ocp.CheckpointManagerOptions(max_to_keep=keep, create=True,
                                                 enable_async_checkpointing=False))

    def _step_dir(self, step: int) -> Path:
        return self.dir / "steps" / str(step)

    def save(self, step: int, state: Any, meta: dict[str, Any] | None = None) -> None:
        """Writes ``state`` (any pytree of arrays) as ``step``, then its manifest."""
        # orbax refuses zero-size arrays (MJX data has some, e.g. ``act`` of a model without
        # activation states); they hold nothing, so they are stored as empty nodes and rebuilt
        # from the template's shapes on restore.
        self._mngr.save(step, args=ocp.args.StandardSave(_without_empty(state)), force=True)
        self._mngr.wait_until_finished()
        manifest = {"step": step, "files": _files(self._step_dir(step)), "meta": meta or {}}
        tmp = self.manifests / f"{step}.json.tmp"
        tmp.write_text(json.dumps(manifest, indent=1))
        os.replace(tmp, self.manifests / f"{step}.json")
        kept = {str(s) for s in self._mngr.all_steps()}
        for m in self.manifests.glob("*.json"):
            if m.stem not in kept:
                m.unlink()

    def steps(self) -> list[int]:
        return sorted(self._mngr.all_steps())

    def verify(self, step: int) -> str | None:
        """None if step ``step`` is complete and intact, else what is wrong (naming the file)."""
        mpath = self.manifests / f"{step}.json"
        if not mpath.exists():
            return f"{self._step_dir(step)}: no manifest {mpath.name} (the save did not finish)"
        try:
            manifest = json.loads(mpath.read_text())
        except (OSError, ValueError, RecursionError) as e:
            return f"{mpath}: unreadable manifest ({e})"
        files = manifest.get("files") if isinstance(manifest, dict) else None
        if not isinstance(files, dict) or not files:
            return f"{mpath}: the manifest lists no files (not written by a finished save)"
        step_dir = self._step_dir(step)
        for rel, digest in files.items():
            f = step_dir / rel
            if not f.is_file():
                return f"{f}: missing"
            if _digest(f) != digest:
                return f"{f}: contents differ from the manifest (corrupt or truncated)"
        return None

    def _set_aside(self, bad_steps: list[int]) -> None:
        """Moves unusable steps to ``set_aside/`` (kept for inspection, out of orbax's way)."""
        aside = self.dir / "set_aside"
        aside.mkdir(exist_ok=True)
        stamp = time.strftime("%Y%m%d-%H%M%S")
        for s in bad_steps:
            src = self._step_dir(s)
            if src.exists():
                dst = aside / f"{s}-{stamp}"
                os.replace(src, dst)
                self.report(f"moved the unusable step {s} to {dst}")
            (self.manifests / f"{s}.json").unlink(missing_ok=True)
        self._mngr.reload()

    def restore_latest(self, template: Any) -> tuple[int, Any] | None:
        """(step, state) of the newest good checkpoint, or None if there is none at all.

        ``template``: a pytree with the target shapes, dtypes and shardings (arrays or
        ``jax.ShapeDtypeStruct``). Raises ``CheckpointError`` if checkpoints exist but none is
        usable.
        """
        steps = self.steps()
        if not steps:
            return None
        abstract = jax.tree.map(
            lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=getattr(x, "sharding", None)),
            template)
        problems = []
        for step in reversed(steps):
            bad = self.verify(step)
            if bad is None:
                try:
                    stored = self._mngr.restore(
                        step, args=ocp.args.StandardRestore(_without_empty(abstract)))
                    state = _with_empty(stored, abstract)
                    if problems:
                        self.report(f"using checkpoint step {step} instead")
                        if self.writer:
                            self._set_aside([s for s in steps if s > step])
                    return step, state
                except Exception as e:  # orbax raises many types for unreadable data
                    bad = f"{self._step_dir(step)}: orbax could not read it ({type(e).__name__}: {e})"
            problems.append(bad)
            self.report(f"checkpoint skipped: {bad}")
        older = (f" (the {len(problems) - 1} older steps are unusable too, as reported above)"
                 if len(problems) > 1 else "")
        raise CheckpointError(f"no usable checkpoint in {self.dir}: {problems[0]}{older}; the "
                              "files stay where they are")
