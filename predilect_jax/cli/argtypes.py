"""The option types of the command line: argparse ``type=`` functions that check a value and
name it when it is bad, output-path checks, the ``--env`` check (``check_option``), and
``UsageError``, the one-line error of bad command-line input."""

from __future__ import annotations

import argparse
import math
from pathlib import Path


class UsageError(Exception):
    """Bad command-line input; printed as a single ``error:`` line, exit status 2."""


_MAX_STEPS = 2**31 - 1  # env steps are counted in int32 on the device


def _positive_int(name, hi: int | None = None):
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be a positive integer")
        if v <= 0:
            raise argparse.ArgumentTypeError(f"{name} = {v}: must be a positive integer")
        if hi is not None and v > hi:
            raise argparse.ArgumentTypeError(f"{name} = {v}: must be an integer in [1, {hi}]")
        return v

    return parse


def _nonnegative_int(name, hi: int):
    """An argparse type: an integer in [0, hi]."""
    def parse(text):
        try:
            v = int(text)
        except ValueError:
            v = None
        if v is None or not 0 <= v <= hi:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be an integer in "
                                             f"[0, {hi}]")
        return v

    return parse


def _float(name, lo=float("-inf"), hi=float("inf"), lo_open=False):
    """An argparse type: a finite number in [lo, hi] (or (lo, hi] with ``lo_open``)."""
    def parse(text):
        left = "(" if lo_open else "["
        allowed = f"must be a finite number in {left}{lo:g}, {hi:g}]"
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: {allowed}") from None
        if not (math.isfinite(v) and (lo < v if lo_open else lo <= v) and v <= hi):
            raise argparse.ArgumentTypeError(f"{name} = {text}: {allowed}")
        return v

    return parse


def _check_out(path: str, option: str = "--out") -> None:
    """An output folder given on the command line must be a folder or not exist yet."""
    if Path(path).exists() and not Path(path).is_dir():
        raise UsageError(f"{option} {path!r}: exists and is not a folder")


def _check_out_file(path: str, option: str = "--out") -> None:
    """An output file given on the command line: not a folder, in a folder that exists."""
    if Path(path).is_dir():
        raise UsageError(f"{option} {path!r}: is a folder; give a file name")
    parent = Path(path).parent
    if not parent.is_dir():
        raise UsageError(f"{option} {path!r}: the folder {str(parent)!r} does not exist")


def _csv(kind, name):
    def parse(text):
        items = [x.strip() for x in text.split(",") if x.strip()]
        if not items:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: give a comma-separated list")
        if kind is int:
            try:
                values = [int(x) for x in items]
            except ValueError:
                raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be integers, e.g. 100,200")
            bad = [v for v in values if not 1 <= v <= 1_000_000]
            if bad:
                raise argparse.ArgumentTypeError(f"{name} = {text!r}: {bad[0]} is not in "
                                                 "[1, 1000000]")
            return values
        return items

    return parse


def _int(name):
    """An argparse type: an integer (the config's own check says which range is allowed)."""
    def parse(text):
        try:
            return int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be an integer")
    return parse


def _sizes(name):
    """An argparse type: layer sizes, e.g. ``256,256``."""
    def parse(text):
        try:
            sizes = tuple(int(x) for x in text.split(",") if x.strip())
        except ValueError:
            sizes = ()
        if not sizes or min(sizes) <= 0 or max(sizes) > 1 << 16:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: layer sizes, positive "
                                             "integers up to 65536, e.g. 256,256")
        return sizes
    return parse


def check_option(name: str, option: str = "--env") -> None:
    """``--env NAME``: a one-line UsageError naming the envs there are when ``name`` is none
    of them, or what is wrong with the env of one's own it names."""
    from predilect_jax.config import BUILTIN, ENVS, ConfigError, env_facts, env_names, external

    eps = external.entry_points()
    if name in BUILTIN and name in eps:
        value, dist = eps[name]
        raise UsageError(f"{option} {name!r}: the entry point {name} = {value} of package "
                         f"{dist} clashes with the built-in env {name!r}; rename the entry "
                         "point")
    if name not in ENVS and not external.is_spec(name) and name not in eps:
        raise UsageError(f"{option} {name!r} is unknown; allowed: {', '.join(env_names())}, or "
                         "pkg.module:ClassName of your own (docs/your-own-env.md)")
    try:
        env_facts(name)
    except ConfigError as e:
        raise UsageError(f"{option}: {e}") from e
