"""What a run learned, for use outside training: ``load(folder, run=...)`` returns a ``Run``,
its policy and reward model as jittable, vmappable functions, read from a sweep (or train)
folder's newest intact checkpoint or from a folder written by ``export``.

    import predilect_jax
    run = predilect_jax.load("runs/social_nav-sweep-20261220-071047", run="predilect-q10-s0")
    action = run.policy(obs, key)            # obs [..., O] -> action [..., A] in [-1, 1]
    r = run.reward(obs, action)              # [..., O], [..., A] -> [...] (ensemble mean)
    out = run.rollout(jax.random.PRNGKey(0), episodes=16)   # true and learned returns

Export folder (``export``)::

  run.json          format, run name and spec, the config (TrainConfig JSON), where it came
                    from (folder, checkpoint step, whether final), both observation statistics,
                    and the SHA-256 of the two parameter files
  policy.msgpack    flax serialization of {"params", "obs_stats"} of the PPO actor-critic
  reward.msgpack    flax serialization of {"params", "obs_stats"} of the reward ensemble
"""

from __future__ import annotations

import functools
import hashlib
import json
from pathlib import Path
from typing import Any, Callable

import jax
import jax.numpy as jnp
import numpy as np
from flax import serialization, struct

from predilect_jax.runs.checkpoint import Checkpoints
from predilect_jax.config import ConfigError, TrainConfig
from predilect_jax.runs.grid import RunSpec, grid_params
from predilect_jax.core.normalize import RunningStats
from predilect_jax.core.ppo import policy_dist
from predilect_jax.runs.summary import read_meta
from predilect_jax.core.train import TrainProgram, make_train

EXPORT_FORMAT = "predilect-run"
EXPORT_VERSION = 1
EXPORT_FILES = ("policy.msgpack", "reward.msgpack")


@struct.dataclass
class Run:
    """One run's policy and reward model (a pytree of its parameters; the rest is static).

    name: the run's name in its folder (``predilect-q200-s3``). spec: its ``RunSpec``.
    config: its ``TrainConfig``. env: the environment (``envs.make``), unwrapped.
    source: where it was read from: ``folder``, ``step`` (checkpoint: chunks done),
      ``chunks`` (of the run), ``final`` (the run's last checkpoint), ``export`` (an export
      folder's path, else None).
    """

    name: str = struct.field(pytree_node=False)
    spec: RunSpec = struct.field(pytree_node=False)
    config: TrainConfig = struct.field(pytree_node=False)
    program: TrainProgram = struct.field(pytree_node=False)
    source: tuple = struct.field(pytree_node=False)  # sorted (key, value) pairs
    policy_params: Any
    policy_obs_stats: RunningStats
    reward_params: Any  # [K, ...] ensemble
    reward_obs_stats: RunningStats

    @property
    def env(self):
        return self.program.env

    @property
    def info(self) -> dict[str, Any]:
        """``source`` as a dict."""
        return dict(self.source)

    @property
    def params(self) -> tuple:
        """(policy params, policy obs stats, reward params, reward obs stats): what
        ``compiled_rollout`` takes."""
        return (self.policy_params, self.policy_obs_stats, self.reward_params,
                self.reward_obs_stats)

    @property
    def learns_reward(self) -> bool:
        """False for PPO on the true reward, whose reward model was never trained."""
        from predilect_jax.config import method as method_row

        return method_row(self.spec.method).learns_reward

    def action_distribution(self, obs: jax.Array):
        """The policy's Gaussian (distrax) for raw observations ``[..., O]``, before the clip."""
        ppo = self.program.ppo
        mean, log_std, _ = ppo.network.apply(self.policy_params,
                                             ppo._norm_obs(self.policy_obs_stats, obs))
        return policy_dist(mean, log_std)

    def raw_action(self, obs: jax.Array, key: jax.Array | None = None) -> jax.Array:
        """``policy`` without the clip: what the reward model saw in training."""
        dist = self.action_distribution(obs)
        return dist.mean() if key is None else dist.sample(seed=key)

    def policy(self, obs: jax.Array, key: jax.Array | None = None) -> jax.Array:
        """Action ``[..., A]`` for observations ``[..., O]``: sampled with ``key`` (as in
        training), or the mean with ``key=None`` (deterministic); clipped to [-1, 1] as the
        env receives it."""
        return jnp.clip(self.raw_action(obs, key), -1.0, 1.0)

    def reward_members(self, obs: jax.Array, action: jax.Array) -> jax.Array:
        """Each ensemble member's learned reward ``[K, ...]``."""
        return self.program.rewards(self.reward_params, self.reward_obs_stats, obs, action)

    def reward(self, obs: jax.Array, action: jax.Array) -> jax.Array:
        """Learned per-step reward ``[...]`` of ``obs`` ``[..., O]`` and ``action`` ``[..., A]``:
        the ensemble mean, with the observation standardisation of training."""
        return self.reward_members(obs, action).mean(0)

    def rollout(self, key: jax.Array, episodes: int, deterministic: bool = False,
                record: bool = False) -> dict[str, jax.Array]:
        """``episodes`` episodes in fresh envs, vmapped, each to its end or the env's time
        limit. Returns ``true_return``, ``learned_return``, ``length`` ``[E]`` and
        ``feature_mean`` ``[E, F]`` (per-step features averaged over each episode's steps);
        with ``record`` also ``steps`` (per-step ``true_reward``, ``learned_reward``, ``alive``
        ``[T, E]`` and the env's render state ``[T, E, ...]``). Jittable with ``episodes``,
        ``deterministic`` and ``record`` static."""
        from envs.wrappers import wrap

        env = wrap(self.env)
        k_reset, k_run = jax.random.split(key)
        state = env.reset(jax.random.split(k_reset, episodes))

        def step(carry, t):
            es, alive = carry
            k = None if deterministic else jax.random.fold_in(k_run, t)
            raw = self.raw_action(es.obs, k)
            learned = self.reward(es.obs, raw)
            ns = env.step(es, jnp.clip(raw, -1.0, 1.0))
            out = {"true_reward": ns.info["true_reward"] * alive, "learned_reward": learned * alive,
                   "features": ns.info["features"] * alive[:, None], "alive": alive}
            if record:
                out["render"] = render_state(self.env, es.pipeline_state)
            return (ns, alive * (1.0 - ns.done)), out

        _, steps = jax.lax.scan(step, (state, jnp.ones(episodes)),
                                jnp.arange(env.episode_length))
        length = steps["alive"].sum(0)
        out = {"true_return": steps["true_reward"].sum(0),
               "learned_return": steps["learned_reward"].sum(0), "length": length,
               "feature_mean": steps["features"].sum(0) / jnp.maximum(length, 1)[:, None]}
        if record:
            out["steps"] = {k: v for k, v in steps.items() if k != "features"}
        return out


@functools.lru_cache(maxsize=32)
def compiled_rollout(program: TrainProgram, episodes: int, deterministic: bool = False,
                     record: bool = False, vmapped: bool = False):
    """``Run.rollout`` as a jitted function of ``(key, run.params)``, built once per program
    and settings: a ``Run``'s name and source are static fields, so jitting a ``Run`` itself
    compiles anew for every run. ``vmapped``: over a leading run axis of the params."""
    def one(key, params):
        pp, ps, rp, rs = params
        run = Run(name="", spec=None, config=program.config, program=program, source=(),
                  policy_params=pp, policy_obs_stats=ps, reward_params=rp, reward_obs_stats=rs)
        return run.rollout(key, episodes, deterministic=deterministic, record=record)

    return jax.jit(jax.vmap(one, in_axes=(None, 0)) if vmapped else one)


def render_state(env, pipeline_state):
    """What the renderers need of a pipeline state: ``qpos`` of an MJX env, the whole state of
    a pure-JAX one."""
    return pipeline_state.qpos if hasattr(pipeline_state, "qpos") else pipeline_state


# --- sweep folders ---------------------------------------------------------------------------

def _folder_meta(folder: Path) -> tuple[dict, TrainConfig, list[RunSpec]]:
    meta = read_meta(folder)
    return meta, TrainConfig.from_json(meta["train"]), [RunSpec(**s) for s in meta["grid"]]


def run_names(folder: str | Path) -> list[str]:
    """The names of a sweep folder's runs, in grid order (a ConfigError if it is not one)."""
    return [s.name for s in _folder_meta(Path(folder))[2]]


def check_runs(folder: str | Path, wanted: list[str]) -> None:
    """ConfigError naming the first of ``wanted`` that is not a run of ``folder``."""
    names = run_names(folder)
    for r in wanted:
        if r not in names:
            shown = ", ".join(names[:12]) + (f", ... ({len(names)} runs)" if len(names) > 12
                                             else "")
            raise ConfigError(f"run {r!r} is not in {folder}; runs: {shown}")


def restore_batches(folder: str | Path, wanted: list[str] | None = None,
                    report: Callable[[str], None] = lambda text: None):
    """Yields ``(program, batch runs, step, state)`` for each checkpointed batch of a sweep
    folder holding one of ``wanted`` (default: all), from its newest intact checkpoint;
    ``state`` has the batch's leading run axis (padded runs last). Reads only: a sweep may be
    writing the folder. A batch whose checkpoints are all unusable raises ``CheckpointError``
    naming the file at fault; ``report`` hears each step skipped for an older one."""
    folder = Path(folder)
    meta, cfg, specs = _folder_meta(folder)
    names = [s.name for s in specs]
    timing = json.loads((folder / "timing.json").read_text()) if (
        folder / "timing.json").exists() else {}
    prog = None
    for bdir in sorted((folder / "checkpoints").glob("batch-*")):
        ck = Checkpoints(bdir, writer=False, report=report)
        steps = ck.steps()
        if not steps:
            continue
        runs = _batch_runs(ck, steps, bdir)
        if wanted is not None and not set(runs) & set(wanted):
            continue
        size = timing.get(bdir.name, {}).get("padded_to", len(runs))
        batch = [specs[names.index(r)] for r in runs]
        dyn, keys = grid_params(cfg, batch + [batch[-1]] * (size - len(batch)))
        prog = prog or make_train(cfg)
        template = jax.eval_shape(jax.vmap(prog.init), keys, dyn)
        restored = ck.restore_latest(template)
        if restored is not None:
            yield prog, runs, restored[0], restored[1]


def _batch_runs(ck: Checkpoints, steps: list[int], bdir: Path) -> list[str]:
    """The run names a batch's checkpoints hold (from the newest readable manifest)."""
    for step in reversed(steps):
        try:
            return json.loads((ck.manifests / f"{step}.json").read_text())["meta"]["runs"]
        except (OSError, ValueError, KeyError, TypeError):
            continue
    raise ConfigError(f"{bdir}: no readable manifest names the batch's runs")


def from_state(prog: TrainProgram, spec: RunSpec, state, source: dict[str, Any]) -> Run:
    """A ``Run`` from one run's train state (no run axis)."""
    return Run(name=spec.name, spec=spec, config=prog.config, program=prog,
               source=tuple(sorted(source.items())),
               policy_params=state.ppo.params, policy_obs_stats=state.ppo.obs_stats,
               reward_params=state.reward_params, reward_obs_stats=state.reward_obs_stats)


def load_runs(folder: str | Path, wanted: list[str] | None = None,
              report: Callable[[str], None] = lambda text: None) -> list[Run]:
    """Every run of ``wanted`` (default: all) of a sweep folder, in grid order; a
    ConfigError for a run name not in it, or a run no checkpoint holds."""
    folder = Path(folder)
    meta, cfg, specs = _folder_meta(folder)
    if wanted is not None:
        check_runs(folder, wanted)
    by_name = {s.name: s for s in specs}
    found: dict[str, Run] = {}
    for prog, runs, step, state in restore_batches(folder, wanted, report):
        for i, r in enumerate(runs):
            if wanted is None or r in wanted:
                one = jax.tree.map(lambda x, i=i: jnp.asarray(x[i]), state)
                found[r] = from_state(prog, by_name[r], one, {
                    "folder": str(folder), "step": int(step), "chunks": cfg.num_chunks,
                    "final": int(step) >= cfg.num_chunks, "export": None})
    order = [s.name for s in specs if wanted is None or s.name in wanted]
    missing = [r for r in order if r not in found]
    if missing and (wanted is not None or not found):
        if meta.get("merged_from"):
            parts = ", ".join(p["folder"] for p in meta["merged_from"])
            raise ConfigError(f"{folder}: a merged folder keeps no checkpoints; load run "
                              f"{missing[0]!r} from the part that ran it ({parts})")
        raise ConfigError(f"{folder}: no checkpoint holds run {missing[0]!r} (checkpoints/ "
                          "is empty or was not kept; a run checkpoints every "
                          "--checkpoint-every chunks and at its end)")
    return [found[r] for r in order if r in found]


def load(folder: str | Path, run: str | None = None) -> Run:
    """The ``Run`` named ``run`` (default: the first in the grid) of a sweep or train folder,
    or the one run of an ``export`` folder."""
    folder = Path(folder)
    if (folder / "run.json").is_file() and not (folder / "sweep.json").exists():
        return load_export(folder, run)
    if not folder.is_dir():
        raise ConfigError(f"{folder}: no such folder (give a sweep, train or export folder)")
    if not (folder / "sweep.json").is_file():
        raise ConfigError(f"{folder}: neither a sweep folder (sweep.json) nor an export "
                          "folder (run.json)")
    (one,) = load_runs(folder, [run or run_names(folder)[0]])
    return one


# --- export ----------------------------------------------------------------------------------

def _stats_json(s: RunningStats) -> dict[str, Any]:
    return {"mean": np.asarray(s.mean).tolist(), "var": np.asarray(s.var).tolist(),
            "count": float(s.count)}


def export(run: Run, out: str | Path) -> Path:
    """Writes ``run`` to the folder ``out`` (created; must be empty or new): see the module
    docstring. Returns the folder."""
    from predilect_jax.runs import results

    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ConfigError(f"--out {out}: exists and is not an empty folder (choose a new one)")
    out.mkdir(parents=True, exist_ok=True)
    blobs = {
        "policy.msgpack": serialization.to_bytes(
            {"params": run.policy_params, "obs_stats": run.policy_obs_stats}),
        "reward.msgpack": serialization.to_bytes(
            {"params": run.reward_params, "obs_stats": run.reward_obs_stats}),
    }
    for name, blob in blobs.items():
        (out / name).write_bytes(blob)
    results.write_json(out / "run.json", {
        "format": EXPORT_FORMAT, "version": EXPORT_VERSION, "name": run.name,
        "spec": results.json_form(run.spec), "env": run.config.env,
        "train": results.json_form(run.config), "source": run.info,
        "obs_stats": {"policy": _stats_json(run.policy_obs_stats),
                      "reward": _stats_json(run.reward_obs_stats)},
        "git_commit": results.git_commit(),
        "files": {n: hashlib.sha256(b).hexdigest() for n, b in blobs.items()}})
    return out


def load_export(folder: str | Path, run: str | None = None) -> Run:
    """The ``Run`` of an export folder; ConfigError if its files are missing, were changed
    (SHA-256), or hold another run than ``run``."""
    folder = Path(folder)
    try:
        meta = json.loads((folder / "run.json").read_text())
    except (OSError, ValueError, RecursionError) as e:
        raise ConfigError(f"{folder / 'run.json'}: unreadable ({type(e).__name__}: "
                          f"{str(e)[:160]})") from None
    if not isinstance(meta, dict) or meta.get("format") != EXPORT_FORMAT:
        raise ConfigError(f"{folder / 'run.json'}: not a predilect export (format "
                          f"{meta.get('format') if isinstance(meta, dict) else None!r}, "
                          f"expected {EXPORT_FORMAT!r})")
    if run is not None and run != meta["name"]:
        raise ConfigError(f"run {run!r} is not in {folder}; it holds {meta['name']!r} only")
    blobs = {}
    for name in EXPORT_FILES:
        path = folder / name
        if not path.is_file():
            raise ConfigError(f"{path}: missing (an export holds {', '.join(EXPORT_FILES)})")
        blobs[name] = path.read_bytes()
        if hashlib.sha256(blobs[name]).hexdigest() != meta["files"].get(name):
            raise ConfigError(f"{path}: contents differ from the SHA-256 in run.json (corrupt "
                              "or changed)")
    cfg = TrainConfig.from_json(meta["train"])
    spec = RunSpec(**meta["spec"])
    prog = make_train(cfg)
    dyn, keys = grid_params(cfg, [spec])
    template = jax.eval_shape(prog.init, keys[0], jax.tree.map(lambda x: x[0], dyn))
    zeros = lambda t: jax.tree.map(lambda s: np.zeros(s.shape, s.dtype), t)  # noqa: E731
    try:
        pol = serialization.from_bytes(
            zeros({"params": template.ppo.params, "obs_stats": template.ppo.obs_stats}),
            blobs["policy.msgpack"])
        rew = serialization.from_bytes(
            zeros({"params": template.reward_params, "obs_stats": template.reward_obs_stats}),
            blobs["reward.msgpack"])
    except Exception as e:  # noqa: BLE001  (msgpack and flax raise several types)
        raise ConfigError(f"{folder}: the parameter files do not fit the config in run.json "
                          f"({type(e).__name__}: {str(e)[:160]})") from None
    as_jnp = lambda t: jax.tree.map(jnp.asarray, t)  # noqa: E731
    source = {**meta.get("source", {}), "export": str(folder)}
    return Run(name=meta["name"], spec=spec, config=cfg, program=prog,
               source=tuple(sorted(source.items())),
               policy_params=as_jnp(pol["params"]), policy_obs_stats=as_jnp(pol["obs_stats"]),
               reward_params=as_jnp(rew["params"]), reward_obs_stats=as_jnp(rew["obs_stats"]))
