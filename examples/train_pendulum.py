"""Trains the baseline and PREDILECT on brax's inverted pendulum (examples/pendulum.py).

    python examples/train_pendulum.py           # from the repository root: the paper preset
    python examples/train_pendulum.py --smoke   # a CPU check (brax compiles slowly on a CPU)
"""

import argparse

import predilect_jax

parser = argparse.ArgumentParser()
parser.add_argument("--smoke", action="store_true", help="tiny run (CPU check)")
parser.add_argument("--out", default="runs")
args = parser.parse_args()

settings = {"env": "examples.pendulum:Pendulum"}
if args.smoke:
    settings.update({"preset": "smoke", "total_steps": 512, "env.episode_length": 32,
                     "ppo.num_envs": 4, "pref.segment_length": 8})
result = predilect_jax.sweep(settings, methods=["baseline", "predilect"],
                             queries=[8] if args.smoke else [50, 100],
                             seeds=1 if args.smoke else 5, out=args.out,
                             quiet=args.smoke, plot=not args.smoke)
for row in result.summary:
    print(f"{row['method']:>10} {row['queries']:>4} queries: final true return "
          f"{row['final_return_mean']:.2f} over {row['seeds']} seed(s)")
print(f"results in {result.folder}")
