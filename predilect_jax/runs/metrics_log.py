"""A run's metrics on disk: one row per PPO update, the same columns in every format.

``runs/<run>/metrics.csv`` (blank cell: no value, e.g. no episode ended in that update),
``runs/<run>/metrics.jsonl`` (one object per update, the CSV's columns as keys, ``null`` for a
blank) and, with ``tensorboard=True``, TensorBoard event files in ``runs/<run>/tensorboard/``
(one scalar per column, at step = update; needs ``tensorboardX``).

A resumed run drops the rows written after its checkpoint (``truncate``) and writes them again;
its event files are reopened with ``purge_step`` at that update, so TensorBoard discards the
old ones. A folder resumed by code that logs other metrics keeps every column: new ones are
added to the header (blank in the rows written before), and ones no longer logged stay blank.
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

import numpy as np

from predilect_jax.config import ConfigError


def tensorboard_writer_class():
    """tensorboardX's ``SummaryWriter``; a ConfigError saying how to install it if missing."""
    try:
        from tensorboardX import SummaryWriter
    except ImportError:
        raise ConfigError("--tensorboard needs the tensorboardX package: pip install "
                          "tensorboardX (or leave --tensorboard out; metrics.csv and "
                          "metrics.jsonl hold the same scalars)") from None
    return SummaryWriter


class RunMetrics:
    """The metrics files of one run folder (``folder`` = ``runs/<run>``)."""

    def __init__(self, folder: Path, tensorboard: bool = False,
                 on_widen=lambda added: None):
        self.folder = Path(folder)
        self.csv = self.folder / "metrics.csv"
        self.jsonl = self.folder / "metrics.jsonl"
        self.tensorboard = tensorboard
        self.on_widen = on_widen
        self._tb = None
        self._purge: int | None = None

    def truncate(self, rows: int) -> None:
        """Keeps the first ``rows`` updates (``rows = 0``: removes the files' rows and header);
        later event files start with ``purge_step = rows``."""
        if rows == 0:
            for p in (self.csv, self.jsonl):
                p.unlink(missing_ok=True)
        else:
            if self.csv.exists():
                with open(self.csv, newline="") as f:
                    lines = list(csv.reader(f))
                _atomic_write(self.csv, lambda f: csv.writer(f).writerows(lines[: rows + 1]))
            if self.jsonl.exists():
                kept = self.jsonl.read_text().splitlines(keepends=True)[:rows]
                _atomic_write(self.jsonl, lambda f: f.writelines(kept))
        self.close()
        self._purge = rows

    def append(self, metrics: dict[str, np.ndarray], r: int, first_update: int) -> None:
        """Appends run ``r``'s rows of a chunk: ``metrics[name]`` is ``[runs, updates]``."""
        self.folder.mkdir(parents=True, exist_ok=True)
        names = sorted(metrics)
        header = ["update", *names]
        if self.csv.exists() and self.csv.stat().st_size > 0:
            with open(self.csv, newline="") as f:
                old = next(csv.reader(f))
            added = [n for n in header if n not in old]
            if added:
                self._widen(old + added)
                self.on_widen(added)
            header = old + added
        else:
            with open(self.csv, "w", newline="") as f:
                csv.writer(f).writerow(header)
        rows = []
        k = np.asarray(metrics[names[0]]).shape[1]
        for i in range(k):
            row: dict[str, float | int | None] = dict.fromkeys(header)
            row["update"] = first_update + i
            for n in names:
                v = float(np.asarray(metrics[n])[r, i])
                row[n] = None if math.isnan(v) else v
            rows.append(row)
        with open(self.csv, "a", newline="") as f:
            w = csv.writer(f)
            for row in rows:
                w.writerow([row["update"]] + ["" if row[n] is None else f"{row[n]:.7g}"
                                              for n in header[1:]])
        with open(self.jsonl, "a") as f:
            for row in rows:
                f.write(json.dumps({n: _short(v) for n, v in row.items()}) + "\n")
        if self.tensorboard:
            self._write_events(rows)

    def close(self) -> None:
        if self._tb is not None:
            self._tb.close()
            self._tb = None

    def _write_events(self, rows: list[dict]) -> None:
        if self._tb is None:
            writer = tensorboard_writer_class()
            self._tb = writer(str(self.folder / "tensorboard"), purge_step=self._purge)
        for row in rows:
            for n, v in row.items():
                if n != "update" and v is not None:
                    self._tb.add_scalar(n, v, global_step=row["update"])
        self._tb.flush()

    def _widen(self, header: list[str]) -> None:
        """Rewrites metrics.csv (atomically) under a longer ``header``; old rows get blanks."""
        with open(self.csv, newline="") as f:
            lines = list(csv.reader(f))
        width = len(header)

        def write(f):
            w = csv.writer(f)
            w.writerow(header)
            w.writerows(row + [""] * (width - len(row)) for row in lines[1:])

        _atomic_write(self.csv, write)


def _short(v):
    """A value as the CSV writes it (7 significant digits), so both files agree exactly."""
    return v if v is None or isinstance(v, int) else float(f"{v:.7g}")


def _atomic_write(path: Path, write) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "w", newline="") as f:
        write(f)
    os.replace(tmp, path)
