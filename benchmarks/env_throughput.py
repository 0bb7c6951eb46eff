"""Env steps/s of the batched environments under random actions (auto-reset included).

  python benchmarks/env_throughput.py --env social_nav --batch 256,4096 --steps 200
  python benchmarks/env_throughput.py --env halfcheetah --batch 3200 --ls-iterations 50,4

For each batch size: one jitted ``lax.scan`` of ``steps`` batched steps, timed after a warm-up
call. The pure-JAX ``target`` env runs in the same process as a baseline of the wrapper's cost.
``--ls-iterations`` (MJX envs only) repeats the MJX row with the env's ``ls_iterations`` (the
solver's line-search iteration cap; brax's files leave MuJoCo's 50) set to each value, 0 for
the model's own.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

import envs  # noqa: E402
from envs.wrappers import wrap  # noqa: E402


def rate(name: str, batch: int, steps: int, ls_iterations: int | None = None,
         physics: str | None = None) -> float:
    """Env steps/s of ``batch`` envs; ``ls_iterations`` and ``physics`` (MJX envs) override the
    env's defaults when given."""
    overrides = {k: v for k, v in (("ls_iterations", ls_iterations), ("physics", physics))
                 if v is not None}
    w = wrap(envs.make(name, **overrides))
    a = w.action_size

    @jax.jit
    def run(s, k):
        def one(s, k):
            return w.step(s, jax.random.uniform(k, (batch, a), minval=-1, maxval=1)), None
        return jax.lax.scan(one, s, jax.random.split(k, steps))[0]

    s = jax.jit(w.reset)(jax.random.split(jax.random.PRNGKey(0), batch))
    s = run(s, jax.random.PRNGKey(1))
    jax.block_until_ready(s.obs)
    t0 = time.perf_counter()
    s = run(s, jax.random.PRNGKey(2))
    jax.block_until_ready(s.obs)
    return batch * steps / (time.perf_counter() - t0)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="social_nav")
    p.add_argument("--batch", default="256,4096")
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--repeat", type=int, default=1,
                   help="time each row this many times and print the best")
    p.add_argument("--ls-iterations", default="",
                   help="comma-separated line-search caps to repeat the MJX row with (0: the model's)")
    a = p.parse_args()
    caps = [int(x) or None for x in a.ls_iterations.split(",") if x]  # 0: the model's own
    if any(c is not None and c < 0 for c in caps):
        sys.exit(f"--ls-iterations {a.ls_iterations!r}: each value must be an integer >= 0")
    if caps:
        try:
            envs.require_mjx(a.env, f"--ls-iterations {a.ls_iterations}")
        except envs.ConfigError as e:
            sys.exit(f"error: {e}")
    print(f"device: {jax.devices()[0].device_kind}")
    print("| env | line-search cap | parallel envs | env steps/s |")
    print("|---|---|---|---|")
    for b in [int(x) for x in a.batch.split(",")]:
        for name, cap in [(a.env, c) for c in (caps or [None])] + [("target", None)]:
            label = "model's" if cap is None else str(cap)
            best = max(rate(name, b, a.steps, cap) for _ in range(max(1, a.repeat)))
            print(f"| {name} | {label} | {b} | {best:,.0f} |", flush=True)


if __name__ == "__main__":
    main()
