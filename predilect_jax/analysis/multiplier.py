"""The effective query multiplier: how many baseline queries one PREDILECT query is worth.

For PREDILECT's mean score y at budget N, the baseline budget B(y) that reaches the same score
is read off the baseline's curve of mean score against log budget, and the multiplier is
B(y) / N. The curve is made non-decreasing first (its running maximum over budgets: a budget
"reaches" a score if some smaller budget already did), then interpolated linearly in log
budget. A score above the baseline's best is reached by no measured budget: the multiplier is
then a lower bound (``max budget / N``, marked ``above``); a score below its smallest budget's
gives an upper bound (``min budget / N``, ``below``).

The interval is a paired bootstrap over seeds: each replicate draws the seed indices with
replacement once and uses them for both methods at every budget, so a seed's luck is shared
as it was in the runs (same seed, same segments and teacher draws up to the method).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def baseline_budget(budgets: np.ndarray, scores: np.ndarray, y: float) -> tuple[float, str]:
    """The budget at which the baseline's curve (``scores`` ``[B]`` at ``budgets`` ``[B]``,
    increasing) reaches ``y``; with ``"inside"``, ``"above"`` (y beyond the best score: the
    largest budget is returned) or ``"below"`` (y under the first score: the smallest)."""
    budgets = np.asarray(budgets, float)
    curve = np.maximum.accumulate(np.asarray(scores, float))
    if y > curve[-1]:
        return float(budgets[-1]), "above"
    if y <= curve[0]:
        return float(budgets[0]), "below" if y < curve[0] else "inside"
    i = int(np.searchsorted(curve, y, side="left"))  # curve[i - 1] < y <= curve[i]
    lo, hi = np.log(budgets[i - 1]), np.log(budgets[i])
    frac = (y - curve[i - 1]) / max(curve[i] - curve[i - 1], 1e-12)
    return float(np.exp(lo + frac * (hi - lo))), "inside"


def multiplier(budgets, base_scores, n: int, y: float) -> tuple[float, str]:
    """B(y) / n with the bound marker of ``baseline_budget``."""
    b, where = baseline_budget(budgets, base_scores, y)
    return b / n, where


def multiplier_with_ci(budgets, base: np.ndarray, pred: np.ndarray, n: int,
                       boot: int = 2000, seed: int = 0) -> dict:
    """The multiplier of PREDILECT at budget ``n`` and its paired-bootstrap 95% interval.

    Args:
      budgets: ``[B]`` the baseline's budgets, increasing.
      base: ``[B, S]`` baseline scores per budget and seed.
      pred: ``[S]`` PREDILECT's scores at budget ``n``, seed for seed with ``base``'s columns.
      n: PREDILECT's budget.

    Returns a dict: ``multiplier``, ``bound`` (``inside``, ``above`` or ``below``),
    ``multiplier_ci95`` ``[low, high]`` (2.5 and 97.5 percentiles of the replicates, each
    clipped to the measured budgets' range as the point estimate is), ``above_fraction``
    (replicates beyond the baseline's best), ``seeds``.
    """
    budgets = np.asarray(budgets, float)
    base, pred = np.asarray(base, float), np.asarray(pred, float)
    if base.ndim != 2 or base.shape[0] != budgets.size or base.shape[1] != pred.size:
        raise ValueError(f"base {base.shape} must be [budgets={budgets.size}, seeds] with "
                         f"seeds = len(pred) = {pred.size}")
    keep = np.isfinite(pred) & np.isfinite(base).all(0)
    base, pred = base[:, keep], pred[keep]
    s = pred.size
    if s == 0:
        raise ValueError("no seed has a finite score for every budget of both methods")
    m, where = multiplier(budgets, base.mean(1), n, float(pred.mean()))
    rng = np.random.default_rng(seed)
    reps, above = [], 0
    for _ in range(boot):
        idx = rng.integers(0, s, s)
        r, w = multiplier(budgets, base[:, idx].mean(1), n, float(pred[idx].mean()))
        reps.append(r)
        above += w == "above"
    lo, hi = np.percentile(reps, [2.5, 97.5])
    return {"multiplier": m, "bound": where, "multiplier_ci95": [float(lo), float(hi)],
            "above_fraction": above / boot, "seeds": int(s)}


def sweep_finals(folder) -> tuple[str, dict[tuple[str, int], dict[int, float]]]:
    """env and {(method, queries): {seed: final true return}} of a sweep folder (runs with
    ``--grid`` settings are left out: a multiplier compares one setting with the baseline).

    Each run's final return comes from its metrics under ``runs/``; a folder kept without
    them (results folders commit only the summaries) gives them from ``summary.json``'s
    ``final_return_per_seed``, which names its seeds (``final_return_seeds``) or, in summaries
    written before that, lists every seed of its group in grid order."""
    from predilect_jax.runs import results
    from predilect_jax.runs.summary import load

    meta, specs, data = load(folder)
    plain = [s for s in specs if not s.settings]
    recorded = recorded_finals(folder, plain) if any(s.name not in data for s in plain) else {}
    out: dict[tuple[str, int], dict[int, float]] = {}
    for s in plain:
        if s.name in data:
            final = float(results.last_returns(data[s.name]["episode_return"][None])[0])
        elif (s.method, s.queries, s.seed) in recorded:
            final = recorded[(s.method, s.queries, s.seed)]
        else:
            continue
        out.setdefault((s.method, s.queries), {})[s.seed] = final
    return meta["env"], out


def recorded_finals(folder, specs) -> dict[tuple[str, int, int], float]:
    """{(method, queries, seed): final true return} from a sweep's ``summary.json`` for the
    runs ``specs`` (no ``--grid`` settings); a group whose seeds the summary does not name
    and whose list is shorter than its seeds (some runs had not finished) is left out."""
    path = Path(folder) / "summary.json"
    if not path.exists():
        return {}
    groups: dict[tuple[str, int], list[int]] = {}
    for s in specs:
        groups.setdefault((s.method, s.queries), []).append(s.seed)
    from predilect_jax.runs.grid import axis_names

    out = {}
    for row in json.loads(path.read_text()):
        if any(row.get(axis) is not None for axis in axis_names()):
            continue  # a --grid setting's row
        seeds = groups.get((row["method"], row["queries"]))
        finals = row.get("final_return_per_seed")
        if seeds is None or finals is None:
            continue
        named = row.get("final_return_seeds")
        if named is None and len(finals) != len(seeds):
            continue
        for seed, x in zip(named if named is not None else seeds, finals):
            if x is not None:
                out[(row["method"], row["queries"], int(seed))] = float(x)
    return out


def sweep_multipliers(folder, boot: int = 2000) -> list[dict]:
    """RL multipliers of every learned-reward method but the baseline at each of its budgets,
    against the baseline's budgets of the same sweep, paired by seed (seeds that every
    baseline budget finished)."""
    return finals_multipliers(*sweep_finals(folder), boot=boot)


def finals_multipliers(env: str, finals: dict, boot: int = 2000) -> list[dict]:
    """``sweep_multipliers`` of final returns ``{(method, queries): {seed: return}}`` (e.g.
    the union of several sweeps of one config, one per budget)."""
    budgets = sorted(q for (m, q) in finals if m == "baseline")
    if len(budgets) < 2:
        return []
    seeds = sorted(set.intersection(*(set(finals[("baseline", q)]) for q in budgets)))
    base = np.asarray([[finals[("baseline", q)][k] for k in seeds] for q in budgets])
    out = []
    for (method, n), per_seed in sorted(finals.items()):
        if method in ("baseline", "ppo-true"):
            continue
        pred = np.asarray([per_seed.get(k, np.nan) for k in seeds])
        try:
            m = multiplier_with_ci(budgets, base, pred, n, boot=boot)
        except ValueError:  # no seed with a finite final return: no multiplier
            continue
        out.append({"env": env, "measure": "rl", "method": method, "score": "final true return",
                    "queries": n, "seeds": m["seeds"], "multiplier": m["multiplier"],
                    "multiplier_ci95": m["multiplier_ci95"], "bound": m["bound"],
                    "above_fraction": m["above_fraction"], "baseline_budgets": budgets})
    return out


def describe(m: dict) -> str:
    """A multiplier row as one line in the docs' notation (">=" a lower bound, "<=" an upper
    one) and one plain sentence of what it means."""
    lo, hi = m["multiplier_ci95"]
    b = m["baseline_budgets"]
    frac = m.get("above_fraction", 0.0)
    mark = {"above": ">= ", "below": "<= "}.get(m["bound"], "")
    top = f"{hi:.2f}" if frac < 0.025 else f">= {hi:.2f}"  # replicates past the largest budget
    x = m["multiplier"]
    meaning = {
        "above": f"it scored above the baseline at its largest budget ({b[-1]}), so one of its "
                 f"queries was worth at least {x:.2f} baseline queries",
        "below": f"it scored below the baseline at its smallest budget ({b[0]}), so one of its "
                 f"queries was worth at most {x:.2f} baseline queries",
    }.get(m["bound"], f"one of its queries did what {x:.2f} baseline queries did")
    verdict = ("the interval is above 1: a gain" if lo > 1.0 else
               "the interval reaches 1: these seeds cannot tell a gain from none")
    return (f"{m['method']} at {m['queries']} queries is worth {mark}{x:.2f}x its queries, 95% "
            f"interval [{lo:.2f}, {top}] over {m['seeds']} seeds paired (baseline budgets "
            f"{', '.join(map(str, b))}): {meaning}; {verdict}")
