"""``predilect reward-bench``: the host side of the offline reward-learning bench
(``reward_bench``): pools made once and cached, runs batched by budget, results, summary,
multipliers and plots written to one folder.

Folder layout (``OUT/ENV-reward-bench/``; the same command again continues it): ``bench.json`` (command, config, pool provenance, versions),
``runs.jsonl`` (one line per run: variant, budget, seed, scores), ``summary.json`` / ``.md``
(per variant and budget: seeds, score mean and 95% interval per score), ``multipliers.json``
(PREDILECT's effective query multiplier per budget, per score) and ``plots/``.
"""

from __future__ import annotations

import hashlib
import json
import time
import zipfile
import zlib
from pathlib import Path

import numpy as np

from predilect_jax.runs import results
from predilect_jax.config import ConfigError, training_form

HEADLINE = "accuracy"


def pool_path(pools: Path, cfg, key: dict) -> Path:
    """The cache file of a pool: named by env and a digest of everything that makes it (the
    env, PPO and its length, the segments' shape; not the reward model or the budgets)."""
    made_by = {"env": cfg.env, "env_overrides": cfg.env_overrides, "ppo": cfg.ppo,
               "num_updates": cfg.num_updates, "segment_length": cfg.pref.segment_length,
               "max_gap": cfg.pref.max_gap}
    blob = json.dumps({**results.json_form(made_by), **key}, sort_keys=True)
    return pools / f"{cfg.env}-{hashlib.sha256(blob.encode()).hexdigest()[:16]}.npz"


def load_or_make_pools(prog, pools: Path, seed: int, fractions, capacity, say):
    """(train, test, info, path): the cached pools for this config, made if missing."""
    import jax
    import jax.numpy as jnp

    from predilect_jax.core import segments
    from predilect_jax.analysis.reward_bench import Pool, make_pools

    key = {"seed": seed, "fractions": list(fractions), "capacity": capacity, "version": 1}
    path = pool_path(pools, prog.config, key)
    fields = ("obs", "action", "true_reward", "features", "restart")
    if path.exists():
        try:
            with np.load(path) as z:
                parts = [Pool(segments.Segments(*(jnp.asarray(z[f"{p}_{f}"]) for f in fields)),
                              jnp.asarray(z[f"{p}_level"]), int(z[f"{p}_level"].max()) + 1)
                         for p in ("train", "test")]
                info = json.loads(str(z["info"]))
            say(f"pools: {path} (cached)")
            return parts[0], parts[1], info, path
        except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile, zlib.error) as e:
            bad = path.with_suffix(".npz.bad")
            path.rename(bad)
            say(f"pools: {path} unreadable ({type(e).__name__}); set aside as {bad.name}, "
                "making it again")
    say(f"pools: making {path} ({len(fractions)} PPO levels and random actions)")
    t0 = time.time()
    train, test, info = make_pools(prog, jax.random.PRNGKey(seed), fractions, capacity,
                                   progress=say)
    info = {**info, **key, "seconds": round(time.time() - t0, 1)}
    pools.mkdir(parents=True, exist_ok=True)
    arrays = {f"{p}_{f}": np.asarray(getattr(pool.segs, f)) for p, pool in
              (("train", train), ("test", test)) for f in fields}
    arrays.update(train_level=np.asarray(train.level), test_level=np.asarray(test.level),
                  info=np.asarray(json.dumps(info)))
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, **arrays)
    tmp.replace(path)
    return train, test, info, path


def summarize(env: str, rows: list[dict]) -> list[dict]:
    """Per (variant, budget): seeds, and per score its mean and 95% interval over seeds."""
    from predilect_jax.analysis.reward_bench import SCORES
    from predilect_jax.runs.summary import ci95

    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault((r["method"], r["queries"]), []).append(r)
    out = []
    for (method, q), rs in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1])):
        row = {"env": env, "method": method, "queries": q, "seeds": len(rs)}
        for s in (*SCORES, "saturation"):
            v = np.asarray([r[s] for r in rs], float)
            row[s], row[f"{s}_ci95"] = float(v.mean()), ci95(v)
        row["score"], row["score_ci95"], row["score_name"] = row[HEADLINE], row[
            f"{HEADLINE}_ci95"], HEADLINE
        out.append(row)
    return out


def bench_multipliers(env: str, rows: list[dict], scores=None) -> list[dict]:
    """PREDILECT's multiplier per budget (and per score) against the baseline, paired by seed;
    ``return_distance`` is negated first (lower is better)."""
    from predilect_jax.analysis.multiplier import multiplier_with_ci
    from predilect_jax.analysis.reward_bench import HIGHER_IS_BETTER

    out = []
    budgets = sorted({r["queries"] for r in rows if r["method"] == "baseline"})
    seeds = sorted({r["seed"] for r in rows})
    if len(budgets) < 2:
        return out
    by = {(r["method"], r["queries"], r["seed"]): r for r in rows}
    for method in sorted({r["method"] for r in rows} - {"baseline"}):
        for s in scores or (HEADLINE,):
            sign = 1.0 if HIGHER_IS_BETTER[s] else -1.0
            base = np.asarray([[sign * by[("baseline", b, k)][s] if ("baseline", b, k) in by
                                else np.nan for k in seeds] for b in budgets])
            for n in sorted({r["queries"] for r in rows if r["method"] == method}):
                pred = np.asarray([sign * by[(method, n, k)][s] if (method, n, k) in by
                                   else np.nan for k in seeds])
                try:
                    m = multiplier_with_ci(budgets, base, pred, n)
                except ValueError:  # no seed with finite scores: no multiplier
                    continue
                out.append({"env": env, "measure": "bench", "method": method, "score": s,
                            "queries": n, "seeds": m["seeds"], "multiplier": m["multiplier"],
                            "multiplier_ci95": m["multiplier_ci95"], "bound": m["bound"],
                            "above_fraction": m["above_fraction"], "baseline_budgets": budgets})
    return out


def write_summary_md(path: Path, env: str, summary: list[dict], mult: list[dict], info: dict):
    from predilect_jax.analysis.reward_bench import SCORES

    f = lambda v: "-" if v is None else f"{v:.3f}"  # noqa: E731
    lines = [f"# Reward bench: {env}", "",
             "Scores of reward models trained on fixed pools (no RL), means over seeds with 95% "
             "intervals (Student t). accuracy: held-out pairs within one policy level; "
             "accuracy_top: within the best level; pearson / spearman: per-step learned vs "
             "true reward; return_distance: sqrt((1 - rho) / 2) of return differences (lower "
             "is better).", "",
             "| method | queries | seeds | " + " | ".join(SCORES) + " | saturated |",
             "|---|---|---|" + "---|" * (len(SCORES) + 1)]
    for r in summary:
        lines.append(f"| {r['method']} | {r['queries']} | {r['seeds']} | " + " | ".join(
            f"{f(r[s])} ± {f(r[s + '_ci95'])}" for s in SCORES) + f" | {f(r['saturation'])} |")
    lines += ["", "Multiplier: the baseline budget that reaches the method's mean score, over "
              "its budget (interpolated on log budget; paired bootstrap 95% interval over "
              "seeds; `above`: beyond the baseline's largest budget, a lower bound; replicates above: "
              "bootstrap replicates beyond it, whose values are clipped to the largest budget "
              "over N).", "",
              "| method | score | queries | multiplier | 95% interval | bound | replicates above |",
              "|---|---|---|---|---|---|---|"]
    for m in mult:
        lo, hi = m["multiplier_ci95"]
        lines.append(f"| {m['method']} | {m['score']} | {m['queries']} | {m['multiplier']:.2f} "
                     f"| [{lo:.2f}, {hi:.2f}] | {m['bound']} | {m['above_fraction']:.0%} |")
    lines += ["", "Pool levels (mean true return of a held-out segment): " + "; ".join(
        f"{name}: {ret:.2f}" for name, ret in zip(info["levels"], info["mean_segment_return"]))]
    path.write_text("\n".join(lines) + "\n")


def plot(folder: Path, env: str, summary: list[dict]) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from predilect_jax.analysis.reward_bench import SCORES

    fig, axes = plt.subplots(1, len(SCORES), figsize=(4 * len(SCORES), 3.4))
    for ax, s in zip(axes, SCORES):
        for method in dict.fromkeys(r["method"] for r in summary):
            rs = [r for r in summary if r["method"] == method]
            q = np.asarray([r["queries"] for r in rs])
            y = np.asarray([r[s] for r in rs])
            ci = np.asarray([r[f"{s}_ci95"] or 0.0 for r in rs])
            ax.plot(q, y, marker="o", label=method)
            ax.fill_between(q, y - ci, y + ci, alpha=0.15)
        ax.set_xscale("log")
        ax.set_xlabel("queries")
        ax.set_title(s)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"reward bench: {env}")
    fig.tight_layout()
    out = folder / "plots"
    out.mkdir(exist_ok=True)
    paths = [out / f"bench-{env}.png", out / f"bench-{env}.svg"]
    for p in paths:
        fig.savefig(p, dpi=110)
    plt.close(fig)
    return paths


def run_bench(cfg, variants: list[str], budgets: list[int], seeds: int, first_seed: int,
              out: Path, pools: Path, pool_seed: int, fractions, capacity: int, test_pairs: int,
              command: str, say=print) -> dict:
    """Runs the bench of one env and writes its folder; returns the summary and multipliers.
    Runs are batched by budget (a batch's reward-model steps are its largest budget's)."""
    import jax

    from predilect_jax.analysis.reward_bench import (bench_fn, held_out_pairs, variant_params)
    from predilect_jax.core.state import stack_params
    from predilect_jax.core.train import make_train

    if max(budgets) > cfg.pref.max_queries:
        raise ConfigError(f"--budgets {max(budgets)}: above pref.max_queries = "
                          f"{cfg.pref.max_queries}; raise --max-queries")
    prog = make_train(cfg)
    train, test, info, path = load_or_make_pools(prog, pools, pool_seed, fractions, capacity, say)
    pairs, top_pairs = held_out_pairs(jax.random.PRNGKey(10_000 + pool_seed), test, test_pairs)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    variants = list(dict.fromkeys(variants))  # a name given twice is one variant
    folder = out / f"{cfg.env}-reward-bench"
    train_json = results.json_form(cfg)
    if (folder / "bench.json").exists():  # the same command again continues the bench
        try:
            old = json.loads((folder / "bench.json").read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise ConfigError(f"{folder / 'bench.json'}: unreadable ({type(e).__name__}); "
                              "move the folder away or choose another --out") from None
        recorded = old.get("train")
        same = (isinstance(recorded, dict)
                and training_form(recorded) == training_form(train_json)
                and old.get("test_pairs") == test_pairs
                and old.get("pool", {}).get("sha256") == digest)
        if not same:
            raise ConfigError(f"{folder}: holds a bench of another config, pool or held-out "
                              "pair count; choose another --out (its runs are kept as they are)")
    folder.mkdir(parents=True, exist_ok=True)
    results.lock_folder(folder)  # one writer at a time: a second bench here is refused
    runs_path = folder / "runs.jsonl"
    done = {}
    if runs_path.exists():  # a bench stopped part-way continues where it was
        for line in runs_path.read_text().splitlines():
            try:
                r = json.loads(line)
                done[(r["method"], r["queries"], r["seed"])] = r
            except (json.JSONDecodeError, KeyError):
                continue  # a line cut by a crash is run again
    meta = {"command": command, "env": cfg.env, "train": train_json,
            "variants": variants, "budgets": budgets, "seeds": seeds, "first_seed": first_seed,
            "pool": {"file": str(path), "sha256": digest,
                     **info}, "test_pairs": test_pairs, "environment": results.environment_info()}
    results.write_json(folder / "bench.json", meta)
    fn = bench_fn(prog)
    seed_list = list(range(first_seed, first_seed + seeds))
    if runs_path.exists() and runs_path.stat().st_size:  # a line cut by a crash stays apart
        with open(runs_path, "rb") as f:
            f.seek(-1, 2)
            cut = f.read(1) != b"\n"
        if cut:
            with open(runs_path, "a") as f:
                f.write("\n")
    with open(runs_path, "a") as log:
        for b in sorted(budgets):
            todo = [(v, k) for v in variants for k in seed_list if (v, b, k) not in done]
            if not todo:
                continue
            t0 = time.time()
            dyn = stack_params([variant_params(prog, v, b) for v, _ in todo])
            keys = jax.numpy.stack([jax.random.PRNGKey(k) for _, k in todo])
            scores = jax.device_get(fn(keys, dyn, train, test, pairs, top_pairs))
            for i, (v, k) in enumerate(todo):
                r = {"method": v, "queries": b, "seed": k,
                     **{s: float(x[i]) for s, x in scores.items()}}
                done[(v, b, k)] = r
                log.write(json.dumps(r) + "\n")
            log.flush()
            say(f"{cfg.env}: {len(todo)} runs at {b} queries in {time.time() - t0:.1f} s")
    rows = [done[(v, b, k)] for v in variants for b in sorted(budgets) for k in seed_list]
    summary = summarize(cfg.env, rows)
    from predilect_jax.analysis.reward_bench import SCORES

    mult = bench_multipliers(cfg.env, rows, SCORES)
    results.write_json(folder / "summary.json", summary)
    results.write_json(folder / "multipliers.json", mult)
    write_summary_md(folder / "summary.md", cfg.env, summary, mult, info)
    plot(folder, cfg.env, summary)
    return {"summary": summary, "multipliers": mult, "folder": folder}
