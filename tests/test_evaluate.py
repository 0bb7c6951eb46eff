"""predilect evaluate and export, and predilect_jax.load: a finished sweep's runs rolled out
again, drawn as videos, loaded into one's own code, and every bad input as one line."""

import json
import shutil
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from predilect_jax.cli.main import main
from predilect_jax.runs.summary import read_run

SN_RUNS = ["baseline-q10-s0", "baseline-q10-s1", "predilect-q10-s0", "predilect-q10-s1"]


def _sweep(tmp, env, *extra):
    assert main(["sweep", "--preset", "smoke", "--env", env, "--out", str(tmp), "--name", env,
                 "--quiet", *extra]) == 0
    (folder,) = Path(tmp).glob(f"{env}-*")
    return folder


@pytest.fixture(scope="module")
def sn_folder(tmp_path_factory):
    """A finished social-navigation sweep: 32 envs per run, so its last updates hold enough
    finished episodes to measure the final return, and a policy learning rate 10x below the
    smoke preset's, so the policy that played them is close to the final one."""
    return _sweep(tmp_path_factory.mktemp("sn"), "social_nav", "--methods",
                  "baseline,predilect", "--queries", "10", "--seeds", "2", "--steps", "40960",
                  "--num-envs", "32", "--ppo.learning-rate", "3e-5")


def _error(capsys, argv, status=2):
    assert main(argv) == status
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def _video_frames(path):
    if path.suffix == ".gif":
        from PIL import Image, ImageSequence

        with Image.open(path) as im:
            return np.stack([np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)])
    import av

    with av.open(str(path)) as c:
        return np.stack([f.to_ndarray(format="rgb24") for f in c.decode(video=0)])


def _check_video(path, frames, width, height):
    v = _video_frames(path)
    assert v.shape == (frames, height, width, 3), v.shape
    assert len(np.unique(v[frames // 2].reshape(-1, 3), axis=0)) > 20  # drawn, not one colour
    assert np.abs(v[0].astype(int) - v[-1].astype(int)).mean() > 0.1  # it moves
    return v


@pytest.mark.slow
def test_evaluate_prints_the_table_writes_json_and_videos(sn_folder, tmp_path, capsys):
    js, mp4, gif = tmp_path / "e.json", tmp_path / "v.mp4", tmp_path / "v.gif"
    assert main(["evaluate", str(sn_folder), "--episodes", "8", "--json", str(js)]) == 0
    out = capsys.readouterr().out
    for r in SN_RUNS:
        assert r in out
    rows = json.loads(js.read_text())
    assert [r["run"] for r in rows["runs"]] == SN_RUNS
    assert [(g["method"], g["seeds"]) for g in rows["groups"]] == [("baseline", 2),
                                                                   ("predilect", 2)]
    for r in rows["runs"]:
        assert len(r["true_return_per_episode"]) == 8 and r["final"] is True
        assert set(r["features"]) == {"goal_distance", "human_distance", "speed"}
        assert r["learned_return_mean"] is not None and r["training_final_return"] is not None
    assert main(["evaluate", str(sn_folder), "--run", "baseline-q10-s0,predilect-q10-s0",
                 "--side-by-side", "--video", str(mp4), "--quiet"]) == 0
    assert main(["evaluate", str(sn_folder), "--run", "predilect-q10-s1", "--video", str(gif),
                 "--quiet"]) == 0
    lines = capsys.readouterr().out.splitlines()
    sizes = [[int(x) for x in line.split(" frames of ")[1].split(",")[0].split("x")]
             for line in lines if line.startswith("video of")]
    n = [int(line.split(", ")[1].split(" frames")[0]) for line in lines
         if line.startswith("video of")]
    one = _check_video(gif, n[1], *sizes[1])
    two = _check_video(mp4, n[0], *sizes[0])
    assert two.shape[2] > 2 * one.shape[2] - 20  # two runs across
    assert n[1] <= 300  # one episode at most


@pytest.mark.slow
def test_load_reproduces_the_training_and_export_round_trips(sn_folder, tmp_path, capsys):
    import predilect_jax
    from predilect_jax.runs import run as runs
    from predilect_jax.runs.sweep import load_run_state

    key = jax.random.PRNGKey(1)
    for name in SN_RUNS:
        run = predilect_jax.load(sn_folder, run=name)
        got = jax.device_get(run.rollout(key, 64))
        # exactly the training program's own evaluation of its final state, episode for episode
        prog, state = load_run_state(sn_folder, name)
        np.testing.assert_allclose(got["true_return"], prog.ppo.evaluate(
            state.ppo, key, 64, run.env.episode_length), rtol=1e-5, atol=1e-5)
        x = np.asarray(got["true_return"])
        m = read_run(sn_folder / "runs" / name / "metrics.csv")
        finite = np.where(np.isfinite(m["episode_return"]))[0]
        last = finite[-max(1, finite.size // 10):]  # the updates summary.json's final uses
        train = float(np.mean(m["episode_return"][last]))
        n_train = float(m["episodes"][last].sum())
        # two estimates of one return: 64 new episodes, and training's last ones (n_train);
        # they must agree within their joint 99% sampling interval
        bound = 2.58 * x.std(ddof=1) * np.sqrt(1 / x.size + 1 / n_train)
        assert abs(x.mean() - train) <= bound, (name, x.mean(), train, bound)

    run = predilect_jax.load(sn_folder, run="predilect-q10-s1")
    obs = jax.random.normal(jax.random.PRNGKey(0), (5, run.env.observation_size))
    act = jax.random.uniform(jax.random.PRNGKey(1), (5, run.env.action_size), minval=-1)
    keys = jax.random.split(jax.random.PRNGKey(2), 5)
    a = jax.jit(jax.vmap(run.policy))(obs, keys)
    assert a.shape == (5, run.env.action_size) and float(jnp.abs(a).max()) <= 1.0
    np.testing.assert_allclose(a, jnp.stack([run.policy(o, k) for o, k in zip(obs, keys)]),
                               atol=1e-5)
    r = jax.jit(jax.vmap(run.reward))(obs, act)
    np.testing.assert_allclose(r, run.reward(obs, act), atol=1e-5)
    assert float(jnp.std(r)) > 0  # a trained model tells these apart

    out = tmp_path / "exp"
    assert main(["export", str(sn_folder), "--run", run.name, "--out", str(out)]) == 0
    back = predilect_jax.load(out)
    assert back.name == run.name and back.config == run.config
    np.testing.assert_array_equal(back.policy(obs), run.policy(obs))
    np.testing.assert_array_equal(back.reward(obs, act), run.reward(obs, act))
    assert json.loads((out / "run.json").read_text())["source"]["final"] is True
    capsys.readouterr()
    assert main(["evaluate", str(out), "--episodes", "4"]) == 0  # an export evaluates alone
    assert run.name in capsys.readouterr().out

    err = _error(capsys, ["export", str(sn_folder), "--out", str(tmp_path / "x")])
    assert "has 4 runs: choose one with --run NAME" in err
    err = _error(capsys, ["export", str(sn_folder), "--run", run.name, "--out", str(out)])
    assert "exists and is not empty" in err
    blob = bytearray((out / "reward.msgpack").read_bytes())
    blob[len(blob) // 2] ^= 0xFF
    (out / "reward.msgpack").write_bytes(bytes(blob))
    err = _error(capsys, ["evaluate", str(out)])
    assert "reward.msgpack: contents differ from the SHA-256 in run.json" in err
    with pytest.raises(Exception, match="contents differ"):
        runs.load(out)


@pytest.mark.slow
def test_a_corrupt_checkpoint_is_named_and_the_one_before_used(sn_folder, tmp_path, capsys):
    folder = tmp_path / "copy"
    shutil.copytree(sn_folder, folder)
    steps = sorted((folder / "checkpoints" / "batch-000" / "steps").iterdir(),
                   key=lambda p: int(p.name))
    victim = max((p for p in steps[-1].rglob("*") if p.is_file()), key=lambda p: p.stat().st_size)
    victim.write_bytes(victim.read_bytes()[: victim.stat().st_size // 2])
    assert main(["evaluate", str(folder), "--run", "baseline-q10-s0", "--episodes", "2"]) == 0
    cap = capsys.readouterr()
    assert "checkpoint skipped" in cap.err and victim.name in cap.err
    assert f"{steps[-2].name}/{steps[-1].name} (not final)" in cap.out
    assert "evaluated from a checkpoint before their end" in cap.err
    for step in steps[:-1]:
        for p in step.rglob("*"):
            if p.is_file():
                p.write_bytes(b"")
    assert main(["evaluate", str(folder), "--run", "baseline-q10-s0"]) == 2
    *skipped, err = capsys.readouterr().err.strip().splitlines()  # each step named, then one line
    assert len(skipped) == len(steps) and all("checkpoint skipped" in x for x in skipped)
    assert err.startswith("predilect: error: no usable checkpoint in")
    assert "the files stay where they are" in err
    assert victim.exists()  # nothing is moved or deleted by a reader


@pytest.mark.slow
def test_reacher_evaluate_and_video(tmp_path, capsys):
    import os
    import subprocess
    import sys

    folder = _sweep(tmp_path, "reacher", "--methods", "predilect,ppo-true", "--queries", "10",
                    "--seeds", "1", "--steps", "8000")
    mp4 = tmp_path / "r.mp4"
    # a process of its own: MuJoCo reads MUJOCO_GL when first imported, and this one has
    # imported it already; the command's default (egl) applies where the variable is unset
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    got = subprocess.run([sys.executable, "-m", "predilect_jax.cli", "evaluate", str(folder),
                          "--episodes", "4", "--video", str(mp4), "--side-by-side"],
                         capture_output=True, text=True, env=env,
                         cwd=Path(__file__).parents[1])
    if got.returncode == 2 and "could not open an OpenGL context" in got.stderr:
        pytest.skip(f"no EGL here for MuJoCo's offscreen renderer: {got.stderr.strip()[-200:]}")
    assert got.returncode == 0, got.stderr
    assert "predilect-q10-s0" in got.stdout and "ppo-true-q0-s0" in got.stdout
    _check_video(mp4, 50, 774, 274)  # Reacher's 50 steps; two 384x240 views and their text


def test_bad_inputs_are_one_line(tmp_path, capsys):
    err = _error(capsys, ["evaluate", str(tmp_path / "nope")])
    assert "no such folder" in err
    err = _error(capsys, ["evaluate", str(tmp_path)])
    assert "neither a sweep or train folder (sweep.json) nor an export folder" in err
    (tmp_path / "f").write_text("x")
    assert "is a file" in _error(capsys, ["evaluate", str(tmp_path / "f")])
    (tmp_path / "sweep.json").write_text("{not json")
    assert "sweep.json: unreadable" in _error(capsys, ["evaluate", str(tmp_path)])
    assert "--episodes = 0: must be a positive integer" in _error(
        capsys, ["evaluate", str(tmp_path), "--episodes", "0"])
    assert "--side-by-side draws two runs in one video: give --video FILE" in _error(
        capsys, ["evaluate", str(tmp_path), "--side-by-side"])


def _fake_sweep(tmp_path, env="target"):
    """A sweep.json of a 2-run grid (enough for the checks made before any checkpoint)."""
    from predilect_jax.runs import results
    from predilect_jax.config import TrainConfig

    cfg = TrainConfig.from_preset(env, "smoke")
    grid = [{"method": "baseline", "queries": 10, "seed": s, "settings": []} for s in (0, 1)]
    results.write_json(tmp_path / "sweep.json", {"train": results.json_form(cfg), "env": env,
                                                 "grid": grid, "args": {}})
    return tmp_path


def test_bad_runs_videos_and_envs_are_one_line(tmp_path, capsys):
    folder = _fake_sweep(tmp_path)
    err = _error(capsys, ["evaluate", str(folder), "--run", "predilect-q10-s0"])
    assert err.endswith("run 'predilect-q10-s0' is not in "
                        f"{folder}; runs: baseline-q10-s0, baseline-q10-s1")
    err = _error(capsys, ["evaluate", str(folder), "--video", str(tmp_path / "v.avi")])
    assert "--video" in err and "unknown extension '.avi'; allowed: .mp4, .webm, .gif, .webp" in err
    err = _error(capsys, ["evaluate", str(folder), "--video", str(tmp_path / "v.mp4"),
                          "--side-by-side", "--run", "baseline-q10-s0"])
    assert "--side-by-side needs exactly two runs (--run A,B); 1 selected" in err
    err = _error(capsys, ["evaluate", str(folder), "--video", str(tmp_path / "v.mp4")])
    assert "env 'target' has no renderer; allowed: halfcheetah, reacher, social_nav, walker2d" in err
    err = _error(capsys, ["evaluate", str(folder), "--run", "baseline-q10-s0"])
    assert f"{folder}: no checkpoint holds run 'baseline-q10-s0'" in err
    err = _error(capsys, ["export", str(folder), "--out", str(tmp_path / "x")])
    assert "has 2 runs: choose one with --run NAME (baseline-q10-s0, baseline-q10-s1)" in err
    meta = json.loads((folder / "sweep.json").read_text())
    meta["merged_from"] = [{"folder": "part-a"}, {"folder": "part-b"}]
    (folder / "sweep.json").write_text(json.dumps(meta))
    err = _error(capsys, ["evaluate", str(folder), "--run", "baseline-q10-s1"])
    assert err.endswith("a merged folder keeps no checkpoints; load run 'baseline-q10-s1' "
                        "from the part that ran it (part-a, part-b)")
    import predilect_jax

    with pytest.raises(Exception, match="run 'x' is not in"):
        predilect_jax.load(folder, run="x")


@pytest.mark.slow
def test_the_docs_example_runs(sn_folder, capsys):
    text = (Path(__file__).parents[1] / "docs" / "evaluate.md").read_text()
    (block,) = [b.split("```")[0] for b in text.split("```python\n")[1:]
                if "predilect_jax.load(" in b.split("```")[0]]
    exec(block.replace("runs/social_nav-sweep-20261220-071738", str(sn_folder)), {})
    assert "social_nav 20" in capsys.readouterr().out  # the env and the checkpoint step


def test_no_opengl_platform_is_one_line_before_any_work(tmp_path):
    import os
    import subprocess
    import sys

    folder = _fake_sweep(tmp_path, "reacher")  # no checkpoint: the check comes first
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    got = subprocess.run([sys.executable, "-m", "predilect_jax.cli", "evaluate", str(folder),
                          "--video", str(tmp_path / "v.mp4")], capture_output=True, text=True,
                         env={**env, "MUJOCO_GL": "glfw"}, cwd=Path(__file__).parents[1])
    assert got.returncode == 2, got.stderr
    (line,) = got.stderr.strip().splitlines()
    assert "MuJoCo could not open an OpenGL context with MUJOCO_GL=glfw" in line
    assert "Debian's libegl1" in line and "libosmesa6" in line
