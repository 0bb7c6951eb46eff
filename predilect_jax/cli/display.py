"""What a running sweep (or `predilect train`, a sweep of one method) shows: a progress bar over
the grid's env steps and a live table of returns per (method, budget)."""

from __future__ import annotations

import hashlib
import json
import os
import sys
import time
from pathlib import Path

import jax
import numpy as np
from rich.console import Console
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                           TimeElapsedColumn, TimeRemainingColumn)
from rich.table import Table

from predilect_jax.runs import results


COMPILE_TIMES = "predilect-compile-seconds.json"  # in the compilation cache's folder


def compile_key(train_json: dict, runs: int) -> str:
    """What a sweep's compile time is remembered under: its config, run count and backend."""
    text = json.dumps([train_json, runs, jax.default_backend()], sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _compile_times(cache: Path) -> dict:
    try:
        times = json.loads((cache / COMPILE_TIMES).read_text())
    except (OSError, ValueError):
        return {}
    return times if isinstance(times, dict) else {}


def compiling_line(command: str, cache: Path, key: str) -> str:
    """The line printed once every check has passed, before compiling: how long the same
    program took to compile here last time, or what a first compile takes."""
    last = _compile_times(cache).get(key)
    when = (f"last time here: {last:.0f} s" if isinstance(last, (int, float)) else
            "a first compile takes about a minute on a 2-core CPU, less once cached in "
            f"{cache}")
    return (f"predilect {command}: settings checked; compiling the program ({when}); the first "
            "progress comes after it")


def record_compile(cache: Path, key: str, seconds: float | None) -> None:
    """Remembers ``seconds`` for ``key``; a cache folder that cannot be written is left be."""
    if seconds is None:
        return
    times = _compile_times(cache)
    times[key] = round(seconds, 1)
    tmp = cache / f".{COMPILE_TIMES}.{os.getpid()}"
    try:
        cache.mkdir(parents=True, exist_ok=True)
        tmp.write_text(json.dumps(times, indent=1, sort_keys=True))
        os.replace(tmp, cache / COMPILE_TIMES)
    except OSError:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass


class SweepDisplay:
    """Progress of a sweep: a bar over all env steps of the grid (steps/s, ETA) and a live table
    of the current mean true return per (method, budget). Without a terminal it prints one line
    per chunk instead; ``quiet`` drops both, but never the messages (resume, skipped
    checkpoints, batching) nor the final summary."""

    def __init__(self, quiet: bool = False, folder: Path | None = None):
        self.console = Console(stderr=True, quiet=quiet, soft_wrap=True)
        self.notes = Console(stderr=True, soft_wrap=True)  # resumes, skipped checkpoints, batching: always shown
        self.folder = folder
        self.live = None
        self.recent: dict[tuple[str, int], dict[str, float]] = {}
        self.total = 0

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.live is not None:
            self.live.stop()
            self.live = None

    def _table(self) -> Table:
        t = Table(title="mean true return of the latest finished episodes")
        for col in ("method", "queries", "runs", "return"):
            t.add_column(col)
        for (m, q), v in sorted(self.recent.items()):
            t.add_row(m, str(q or "-"), str(v["runs"]), f"{v['ret']:.2f}")
        return t

    def __call__(self, event: str, **info):
        if event == "message":
            self.notes.print(info["text"])
        elif event == "start":
            specs = info["specs"]
            self.total = info["steps_per_run"] * len(specs)
            self.console.print(
                f"sweep: {len(specs)} runs x {info['steps_per_run']:,} env steps on "
                f"{info['devices']} device(s), {len(info['batches'])} batch(es) of up to "
                f"{info['batch_size']} runs (compiled in {info['compile_seconds']:.0f} s); "
                f"folder {self.folder}")
            self.t0 = time.time()
            if self.console.is_terminal and not self.console.quiet:
                from rich.console import Group
                from rich.live import Live

                columns = (TextColumn("env steps"), BarColumn(), MofNCompleteColumn(),
                           TextColumn("{task.fields[rate]} steps/s"), TimeElapsedColumn(),
                           TextColumn("ETA"), TimeRemainingColumn())
                self.bar = Progress(*columns)
                self.task = self.bar.add_task("steps", total=self.total, rate="-")
                self.group = Group(self.bar, self._table())
                self.live = Live(self.group, console=self.console, refresh_per_second=2)
                self.live.start()
        elif event == "chunk":
            m, specs = info["metrics"], info["specs"]
            groups: dict[tuple[str, int], list[float]] = {}
            for r, s in enumerate(specs):
                v = m["episode_return"][r]
                v = v[np.isfinite(v)]
                if v.size:
                    groups.setdefault((s.label, s.queries), []).append(float(v[-1]))
            for k, v in groups.items():
                self.recent[k] = {"runs": len(v), "ret": float(np.mean(v))}
            done = info["steps_done"]
            rate = info["steps_this_session"] / max(time.time() - self.t0, 1e-9)
            if self.live is not None:
                self.bar.update(self.task, completed=done, rate=f"{rate:,.0f}")
                self.group.renderables[1] = self._table()
            else:
                now = ", ".join(f"{k[0]}/{k[1] or '-'} {v['ret']:.1f}"
                                for k, v in sorted(self.recent.items()))
                self.console.print(f"batch {info['batch']} chunk {info['chunk']}: "
                                   f"{done:,}/{self.total:,} env steps, {rate:,.0f} steps/s; "
                                   f"return {now}")

    def final(self, summary, timing, stopped: dict | None = None, wall: float | None = None):
        """The summary table, marked unfinished where the sweep stopped early (``stopped``:
        the sweep's record of where), and the timing line: training time (chunks run this
        session) and, given ``wall``, the wall time since the command started."""
        title = "sweep summary (final true return, last 10% of updates)"
        if stopped:
            title = (f"sweep summary, UNFINISHED (chunk {stopped['chunk']} of "
                     f"{stopped['chunks']} of batch {stopped['batch']} of "
                     f"{stopped['batches']}; returns so far)")
        t = Table(title=title)
        for col in ("method", "queries", "seeds", "final return", "95% CI", "AUC"):
            t.add_column(col)
        f = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
        from predilect_jax.runs.grid import row_label

        for r in summary:
            t.add_row(row_label(r), str(r["queries"] or "-"), str(r["seeds"]),
                      f(r["final_return_mean"]), "± " + f(r["final_return_ci95"]), f(r["auc"]))
        Console().print(t)
        wall_total = wall
        wall = sum(v["wall_seconds"] for v in timing.values())
        steps = sum(v["env_steps"] for v in timing.values())
        since = "" if wall_total is None else (f"; {wall_total:.0f} s wall since the command "
                                                f"started (imports and compilation included)")
        print(f"{steps:,} env steps in {wall:.1f} s of training ({steps / max(wall, 1e-9):,.0f} "
              f"steps/s){since}; results in {self.folder}")

    def end(self, out: dict, wall: float | None = None, plot: bool = True) -> None:
        """After the live display has stopped (so nothing here is redrawn away): the summary
        (``final``), where a stopped sweep stopped and the command that continues it (on
        stderr), and the folder's plots unless ``plot`` is False."""
        stopped = out.get("stopped")
        self.final(out["summary"], out["timing"], stopped, wall)
        if stopped:
            kept = (f"the checkpoint after chunk {stopped['checkpoint']} is kept"
                    if stopped["checkpoint"] else "no chunk of it finished, so no checkpoint "
                    "was written and resuming starts the batch again")
            print(f"stopped after chunk {stopped['chunk']} of {stopped['chunks']} of batch "
                  f"{stopped['batch']} {stopped['why']}; {kept}; continue with: "
                  f"{results.invoked_as()} sweep --resume {self.folder}", file=sys.stderr)
        if plot:
            self.plots()

    def plots(self) -> None:
        """Draws the folder's plots into FOLDER/plots/ and says where; a plot that cannot be
        drawn is one line, and the run's results stand."""
        from predilect_jax.analysis import plots

        try:
            written = plots.plot_sweep(self.folder, self.folder / "plots")
        except Exception as e:  # a plot is a view of the results, never a reason to fail
            print(f"plots not drawn ({type(e).__name__}: {e}); try: {results.invoked_as()} "
                  f"plot {self.folder}", file=sys.stderr)
            return
        print(f"plots: {', '.join(str(p) for p in written if p.suffix == '.png')}")
