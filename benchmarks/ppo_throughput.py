"""PPO throughput on MJX HalfCheetah: ours vs brax's ``ppo.train``, plus raw MJX stepping.

All three use our HalfCheetah env (brax's trainer accepts it: it is a brax ``Env``), the same
num_envs, unroll length, minibatch count, epochs and network sizes, in one process on one device.
Prints env-steps/s of each and the ratios.

  python benchmarks/ppo_throughput.py --num-envs 2048 --unroll 20 --minibatches 32 --epochs 4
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

import envs  # noqa: E402
from envs.wrappers import wrap  # noqa: E402
from predilect_jax.config import PPOConfig  # noqa: E402
from predilect_jax.core.ppo import PPO, PPOParams  # noqa: E402


def raw_stepping(env, num_envs: int, steps: int = 100) -> float:
    w = wrap(env)

    @jax.jit
    def run(state):
        def body(s, _):
            return w.step(s, jnp.zeros((num_envs, env.action_size))), None
        return jax.lax.scan(body, state, None, length=steps)[0]

    state = jax.jit(w.reset)(jax.random.split(jax.random.PRNGKey(0), num_envs))
    state = run(state)
    jax.block_until_ready(state.obs)
    t = time.perf_counter()
    state = run(state)
    jax.block_until_ready(state.obs)
    return num_envs * steps / (time.perf_counter() - t)


def ours(env, cfg: PPOConfig, updates: int) -> tuple[float, float]:
    ppo = PPO(wrap(env), cfg)
    hp = PPOParams.from_config(cfg)

    @functools.partial(jax.jit, donate_argnums=0)
    def chunk(state):
        def body(s, _):
            s, m, _ = ppo.update(s, hp, None)
            return s, m["episode_return"]
        return jax.lax.scan(body, state, None, length=updates)

    t0 = time.perf_counter()
    state = jax.jit(ppo.init)(jax.random.PRNGKey(0), hp)
    state, _ = chunk(state)
    jax.block_until_ready(state.env_steps)
    compile_and_first = time.perf_counter() - t0
    t = time.perf_counter()
    state, _ = chunk(state)
    jax.block_until_ready(state.env_steps)
    return updates * cfg.batch_size / (time.perf_counter() - t), compile_and_first


def brax_ppo(env, cfg: PPOConfig, updates: int) -> float:
    from benchmarks import brax_compat

    brax_compat.install()
    from brax.training.agents.ppo import networks as ppo_networks
    from brax.training.agents.ppo import train as brax_train
    import flax.linen as nn

    act = {"relu": nn.relu, "tanh": nn.tanh, "swish": nn.swish, "elu": nn.elu}[cfg.activation]
    factory = functools.partial(
        ppo_networks.make_ppo_networks, policy_hidden_layer_sizes=tuple(cfg.actor_hidden),
        value_hidden_layer_sizes=tuple(cfg.critic_hidden), activation=act)
    envs_per_mb = cfg.minibatch_size // cfg.unroll_length
    sps = []

    def progress(step, metrics):
        if "training/sps" in metrics:
            sps.append(float(metrics["training/sps"]))

    # three training epochs: the first includes compilation; brax times each one itself
    brax_train.train(
        environment=env, num_timesteps=3 * updates * cfg.batch_size, num_evals=4,
        run_evals=False, episode_length=env.episode_length, num_envs=cfg.num_envs,
        unroll_length=cfg.unroll_length, batch_size=envs_per_mb,
        num_minibatches=cfg.num_minibatches, num_updates_per_batch=cfg.update_epochs,
        learning_rate=cfg.learning_rate, entropy_cost=cfg.ent_coef, discounting=cfg.gamma,
        gae_lambda=cfg.gae_lambda, clipping_epsilon=cfg.clip_eps,
        max_grad_norm=cfg.max_grad_norm, normalize_observations=cfg.normalize_obs,
        network_factory=factory, progress_fn=progress, seed=0,
    )
    print(f"brax training/sps per epoch: {sps}", flush=True)
    return sps[-1] if sps else float("nan")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="halfcheetah")
    p.add_argument("--num-envs", type=int, default=2048)
    p.add_argument("--unroll", type=int, default=20)
    p.add_argument("--minibatches", type=int, default=32)
    p.add_argument("--epochs", type=int, default=4)
    p.add_argument("--updates", type=int, default=10, help="updates per timed measurement")
    p.add_argument("--actor-hidden", default="32,32,32,32")
    p.add_argument("--critic-hidden", default="256,256,256,256,256")
    p.add_argument("--activation", default="swish")
    p.add_argument("--skip-brax", action="store_true")
    a = p.parse_args()

    env = envs.make(a.env)
    batch = a.num_envs * a.unroll
    cfg = dataclasses.replace(
        PPOConfig(), num_envs=a.num_envs, unroll_length=a.unroll,
        minibatch_size=batch // a.minibatches, update_epochs=a.epochs,
        actor_hidden=tuple(int(x) for x in a.actor_hidden.split(",")),
        critic_hidden=tuple(int(x) for x in a.critic_hidden.split(",")),
        activation=a.activation, normalize_reward=False, max_grad_norm=1.0,
        learning_rate=3e-4, gamma=0.97, gae_lambda=0.95, clip_eps=0.3, ent_coef=1e-2,
    )
    cfg.validate()
    print(f"device: {jax.devices()[0].device_kind} ({jax.devices()[0].platform}), jax {jax.__version__}")
    print(f"config: env={a.env} num_envs={a.num_envs} unroll={a.unroll} "
          f"minibatches={a.minibatches} epochs={a.epochs} updates={a.updates}", flush=True)
    raw = raw_stepping(env, a.num_envs)
    print(f"raw MJX stepping: {raw:,.0f} env steps/s", flush=True)
    our_sps, our_compile = ours(env, cfg, a.updates)
    print(f"ours: {our_sps:,.0f} env steps/s (compile + first chunk {our_compile:.1f} s)", flush=True)
    brax_sps = float("nan") if a.skip_brax else brax_ppo(env, cfg, a.updates)
    print(f"brax ppo.train: {brax_sps:,.0f} env steps/s", flush=True)
    print()
    print("| what | env steps/s | vs raw stepping | vs brax PPO |")
    print("|---|---|---|---|")
    print(f"| raw MJX stepping (zero actions) | {raw:,.0f} | 1.00 | - |")
    print(f"| ours (PPO update included) | {our_sps:,.0f} | {our_sps / raw:.2f} | "
          f"{our_sps / brax_sps:.2f} |")
    print(f"| brax ppo.train | {brax_sps:,.0f} | {brax_sps / raw:.2f} | 1.00 |")


if __name__ == "__main__":
    main()
