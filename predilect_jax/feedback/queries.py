"""Query pairs for a study: segments from a policy, rendered to small videos, stored exactly.

A query folder holds ``queries.json`` (env, segment length, feature names, and per pair its id
and the two video files), ``segments.npz`` (the pairs' arrays, so answers join back exactly:
obs ``[N, 2, L, O]``, action ``[N, 2, L, A]``, true_reward ``[N, 2, L]``, features
``[N, 2, L, F]``, restart ``[N, 2, L]``), ``states.npz`` (the env states shown in the videos,
``[N, 2, L, ...]`` per field) and ``media/`` with one video per segment.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

import envs
from envs.wrappers import wrap
from predilect_jax.config import ConfigError
from predilect_jax.core.segments import Segments

POLICIES = ("mixed", "random", "run")
SELECTIONS = ("uniform", "disagreement")
POOL_FACTOR = 8  # candidates per pair kept when selecting by disagreement
VIDEO_FORMATS = ("gif", "webp")


def towards_star(env, obs: jax.Array, rand: jax.Array) -> jax.Array:
    """social_nav's scripted action ``[..., 3]``: full speed straight at the star, the gain
    change taken from ``rand`` (uniform actions of the same shape)."""
    goal = obs[..., :2] * env.config.length
    direction = goal / (jnp.linalg.norm(goal, axis=-1, keepdims=True) + 1e-6)
    return jnp.concatenate([direction, rand[..., 2:]], axis=-1)


def to_segments(arrays: dict[str, np.ndarray], index=slice(None)) -> Segments:
    """The stored pairs (``segments.npz`` arrays), or those at ``index``, as ``Segments``."""
    return Segments(**{f.name: jnp.asarray(arrays[f.name][index])
                       for f in dataclasses.fields(Segments)})


def sample_pairs(env_name: str, num_pairs: int, segment_length: int, seed: int = 0,
                 policy: str = "mixed", max_warmup: int = 100, run_policy=None
                 ) -> tuple[dict[str, np.ndarray], Any]:
    """``num_pairs`` pairs of segments of ``segment_length`` steps; returns (arrays, states).

    Each segment comes from its own env, started after a random number of warm-up steps in
    ``[0, max_warmup]``; ``states`` holds the env's pipeline states ``[N, 2, L, ...]`` for
    rendering. ``policy="run"`` acts with ``run_policy`` (``(program, train state)`` of a
    trained run, ``sweep.load_run_state``): its deterministic action blended with uniform
    noise of a per-segment weight in [0, 0.5], so the pairs differ.
    """
    if policy == "run" and run_policy is None:
        raise ConfigError("policy 'run' needs a trained run (--run SWEEP_DIR)")
    if num_pairs < 1:
        raise ConfigError(f"pairs = {num_pairs!r}: must be a positive integer")
    if policy not in POLICIES:
        raise ConfigError(f"policy {policy!r} is unknown; allowed: {', '.join(POLICIES)}")
    if env_name not in envs.names():
        raise ConfigError(f"env {env_name!r} is unknown; allowed: {', '.join(envs.names())}")
    if policy == "mixed" and env_name != "social_nav":
        policy = "random"  # "towards the star" exists only in the corridor
    env = envs.make(env_name)
    benv = wrap(env)
    n = 2 * num_pairs
    rng = jax.random.PRNGKey(seed)
    k_reset, k_warm, k_noise, k_run = jax.random.split(rng, 4)
    warm = jax.random.randint(k_warm, (n,), 0, max_warmup + 1)
    noise = {"mixed": jax.random.uniform(k_noise, (n,)), "random": jnp.ones(n),
             "run": 0.5 * jax.random.uniform(k_noise, (n,))}[policy]
    total = max_warmup + segment_length

    def step(state, k):
        # every policy: its own action blended with uniform noise of a per-segment weight
        rand = jax.random.uniform(k, (n, env.action_size), minval=-1.0, maxval=1.0)
        if policy == "run":
            base = run_policy[0].ppo.act(run_policy[1].ppo, state.obs)
        elif policy == "mixed":
            base = towards_star(env, state.obs, rand)
        else:
            base = rand
        action = (1.0 - noise[:, None]) * base + noise[:, None] * rand
        nxt = benv.step(state, action)
        out = dict(obs=state.obs, action=action, true_reward=nxt.info["true_reward"],
                   features=nxt.info["features"], restart=state.done)
        return nxt, (out, nxt.pipeline_state)

    @jax.jit
    def run(k_reset, k_run):
        state = benv.reset(jax.random.split(k_reset, n))
        _, (traj, ps) = jax.lax.scan(step, state, jax.random.split(k_run, total))
        idx = warm[None, :] + jnp.arange(segment_length)[:, None]  # [L, n]
        take = lambda x: jnp.take_along_axis(  # noqa: E731  [T, n, ...] -> [n, L, ...]
            x, idx.reshape(idx.shape + (1,) * (x.ndim - 2)), axis=0).swapaxes(0, 1)
        return jax.tree.map(take, traj), jax.tree.map(take, ps)

    traj, ps = run(k_reset, k_run)
    pair = lambda x: np.array(x).reshape((num_pairs, 2) + x.shape[1:])  # noqa: E731
    arrays = {k: pair(v) for k, v in traj.items()}
    arrays["restart"][:, :, 0] = 0.0  # a segment's first step is its start, not a restart
    return arrays, (jax.tree.map(pair, ps), env.config)


def export(out: str | Path, env_name: str = "social_nav", num_pairs: int = 20,
           segment_length: int = 50, seed: int = 0, policy: str = "mixed",
           video_format: str = "gif", scale: int = 24, fps: int = 10,
           run: str | Path | None = None, run_name: str | None = None,
           videos: bool = True, select: str = "uniform") -> Path:
    """Writes a query folder (see the module docstring); refuses a folder that already has one.

    ``run``: a sweep folder whose run ``run_name`` (default: its first) supplies the policy
    (its newest checkpoint); implies ``policy="run"``. ``videos=False`` stores the pairs
    without rendering them (held-out pairs for scoring a reward model). ``select``:
    ``uniform`` (pairs as sampled) or ``disagreement`` (needs a run whose reward model is an
    ensemble: of ``POOL_FACTOR`` x ``num_pairs`` candidates, the pairs on which the members'
    Bradley-Terry preference probabilities differ most, by their standard deviation).
    """
    from predilect_jax.feedback.render import save_video
    from predilect_jax.feedback import render

    if video_format not in VIDEO_FORMATS:
        raise ConfigError(f"video format {video_format!r} is unknown; allowed: "
                          f"{', '.join(VIDEO_FORMATS)}")
    out = Path(out)
    if (out / "queries.json").exists():
        raise ConfigError(f"{out}: already holds queries.json; choose a new folder (answers "
                          "refer to these queries by id)")
    if select not in SELECTIONS:
        raise ConfigError(f"selection {select!r} is unknown; allowed: {', '.join(SELECTIONS)}")
    run_policy = None
    if run is not None:
        from predilect_jax.runs.sweep import load_run_state

        run_policy = load_run_state(run, run_name)
        if run_policy[0].config.env != env_name:
            raise ConfigError(f"run {run} trained env {run_policy[0].config.env!r}, not "
                              f"{env_name!r}")
        policy = "run"
    pool = num_pairs
    if select == "disagreement":
        members = 0 if run_policy is None else run_policy[0].config.pref.ensemble
        if members < 2:
            raise ConfigError("selection 'disagreement' needs --run with a reward-model "
                              f"ensemble of 2 or more members (this one has {members or 'none'})")
        pool = POOL_FACTOR * num_pairs
    arrays, (states, _) = sample_pairs(env_name, pool, segment_length, seed, policy,
                                       run_policy=run_policy)
    scores = None
    if select == "disagreement":
        scores = disagreement(run_policy, arrays)
        keep = np.sort(np.argsort(-scores, kind="stable")[:num_pairs])
        arrays = {k: v[keep] for k, v in arrays.items()}
        states = jax.tree.map(lambda x: x[keep], states)
        scores = scores[keep]
    env = envs.make(env_name)
    media = out / "media"
    media.mkdir(parents=True, exist_ok=True)
    pairs = []
    for i in range(num_pairs):
        qid = f"q{i:03d}"
        files = {}
        for j, side in enumerate("ab"):
            if not videos:
                continue
            seg = jax.tree.map(lambda x: x[i, j], states)
            name = f"{qid}_{side}.{video_format}"
            save_video(render.frames(env_name, env, seg, scale), media / name, fps=fps)
            files[side] = f"media/{name}"
        pairs.append({"id": qid, **files,
                      **({} if scores is None else {"disagreement": float(scores[i])})})
    np.savez_compressed(out / "segments.npz", **arrays)
    np.savez_compressed(out / "states.npz", **state_arrays(env_name, states))
    meta = {"env": env_name, "segment_length": segment_length, "seed": seed, "policy": policy,
            "run": None if run is None else {"folder": str(run), "name": run_name},
            "select": select,
            "feature_names": list(env.feature_names), "pairs": pairs}
    (out / "queries.json").write_text(json.dumps(meta, indent=1))
    return out


def state_arrays(env_name: str, states: Any) -> dict[str, np.ndarray]:
    """The env states behind the videos, ``[N, 2, L, ...]`` per field: every field of the
    corridor's state; ``qpos`` and ``qvel`` of an MJX env (enough to render or replay)."""
    if env_name != "social_nav":
        return {"qpos": np.asarray(states.qpos), "qvel": np.asarray(states.qvel)}
    return {f.name: np.asarray(getattr(states, f.name)) for f in dataclasses.fields(states)}


def disagreement(run_policy, arrays: dict[str, np.ndarray]) -> np.ndarray:
    """Per pair ``[N]``: std over ensemble members of P(first segment preferred) (eq. 1)."""
    prog, state = run_policy
    r = prog.state_segment_returns(state, to_segments(arrays))  # [K, N, 2]
    return np.asarray(jax.nn.sigmoid(r[..., 0] - r[..., 1]).std(0))


def load(folder: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(queries.json, segments.npz arrays) of a query folder, with a clear error if it is not one."""
    folder = Path(folder)
    meta_path = folder / "queries.json"
    if not meta_path.exists():
        raise ConfigError(f"{folder}: no queries.json (make one with `predilect feedback queries`)")
    meta = json.loads(meta_path.read_text())
    with np.load(folder / "segments.npz") as z:
        arrays = {k: z[k] for k in z.files}
    n = len(meta["pairs"])
    for k, v in arrays.items():
        if v.shape[:2] != (n, 2):
            raise ConfigError(f"{folder}/segments.npz: {k} has shape {v.shape}; expected "
                              f"({n}, 2, ...) for the {n} pairs of queries.json")
    return meta, arrays
