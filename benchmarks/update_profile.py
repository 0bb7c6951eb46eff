"""Where one training update's time goes: each part of ``TrainProgram.update`` compiled and
timed on its own, vmapped over ``--runs`` runs, against the whole update, on one machine.

  python benchmarks/update_profile.py --env social_nav --runs 20 [--preset paper] [--reps 5]

Parts: an update that measures the reward model (as every ``pref.eval_every``-th does), the
PPO update (rollout on the learned reward, returns, GAE, SGD), its rollout alone,
the segment buffer, the per-update reward-model evaluation (``evaluate``: fresh pairs and the
rollout's per-step correlations), the highlight counts, and one feedback session (new
queries, labels, ``epochs`` reward-model epochs). The update row is an update without a
session; a session's cost is spread over ``session_interval`` env steps, so the table also
gives it per update. Last, 10 updates in one compiled scan with the reward model measured at
every update (``pref.eval_every`` = 1, as before that field) and at every 10th, timed in turn,
and the cost per update with the sessions' share, both ways. Times are medians of ``--reps``
calls after a warm-up call.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

from predilect_jax.core import segments  # noqa: E402
from predilect_jax.core import train as train_mod  # noqa: E402
from predilect_jax.core.state import highlight_counts, stack_params  # noqa: E402
from predilect_jax.core.train import TrainConfig, make_train  # noqa: E402


def timed(fn, *args, reps: int) -> float:
    """Median seconds of ``fn(*args)`` over ``reps`` calls, after one warm-up call. Every
    part returns all that a run keeps of it (state and logged metrics): what a function does
    not return, the compiler drops, and it would time nothing."""
    jax.block_until_ready(fn(*args))
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(*args))
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def profile(cfg: TrainConfig, runs: int, budget: int, reps: int) -> list[tuple[str, float]]:
    """(part, seconds per call) of the parts of one update, ``runs`` runs vmapped."""
    prog = make_train(cfg).with_run_axis(train_mod.RUN_AXIS)
    dyn = stack_params([train_mod.DynamicParams.from_config(cfg, method="predilect",
                                                            queries=budget)] * runs)
    keys = jax.vmap(jax.random.PRNGKey)(jnp.arange(runs))
    vm = lambda f: jax.jit(jax.vmap(f, axis_name=train_mod.RUN_AXIS))  # noqa: E731
    state = vm(prog.init)(keys, dyn)
    # fill the segment buffer and the query buffer as a run would by its first session
    fill = vm(lambda s, d: prog.update(s, d, jnp.int32(1))[0])
    for _ in range(max(1, -(-cfg.pref.segment_capacity * cfg.pref.segment_length
                            // cfg.ppo.unroll_length))):
        state = fill(state, dyn)
    epochs = jnp.int32(cfg.pref.epochs)
    state = vm(lambda s, d: prog.feedback_session(s, d, epochs))(state, dyn)

    _, _, traj = vm(lambda s, d: prog.ppo.update(s.ppo, d.ppo, prog.ppo_reward(s, d)))(state, dyn)
    steps = lambda t: segments.Segments(t.obs, t.action, t.true_reward, t.features,  # noqa: E731
                                        t.restart)
    parts = {
        "update (no session)": (vm(lambda s, d: prog.update(s, d, jnp.int32(0))),
                                (state, dyn)),
        "  PPO update": (vm(lambda s, d: prog.ppo.update(s.ppo, d.ppo, prog.ppo_reward(s, d))[:2]),
                         (state, dyn)),
        "    rollout": (vm(lambda s, d: prog.ppo.rollout(s.ppo, prog.ppo_reward(s, d))[1]),
                        (state, dyn)),
        "  segment buffer": (vm(lambda s, t: segments.add_steps(s.segments, s.rng, steps(t),
                                                                cfg.pref.max_gap)),
                             (state, traj)),
        "  evaluate": (vm(lambda s, t, d: prog.evaluate(s, s.rng, t, d)), (state, traj, dyn)),
        "  highlight counts": (vm(lambda s, d: highlight_counts(
            s.queries, cfg.pref.highlight_length, d.highlight_lambda)), (state, dyn)),
        "feedback session": (vm(lambda s, d: prog.feedback_session(s, d, epochs)), (state, dyn)),
        "  reward training": (vm(lambda s, d: prog.train_reward(s, d, epochs).reward_params),
                              (state, dyn)),
        "  loss diagnostics": (vm(lambda s, d: prog.loss_diagnostics(s, d, s.rng)), (state, dyn)),
    }
    rows = [(name, timed(fn, *args, reps=reps)) for name, (fn, args) in parts.items()]
    # 10 updates without a session in one scan, the reward model measured at every update
    # and at every 10th, timed in turn
    u0 = 10 * (cfg.num_updates // 10 + 1)  # past every session, a multiple of 10

    def ten(p):
        def run(s, d):
            return jax.lax.scan(lambda c, u: p.update(c, d, u), s,
                                u0 + jnp.arange(10, dtype=jnp.int32))
        return vm(run)

    scans = {k: ten(make_train(dataclasses.replace(
        cfg, pref=dataclasses.replace(cfg.pref, eval_every=k))).with_run_axis(train_mod.RUN_AXIS))
        for k in (1, 10)}
    for fn in scans.values():
        jax.block_until_ready(fn(state, dyn))
    ts = {k: [] for k in scans}
    for _ in range(reps):
        for k, fn in scans.items():
            t0 = time.perf_counter()
            jax.block_until_ready(fn(state, dyn))
            ts[k].append(time.perf_counter() - t0)
    rows += [(f"10 updates, measured every {k}", statistics.median(v)) for k, v in ts.items()]
    return rows


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="social_nav")
    p.add_argument("--preset", default="paper")
    p.add_argument("--runs", type=int, default=20)
    p.add_argument("--budget", type=int, default=None,
                   help="queries per run (default: 100, or the preset's max_queries if smaller)")
    p.add_argument("--reps", type=int, default=5)
    a = p.parse_args()
    cfg = TrainConfig.from_preset(a.env, a.preset, method="predilect")
    n = cfg.ppo.num_envs * cfg.ppo.unroll_length
    per_session = cfg.pref.session_interval / n
    print(f"device: {jax.devices()[0].device_kind}; env {a.env}, preset {a.preset}, {a.runs} runs "
          f"vmapped, {n} env steps per update and run, a session every {per_session:.0f} "
          f"updates ({cfg.pref.epochs} epochs)", flush=True)
    budget = min(100, cfg.pref.max_queries) if a.budget is None else a.budget
    rows = profile(cfg, a.runs, budget, a.reps)
    whole = rows[0][1]
    print()
    print("| part | ms per call | share of an update |")
    print("|---|---|---|")
    for name, t in rows:
        share = f"{t / whole:.0%}" if not name.startswith("feedback") else \
            f"{t / per_session / whole:.0%} (per update)"
        print(f"| {name} | {t * 1e3:.1f} | {share} |")
    t = dict(rows)
    session = t["feedback session"] / per_session
    every, tenth = (t[f"10 updates, measured every {k}"] / 10 + session for k in (1, 10))
    print()
    print(f"per update, its share of a session included: the reward model measured at every "
          f"update {every * 1e3:.1f} ms ({a.runs * n / every:,.0f} env steps/s), at every 10th "
          f"{tenth * 1e3:.1f} ms ({a.runs * n / tenth:,.0f} env steps/s): {every / tenth:.2f}x")

if __name__ == "__main__":
    main()
