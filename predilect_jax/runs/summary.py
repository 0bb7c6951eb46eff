"""What a sweep folder holds, read back: its metadata (``read_meta``), each run's metrics
(``read_run``), the statistics of a grid (``summarize``: final true return with its 95%
interval, AUC, diagnostics, per group of seeds) and the merge of folders that ran parts of one
grid (``merge``).
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

import numpy as np

from predilect_jax.runs import results
from predilect_jax.runs.grid import RunSpec
from predilect_jax.config import ConfigError, training_form
from predilect_jax.core.train import TrainConfig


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
            "final_return_seeds": [s.seed for s in members if s.name in data],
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
    cols = [k for k in rows[0] if k not in ("final_return_per_seed", "final_return_seeds")
            ] if rows else []
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow(["" if r[k] is None else r[k] for k in cols])



def merge(out: Path, parts: list[Path]) -> list[dict[str, Any]]:
    """Joins sweep folders that ran parts of one grid (same config, disjoint runs, e.g. seeds
    0-4 and 5-9 in two device sessions) into a new sweep folder ``out``: the runs' metrics
    copied, ``sweep.json`` with the union of the grids and where each part came from,
    ``timing.json`` with every part's timing, and a fresh summary. The parts are only read.
    Checkpoints are not copied, so the merged folder cannot be resumed (its parts can).

    Parts may differ in their default budget (``TrainConfig.queries``: one sweep per budget,
    as experiments/query_efficiency_rl.sh runs them; each run's budget is in its grid entry)
    and in ``pref.eval_every`` (how often the reward model was measured; training does not
    depend on it). Raises ``ConfigError`` (naming the folder or run) if a part is not a sweep
    folder, ran another config, repeats a run of another part, or has a run that has not
    finished.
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

    def grid_config(train: dict) -> dict:  # what every run of a part shares
        d = results.json_form(TrainConfig.from_json(train))
        d.pop("queries", None)  # the default budget: each run's own is in its grid entry
        return training_form(d)

    base_train = grid_config(base["train"])
    owner: dict[str, Path] = {}
    grid: list[dict[str, Any]] = []
    for p, m in zip(parts, metas):
        train = grid_config(m["train"])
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
                                  f"({results.invoked_as()} sweep --resume {p})")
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
