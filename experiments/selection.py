"""The selection grid of the highlight setting: PREDILECT-200 over highlight forms x explainer
modes (every env feature explained), the literal paper setting, and the preference-only
baselines at 200 and 400 queries, as one sweep folder (one compiled program).

    python experiments/selection.py --env halfcheetah --seeds 5 --out runs/selection \
        [--ls-iterations 4] [--time-limit S]
    python experiments/selection.py --resume runs/selection/halfcheetah-selection-...

The rule that picks the setting is written in ``experiments/results/selection/README.md``
(before the grid ran). The folder is a sweep folder: ``predilect plot`` and ``predilect merge``
read it; ``--resume`` here continues it from its last checkpoint.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from predilect_jax.cli import main as cli  # noqa: E402
from predilect_jax.cli import commands
from predilect_jax.runs import results
from predilect_jax.core import highlights, teacher
from predilect_jax.runs.grid import RunSpec  # noqa: E402
from predilect_jax.runs.sweep import Sweep  # noqa: E402

LITERAL = (("highlight_form", "paper"), ("explainer", "threshold"), ("features", "paper"))


def specs(seeds: int, first_seed: int = 0) -> list[RunSpec]:
    out = []
    seed_range = range(first_seed, first_seed + seeds)
    for form in highlights.FORMS:
        for mode in teacher.EXPLAINER_MODES:
            st = (("highlight_form", form), ("explainer", mode), ("features", "all"))
            out += [RunSpec("predilect", 200, s, st) for s in seed_range]
    out += [RunSpec("predilect", 200, s, LITERAL) for s in seed_range]
    for q in (200, 400):
        out += [RunSpec("baseline", q, s) for s in seed_range]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="halfcheetah")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="runs/selection")
    ap.add_argument("--ls-iterations", type=int, default=None)
    ap.add_argument("--time-limit", type=float, default=None)
    ap.add_argument("--checkpoint-every", type=int, default=4)
    ap.add_argument("--resume", default=None)
    ap.add_argument("--preset", default="paper", help="smoke: a CPU check of the script")
    ap.add_argument("--steps", type=int, default=None)
    a = ap.parse_args(argv)
    if a.resume:
        folder = Path(a.resume)
        meta = json.loads((folder / "sweep.json").read_text())
        opts = meta["selection_options"]
        a.env, a.ls_iterations = opts["env"], opts["ls_iterations"]
        a.preset, a.steps = opts.get("preset", "paper"), opts.get("steps")
        grid = [RunSpec(**s) for s in meta["grid"]]
    sweep_argv = ["sweep", "--env", a.env, "--preset", a.preset, "--queries", "200,400"]
    sweep_argv += ["--chunk", "25"] if a.preset == "paper" else []
    sweep_argv += ["--steps", str(a.steps)] if a.steps else []
    sweep_argv += ["--max-queries", "400"]
    if a.ls_iterations:
        sweep_argv += ["--ls-iterations", str(a.ls_iterations)]
    args = cli.build_parser().parse_args(sweep_argv)
    cfg = commands.run_config(args, "baseline", 400)
    if not a.resume:
        grid = specs(a.seeds, a.seed)
        folder = results.new_run_dir(a.out, f"{a.env}-selection")
        meta = {"args": {k: getattr(args, k, None) for k in commands._sweep_args()},
                "selection_options": {"env": a.env, "ls_iterations": a.ls_iterations,
                                      "seeds": a.seeds, "seed": a.seed, "preset": a.preset,
                                      "steps": a.steps},
                "train": results.json_form(cfg), "env": a.env,
                "grid": [dataclasses.asdict(s) for s in grid],
                "steps_per_run": cfg.num_chunks * cfg.steps_per_chunk,
                "environment": results.environment_info()}
        results.write_json(folder / "sweep.json", meta)
    commands._setup_jax_cache()
    from predilect_jax.cli.display import SweepDisplay

    display = SweepDisplay(quiet=True, folder=folder)
    sweep = Sweep(cfg, grid, folder, meta, checkpoint_every=a.checkpoint_every,
                  progress=display, time_limit=a.time_limit)
    with display:
        out = sweep.run()
    display.final(out["summary"], out["timing"])
    return 0 if out["complete"] else 3


if __name__ == "__main__":
    sys.exit(main())
