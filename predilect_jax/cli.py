"""The ``predilect`` command line."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path


class UsageError(Exception):
    """Bad command-line input; printed as a single ``error:`` line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise UsageError(message)


def _setup_jax_cache() -> None:
    """Persistent compilation cache (repeat runs skip most compilation)."""
    cache = os.environ.get("JAX_COMPILATION_CACHE_DIR")
    if not cache:
        cache = str(Path.cwd() / ".cache" / "jax")
    import jax

    jax.config.update("jax_compilation_cache_dir", cache)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 1.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


def _positive_int(name):
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be a positive integer")
        if v <= 0:
            raise argparse.ArgumentTypeError(f"{name} = {v}: must be a positive integer")
        return v

    return parse


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="predilect", description="PREDILECT preference-based RL in JAX.")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    t = sub.add_parser("train", help="train one experiment (several seeds vmapped)")
    t.add_argument("--env", default="reacher", help="environment name (default: reacher)")
    t.add_argument("--method", default="ppo-true", help="training method (default: ppo-true)")
    t.add_argument("--preset", default="smoke", help="paper | smoke (default: smoke)")
    t.add_argument("--steps", type=_positive_int("--steps"), default=None,
                   help="env steps per run (default: the preset's)")
    t.add_argument("--queries", type=_positive_int("--queries"), default=None,
                   help="query budget per run for learned-reward methods (default: 400, "
                        "or the preset's max_queries if smaller)")
    t.add_argument("--error-rate", type=float, default=0.1,
                   help="simulated teacher's error rate, in [0, 1] (default: 0.1)")
    t.add_argument("--seeds", type=_positive_int("--seeds"), default=1,
                   help="number of seeds, run together as one vmapped program")
    t.add_argument("--seed", type=int, default=0, help="first seed")
    t.add_argument("--num-envs", type=_positive_int("--num-envs"), default=None,
                   help="parallel envs per run (default: the preset's)")
    t.add_argument("--chunk", type=_positive_int("--chunk"), default=None,
                   help="PPO updates per compiled chunk (progress is drawn between chunks)")
    t.add_argument("--out", default="runs", help="parent folder of the run folder")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def cmd_train(args) -> int:
    import dataclasses

    import envs
    from predilect_jax import presets
    from predilect_jax.ppo import ConfigError
    from predilect_jax.train import METHODS, TrainConfig

    if args.env not in envs.names():
        raise UsageError(f"--env {args.env!r} is unknown; allowed: {', '.join(envs.names())}")
    if args.method not in METHODS:
        raise UsageError(f"--method {args.method!r} is unknown; allowed: {', '.join(METHODS)}")
    if args.preset not in presets.PRESETS:
        raise UsageError(
            f"--preset {args.preset!r} is unknown; allowed: {', '.join(presets.PRESETS)}"
        )
    try:
        cfg = TrainConfig.from_preset(args.env, args.preset, method=args.method,
                                      error_rate=args.error_rate)
        max_q = cfg.pref.max_queries
        if args.queries is not None and args.queries > max_q:
            cfg = dataclasses.replace(cfg, pref=dataclasses.replace(cfg.pref, max_queries=args.queries))
        cfg = dataclasses.replace(cfg, queries=args.queries or min(400, cfg.pref.max_queries))
        if args.steps:
            cfg = dataclasses.replace(cfg, total_steps=args.steps)
        if args.num_envs:
            cfg = dataclasses.replace(cfg, ppo=dataclasses.replace(cfg.ppo, num_envs=args.num_envs))
        if args.chunk:
            cfg = dataclasses.replace(cfg, updates_per_chunk=args.chunk)
        else:  # about 20 progress points per run
            per_update = cfg.ppo.batch_size
            cfg = dataclasses.replace(
                cfg, updates_per_chunk=max(1, cfg.total_steps // (20 * per_update))
            )
        cfg.validate()
    except ConfigError as e:
        raise UsageError(str(e)) from None

    _setup_jax_cache()
    from predilect_jax.run import run_training

    run_training(cfg, seeds=list(range(args.seed, args.seed + args.seeds)), out=args.out,
                 name=f"{args.env}-{args.method}", quiet=args.quiet, preset=args.preset)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        return {"train": cmd_train}[args.command](args)
    except UsageError as e:
        print(f"predilect: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("predilect: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
