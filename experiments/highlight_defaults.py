"""Small sweep behind the highlight defaults (alpha, lambda, L), which the paper does not give.

  python experiments/highlight_defaults.py --env reacher --preset smoke --lengths 5,10 \
      --alphas 0.03,0.1,0.3,1 --lambdas 0.5,0.9,1 --seeds 3 --queries 50

For each window length L (static: one compiled program each), all (alpha, lambda, seed) runs of
PREDILECT (alpha+ = alpha- = alpha) plus the baseline at the same budget run as one vmapped
program. Prints final true return (last 10% of updates), the mean return over training (AUC)
and the reward model's held-out accuracy at the end, as mean over seeds.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from predilect_jax.runs import results, summary  # noqa: E402
from predilect_jax.core.train import DynamicParams, TrainConfig, make_train, stack_params, vmap_train  # noqa: E402


def floats(text):
    return [float(x) for x in text.split(",")]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="reacher")
    p.add_argument("--preset", default="smoke")
    p.add_argument("--steps", type=int, default=None)
    p.add_argument("--lengths", default="5,10")
    p.add_argument("--alphas", type=floats, default=[0.03, 0.1, 0.3, 1.0])
    p.add_argument("--lambdas", type=floats, default=[0.5, 0.9, 1.0])
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--queries", type=int, default=50)
    p.add_argument("--chunk", type=int, default=10)
    a = p.parse_args()

    print(f"device: {jax.devices()[0].device_kind}; {a.env} ({a.preset}), budget {a.queries}, "
          f"{a.seeds} seeds")
    print("| L | alpha | lambda | final return | AUC | reward accuracy |")
    print("|---|---|---|---|---|---|")
    for length in [int(x) for x in a.lengths.split(",")]:
        base = TrainConfig.from_preset(a.env, a.preset, updates_per_chunk=a.chunk)
        cfg = dataclasses.replace(
            base, total_steps=a.steps or base.total_steps,
            pref=dataclasses.replace(base.pref, highlight_length=length))
        prog = make_train(cfg)
        combos = [("baseline", 0.0, 1.0)] + [("predilect", al, la) for al in a.alphas
                                            for la in a.lambdas]
        params, keys = [], []
        for method, al, la in combos:
            for s in range(a.seeds):
                changes = {} if method == "baseline" else dict(
                    alpha_plus=al, alpha_minus=al, highlight_lambda=la)
                params.append(DynamicParams.from_config(cfg, method=method, queries=a.queries,
                                                        **changes))
                keys.append(s)
        t0 = time.time()
        _, m = jax.jit(vmap_train(prog))(jax.vmap(jax.random.PRNGKey)(jnp.asarray(keys)),
                                             stack_params(params))
        m = jax.tree.map(np.asarray, m)
        finals = results.last_returns(m["episode_return"]).reshape(len(combos), a.seeds)
        aucs = np.asarray([summary.auc(m["env_steps"][i], m["episode_return"][i])
                           for i in range(len(params))]).reshape(len(combos), a.seeds)
        acc = np.nanmean(m["reward_accuracy"][:, -5:], axis=1).reshape(len(combos), a.seeds)
        for (method, al, la), f, au, ac in zip(combos, finals, aucs, acc):
            name = "baseline" if method == "baseline" else f"{al:g}"
            print(f"| {length if method != 'baseline' else '-'} | {name} | "
                  f"{la if method != 'baseline' else '-'} | {f.mean():.2f} ± {f.std():.2f} | "
                  f"{au.mean():.2f} | {ac.mean():.3f} |", flush=True)
        print(f"(L = {length}: {len(params)} runs in {time.time() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
