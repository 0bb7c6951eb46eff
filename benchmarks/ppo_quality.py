"""Final return of our PPO vs brax's ``ppo.train`` on the same env and matched settings.

  python benchmarks/ppo_quality.py --steps 1000000 --num-envs 256 --unroll 16 \
      --minibatches 16 --epochs 4 --our-seeds 5 --brax-seeds 3

Ours: all seeds as one vmapped program; final return = mean true return of the training
episodes finished in the last 10% of updates (stochastic policy), and also the final policy
evaluated as brax evaluates (128 fresh envs, one stochastic episode each). brax: seeds one after another;
final return = its last evaluation (128 envs, one episode each, stochastic policy).
Prints both per seed, the means and their ratio. ``--our-seeds 0`` skips ours and
``--brax-first-seed S`` starts brax's seeds at S, so brax's slow seeds can be split over
several device commands.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import envs  # noqa: E402
from predilect_jax.runs import results  # noqa: E402
from predilect_jax.core.train import DynamicParams, TrainConfig, make_train, stack_params, vmap_train  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="halfcheetah")
    p.add_argument("--steps", type=int, default=1_000_000)
    p.add_argument("--num-envs", type=int, default=256)
    p.add_argument("--unroll", type=int, default=16)
    p.add_argument("--minibatches", type=int, default=16)
    p.add_argument("--epochs", type=int, default=4)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--gamma", type=float, default=0.98)
    p.add_argument("--our-seeds", type=int, default=5)
    p.add_argument("--brax-seeds", type=int, default=3)
    p.add_argument("--brax-first-seed", type=int, default=0)
    a = p.parse_args()
    if a.our_seeds < 0 or a.brax_seeds < 0 or a.brax_first_seed < 0:
        p.error("--our-seeds, --brax-seeds and --brax-first-seed must be >= 0")

    base = TrainConfig.from_preset(a.env, "paper")
    ppo = dataclasses.replace(
        base.ppo, num_envs=a.num_envs, unroll_length=a.unroll,
        minibatch_size=a.num_envs * a.unroll // a.minibatches, update_epochs=a.epochs,
        learning_rate=a.lr, gamma=a.gamma, log_std_init=-0.5)
    updates = max(1, a.steps // ppo.batch_size)
    cfg = dataclasses.replace(base, ppo=ppo, total_steps=updates * ppo.batch_size,
                              updates_per_chunk=updates)
    print(f"device: {jax.devices()[0].device_kind}; {a.env}, {cfg.total_steps:,} steps, "
          f"{a.num_envs} envs x {a.unroll} unroll, {a.minibatches} minibatches, "
          f"{a.epochs} epochs, lr {a.lr}, gamma {a.gamma}", flush=True)

    env_len = envs.make(a.env).episode_length
    ours = ours_eval = np.zeros(0)
    if a.our_seeds:
        prog = make_train(cfg)
        dyn = stack_params([DynamicParams.from_config(cfg)] * a.our_seeds)
        keys = jax.vmap(jax.random.PRNGKey)(jnp.arange(a.our_seeds))
        t0 = time.perf_counter()
        state, m = jax.jit(vmap_train(prog))(keys, dyn)
        ours = results.last_returns(np.asarray(m["episode_return"]))
        print(f"ours: {time.perf_counter() - t0:.1f} s incl. compile; final returns "
              f"{np.round(ours, 1).tolist()}", flush=True)
        # brax's protocol: the final policy, 128 fresh envs, one stochastic episode each
        ev = jax.jit(jax.vmap(lambda s, k: prog.ppo.evaluate(s, k, 128, env_len)))
        ours_eval = np.asarray(ev(state.ppo, jax.random.split(jax.random.PRNGKey(10**6),
                                                              a.our_seeds))).mean(-1)
        print(f"ours, final policy evaluated as brax does: {[round(float(x), 1) for x in ours_eval]}",
              flush=True)

    from benchmarks import brax_compat

    brax_compat.install()
    import flax.linen as nn
    from brax.training.agents.ppo import networks as ppo_networks
    from brax.training.agents.ppo import train as brax_train

    env = envs.make(a.env)
    factory = functools.partial(
        ppo_networks.make_ppo_networks, policy_hidden_layer_sizes=tuple(ppo.actor_hidden),
        value_hidden_layer_sizes=tuple(ppo.critic_hidden), activation=nn.relu)
    brax = []
    for seed in range(a.brax_first_seed, a.brax_first_seed + a.brax_seeds):
        t0 = time.perf_counter()
        evals = []
        brax_train.train(
            environment=env, num_timesteps=cfg.total_steps, num_evals=2,
            episode_length=env.episode_length, num_envs=a.num_envs, unroll_length=a.unroll,
            batch_size=a.num_envs // a.minibatches, num_minibatches=a.minibatches,
            num_updates_per_batch=a.epochs, learning_rate=a.lr, entropy_cost=ppo.ent_coef,
            discounting=a.gamma, gae_lambda=ppo.gae_lambda, clipping_epsilon=ppo.clip_eps,
            max_grad_norm=ppo.max_grad_norm, normalize_observations=True,
            network_factory=factory, seed=seed,
            progress_fn=lambda step, met: evals.append(float(met.get("eval/episode_reward", np.nan))),
        )
        brax.append(evals[-1])
        print(f"brax seed {seed}: {time.perf_counter() - t0:.1f} s; final eval return "
              f"{evals[-1]:.1f}", flush=True)
    brax = np.asarray(brax)
    mean = lambda x: float(np.nanmean(x)) if len(x) else float("nan")  # noqa: E731
    print()
    print("| trainer | seeds | final return mean | per seed |")
    print("|---|---|---|---|")
    print(f"| ours, last 10% of training episodes | {a.our_seeds} | {mean(ours):.1f} | "
          f"{', '.join(f'{x:.0f}' for x in ours)} |")
    print(f"| ours, final policy, brax's evaluation | {a.our_seeds} | {mean(ours_eval):.1f} | "
          f"{', '.join(f'{x:.0f}' for x in ours_eval)} |")
    print(f"| brax ppo.train | {a.brax_seeds} | {mean(brax):.1f} | "
          f"{', '.join(f'{x:.0f}' for x in brax)} |")
    if len(ours) and len(brax):
        print(f"ratio ours / brax, both evaluated as brax does: {mean(ours_eval) / mean(brax):.3f}"
              f" (ours from training episodes: {mean(ours) / mean(brax):.3f})")


if __name__ == "__main__":
    main()
