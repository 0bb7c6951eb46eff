"""Run folders: resolved config, per-update metrics (CSV) and a final summary."""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import platform
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np


from predilect_jax.config.base import _jsonable, json_form  # noqa: E402,F401  (their home)


_PACKAGE_ROOT = Path(__file__).resolve().parents[2]  # the repository: above predilect_jax/runs/
SOURCE_DIRS = ("predilect_jax", "envs")


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", *args], capture_output=True, text=True,
                             cwd=_PACKAGE_ROOT, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout if out.returncode == 0 else None


def git_commit() -> str:
    return (_git("rev-parse", "HEAD") or "").strip() or "unknown"


def git_dirty() -> bool | None:
    """True if tracked files differ from the commit (None: no git checkout here)."""
    out = _git("status", "--porcelain", "--untracked-files=no")
    return None if out is None else bool(out.strip())


def source_digest(root: str | os.PathLike = _PACKAGE_ROOT) -> str:
    """SHA-256 over the paths and bytes of every ``.py`` file under ``SOURCE_DIRS`` of ``root``:
    names the code that ran even where the git metadata is stale, absent or dirty."""
    import hashlib

    h = hashlib.sha256()
    root = Path(root)
    for d in SOURCE_DIRS:
        for f in sorted((root / d).rglob("*.py")):
            h.update(f.relative_to(root).as_posix().encode() + b"\0")
            h.update(f.read_bytes() + b"\0")
    return h.hexdigest()


def environment_info() -> dict[str, Any]:
    import jax

    return {
        "jax": jax.__version__,
        "devices": [str(d) for d in jax.devices()],
        "python": platform.python_version(),
        "host": platform.node(),
        "git_commit": git_commit(),
        "git_dirty": git_dirty(),
        "source_sha256": source_digest(),
        "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def new_run_dir(root: str | os.PathLike, name: str) -> Path:
    """A fresh folder ``root/name-YYYYmmdd-HHMMSS[-k]``; never reuses an existing one."""
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    name = name.replace(":", "-").replace("/", "-")  # an env spec, pkg.module:Class
    stamp = time.strftime("%Y%m%d-%H%M%S")
    path = root / f"{name}-{stamp}"
    k = 1
    while path.exists():
        path = root / f"{name}-{stamp}-{k}"
        k += 1
    path.mkdir()
    return path


LOCK_NAME = ".predilect.lock"
_held_locks: dict[Path, Any] = {}


def lock_folder(folder: str | os.PathLike) -> None:
    """Makes this process the only writer of ``folder`` until it exits: an exclusive
    ``flock`` on ``folder/.predilect.lock``, which the system drops when the process ends in
    any way, so a crashed or killed writer never leaves the folder locked. A second process
    gets a ``ConfigError`` naming the folder and the pid that holds it. Taking a lock this
    process holds already does nothing."""
    import fcntl

    from predilect_jax.config import ConfigError

    folder = Path(folder).resolve()
    if folder in _held_locks:
        return
    f = open(folder / LOCK_NAME, "a+")
    try:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        f.seek(0)
        pid = f.read().strip() or "unknown"
        f.close()
        raise ConfigError(f"{folder}: another predilect process (pid {pid}) is writing to it; "
                          "wait for it to end or stop it, then run the command again") from None
    f.seek(0)
    f.truncate()
    f.write(str(os.getpid()))
    f.flush()
    _held_locks[folder] = f


def write_json(path: Path, obj: Any) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(_jsonable(obj), indent=2, sort_keys=True) + "\n")
    os.replace(tmp, path)


def read_metrics(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def last_returns(history: np.ndarray) -> np.ndarray:
    """Mean of the last 10% of finite episode-return entries per run; ``history`` ``[R, U]``."""
    out = []
    for row in np.asarray(history, dtype=float):
        finite = row[np.isfinite(row)]
        if finite.size == 0:
            out.append(np.nan)
            continue
        k = max(1, finite.size // 10)
        out.append(float(finite[-k:].mean()))
    return np.asarray(out)


def invoked_as(argv0: str | None = None) -> str:
    """The command the user ran ``predilect`` with, to print in a line they can paste: the
    executable as invoked (a relative path stays relative, a bare name on PATH stays bare,
    ``python -m predilect_jax.cli`` stays that), never a bare name the shell would not find."""
    import shutil
    import sys

    prog = argv0 if argv0 is not None else (sys.argv[0] if sys.argv and sys.argv[0] else "")
    if not prog or prog.endswith("__main__.py") or prog in ("-c", "-m"):  # -m: cli/__main__
        return f"{sys.executable} -m predilect_jax.cli"
    if os.sep not in prog:
        found = shutil.which(prog)
        return prog if found else os.path.abspath(prog)
    rel = os.path.relpath(prog)
    if rel.startswith(".."):
        return os.path.abspath(prog)
    return rel if os.sep in rel else f".{os.sep}{rel}"
