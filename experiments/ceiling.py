"""The ceiling table: how much of the way from random actions (0) to PPO on the true reward (1)
the learned-reward policies get (experiments/results/ceiling/README.md).

    python experiments/ceiling.py random FOLDER...   # random actions of each sweep folder's
                                                     # env and seeds -> FOLDER/random.json
    python experiments/ceiling.py diagnose FOLDER... # what caps it, from runs/*/metrics.csv
                                                     # -> FOLDER/diagnosis.json
    python experiments/ceiling.py commit FOLDER...   # the commit whose source ran the sweep
                                                     # -> FOLDER/source.json
    python experiments/ceiling.py                    # summary.json, selection.json and the
                                                     # confirmed settings' multipliers.json
    python experiments/ceiling.py --check            # exit 1 if either is not current

A sweep folder under experiments/results/ceiling/ holds baseline and predilect runs and
ppo-true with the same seeds and steps (``experiments/ceiling_gpu.sh``). A run's normalised
final return is (final - random) / (ppo_true - random), with random and ppo_true the means
over the folder's seeds; its 95% interval is a percentile bootstrap over seeds (the two
anchors held fixed). ``selection.json`` applies the folder README's declared rule: a
setting's score is its mean normalised return over baseline and predilect at every budget.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CEILING = Path("experiments/results/ceiling")
AXES = ("reward_norm", "label_noise", "bootstrap", "recent_segments", "explore")
BOOT = 2000  # bootstrap resamples
MARGIN = 0.05  # the rule's least gain of the chosen setting over the defaults
EPISODES_FRACTION = 0.1  # random actions run for the span the final return averages over


# --- random actions --------------------------------------------------------------------------

def random_returns(folder: Path) -> dict:
    """Mean true return of finished episodes under uniform random actions in [-1, 1], per seed
    of the sweep in ``folder``: the sweep's env (with its overrides) and number of parallel
    envs, for the last ``EPISODES_FRACTION`` of its steps per env (at least two episodes)."""
    import jax
    import jax.numpy as jnp

    import envs
    from envs.wrappers import wrap
    from predilect_jax.config import TrainConfig

    sweep = json.loads((folder / "sweep.json").read_text())
    cfg = TrainConfig.from_json(sweep["train"])
    seeds = list(range(sweep["args"]["seed"], sweep["args"]["seed"] + sweep["args"]["seeds"]))
    env = envs.make(cfg.env, **dict(cfg.env_overrides))
    benv = wrap(env)
    n = cfg.ppo.num_envs
    episode = dict(cfg.env_overrides).get("episode_length", env.config.episode_length)
    steps = max(2 * episode, math.ceil(EPISODES_FRACTION * sweep["steps_per_run"] / n))

    def one(key):
        k_reset, k_act = jax.random.split(key)

        def step(state, k):
            a = jax.random.uniform(k, (n, env.action_size), minval=-1.0, maxval=1.0)
            nxt = benv.step(state, a)
            return nxt, (nxt.info["episode_return"], nxt.done)

        _, (ret, done) = jax.lax.scan(step, benv.reset(jax.random.split(k_reset, n)),
                                      jax.random.split(k_act, steps))
        return (ret * done).sum() / jnp.maximum(done.sum(), 1), done.sum()

    keys = jax.vmap(jax.random.PRNGKey)(jnp.asarray(seeds, jnp.uint32))
    means, counts = map(np.asarray, jax.jit(jax.vmap(one))(keys))
    if (counts == 0).any():
        raise SystemExit(f"{folder}: no episode ended in {steps} random steps")
    return {"env": cfg.env, "seeds": seeds, "num_envs": n, "steps_per_env": steps,
            "return_per_seed": [float(x) for x in means], "return_mean": float(means.mean()),
            "episodes": int(counts.sum()),
            "command": f"python experiments/ceiling.py random {folder.as_posix()}"}


# --- the diagnosis ---------------------------------------------------------------------------

PHASES = ((0.0, 0.1), (0.45, 0.55), (0.9, 1.0))  # first 10%, middle, last 10% of updates
DIAGNOSIS = ("episode_return", "learned_return", "reward_accuracy", "reward_spearman",
             "reward_correlation", "labelled_event_fraction", "segment_event_fraction")


def diagnose(folder: Path) -> dict:
    """Per group (setting, method, budget; seeds pooled): each ``DIAGNOSIS`` column's mean over
    ``PHASES`` of training (``experiments/phase_means.py``'s rule), from the runs'
    ``metrics.csv``; and where in the run the feedback sessions fall."""
    import re

    from experiments.phase_means import run_phase_means
    from predilect_jax.runs.results import read_metrics

    sweep = json.loads((folder / "sweep.json").read_text())
    runs = sorted((folder / "runs").glob("*/metrics.csv"))
    if not runs:
        raise SystemExit(f"error: no runs/*/metrics.csv under {folder}")
    groups: dict[str, list] = {}
    for path in runs:
        rows = read_metrics(path)
        group = re.sub(r"-s\d+(?=-|$)", "", path.parent.name, count=1)
        groups.setdefault(group, []).append(
            [run_phase_means(rows, c, list(PHASES)) if c in rows[0] else [np.nan] * len(PHASES)
             for c in DIAGNOSIS])
    out = {}
    for group, per_run in groups.items():
        with np.errstate(all="ignore"):
            import warnings
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                mean = np.nanmean(np.asarray(per_run, float), axis=0)  # [columns, phases]
        out[group] = {"runs": len(per_run), **{
            c: [None if not np.isfinite(v) else round(float(v), 4) for v in col]
            for c, col in zip(DIAGNOSIS, mean)}}
    return {"phases": [list(p) for p in PHASES], "groups": out,
            "sessions_in_run": sweep.get("sessions_in_run"),
            "steps_per_run": sweep.get("steps_per_run"),
            "error_rate": sweep["train"].get("error_rate"),
            "command": f"python experiments/ceiling.py diagnose {folder.as_posix()}"}


# --- the commit that ran --------------------------------------------------------------------

def find_commit(folder: Path, depth: int = 40) -> dict:
    """The newest of the last ``depth`` commits whose source digest
    (``results.source_digest``) is the one ``sweep.json`` recorded: a GPU machine's copy of
    the tree carries the git metadata of another commit, marked dirty."""
    import subprocess
    import tempfile

    from predilect_jax.runs.results import source_digest

    want = json.loads((folder / "sweep.json").read_text())["environment"]["source_sha256"]
    log = subprocess.run(["git", "log", "--format=%h", f"-n{depth}"], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout.split()
    for c in log:
        with tempfile.TemporaryDirectory() as tmp:
            archive = subprocess.run(["git", "archive", c], cwd=ROOT, check=True,
                                     capture_output=True).stdout
            subprocess.run(["tar", "x", "-C", tmp], input=archive, check=True)
            if source_digest(tmp) == want:
                return {"commit": c, "source_sha256": want,
                        "how": "the commit whose source digest is sweep.json's",
                        "command": f"python experiments/ceiling.py commit {folder.as_posix()}"}
    raise SystemExit(f"{folder}: no commit of the last {depth} has source digest {want[:12]}")


# --- the table -------------------------------------------------------------------------------

def static_settings(train: dict) -> list[str]:
    """The static techniques a sweep's recorded config has on (``sweep.json``'s "train"):
    ``session_spread=1``, ``ensemble=K``."""
    pref = train.get("pref", {})
    out = []
    if pref.get("session_spread"):
        out.append("session_spread=1")
    if pref.get("ensemble", 1) != 1:
        out.append(f"ensemble={pref['ensemble']}")
    return out


def setting_name(row: dict, static: list[str] = ()) -> str:
    """``defaults`` or the row's technique settings that differ from off, e.g.
    ``reward_norm=1 label_noise=0.1``, then the folder's static ones (``static_settings``)."""
    parts = []
    for k in AXES:
        v = row.get(k)
        if v:  # None (not on the grid) and 0 are off
            parts.append(f"{k}={v:g}")
    return " ".join([*parts, *static]) or "defaults"


def group_of(folder: str, env: str) -> str:
    """The selection group of a folder: its round (the name before the first "-": ``sel``,
    ``sel2``, ``confirm``, ...) and env; folders of one round and env (e.g. a static setting's
    own sweep, ``sel2-social_nav-spread``) are scored together."""
    return f"{folder.split('-', 1)[0]}-{env}"


def _boot_means(per_seed: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    idx = rng.integers(0, len(per_seed), (BOOT, len(per_seed)))
    return per_seed[idx].mean(1)


def folder_rows(root: Path, folder: Path) -> list[dict]:
    """The ceiling rows of one sweep folder (its ``summary.json``, ``random.json`` and
    ``sweep.json``)."""
    summary = json.loads((root / folder / "summary.json").read_text())
    rnd = json.loads((root / folder / "random.json").read_text())
    sweep = json.loads((root / folder / "sweep.json").read_text())
    envinfo = sweep["environment"]
    commit = envinfo["git_commit"][:7] + ("-dirty" if envinfo.get("git_dirty") else "")
    if (root / folder / "source.json").exists():
        commit = json.loads((root / folder / "source.json").read_text())["commit"]
    static = static_settings(sweep["train"])
    true = [r for r in summary if r["method"] == "ppo-true"]
    if len(true) != 1:
        raise SystemExit(f"{folder}: needs exactly one ppo-true row, has {len(true)}")
    lo_anchor, hi_anchor = rnd["return_mean"], true[0]["final_return_mean"]
    span = hi_anchor - lo_anchor
    rng = np.random.default_rng(0)
    out = []
    for r in summary:
        if r["method"] == "ppo-true":
            continue
        per = np.asarray(r["final_return_per_seed"], float)
        norm = (per - lo_anchor) / span
        boot = _boot_means(norm, rng)
        out.append({
            "env": r["env"], "method": r["method"], "queries": r["queries"],
            "seeds": r["seeds"], "steps": r["env_steps"],
            "normalised": float(norm.mean()),
            "normalised_ci95": [float(np.percentile(boot, 2.5)), float(np.percentile(boot, 97.5))],
            "normalised_per_seed": [float(x) for x in norm],
            "seed_ids": r.get("final_return_seeds"),
            "final_return": r["final_return_mean"], "random_return": lo_anchor,
            "ppo_true_return": hi_anchor, "setting": setting_name(r, static), "commit": commit,
            "folder": folder.name,
            "reward_accuracy": r.get("reward_accuracy_last10"),
            "reward_spearman": r.get("reward_spearman_last10"),
        })
    return out


def scores(rows: list[dict]) -> dict[str, dict]:
    """{setting: {"score", "per_seed"}}: the mean normalised return over a setting's cells
    (methods x budgets), overall and per seed (seeds as the rows list them)."""
    by: dict[str, list[dict]] = {}
    for r in rows:
        by.setdefault(r["setting"], []).append(r)
    out = {}
    for name, cells in by.items():
        per = np.mean([c["normalised_per_seed"] for c in cells], axis=0)
        out[name] = {"score": float(per.mean()), "per_seed": [float(x) for x in per],
                     "cells": len(cells)}
    return out


def selection(rows: list[dict]) -> list[dict]:
    """The declared rule (the folder README) applied per round and env (``group_of``): on a
    selection round (``sel*``) the best setting and whether it clears the margin; on a
    confirmation (``confirm*``) the paired difference of the chosen setting and the defaults,
    with its 95% bootstrap interval over seeds. Two folders of one group must hold the same
    seeds (they are paired by seed) and give a setting once."""
    out = []
    rng = np.random.default_rng(1)
    groups: dict[str, list[dict]] = {}
    for r in rows:
        groups.setdefault(group_of(r["folder"], r["env"]), []).append(r)
    for group, mine in sorted(groups.items()):
        seeds = {tuple(r["seed_ids"] or ()) for r in mine}
        if len(seeds) > 1:
            raise SystemExit(f"{group}: its folders hold different seeds; a group is paired "
                             "by seed")
        cells = [(r["setting"], r["method"], r["queries"]) for r in mine]
        if len(set(cells)) != len(cells):
            raise SystemExit(f"{group}: a setting, method and budget appear twice")
        sc = scores(mine)
        base = sc.get("defaults")
        best = max(sc, key=lambda k: sc[k]["score"])
        entry = {"group": group, "env": mine[0]["env"],
                 "folders": sorted({r["folder"] for r in mine}),
                 "scores": {k: round(v["score"], 4) for k, v in sc.items()}, "best": best}
        if group.startswith("sel") and base is not None:
            entry["chosen"] = best if sc[best]["score"] >= base["score"] + MARGIN else "defaults"
        if group.startswith("confirm") and base is not None:
            other = [k for k in sc if k != "defaults"]
            if len(other) == 1:
                d = np.asarray(sc[other[0]]["per_seed"]) - np.asarray(base["per_seed"])
                boot = _boot_means(d, rng)
                lo, hi = float(np.percentile(boot, 2.5)), float(np.percentile(boot, 97.5))
                entry.update(candidate=other[0], difference=float(d.mean()),
                             difference_ci95=[lo, hi], confirmed=bool(lo > 0))
        out.append(entry)
    return out


def collect(root: Path) -> tuple[list[dict], list[dict]]:
    folders = sorted(p.parent.relative_to(root) for p in (root / CEILING).glob("*/summary.json"))
    rows = [r for f in folders for r in folder_rows(root, f)]
    return rows, selection(rows)


def confirmed_multipliers(rows: list[dict], sel: list[dict]) -> list[dict]:
    """Rule 5: PREDILECT's effective query multiplier under each confirmed setting, on its
    confirmation folder's seeds, against the baseline's budgets under the same setting
    (``multiplier.finals_multipliers`` on the normalised returns, an affine map of the true
    ones, which leaves the multiplier as it is); each row named ``rl-ENV-ceiling-s20``."""
    from predilect_jax.analysis.multiplier import finals_multipliers

    out = []
    for s in sel:
        if not s.get("confirmed"):
            continue
        (folder,) = s["folders"]
        finals = {}
        for r in rows:
            if r["folder"] == folder and r["setting"] == s["candidate"]:
                finals[(r["method"], r["queries"])] = dict(zip(r["seed_ids"],
                                                               r["normalised_per_seed"]))
        first = min(min(v) for v in finals.values())
        for m in finals_multipliers(s["env"], finals):
            out.append({**m, "folder": f"rl-{s['env']}-ceiling-s{first}",
                        "setting": s["candidate"], "score": "normalised final true return"})
    return out


def _dump(x) -> str:
    return json.dumps(x, indent=1, sort_keys=True) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", nargs="?", default="table",
                    choices=("table", "random", "diagnose", "commit"))
    ap.add_argument("folders", nargs="*", type=Path)
    ap.add_argument("--check", action="store_true", help="exit 1 if a written file is stale")
    a = ap.parse_args(argv)
    per_folder = {  # subcommand -> (what it computes, the file it writes, what it says)
        "random": (random_returns, "random.json",
                   lambda d: f"random actions {d['return_mean']:.3f} over {d['episodes']} "
                             "episodes"),
        "commit": (find_commit, "source.json", lambda d: d["commit"]),
        "diagnose": (diagnose, "diagnosis.json", lambda d: "diagnosis.json"),
    }
    if a.what in per_folder:
        compute, name, say = per_folder[a.what]
        for f in a.folders:
            out = compute(f)
            (f / name).write_text(_dump(out))
            print(f"{f}: {say(out)}")
        return 0
    rows, sel = collect(ROOT)
    files = {ROOT / CEILING / "summary.json": _dump(rows),
             ROOT / CEILING / "selection.json": _dump(sel),
             ROOT / CEILING / "multipliers.json": _dump(confirmed_multipliers(rows, sel))}
    stale = [p for p, text in files.items() if not p.exists() or p.read_text() != text]
    if a.check:
        for p in stale:
            print(f"stale: {p.relative_to(ROOT)} (run python experiments/ceiling.py)")
        return 1 if stale else 0
    for p, text in files.items():
        p.write_text(text)
    for s in sel:
        print(s)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
