"""What the shared branch predicates under vmap save: ppo-true runs with and without them.

  python benchmarks/vmap_branches.py [--env social_nav] [--runs 2] [--updates 5]

A ``lax.cond`` or ``lax.switch`` whose predicate or index differs between vmapped runs becomes
a select that runs every branch for every run. The training program names its run axis and
makes those predicates the same for all runs over it (``TrainProgram.any_run``, a ``psum``;
the reward-model step's row bucket, a ``pmax``), so a branch no run needs is skipped: the
reward-model SGD step on an empty batch, the auto-reset when no env is done, and every row
bucket but the one that holds the labelled queries. ppo-true runs never train their reward
model, so the feedback sessions' reward-model steps are pure waste when they run. Each row:
``--runs`` ppo-true runs (paper preset, distinct seeds), the first chunk of ``--updates``
updates (which holds the first feedback session), compiled and run once, then timed from the
same initial state; "named axis" is ``train.vmap_chunk`` (the trainer's), "plain vmap" is
``jax.vmap`` of the same chunk with no axis name (every predicate and bucket index per run).
Both must give the same chunk, and the script says whether they do, bit for bit. Results:
docs/design.md, "Branches under vmap".
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from predilect_jax.core.train import (DynamicParams, TrainConfig, make_train, stack_params,  # noqa: E402
                                 vmap_chunk)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="social_nav")
    p.add_argument("--preset", default="paper")
    p.add_argument("--runs", type=int, default=2)
    p.add_argument("--updates", type=int, default=5)
    a = p.parse_args()
    cfg = TrainConfig.from_preset(a.env, a.preset, method="ppo-true", updates_per_chunk=a.updates)
    prog = make_train(cfg)
    first_session = prog.schedule[0][0]
    if first_session >= a.updates:
        sys.exit(f"--updates {a.updates}: the chunk must hold the first feedback session "
                 f"(update {first_session}); pass at least {first_session + 1}")
    dyn = stack_params([DynamicParams.from_config(cfg)] * a.runs)
    init = jax.jit(jax.vmap(prog.init))
    keys = jax.vmap(jax.random.PRNGKey)(jnp.arange(a.runs))
    jax.block_until_ready(init(keys, dyn))  # compiled once, outside both rows' times
    print(f"device: {jax.devices()[0].device_kind}; env {a.env}, preset {a.preset}, {a.runs} "
          f"ppo-true runs, {a.updates} updates per chunk (first session at update "
          f"{first_session})", flush=True)
    rows, outs = [], []
    for name, fn in (("plain vmap", jax.vmap(prog.step_chunk, in_axes=(0, 0, None))),
                     ("named axis", vmap_chunk(prog))):
        chunk = jax.jit(fn)
        t0 = time.perf_counter()
        jax.block_until_ready(chunk(init(keys, dyn), dyn, jnp.int32(0)))
        first = time.perf_counter() - t0
        state = jax.block_until_ready(init(keys, dyn))
        t0 = time.perf_counter()
        outs.append(jax.block_until_ready(chunk(state, dyn, jnp.int32(0))))
        rows.append((name, (time.perf_counter() - t0) / a.updates, first))
        print(f"{name}: {rows[-1][1]:.3f} s per update", flush=True)
    # The shared predicates skip work, never change a result: both ways give the same chunk.
    pairs = list(zip(jax.tree.leaves(outs[0]), jax.tree.leaves(outs[1])))
    same = all(np.array_equal(np.asarray(x), np.asarray(y), equal_nan=True) for x, y in pairs)
    diff = max(float(np.nanmax(np.abs(np.asarray(x, np.float64) - np.asarray(y, np.float64)),
                                initial=0.0)) for x, y in pairs)
    print(f"the two ways' states and metrics are bitwise equal: {'yes' if same else 'no'} "
          f"(largest difference {diff:.2e})")
    print()
    print("| branch predicates | s per update | ratio | first chunk, compilation included, s |")
    print("|---|---|---|---|")
    for name, s, first in rows:
        print(f"| {name} | {s:.3f} | {rows[0][1] / s:.1f}x | {first:.1f} |")


if __name__ == "__main__":
    main()
