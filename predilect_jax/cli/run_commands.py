"""The commands of ``predilect`` that reuse what runs learned: evaluate (a table, JSON, videos)
and export (a run's policy and reward model as files ``predilect_jax.load`` reads)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from predilect_jax.cli.argtypes import UsageError, _check_out, _check_out_file

VIDEO_EXTENSIONS = (".mp4", ".webm", ".gif", ".webp")
MAX_VIDEO_RUNS = 8


def _report(text: str) -> None:
    print(f"predilect: {text}", file=sys.stderr)


def _check_folder(folder: str) -> Path:
    path = Path(folder)
    if not path.exists():
        raise UsageError(f"{folder!r}: no such folder (give a sweep, train or export folder)")
    if not path.is_dir():
        raise UsageError(f"{folder!r}: is a file; give a sweep, train or export folder")
    if not (path / "sweep.json").is_file() and not (path / "run.json").is_file():
        raise UsageError(f"{folder!r}: neither a sweep or train folder (sweep.json) nor an "
                         "export folder (run.json)")
    return path


def _check_video(args, wanted: list[str] | None, names: list[str]) -> None:
    ext = Path(args.video).suffix.lower()
    if ext not in VIDEO_EXTENSIONS:
        raise UsageError(f"--video {args.video!r}: unknown extension {ext or '(none)'!r}; "
                         f"allowed: {', '.join(VIDEO_EXTENSIONS)}")
    _check_out_file(args.video, "--video")
    count = len(wanted) if wanted else len(names)
    if args.side_by_side and count != 2:
        raise UsageError(f"--side-by-side needs exactly two runs (--run A,B); {count} selected")
    if count > MAX_VIDEO_RUNS:
        raise UsageError(f"--video renders one episode per run: {count} runs selected, at most "
                         f"{MAX_VIDEO_RUNS}; choose them with --run NAME[,NAME]")


def cmd_evaluate(args) -> int:
    from predilect_jax.cli.commands import _setup_jax_cache

    folder = _check_folder(args.folder)
    if not 0 <= args.seed < 2**32:
        raise UsageError(f"--seed = {args.seed}: must be an integer in [0, 2**32 - 1]")
    if args.side_by_side and not args.video:
        raise UsageError("--side-by-side draws two runs in one video: give --video FILE")
    if args.json:
        _check_out_file(args.json, "--json")
    if args.video:  # MuJoCo reads MUJOCO_GL once, when it is first imported (through envs)
        os.environ.setdefault("MUJOCO_GL", "egl")
    _setup_jax_cache()
    from predilect_jax.analysis import evaluate
    from predilect_jax.runs import results, run as runs

    exported = None if (folder / "sweep.json").is_file() else runs.load_export(folder)
    names = [exported.name] if exported else runs.run_names(folder)
    wanted = list(dict.fromkeys(args.run)) if args.run else None
    if wanted:
        if exported:
            bad = [r for r in wanted if r not in names]
            if bad:
                raise UsageError(f"run {bad[0]!r} is not in {folder}; it holds {names[0]!r} only")
        else:
            runs.check_runs(folder, wanted)
    if args.video:
        _check_video(args, wanted, names)
        from predilect_jax.analysis import video

        video.check_renderable(exported.config.env if exported
                               else runs._folder_meta(folder)[0]["env"])
    loaded = [exported] if exported else runs.load_runs(folder, wanted, report=_report)
    _report(f"evaluating {len(loaded)} run(s), {args.episodes} episodes each (the first call "
            "compiles)")
    rows = evaluate.evaluate_runs(loaded, args.episodes, args.seed, args.deterministic)
    how = "mean action" if args.deterministic else "sampled actions"
    if not args.quiet:
        from rich.console import Console

        Console(width=None if sys.stdout.isatty() else 240).print(evaluate.table(rows, f"{folder}: {args.episodes} episodes per run, "
                                             f"seed {args.seed}, {how}"))
    not_final = [r["run"] for r in rows if r["final"] is False]
    if not_final:
        _report(f"{len(not_final)} run(s) evaluated from a checkpoint before their end "
                f"({', '.join(not_final[:4])}{', ...' if len(not_final) > 4 else ''})")
    if args.json:
        results.write_json(Path(args.json), {
            "folder": str(folder), "episodes": args.episodes, "seed": args.seed,
            "deterministic": args.deterministic, "runs": rows, "groups": evaluate.groups(rows)})
        print(f"rows written to {args.json}")
    if args.video:
        _write_video(loaded, args)
    return 0


def _write_video(loaded, args) -> None:
    from predilect_jax.analysis import video
    from predilect_jax.feedback.render import save_video

    clips = [video.frames(r, args.seed, args.deterministic) for r in loaded]
    joined = (video.side_by_side(*clips) if args.side_by_side
              else video.one_after_another(clips))
    save_video(joined, args.video, fps=args.fps)
    print(f"video of {len(clips)} run(s), {len(joined)} frames of {joined.shape[2]}x"
          f"{joined.shape[1]}, written to {args.video}")


def cmd_export(args) -> int:
    from predilect_jax.cli.commands import _setup_jax_cache

    folder = _check_folder(args.folder)
    _check_out(args.out)
    if Path(args.out).is_dir() and any(Path(args.out).iterdir()):
        raise UsageError(f"--out {args.out!r}: exists and is not empty (choose a new folder)")
    _setup_jax_cache()
    from predilect_jax.runs import run as runs

    if not (folder / "sweep.json").is_file():
        raise UsageError(f"{args.folder!r}: an export folder already; copy it, or export "
                         "from the sweep folder it came from")
    names = runs.run_names(folder)
    if args.run is None and len(names) > 1:
        shown = ", ".join(names[:8]) + (", ..." if len(names) > 8 else "")
        raise UsageError(f"{folder} has {len(names)} runs: choose one with --run NAME ({shown})")
    run = runs.load(folder, args.run or names[0])
    if not run.info.get("final"):
        _report(f"{run.name}: exporting checkpoint step {run.info.get('step')} of "
                f"{run.info.get('chunks')} (the run had not finished)")
    out = runs.export(run, args.out)
    print(f"{run.name} exported to {out} (load it with predilect_jax.load({str(out)!r}))")
    return 0
