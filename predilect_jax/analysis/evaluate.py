"""Evaluation of finished (or stopped) runs: ``evaluate_runs`` rolls out each run's policy in
fresh envs, vmapped over the runs of one program and over episodes, compiled once, and
reports per run the true return (mean and 95% interval over episodes), the learned-reward
return, the episode length and the per-step feature means, beside the training's own final
return (its metrics). Every run is evaluated with the same key (``seed``): the same initial
states for every run, so runs are compared on equal terms.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from predilect_jax.runs import results
from predilect_jax.runs.run import Run, compiled_rollout
from predilect_jax.runs.summary import ci95, read_run

GROUP = 32  # runs per compiled evaluation (the last group padded)


def rollouts(runs: list[Run], episodes: int, seed: int = 0,
             deterministic: bool = False) -> list[dict[str, np.ndarray]]:
    """``Run.rollout`` of every run with the key ``PRNGKey(seed)``, as numpy; runs must share
    one program (one folder). Groups of ``GROUP`` runs are vmapped in one compiled call."""
    if not runs:
        return []
    key = jax.random.PRNGKey(seed)
    size = min(GROUP, len(runs))
    fn = compiled_rollout(runs[0].program, episodes, deterministic, vmapped=True)
    out = []
    for i in range(0, len(runs), size):
        part = runs[i:i + size]
        padded = part + [part[-1]] * (size - len(part))
        stacked = jax.tree.map(lambda *x: jnp.stack(x), *[r.params for r in padded])
        got = jax.device_get(fn(key, stacked))
        out += [{k: np.asarray(v[j]) for k, v in got.items()} for j in range(len(part))]
    return out


def training_final(run: Run) -> float | None:
    """The run's final true return as its training recorded it (the mean of the last 10% of
    its episode returns, ``summary.json``'s per-seed value), or None without metrics."""
    folder = run.info.get("folder")
    path = Path(folder) / "runs" / run.name / "metrics.csv" if folder else None
    if path is None or not path.is_file():
        return None
    data = read_run(path)
    if not data or "episode_return" not in data:
        return None
    x = float(results.last_returns(data["episode_return"][None])[0])
    return x if np.isfinite(x) else None


def _num(x) -> float | None:
    x = float(x) if x is not None else None
    return x if x is not None and np.isfinite(x) else None


def evaluate_runs(runs: list[Run], episodes: int = 16, seed: int = 0,
                  deterministic: bool = False) -> list[dict[str, Any]]:
    """One JSON-ready row per run (see the module docstring)."""
    rows = []
    for run, got in zip(runs, rollouts(runs, episodes, seed, deterministic)):
        info = run.info
        feats = got["feature_mean"].mean(0)
        learned = run.learns_reward
        rows.append({
            "run": run.name, "method": run.spec.method,
            "queries": run.spec.queries if learned else None, "seed": run.spec.seed,
            **{k: v for k, v in run.spec.settings},
            "episodes": episodes, "eval_seed": seed, "deterministic": deterministic,
            "true_return_mean": _num(got["true_return"].mean()),
            "true_return_ci95": ci95(got["true_return"]),
            "true_return_per_episode": [float(x) for x in got["true_return"]],
            "learned_return_mean": _num(got["learned_return"].mean()) if learned else None,
            "learned_return_ci95": ci95(got["learned_return"]) if learned else None,
            "length_mean": _num(got["length"].mean()),
            "features": {n: _num(v) for n, v in zip(run.env.feature_names, feats)},
            "training_final_return": training_final(run),
            "checkpoint_step": info.get("step"), "chunks": info.get("chunks"),
            "final": info.get("final"), "source": info.get("export") or info.get("folder"),
        })
    return rows


def groups(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows of the runs that differ only in their seed, joined as ``summary.json`` groups
    them: the mean over seeds of each run's mean true return, and its 95% interval."""
    out: dict[tuple, list[dict]] = {}
    for r in rows:
        key = (r["method"], r["queries"], tuple((k, r[k]) for k in r if k not in _ROW_KEYS))
        out.setdefault(key, []).append(r)
    joined = []
    for (method, queries, settings), members in out.items():
        means = np.asarray([m["true_return_mean"] if m["true_return_mean"] is not None
                            else np.nan for m in members])
        learned = np.asarray([m["learned_return_mean"] if m["learned_return_mean"] is not None
                              else np.nan for m in members])
        ok = means[np.isfinite(means)]
        joined.append({"method": method, "queries": queries, **dict(settings),
                       "seeds": len(members), "runs": [m["run"] for m in members],
                       "true_return_mean": float(ok.mean()) if ok.size else None,
                       "true_return_ci95": ci95(means),
                       "learned_return_mean": (float(np.nanmean(learned))
                                               if np.isfinite(learned).any() else None)})
    return joined


_ROW_KEYS = {"run", "method", "queries", "seed", "episodes", "eval_seed", "deterministic",
             "true_return_mean", "true_return_ci95", "true_return_per_episode",
             "learned_return_mean", "learned_return_ci95", "length_mean", "features",
             "training_final_return", "checkpoint_step", "chunks", "final", "source"}


def table(rows: list[dict[str, Any]], title: str):
    """A rich Table of ``rows``, one section per group of seeds: true and learned return (mean
    ± 95% half-width over episodes), the training's final return, length, feature means and
    the checkpoint used (chunks done / chunks of the run)."""
    from rich.table import Table

    feats = list(rows[0]["features"]) if rows else []
    t = Table(title=title)
    for col in ("run", "true return", "learned return", "training final", "length", *feats,
                "checkpoint"):
        t.add_column(col, justify="left" if col == "run" else "right", no_wrap=True)
    f = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
    pm = lambda m, c: "-" if m is None else f(m) + ("" if c is None else f" ± {c:.2f}")  # noqa: E731
    last = None
    for r in rows:
        key = (r["method"], r["queries"], tuple((k, r[k]) for k in r if k not in _ROW_KEYS))
        if last is not None and key != last:
            t.add_section()
        last = key
        ck = "-" if r["checkpoint_step"] is None else (
            f"{r['checkpoint_step']}/{r['chunks']}" + ("" if r["final"] else " (not final)"))
        t.add_row(r["run"], pm(r["true_return_mean"], r["true_return_ci95"]),
                  pm(r["learned_return_mean"], r["learned_return_ci95"]),
                  f(r["training_final_return"]), f(r["length_mean"]),
                  *[f(r["features"][k]) for k in feats], ck)
    return t
