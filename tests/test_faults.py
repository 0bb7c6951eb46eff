"""Faults at the host edge, unit by unit: signals asking a run to stop, a disk that fills during
a checkpoint (injected, and real on a small tmpfs), checkpoints corrupted at a random byte or
cut short. The same faults in whole sweeps are in test_sweep.py."""

import errno
import os
import shutil
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from predilect_jax.runs.checkpoint import Checkpoints
from predilect_jax.runs.faults import StopOnSignal, is_disk_full

ROOT = Path(__file__).resolve().parents[1]


def test_disk_full_is_recognised_however_the_writer_raised_it():
    assert is_disk_full(OSError(errno.ENOSPC, "No space left on device"))
    assert is_disk_full(OSError(errno.EDQUOT, "Disk quota exceeded"))
    orbax = ValueError("RESOURCE_EXHAUSTED: Error writing \"a/0\" in OCDBT database: Failed to "
                       "write 3357026 bytes to file 14: No space left on device "
                       "[os_error_code='28']")
    assert is_disk_full(orbax)
    try:
        try:
            raise orbax
        except ValueError as e:
            raise RuntimeError("save failed") from e
    except RuntimeError as wrapped:
        assert is_disk_full(wrapped)
    for other in (OSError(errno.EACCES, "Permission denied"), ValueError("bad shape"),
                  FileNotFoundError(errno.ENOENT, "No such file"), None):
        assert not is_disk_full(other)


def test_the_first_signal_is_a_request_the_second_stops_and_handlers_come_back():
    told = []
    before = {s: signal.getsignal(s) for s in StopOnSignal.SIGNALS}
    with StopOnSignal(told.append) as stop:
        os.kill(os.getpid(), signal.SIGINT)
        assert stop.requested == "SIGINT" and "stopping after the chunk" in told[0]
        with pytest.raises(KeyboardInterrupt):  # the second: at once, as without the handler
            os.kill(os.getpid(), signal.SIGINT)
    assert {s: signal.getsignal(s) for s in StopOnSignal.SIGNALS} == before
    with StopOnSignal() as stop:
        os.kill(os.getpid(), signal.SIGTERM)
        assert stop.requested == "SIGTERM"
    assert {s: signal.getsignal(s) for s in StopOnSignal.SIGNALS} == before


def _three_steps(folder: Path, report) -> tuple[Checkpoints, dict]:
    ck = Checkpoints(folder, report=report)
    rng = np.random.default_rng(1)
    tree = {"a": jnp.asarray(rng.normal(size=500)), "b": jnp.arange(12).reshape(3, 4)}
    for step in (1, 2, 3):
        ck.save(step, {k: v * step for k, v in tree.items()})
    return ck, tree


@pytest.mark.parametrize("fault", ["byte-0", "byte-1", "byte-2", "byte-3", "truncated-0",
                                   "truncated-1", "emptied", "removed"])
def test_a_damaged_newest_checkpoint_is_named_and_the_one_before_is_used(tmp_path, fault):
    messages = []
    ck, tree = _three_steps(tmp_path / "ck", messages.append)
    rng = np.random.default_rng(int(fault.split("-")[-1]) if fault[-1].isdigit() else 7)
    files = sorted(p for p in (ck.dir / "steps" / "3").rglob("*") if p.is_file())
    victim = files[int(rng.integers(len(files)))]
    data = bytearray(victim.read_bytes())
    if fault.startswith("byte"):
        i = int(rng.integers(len(data)))
        data[i] ^= 1 << int(rng.integers(8))  # one bit of one byte
        victim.write_bytes(bytes(data))
    elif fault.startswith("truncated"):
        victim.write_bytes(bytes(data[: int(rng.integers(len(data)))]))
    elif fault == "emptied":
        victim.write_bytes(b"")
    else:
        victim.unlink()
    step, state = ck.restore_latest(tree)
    assert step == 2
    np.testing.assert_array_equal(state["a"], tree["a"] * 2)
    text = "\n".join(messages)
    assert str(victim) in text and "step 2 instead" in text, text
    assert not (ck.dir / "steps" / "3").exists()  # set aside, kept for inspection
    assert any((ck.dir / "set_aside").iterdir())


def test_an_unfinished_save_is_removed_by_the_writer_and_left_to_a_reader(tmp_path):
    messages = []
    ck, tree = _three_steps(tmp_path / "ck", messages.append)
    tmp = ck.dir / "steps" / "4.orbax-checkpoint-tmp"
    tmp.mkdir()
    (tmp / "part").write_bytes(b"x" * 100)
    reader = Checkpoints(ck.dir, writer=False)
    assert reader.restore_latest(tree)[0] == 3 and tmp.exists()
    Checkpoints(ck.dir, report=messages.append)
    assert not tmp.exists() and any("removed the unfinished save" in m for m in messages)


# A real "no space left on device": a 2 MB tmpfs mounted in a private mount namespace of an
# unprivileged user namespace (unshare -rm), where a second, larger checkpoint cannot fit.
_FULL_DISK = textwrap.dedent("""
    import os, shutil, sys
    import jax, jax.numpy as jnp, numpy as np
    from predilect_jax.runs.checkpoint import Checkpoints
    from predilect_jax.runs.faults import is_disk_full
    d = sys.argv[1] + "/ck"
    small = {"a": jnp.arange(1000.0)}
    big = {"a": jax.random.normal(jax.random.PRNGKey(0), (1000,))}
    ck = Checkpoints(d, report=print)
    ck.save(1, small)
    filler = sys.argv[1] + "/filler"
    try:
        with open(filler, "wb") as f:  # fill the disk but for a little
            while True:
                f.write(os.urandom(1 << 16)); f.flush()
    except OSError as e:
        print("filled", is_disk_full(e))
    os.truncate(filler, max(os.path.getsize(filler) - (40 << 10), 0))
    try:
        ck.save(2, {"a": jax.random.normal(jax.random.PRNGKey(1), (100_000,))})
        print("saved 2")
    except Exception as e:
        print("full", type(e).__name__, is_disk_full(e))
    os.unlink(filler)  # space is back
    ck = Checkpoints(d, report=print)
    step, state = ck.restore_latest(small)
    print("restored", step, bool(np.array_equal(state["a"], small["a"])))
    ck.save(2, big)
    print("then saved", ck.steps())
""")


@pytest.mark.slow
def test_a_checkpoint_that_fills_a_real_disk_keeps_the_one_before(tmp_path):
    if shutil.which("unshare") is None:
        pytest.skip("needs unshare (util-linux) to mount a small tmpfs without root")
    probe = subprocess.run(["unshare", "-rm", "sh", "-c", f"mount -t tmpfs -o size=1m none "
                            f"{tmp_path}"], capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"this machine allows no private tmpfs mount ({probe.stderr.strip()[:100]})")
    script = tmp_path / "full.py"
    script.write_text(_FULL_DISK)
    disk = tmp_path / "disk"
    disk.mkdir()
    env = {**os.environ, "PYTHONPATH": str(ROOT), "JAX_PLATFORMS": "cpu"}
    p = subprocess.run(["unshare", "-rm", "sh", "-c", f"mount -t tmpfs -o size=2m none {disk} "
                        f"&& exec {sys.executable} {script} {disk}"], capture_output=True,
                       text=True, env=env, timeout=300)
    out = p.stdout
    assert p.returncode == 0, (out, p.stderr[-2000:])
    assert "filled True" in out and "full ValueError True" in out, out
    assert "removed the unfinished save" in out, out
    assert "restored 1 True" in out and "then saved [1, 2]" in out, out
