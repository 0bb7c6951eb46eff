"""Host loop: compile the chunked program, run it, draw progress, write the run folder."""

from __future__ import annotations

import time
from pathlib import Path

import jax
import numpy as np
from rich.console import Console
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                           TimeElapsedColumn, TimeRemainingColumn)
from rich.table import Table

from predilect_jax import results
from predilect_jax.train import DynamicParams, TrainConfig, make_train, stack_params, vmap_chunk


def run_training(cfg: TrainConfig, seeds: list[int], out: str | Path, name: str,
                 quiet: bool = False, preset: str = "") -> Path:
    """Runs ``len(seeds)`` runs of ``cfg`` as one vmapped program; returns the run folder."""
    console = Console(stderr=True, quiet=quiet)
    prog = make_train(cfg)
    num_runs = len(seeds)
    dyn = stack_params([DynamicParams.from_config(cfg)] * num_runs)
    rngs = jax.vmap(jax.random.PRNGKey)(np.asarray(seeds, dtype=np.uint32))

    run_dir = results.new_run_dir(out, name)
    results.write_json(run_dir / "config.json", {
        "train": cfg, "seeds": seeds, "preset": preset, "environment": results.environment_info(),
        "env_steps_per_run": cfg.num_chunks * cfg.steps_per_chunk,
    })
    writer = results.MetricsWriter(run_dir / "metrics.csv")
    labels = [{"seed": s} for s in seeds]

    init = jax.jit(jax.vmap(prog.init))
    step_chunk = jax.jit(vmap_chunk(prog), donate_argnums=0)
    if cfg.method != "ppo-true":
        console.print(f"{cfg.queries} queries per run in {len(prog.schedule)} feedback sessions")
    console.print(f"[bold]{name}[/]: {num_runs} run(s) x "
                  f"{cfg.num_chunks * cfg.steps_per_chunk:,} env steps, "
                  f"{cfg.ppo.num_envs} envs each; run folder {run_dir}")
    t0 = time.time()
    state = init(rngs, dyn)
    console.print("compiling ...")
    compiled = step_chunk.lower(state, dyn, np.int32(0)).compile()
    console.print(f"compiled in {time.time() - t0:.1f} s")

    history = []
    steps_done = 0
    total = cfg.num_chunks * cfg.steps_per_chunk * num_runs
    t_run = time.time()
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
               TextColumn("{task.fields[rate]} steps/s  return {task.fields[ret]}"),
               TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn())
    with Progress(*columns, console=console, disable=quiet) as bar:
        task = bar.add_task("env steps", total=total, rate="-", ret="-")
        for c in range(cfg.num_chunks):
            state, metrics = compiled(state, dyn, np.int32(c))
            metrics = jax.device_get(metrics)
            writer.write_chunk(metrics, labels)
            history.append(np.asarray(metrics["episode_return"]))
            steps_done += cfg.steps_per_chunk * num_runs
            rate = steps_done / max(time.time() - t_run, 1e-9)
            recent = results.last_returns(np.concatenate(history, axis=1))
            bar.update(task, completed=steps_done, rate=f"{rate:,.0f}",
                       ret=f"{np.nanmean(recent):.2f}" if np.isfinite(recent).any() else "-")
    writer.close()
    wall = time.time() - t_run

    final = results.last_returns(np.concatenate(history, axis=1))
    summary = {
        "env": cfg.env, "method": cfg.method, "seeds": seeds,
        "queries": cfg.queries if cfg.method != "ppo-true" else 0,
        "env_steps": cfg.num_chunks * cfg.steps_per_chunk,
        "final_return_per_seed": final.tolist(),
        "final_return_mean": float(np.nanmean(final)) if np.isfinite(final).any() else None,
        "wall_seconds": wall, "env_steps_per_second": steps_done / wall,
    }
    results.write_json(run_dir / "summary.json", summary)
    table = Table(title=f"{name} summary")
    for col in ("seed", "final true return (last 10% of updates)"):
        table.add_column(col)
    for s, r in zip(seeds, final):
        table.add_row(str(s), f"{r:.2f}")
    console.print(table)
    print(f"mean final true return {summary['final_return_mean']}: "
          f"{steps_done:,} env steps in {wall:.1f} s ({steps_done / wall:,.0f} steps/s); "
          f"metrics in {run_dir / 'metrics.csv'}")
    return run_dir
