"""Sweeps end to end on the tiny env: files and counts, exact resume after SIGKILL, corrupt
checkpoints, sharding over fake CPU devices, batching and bad grid values."""

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from predilect_jax.cli import main as cli
from predilect_jax.runs.checkpoint import CheckpointError, Checkpoints
from predilect_jax.runs.grid import build_grid

ROOT = Path(__file__).resolve().parents[1]
# 2 methods x 2 budgets x 2 seeds + ppo-true x 2 seeds = 10 runs; 6 chunks of 2 updates
GRID = ["--env", "target", "--preset", "smoke", "--methods", "baseline,predilect,ppo-true",
        "--queries", "10,40", "--seeds", "2", "--steps", "3072", "--chunk", "2", "--quiet"]
NUM_RUNS, NUM_UPDATES = 10, 12


def sweep_cli(out: Path, *extra: str, env: dict | None = None, prelude: str = "") -> Path:
    """Runs ``predilect sweep`` in a fresh process; returns the sweep folder."""
    code = (prelude + "\nimport sys\nfrom predilect_jax.cli import main as cli\n"
            f"sys.exit(cli.main({['sweep', *GRID, '--out', str(out), *extra]!r}))")
    e = {**os.environ, **(env or {})}
    e.setdefault("JAX_COMPILATION_CACHE_DIR", str(ROOT / ".cache" / "jax"))
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=e, capture_output=True,
                       text=True, timeout=600)
    folders = sorted(out.glob("target-sweep-*"))
    assert folders, p.stderr[-3000:]
    return folders[-1], p


def csvs(folder: Path) -> dict[str, str]:
    """Every run's metrics.csv by run name; each run's metrics.jsonl is checked to hold the same
    rows and columns on the way."""
    out = {}
    for p in sorted((folder / "runs").glob("*/metrics.csv")):
        out[p.parent.name] = p.read_text()
        rows = list(csv.DictReader(out[p.parent.name].splitlines()))
        lines = [json.loads(x) for x in (p.parent / "metrics.jsonl").read_text().splitlines()]
        assert [list(r) for r in rows] == [list(x) for x in lines], p.parent
        assert rows == [{k: "" if v is None else (str(v) if k == "update" else f"{v:.7g}")
                         for k, v in x.items()} for x in lines], p.parent
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    folder, p = sweep_cli(tmp_path_factory.mktemp("ref"))
    assert p.returncode == 0, p.stderr[-3000:]
    return folder


@pytest.mark.slow
def test_final_returns_come_back_from_the_summary_without_the_runs(reference, tmp_path):
    """A results folder commits the summaries, not runs/: the multiplier's per-seed finals
    are the same from summary.json alone, also from a summary written before it named its
    seeds; a group with a seed missing and unnamed seeds is left out, not misassigned."""
    import shutil

    from predilect_jax.analysis.multiplier import sweep_finals

    env, from_runs = sweep_finals(reference)
    assert env == "target" and len(from_runs) == 5
    assert all(len(v) == 2 for v in from_runs.values())
    kept = tmp_path / "kept"
    shutil.copytree(reference, kept, ignore=shutil.ignore_patterns("runs", "checkpoints"))
    assert sweep_finals(kept) == (env, from_runs)
    rows = json.loads((kept / "summary.json").read_text())
    for r in rows:
        del r["final_return_seeds"]
    rows[0]["final_return_per_seed"] = rows[0]["final_return_per_seed"][1:]
    (kept / "summary.json").write_text(json.dumps(rows))
    group = (rows[0]["method"], rows[0]["queries"])
    assert sweep_finals(kept) == (env, {k: v for k, v in from_runs.items() if k != group})


@pytest.mark.slow
def test_sweep_writes_runs_summary_and_plots(reference, tmp_path):
    runs = csvs(reference)
    assert len(runs) == NUM_RUNS
    for text in runs.values():
        assert len(text.strip().splitlines()) == NUM_UPDATES + 1  # header + one row per update
    summary = json.loads((reference / "summary.json").read_text())
    assert {(r["method"], r["queries"]) for r in summary} == {
        ("baseline", 10), ("baseline", 40), ("predilect", 10), ("predilect", 40), ("ppo-true", 0)}
    for r in summary:
        assert r["env"] == "target" and r["seeds"] == 2 and r["env_steps"] == 3072
        for key in ("final_return_mean", "final_return_ci95", "auc"):
            assert np.isfinite(r[key]), (key, r)
    meta = json.loads((reference / "sweep.json").read_text())
    assert len(meta["grid"]) == NUM_RUNS and meta["environment"]["git_commit"]
    assert "| predilect | 40 | 2 |" in (reference / "summary.md").read_text()
    assert cli.main(["plot", str(reference), "--out", str(tmp_path)]) == 0
    for name in ("curves.png", "curves.svg", "final_vs_queries.png", "final_vs_queries.svg"):
        assert (tmp_path / name).stat().st_size > 1000


@pytest.mark.slow
def test_summary_numbers_match_the_csvs(reference):
    from predilect_jax.runs import results
    from predilect_jax.runs.summary import read_run

    summary = {(r["method"], r["queries"]): r
               for r in json.loads((reference / "summary.json").read_text())}
    finals = [results.last_returns(read_run(reference / "runs" / f"predilect-q40-s{s}"
                                                  / "metrics.csv")["episode_return"][None])[0]
              for s in (0, 1)]
    np.testing.assert_allclose(summary[("predilect", 40)]["final_return_mean"], np.mean(finals))
    # half-width of a 2-sample t interval: t(0.975, 1) * sd / sqrt(2)
    np.testing.assert_allclose(summary[("predilect", 40)]["final_return_ci95"],
                               12.7062047 * np.std(finals, ddof=1) / np.sqrt(2), rtol=1e-6)


SIGNAL_AT_CHUNK = """
import os, signal
from predilect_jax.cli import display
_orig = display.SweepDisplay.__call__
def _signal(self, event, **info):
    _orig(self, event, **info)
    if event == "chunk" and info["chunk"] == {chunk}:
        os.kill(os.getpid(), signal.{name})
display.SweepDisplay.__call__ = _signal
"""
KILL_AT_CHUNK_3 = SIGNAL_AT_CHUNK.format(chunk=3, name="SIGKILL")


@pytest.mark.slow
def test_resume_after_sigkill_is_exact(reference, tmp_path):
    folder, p = sweep_cli(tmp_path, "--checkpoint-every", "2", prelude=KILL_AT_CHUNK_3)
    assert p.returncode == -9  # killed after chunk 3, i.e. one chunk after the checkpoint at 2
    partial = csvs(folder)
    assert all(len(t.strip().splitlines()) == 3 * 2 + 1 for t in partial.values())
    r = subprocess.run([sys.executable, "-m", "predilect_jax.cli", "sweep", "--resume",
                        str(folder), "--quiet"], cwd=ROOT, capture_output=True, text=True,
                       timeout=600, env={**os.environ, "JAX_COMPILATION_CACHE_DIR":
                                         str(ROOT / ".cache" / "jax")})
    assert r.returncode == 0, r.stderr[-3000:]
    assert "resuming after chunk 2" in r.stderr
    assert csvs(folder) == csvs(reference)  # bitwise: same text, every metric, every update


def test_corrupt_and_partial_checkpoints_are_reported_and_skipped(tmp_path):
    messages = []
    ck = Checkpoints(tmp_path / "ck", report=messages.append)
    tree = {"a": jnp.arange(6.0), "b": jnp.ones((2, 3), jnp.int32)}
    ck.save(1, tree)
    ck.save(2, jax_tree_scale(tree, 2))
    ck.save(3, jax_tree_scale(tree, 3))
    (ck.manifests / "3.json").unlink()  # step 3 never finished its manifest
    victim = max((p for p in (ck.dir / "steps" / "2").rglob("*") if p.is_file()),
                 key=lambda p: p.stat().st_size)
    victim.write_bytes(victim.read_bytes()[:-8] + b"corrupt!")
    step, state = ck.restore_latest(tree)
    assert step == 1
    np.testing.assert_array_equal(state["a"], tree["a"])
    text = "\n".join(messages)
    assert "did not finish" in text and str(victim) in text and "step 1 instead" in text
    for m in ck.manifests.glob("*.json"):
        m.unlink()
    with pytest.raises(CheckpointError, match="no usable checkpoint"):
        ck.restore_latest(tree)


def test_zero_size_arrays_round_trip(tmp_path):
    # MJX data holds zero-size arrays (``act`` of a model without activation states), which
    # orbax refuses to write; they must come back with their shape and dtype.
    ck = Checkpoints(tmp_path / "ck")
    tree = {"a": jnp.arange(4.0), "empty": jnp.zeros((8, 0), jnp.float32),
            "nested": {"b": jnp.ones((2,), jnp.int32), "e": jnp.zeros((0,), jnp.int32)}}
    ck.save(1, tree)
    step, state = ck.restore_latest(tree)
    assert step == 1
    assert jax.tree.structure(state) == jax.tree.structure(tree)
    for got, want in zip(jax.tree.leaves(state), jax.tree.leaves(tree)):
        assert got.shape == want.shape and got.dtype == want.dtype
        np.testing.assert_array_equal(got, want)


def jax_tree_scale(tree, k):
    return {n: v * k for n, v in tree.items()}


@pytest.mark.slow
def test_resume_uses_previous_checkpoint_when_latest_is_corrupt(reference, tmp_path):
    folder, p = sweep_cli(tmp_path, "--checkpoint-every", "2", prelude=KILL_AT_CHUNK_3.replace(
        '["chunk"] == 3', '["chunk"] == 5'))
    assert p.returncode == -9
    step4 = folder / "checkpoints" / "batch-000" / "steps" / "4"
    victim = max((q for q in step4.rglob("*") if q.is_file()), key=lambda q: q.stat().st_size)
    victim.write_bytes(b"\0" * victim.stat().st_size)
    r = subprocess.run([sys.executable, "-m", "predilect_jax.cli", "sweep", "--resume",
                        str(folder), "--quiet"], cwd=ROOT, capture_output=True, text=True,
                       timeout=600, env={**os.environ, "JAX_COMPILATION_CACHE_DIR":
                                         str(ROOT / ".cache" / "jax")})
    assert r.returncode == 0, r.stderr[-3000:]
    assert str(victim) in r.stderr and "resuming after chunk 2" in r.stderr
    assert csvs(folder) == csvs(reference)


@pytest.mark.parametrize("devices", [4, 8])
@pytest.mark.slow
def test_sharded_over_fake_cpu_devices_equals_one_device(reference, tmp_path, devices):
    """10 runs over 4 (8) fake devices, padded to 12 (16), equal the same runs on one device,
    in one batch of 10 and in batches of the per-device size, to float rounding over the first 4
    of 12 updates. Not bit for bit: XLA's CPU kernels round differently for other shapes and thread
    layouts, and after a few updates the RL dynamics amplify that, as for vmapped vs single
    runs; a run mixed up with another or a wrong padding differs from update 0."""
    per_device = -(-NUM_RUNS // devices)
    folder, p = sweep_cli(tmp_path / "many", env={
        "XLA_FLAGS": f"--xla_force_host_platform_device_count={devices}"})
    assert p.returncode == 0, p.stderr[-3000:]
    timing = json.loads((folder / "timing.json").read_text())["batch-000"]
    assert timing["devices"] == devices and timing["padded_to"] == per_device * devices
    same_shape, p = sweep_cli(tmp_path / "one", "--max-batch", str(per_device))
    assert p.returncode == 0, p.stderr[-3000:]
    a = csvs(folder)
    # rtol 1e-3: by update 3 the rounding has grown to ~1.5e-4 in the episode return. A rank
    # correlation is not continuous in its inputs: rounding that swaps two nearly equal learned
    # rewards moves it by about 2 / n^2 per swap (n = 256 steps here), so it gets atol 5e-3.
    header = a[next(iter(a))].splitlines()[0].split(",")
    atol = np.where(np.asarray(header) == "reward_spearman", 5e-3, 1e-4)
    for ref, rows, rtol in ((csvs(same_shape), 4, 1e-3), (csvs(reference), 4, 1e-3)):
        assert a.keys() == ref.keys()
        for name in a:
            x = np.genfromtxt(a[name].splitlines(), delimiter=",", skip_header=1)[:rows]
            y = np.genfromtxt(ref[name].splitlines(), delimiter=",", skip_header=1)[:rows]
            ok = np.isclose(x, y, rtol=rtol, atol=atol) | (np.isnan(x) & np.isnan(y))
            assert ok.all(), (name, [header[i] for i in np.nonzero(~ok.all(0))[0]],
                              x[~ok], y[~ok])


@pytest.mark.slow
def test_max_batch_splits_the_grid_and_says_so(tmp_path):
    folder, p = sweep_cli(tmp_path, "--max-batch", "4")
    assert p.returncode == 0, p.stderr[-3000:]
    assert "3 batches of up to 4 runs" in p.stderr
    assert len(csvs(folder)) == NUM_RUNS
    assert len(json.loads((folder / "timing.json").read_text())) == 3


@pytest.mark.parametrize("args,message", [
    (["--methods", "baseline,magic"], "unknown method 'magic'; allowed: ppo-true, baseline"),
    (["--queries", "100,5000"], "queries = 5000: must be in [1, max_queries"),
    (["--seeds", "0"], "--seeds = 0: must be a positive integer"),
    (["--queries", "10,x"], "--queries = '10,x': must be integers"),
    (["--env", "nope"], "--env 'nope' is unknown"),
    (["--methods", "predilect:x"], "budget 'x' is not an integer"),
    (["--methods", "ppo-true:10"], "ppo-true asks no queries"),
    (["--methods", "predilect:5000"], "queries = 5000: must be in [1, max_queries"),
    (["--methods", "baseline,baseline:20", "--queries", "20"],
     "baseline with 20 queries is listed twice"),
])
def test_bad_grid_values_give_one_line_errors(args, message, capsys, tmp_path):
    base = ["sweep", "--env", "target", "--preset", "smoke", "--out", str(tmp_path)]
    assert cli.main(base + args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not any(tmp_path.iterdir())  # nothing started


def test_method_entries_with_a_budget_make_a_partial_grid():
    specs = build_grid(["predilect:200", "baseline:400", "llm-only", "ppo-true"], [200, 400],
                       2, 400)
    assert [(s.method, s.queries, s.seed) for s in specs] == [
        ("predilect", 200, 0), ("predilect", 200, 1), ("baseline", 400, 0), ("baseline", 400, 1),
        ("llm-only", 200, 0), ("llm-only", 200, 1), ("llm-only", 400, 0), ("llm-only", 400, 1),
        ("ppo-true", 0, 0), ("ppo-true", 0, 1)]


def test_resume_of_a_folder_that_is_not_a_sweep_is_refused(tmp_path, capsys):
    assert cli.main(["sweep", "--resume", str(tmp_path)]) == 2
    assert "no sweep.json" in capsys.readouterr().err


@pytest.mark.slow
def test_time_limit_stops_cleanly_and_resume_finishes(reference, tmp_path):
    folder, p = sweep_cli(tmp_path, "--time-limit", "0.001")
    assert p.returncode == 3, p.stderr[-3000:]
    # a line once the settings are checked, before compiling; the stop line comes last,
    # after the display, with the command as it was invoked here
    assert p.stderr.splitlines()[0].startswith("predilect sweep: settings checked; compiling")
    last = p.stderr.strip().splitlines()[-1]
    assert last.startswith("stopped after chunk 1 of 6 of batch 0 at the time limit; the "
                           "checkpoint after chunk 1 is kept; continue with: "), last
    assert last.endswith(f"{sys.executable} -m predilect_jax.cli sweep --resume {folder}"), last
    assert "UNFINISHED (chunk 1 of 6 of batch 0 of 1" in p.stdout, p.stdout
    assert "s of training" in p.stdout and "s wall since the command started" in p.stdout
    assert (folder / "plots" / "curves.png").exists()  # drawn at the end, unfinished too
    assert all(len(t.strip().splitlines()) == 2 + 1 for t in csvs(folder).values())
    shutil.rmtree(folder / "plots")
    r = subprocess.run([sys.executable, "-m", "predilect_jax.cli", "sweep", "--resume",
                        str(folder), "--quiet", "--no-plot"], cwd=ROOT, capture_output=True, text=True,
                       timeout=600, env={**os.environ, "JAX_COMPILATION_CACHE_DIR":
                                         str(ROOT / ".cache" / "jax")})
    assert r.returncode == 0, r.stderr[-3000:]
    assert csvs(folder) == csvs(reference)
    assert not (folder / "plots").exists() and "UNFINISHED" not in r.stdout
    timing = json.loads((folder / "timing.json").read_text())["batch-000"]
    assert timing["chunks"] == 6 and len(timing["parts"]) == 2


@pytest.mark.slow
def test_resume_of_a_folder_recorded_before_an_option_existed(reference, tmp_path):
    """sweep.json without a later option (here reward_input) resumes at its default."""
    folder, p = sweep_cli(tmp_path, "--time-limit", "0.001")
    assert p.returncode == 3, p.stderr[-3000:]
    meta_path = folder / "sweep.json"
    meta = json.loads(meta_path.read_text())
    del meta["args"]["reward_input"], meta["train"]["pref"]["reward_input"]
    meta_path.write_text(json.dumps(meta))
    assert cli.main(["sweep", "--resume", str(folder), "--quiet"]) == 0
    assert csvs(folder) == csvs(reference)


@pytest.mark.slow
def test_resume_by_code_logging_other_metrics_keeps_every_column(reference, tmp_path):
    """Rows after a resume go under the file's own columns: a metric the older code did not log
    is added (blank before), one it logged and the newer code does not stays (blank after)."""
    import csv

    folder, p = sweep_cli(tmp_path, "--time-limit", "0.001")
    assert p.returncode == 3, p.stderr[-3000:]
    written = 2  # chunk 1 of 2 updates
    for path in (folder / "runs").glob("*/metrics.csv"):
        rows = list(csv.DictReader(path.open()))
        assert len(rows) == written
        cols = [c for c in rows[0] if c != "reward_mean"] + ["old_metric"]
        with path.open("w", newline="") as f:  # as older code, without reward_mean, wrote it
            w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
            w.writeheader()
            w.writerows({**r, "old_metric": "7"} for r in rows)
    assert cli.main(["sweep", "--resume", str(folder), "--quiet"]) == 0
    for name, text in csvs(reference).items():
        ref = list(csv.DictReader(text.splitlines()))
        got = list(csv.DictReader((folder / "runs" / name / "metrics.csv").open()))
        assert list(got[0])[-2:] == ["old_metric", "reward_mean"]
        assert len(got) == len(ref) == NUM_UPDATES
        for i, (g, r) in enumerate(zip(got, ref)):
            before = i < written
            assert g.pop("old_metric") == ("7" if before else "")
            assert g.pop("reward_mean") == ("" if before else r.pop("reward_mean"))
            r.pop("reward_mean", None)
            assert g == r, (name, i)


def test_smoothing_of_sparse_returns_is_one_line():
    from predilect_jax.analysis.plots import _smooth

    x = np.full(10, np.nan)
    x[2], x[7] = 1.0, 3.0  # two finished episodes, far apart
    y = _smooth(x, 2)
    assert np.isnan(y[:2]).all()  # nothing finished yet
    np.testing.assert_allclose(y[2:], [1, 1, 1, 1, 1, 3, 3, 3])  # carried between finishes
    np.testing.assert_allclose(_smooth(np.array([1.0, 3.0, 5.0]), 2), [1, 2, 4])


@pytest.mark.slow
def test_parts_of_a_grid_merge_into_the_whole(reference, tmp_path, capsys):
    """Seeds 0 and 1 run as two sweeps, merged, give the one sweep's metrics exactly; bad
    merges are refused with the folder or run named, and nothing of the parts changes."""
    import shutil

    a, pa = sweep_cli(tmp_path / "a", "--seeds", "1")
    b, pb = sweep_cli(tmp_path / "b", "--seeds", "1", "--seed", "1")
    assert pa.returncode == 0 and pb.returncode == 0, (pa.stderr[-2000:], pb.stderr[-2000:])
    before = csvs(a), csvs(b)
    merged = tmp_path / "merged"
    assert cli.main(["merge", str(merged), str(a), str(b)]) == 0
    assert csvs(merged) == {**before[0], **before[1]} and (csvs(a), csvs(b)) == before
    # (not bitwise the 10-run sweep's: XLA on the CPU rounds a 5-run batch differently from a
    # 10-run one, and RL amplifies it; the summary is that of the parts' runs together)
    def rows(folder):
        return {(r["method"], r["queries"]): r
                for r in json.loads((folder / "summary.json").read_text())}

    ra, rb, rm = rows(a), rows(b), rows(merged)
    assert rm.keys() == rows(reference).keys() == ra.keys()
    for k, r in rm.items():
        seeds = ra[k]["final_return_per_seed"] + rb[k]["final_return_per_seed"]
        assert r["seeds"] == 2 and r["final_return_per_seed"] == seeds
        assert r["final_return_mean"] == pytest.approx(np.mean(seeds), rel=1e-12)
        assert r["env_steps"] == ra[k]["env_steps"] == 3072
    meta = json.loads((merged / "sweep.json").read_text())
    assert len(meta["grid"]) == NUM_RUNS and [p["runs"] for p in meta["merged_from"]] == [5, 5]
    assert cli.main(["plot", str(merged)]) == 0
    capsys.readouterr()

    def refused(*args):
        assert cli.main(["merge", *map(str, args)]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1, err
        return err

    assert "is in both" in refused(tmp_path / "m2", a, a)
    assert "not empty" in refused(merged, a, b)
    assert "not a sweep folder" in refused(tmp_path / "m3", a, tmp_path)
    other = tmp_path / "other"
    shutil.copytree(b, other)
    m = json.loads((other / "sweep.json").read_text())
    m["train"]["total_steps"] = 2048
    (other / "sweep.json").write_text(json.dumps(m))
    assert "ran another config" in refused(tmp_path / "m4", a, other)
    # one sweep per budget: parts that differ only in the default budget (and in how often
    # the reward model was measured) merge
    budget = tmp_path / "budget"
    shutil.copytree(b, budget)
    m = json.loads((budget / "sweep.json").read_text())
    m["train"]["queries"] += 7
    m["train"]["pref"]["eval_every"] = 5
    (budget / "sweep.json").write_text(json.dumps(m))
    assert cli.main(["merge", str(tmp_path / "m6"), str(a), str(budget)]) == 0
    assert csvs(tmp_path / "m6") == {**before[0], **before[1]}
    short = tmp_path / "short"
    shutil.copytree(b, short)
    path = short / "runs" / "baseline-q10-s1" / "metrics.csv"
    path.write_text("".join(path.read_text().splitlines(keepends=True)[:4]))
    assert "baseline-q10-s1" in refused(tmp_path / "m5", a, short)
    assert cli.main(["sweep", "--resume", str(merged), "--quiet"]) == 2
    assert "merged folder" in capsys.readouterr().err


# --- --grid: sweeps over dynamic settings --------------------------------------------------

def test_grid_axes_cross_only_the_methods_they_apply_to():
    from predilect_jax.runs.grid import parse_grid

    grid = parse_grid(["alpha=0.1,1", "highlight_form=paper,bounded", "error_rate=0.1,0.2"])
    specs = build_grid(["baseline", "predilect", "ppo-true"], [20], 1, 40, grid=grid)
    by = {}
    for s in specs:
        by.setdefault(s.method, []).append(dict(s.settings))
    assert by["ppo-true"] == [{}]
    assert by["baseline"] == [{"error_rate": 0.1}, {"error_rate": 0.2}]
    assert len(by["predilect"]) == 8 and {"alpha": 1.0, "highlight_form": "bounded",
                                          "error_rate": 0.2} in by["predilect"]
    assert len({s.name for s in specs}) == len(specs)


@pytest.mark.slow
def test_a_grid_of_two_axes_is_one_compilation():
    from predilect_jax.runs.grid import grid_params, parse_grid
    from predilect_jax.core.train import TrainConfig, make_train, vmap_chunk

    cfg = TrainConfig.from_preset("target", "smoke", total_steps=1024, updates_per_chunk=2,
                                  queries=20)
    prog = make_train(cfg)
    chunk = jax.jit(vmap_chunk(prog))
    init = jax.jit(jax.vmap(prog.init))
    for axes in (["alpha=0.1,1", "highlight_form=paper,bounded-scaled"],
                 ["lambda=0.5,0.9", "explainer=comparative,oracle"]):
        specs = build_grid(["predilect"], [20], 1, 40, grid=parse_grid(axes))
        assert len(specs) == 4
        dyn, keys = grid_params(cfg, specs)
        state = init(keys, dyn)
        state, m = chunk(state, dyn, jnp.int32(0))
        assert np.isfinite(np.asarray(m["policy_loss"])).all()
    assert chunk._cache_size() == 1 and init._cache_size() == 1


@pytest.mark.parametrize("grid,message", [
    ("temperature=1,2", "--grid 'temperature': unknown setting; allowed: alpha, alpha_plus"),
    ("alpha=0.1,x", "--grid alpha: 'x' is not a number"),
    ("alpha=-1", "--grid alpha=-1: must be in [0.0, inf]"),
    ("lambda=0", "--grid lambda=0: must be in (0.0, 1.0]"),
    ("highlight_form=soft", "--grid highlight_form=soft: unknown; allowed: paper, bounded"),
    ("explainer=gpt", "--grid explainer=gpt: unknown; allowed: threshold, comparative, oracle"),
    ("alpha", "write NAME=v1,v2,... with NAME one of alpha"),
    ("alpha=1,1", "a value is listed twice"),
    ("features=all,speed", "explain_features: unknown feature 'speed'; allowed: target_error"),
    ("features=all,a b", "--grid features=a b: must be paper, all or feature names joined by +"),
])
def test_bad_grid_settings_give_one_line_errors(grid, message, capsys, tmp_path):
    base = ["sweep", "--env", "target", "--preset", "smoke", "--out", str(tmp_path)]
    assert cli.main(base + ["--grid", grid]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not any(tmp_path.iterdir())


@pytest.mark.slow
def test_grid_settings_are_recorded_summarised_plotted_and_merged(tmp_path, capsys):
    extra = ["--methods", "baseline,predilect", "--queries", "10", "--grid", "alpha=0.5,2",
             "--grid", "explainer=threshold,comparative"]
    parts = []
    for seed in (0, 1):
        base = ["sweep", "--env", "target", "--preset", "smoke", "--steps", "1024", "--chunk",
                "4", "--seeds", "1", "--seed", str(seed), "--quiet"]
        assert cli.main(base + extra + ["--out", str(tmp_path / f"p{seed}")]) == 0
        parts.append(next((tmp_path / f"p{seed}").glob("target-sweep-*")))
    meta = json.loads((parts[0] / "sweep.json").read_text())
    assert meta["args"]["grid"] == ["alpha=0.5,2", "explainer=threshold,comparative"]
    assert sum(1 for s in meta["grid"] if s["method"] == "predilect") == 4
    rows = json.loads((parts[0] / "summary.json").read_text())
    keyed = {(r["method"], r["alpha"], r["explainer"]) for r in rows}
    assert keyed == {("baseline", None, None), ("predilect", 0.5, "threshold"),
                     ("predilect", 0.5, "comparative"), ("predilect", 2.0, "threshold"),
                     ("predilect", 2.0, "comparative")}
    header = (parts[0] / "summary.csv").read_text().splitlines()[0].split(",")
    assert {"alpha", "explainer", "final_return_mean", "reward_saturation_last10"} <= set(header)
    assert "| alpha | explainer |" in (parts[0] / "summary.md").read_text()
    merged = tmp_path / "merged"
    assert cli.main(["merge", str(merged), *map(str, parts)]) == 0
    rows = json.loads((merged / "summary.json").read_text())
    assert len(rows) == 5 and all(r["seeds"] == 2 for r in rows)
    assert cli.main(["plot", str(merged)]) == 0
    assert (merged / "plots" / "curves.png").stat().st_size > 0


def test_features_axis_takes_feature_names():
    """``features=all,human_distance`` (the paper's H2: every feature vs safety only) gives two
    predilect groups whose explainer masks differ, and names joined by + select several."""
    from predilect_jax.runs import grid as sweep_lib
    from predilect_jax.presets import explain_features
    from predilect_jax.runs.grid import parse_grid
    from predilect_jax.core.train import DynamicParams, TrainConfig

    grid = parse_grid(["features=all,human_distance,goal_distance+speed"])
    specs = build_grid(["predilect", "baseline"], [10], 1, 40, 0, grid)
    cfg = TrainConfig.from_preset("social_nav", "smoke", method="predilect", queries=10)
    sweep_lib.check_settings(cfg, specs)
    masks = {s.label: np.asarray(DynamicParams.from_config(
        cfg, method=s.method, **sweep_lib.settings_params(s.settings)).explainer.feature_mask)
        for s in specs}
    assert masks["predilect features=all"].tolist() == [1, 1, 1]
    assert masks["predilect features=human_distance"].tolist() == [0, 1, 0]
    assert masks["predilect features=goal_distance+speed"].tolist() == [1, 0, 1]
    assert "baseline" in masks  # the baseline takes no features setting
    assert explain_features("reacher", "paper") == ("fingertip_distance",)
    assert explain_features("reacher", "a+b") == ("a", "b")


@pytest.mark.slow
def test_a_second_writer_of_a_sweep_folder_is_refused_until_the_first_ends(reference, tmp_path,
                                                                            capsys):
    import shutil

    folder = tmp_path / "copy"
    shutil.copytree(reference, folder)
    code = ("import sys, time\nfrom predilect_jax.runs import results\n"
            "results.lock_folder(sys.argv[1])\nprint('locked', flush=True)\ntime.sleep(600)")
    holder = subprocess.Popen([sys.executable, "-c", code, str(folder)], cwd=ROOT,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        files = {p: p.stat().st_mtime_ns for p in folder.rglob("*")}
        capsys.readouterr()
        assert cli.main(["sweep", "--resume", str(folder), "--quiet"]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1, err
        assert f"pid {holder.pid}" in err and "another predilect process" in err, err
        assert {p: p.stat().st_mtime_ns for p in folder.rglob("*")} == files  # nothing touched
    finally:
        holder.kill()
        holder.wait()
    # the killed holder leaves no lock behind: the resume runs (the sweep is finished)
    before = (folder / "summary.json").read_text()
    assert cli.main(["sweep", "--resume", str(folder), "--quiet"]) == 0
    assert (folder / "summary.json").read_text() == before


# --- faults: signals, a full disk, a cut metrics row (docs/reliability.md) -------------------

def resume_cli(folder: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "predilect_jax.cli", "sweep", "--resume",
                           str(folder), "--quiet"], cwd=ROOT, capture_output=True, text=True,
                          timeout=600, env={**os.environ, "JAX_COMPILATION_CACHE_DIR":
                                            str(ROOT / ".cache" / "jax")})




@pytest.mark.slow
@pytest.mark.parametrize("name", ["SIGTERM", "SIGINT"])
def test_a_signal_stops_after_the_chunk_with_a_checkpoint_and_resume_is_exact(
        reference, tmp_path, name):
    folder, p = sweep_cli(tmp_path, "--checkpoint-every", "10",
                          prelude=SIGNAL_AT_CHUNK.format(chunk=3, name=name))
    assert p.returncode == 3, p.stderr[-3000:]
    assert f"stopped after chunk 3 of 6 of batch 0 on {name}" in p.stderr, p.stderr[-3000:]
    ck = Checkpoints(folder / "checkpoints" / "batch-000", writer=False)
    assert ck.steps() == [3] and ck.verify(3) is None  # written although every 10 was asked
    r = resume_cli(folder)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "resuming after chunk 3" in r.stderr
    assert csvs(folder) == csvs(reference)


# The second SIGTERM arrives while orbax writes step 3 (the first came during chunk 3): the
# process dies mid-write, leaving an unfinished save that the resume removes.
TWO_SIGTERMS_DURING_A_SAVE = """
import os, signal
import orbax.checkpoint as ocp
from predilect_jax.cli import display
from predilect_jax.runs import checkpoint
_orig_call = display.SweepDisplay.__call__
def _call(self, event, **info):
    _orig_call(self, event, **info)
    if event == "chunk" and info["chunk"] == 3:
        os.kill(os.getpid(), signal.SIGTERM)
display.SweepDisplay.__call__ = _call
_orig_save = ocp.CheckpointManager.save
def _save(self, step, *a, **k):
    if step == 3:
        tmp = os.path.join(str(self.directory), "3.orbax-checkpoint-tmp")
        os.makedirs(tmp, exist_ok=True)
        open(os.path.join(tmp, "half"), "wb").write(b"x" * 1000)
        os.kill(os.getpid(), signal.SIGTERM)
        import time; time.sleep(5)
    return _orig_save(self, step, *a, **k)
ocp.CheckpointManager.save = _save
"""


@pytest.mark.slow
def test_a_second_sigterm_during_a_checkpoint_write_leaves_a_folder_that_resumes(reference,
                                                                                tmp_path):
    folder, p = sweep_cli(tmp_path, "--checkpoint-every", "2",
                          prelude=TWO_SIGTERMS_DURING_A_SAVE)
    assert p.returncode == -15, p.stderr[-3000:]
    steps = folder / "checkpoints" / "batch-000" / "steps"
    assert (steps / "3.orbax-checkpoint-tmp").is_dir() and not (steps / "3").exists()
    r = resume_cli(folder)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "removed the unfinished save" in r.stderr and "resuming after chunk 2" in r.stderr
    assert csvs(folder) == csvs(reference)


# An injected "no space left on device", as each writer raises it: orbax's ValueError (after a
# part of the step was written) for a checkpoint, Python's OSError for a metrics row (after half
# of the row reached the file).
DISK_FULL_IN = {
    "checkpoint": """
import os
import orbax.checkpoint as ocp
_orig_save = ocp.CheckpointManager.save
def _save(self, step, *a, **k):
    if step == 4:
        tmp = os.path.join(str(self.directory), "4.orbax-checkpoint-tmp")
        os.makedirs(tmp, exist_ok=True)
        open(os.path.join(tmp, "part"), "wb").write(b"x" * 1000)
        raise ValueError("RESOURCE_EXHAUSTED: Error writing: Failed to write 3357026 bytes to "
                         "file 14: No space left on device [os_error_code='28']")
    return _orig_save(self, step, *a, **k)
ocp.CheckpointManager.save = _save
""",
    "metrics": """
import errno, os
from predilect_jax.runs import metrics_log
_orig = metrics_log.RunMetrics.append
def _append(self, metrics, r, first_update):
    if first_update == 6 and self.folder.name.startswith("predilect-q40"):
        with open(self.csv, "a") as f:
            f.write("6,0.12")
        raise OSError(errno.ENOSPC, "No space left on device", str(self.csv))
    return _orig(self, metrics, r, first_update)
metrics_log.RunMetrics.append = _append
"""}


@pytest.mark.slow
@pytest.mark.parametrize("writer", sorted(DISK_FULL_IN))
def test_a_full_disk_is_one_line_and_resume_continues_from_the_last_checkpoint(
        reference, tmp_path, writer):
    folder, p = sweep_cli(tmp_path, "--checkpoint-every", "2", prelude=DISK_FULL_IN[writer])
    assert p.returncode == 1, p.stderr[-3000:]
    err = [x for x in p.stderr.splitlines() if x.startswith("predilect: error:")]
    assert len(err) == 1, p.stderr[-3000:]
    assert "no space left on device" in err[0] and "unexpected" not in err[0], err[0]
    assert "after chunk 2 of batch 0" in err[0] and f"--resume {folder}" in err[0], err[0]
    ck = Checkpoints(folder / "checkpoints" / "batch-000", writer=False)
    assert ck.verify(2) is None  # the checkpoint before the failed write is intact
    ref = csvs(reference)
    for name, text in csvs_lenient(folder).items():  # every row written before is as it was
        assert ref[name].startswith(text.rsplit("\n", 1)[0]), name
        assert len(text.strip().splitlines()) >= 2 * 2 + 1
    assert cli.main(["plot", str(folder), "--out", str(tmp_path / "plots")]) == 0
    r = resume_cli(folder)  # "space is back"
    assert r.returncode == 0, r.stderr[-3000:]
    assert "resuming after chunk 2" in r.stderr
    assert csvs(folder) == csvs(reference)


def csvs_lenient(folder: Path) -> dict[str, str]:
    return {p.parent.name: p.read_text() for p in sorted((folder / "runs").glob("*/metrics.csv"))}


@pytest.mark.slow
def test_metrics_cut_at_any_byte_by_a_crash_do_not_stop_plot_summary_or_merge(reference,
                                                                               tmp_path, capsys):
    import shutil

    from predilect_jax.runs.summary import summarize

    rng = np.random.default_rng(0)
    folder = tmp_path / "cut"
    shutil.copytree(reference, folder, ignore=shutil.ignore_patterns("checkpoints"))
    for p in sorted((folder / "runs").glob("*/metrics.*")):
        data = p.read_bytes()
        last = data.rstrip(b"\n").rfind(b"\n") + 1  # the last row starts here
        p.write_bytes(data[: int(rng.integers(last + 1, len(data) - 1))])  # a cut inside it
    rows = summarize(folder)
    assert {r["method"] for r in rows} == {"baseline", "predilect", "ppo-true"}
    assert all(np.isfinite(r["final_return_mean"]) for r in rows)
    assert cli.main(["plot", str(folder), "--out", str(tmp_path / "plots")]) == 0
    capsys.readouterr()
    # merge reads the rows as summarize does: the cut runs are unfinished, and it says so
    assert cli.main(["merge", str(tmp_path / "merged"), str(folder), str(reference)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "finish it first" in err, err
