"""Figures of a sweep folder: learning curves per budget and final return vs queries.

Reads whatever rows the runs have written, so it works on a sweep that is still running (each
group's curve stops at its shortest run).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import numpy as np

from predilect_jax.runs import grid, summary
from predilect_jax.config import TRUE_REWARD

_COLORS = {TRUE_REWARD: "#444444", "baseline": "#1f77b4", "predilect": "#d62728",
           "llm-only": "#2ca02c"}


def _smooth(x: np.ndarray, k: int) -> np.ndarray:
    """Trailing moving average over ``k`` updates, ignoring NaN (no episode finished in that
    update). Where a window holds no finished episode the last value is carried forward, so
    long episodes (HalfCheetah: one finish every 62.5 paper-preset updates) draw one line."""
    ok = np.isfinite(x)
    v = np.where(ok, x, 0.0)
    c = np.cumsum(np.insert(v, 0, 0.0))
    n = np.cumsum(np.insert(ok.astype(float), 0, 0.0))
    i = np.arange(1, x.size + 1)
    lo = np.maximum(0, i - k)
    with np.errstate(invalid="ignore", divide="ignore"):
        y = (c[i] - c[lo]) / (n[i] - n[lo])
    ok = np.isfinite(y)
    last = np.maximum.accumulate(np.where(ok, np.arange(y.size), -1))
    return np.where(last >= 0, y[np.maximum(last, 0)], np.nan)


FEW_SEEDS = 6  # below this many seeds a curve's band is +-1 standard error, not a 95% CI


def _band(curves: np.ndarray) -> tuple[np.ndarray, np.ndarray, str]:
    """Mean and band half-width over seeds, per update (curves ``[S, U]``), and what the band
    is: the 95% CI (Student t) from ``FEW_SEEDS`` seeds up, +-1 standard error below (with
    2-5 seeds the t quantile, 12.7 at 2, makes a CI band so wide that every curve's axis
    flattens it), "" for one seed."""
    with warnings.catch_warnings():  # columns before any run's first episode are all NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(curves, axis=0)
        n = np.sum(np.isfinite(curves), axis=0)
        if curves.shape[0] >= FEW_SEEDS:
            return mean, summary.ci95_columns(curves), "95% CI"
        if curves.shape[0] < 2:
            return mean, np.zeros_like(mean), ""
        se = np.nanstd(curves, axis=0, ddof=1) / np.sqrt(np.maximum(n, 1))
        return mean, np.where(n >= 2, se, 0.0), "+-1 s.e."


def _styles(labels, method_of) -> dict[str, tuple[Any, str]]:
    """(colour, line style) per curve label: a method's colour for a method alone; with grid
    settings, one colour per label from a qualitative map, ppo-true dashed."""
    import matplotlib

    cmap = matplotlib.colormaps["tab10"]
    plain = all(lab == method_of[lab] for lab in labels)
    out = {}
    for i, lab in enumerate(labels):
        m = method_of[lab]
        color = _COLORS.get(m) if plain or m == TRUE_REWARD else cmap(i % 10)
        out[lab] = (color, "--" if m == TRUE_REWARD else "-")
    return out


def _group_curves(specs, data, label, queries, smooth, metric="episode_return"):
    runs = [data[s.name] for s in specs
            if s.label == label and s.queries == queries and s.name in data]
    if not runs:
        return None
    u = min(len(r[metric]) for r in runs)
    steps = runs[0]["env_steps"][:u]
    curves = np.stack([_smooth(r[metric][:u], smooth) for r in runs])
    return steps, curves


def plot_sweep(folder: Path, out: Path, smooth: int | None = None,
               metric: str = "episode_return") -> list[Path]:
    """Writes curves.{png,svg} and final_vs_queries.{png,svg} into ``out``; returns the paths.
    Another ``metric`` (a metrics.csv column) draws its curves as ``curves_<metric>.*`` only."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    meta, specs, data = summary.load(folder)
    out.mkdir(parents=True, exist_ok=True)
    labels = list(dict.fromkeys(s.label for s in specs))  # a method, or a method and settings
    method_of = {s.label: s.method for s in specs}
    styles = _styles(labels, method_of)
    budgets = sorted({s.queries for s in specs if s.method != TRUE_REWARD}) or [0]
    longest = max((len(d["episode_return"]) for d in data.values()), default=1)
    if data and metric not in next(iter(data.values())):
        raise KeyError(f"metric {metric!r} is not a column of the runs' metrics.csv; allowed: "
                       f"{', '.join(sorted(next(iter(data.values()))))}")
    k = smooth or max(1, longest // 50)

    fig, axes = plt.subplots(1, len(budgets), figsize=(5 * len(budgets), 4), squeeze=False,
                             sharey=True)
    for ax, q in zip(axes[0], budgets):
        for m in labels:
            g = _group_curves(specs, data, m, 0 if method_of[m] == TRUE_REWARD else q, k, metric)
            if g is None:
                continue
            steps, curves = g
            mean, half, kind = _band(curves)
            label = f"{m} (n={curves.shape[0]}{', ' + kind if kind else ''})"
            color, style = styles[m]
            ax.plot(steps, mean, color=color, label=label, linestyle=style)
            ax.fill_between(steps, mean - half, mean + half, color=color, alpha=0.2)
        ax.set_title(f"{meta['env']}: {q} queries" if q else meta["env"])
        ax.set_xlabel("env steps")
        ax.grid(alpha=0.3)
    label = "true episode return" if metric == "episode_return" else metric
    axes[0][0].set_ylabel(f"{label} (mean and band)")
    fig.suptitle(f"moving mean over {k} updates", fontsize="small")
    handles = {}
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(lab, h)
    if handles:
        axes[0][0].legend(handles.values(), handles.keys(), loc="best", fontsize="small")
    fig.tight_layout()
    paths = []
    stem = "curves" if metric == "episode_return" else f"curves_{metric}"
    for ext in ("png", "svg"):
        p = out / f"{stem}.{ext}"
        fig.savefig(p, dpi=120)
        paths.append(p)
    plt.close(fig)
    if metric != "episode_return":
        return paths

    rows = summary.summarize(folder)
    fig, ax = plt.subplots(figsize=(5, 4))
    for m in labels:
        pts = [r for r in rows if grid.row_label(r) == m and r["final_return_mean"] is not None]
        if not pts:
            continue
        color, style = styles[m]
        if method_of[m] == TRUE_REWARD:
            r = pts[0]
            ax.axhline(r["final_return_mean"], color=color, linestyle="--",
                       label=f"{m} (n={r['seeds']})")
            continue
        pts.sort(key=lambda r: r["queries"])
        x = [r["queries"] for r in pts]
        y = [r["final_return_mean"] for r in pts]
        e = [r["final_return_ci95"] or 0.0 for r in pts]
        ax.errorbar(x, y, yerr=e, marker="o", capsize=3, color=color, linestyle=style, label=m)
    ax.set_xlabel("queries (preference budget)")
    ax.set_ylabel("final true return (mean, 95% CI)")
    ax.set_title(f"{meta['env']}: return vs queries")
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:  # nothing to label before any episode has finished
        ax.legend(loc="best", fontsize="small")
    fig.tight_layout()
    for ext in ("png", "svg"):
        p = out / f"final_vs_queries.{ext}"
        fig.savefig(p, dpi=120)
        paths.append(p)
    plt.close(fig)
    return paths
