"""Trains the baseline and PREDILECT on the slider (examples/slider.py), from Python.

    python examples/train_slider.py             # from the repository root: the paper preset
    python examples/train_slider.py --smoke     # a CPU check of a minute

The folder it prints is a sweep folder: ``predilect plot FOLDER`` draws it and
``predilect sweep --resume FOLDER`` continues it (from the same directory, where
``examples.slider`` imports).
"""

import argparse

import predilect_jax

parser = argparse.ArgumentParser()
parser.add_argument("--smoke", action="store_true", help="tiny run (CPU check)")
parser.add_argument("--out", default="runs")
args = parser.parse_args()

settings = {"env": "examples.slider:Slider", "env.episode_length": 50}
if args.smoke:
    settings.update({"preset": "smoke", "total_steps": 1024, "pref.segment_length": 10})
result = predilect_jax.sweep(settings, methods=["baseline", "predilect"],
                             queries=[10] if args.smoke else [50, 100],
                             seeds=1 if args.smoke else 5, out=args.out,
                             quiet=args.smoke, plot=not args.smoke)
for row in result.summary:
    print(f"{row['method']:>10} {row['queries']:>4} queries: final true return "
          f"{row['final_return_mean']:.2f} over {row['seeds']} seed(s)")
print(f"results in {result.folder}")
