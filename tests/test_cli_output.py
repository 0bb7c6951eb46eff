"""What the CLI tells the user: the version, the envs in --help, the command it names for
resuming, and the multiplier line in the docs' notation (the line at start, the stop line
after the display and the unfinished summary: tests/test_sweep.py, end to end)."""

import os
import sys

import numpy as np
import pytest

from predilect_jax.cli import main as cli
from predilect_jax.runs import results
from predilect_jax.config import env_names
from predilect_jax.analysis.multiplier import describe

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["--version"])
    assert e.value.code == 0
    out = capsys.readouterr().out.strip()
    assert out.startswith("predilect ") and out != "predilect "


@pytest.mark.parametrize("command", ["train", "sweep", "compare", "explain"])
def test_env_help_lists_every_env(command, capsys):
    with pytest.raises(SystemExit):
        cli.main([command, "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "environment: " + ", ".join(env_names()) in text or \
        "task: " + ", ".join(env_names()) in text


def test_invoked_as_names_a_command_the_shell_finds(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    (tmp_path / ".venv" / "bin").mkdir(parents=True)
    assert results.invoked_as(".venv/bin/predilect") == os.path.join(".venv", "bin", "predilect")
    assert results.invoked_as("./predilect") == os.path.join(".", "predilect")
    outside = os.path.abspath(os.path.join(tmp_path, "..", "elsewhere", "predilect"))
    assert results.invoked_as(outside) == outside
    assert results.invoked_as("/x/predilect_jax/cli/__main__.py") == f"{sys.executable} -m predilect_jax.cli"
    assert results.invoked_as("-c") == f"{sys.executable} -m predilect_jax.cli"
    monkeypatch.setattr("shutil.which", lambda name: "/usr/bin/" + name)
    assert results.invoked_as("predilect") == "predilect"  # on PATH: as typed
    monkeypatch.setattr("shutil.which", lambda name: None)
    assert results.invoked_as("predilect") == str(tmp_path / "predilect")  # not on PATH


def _row(bound, multiplier, ci, above_fraction=0.0):
    return {"method": "predilect", "queries": 25, "multiplier": multiplier,
            "multiplier_ci95": ci, "bound": bound, "above_fraction": above_fraction,
            "seeds": 5, "baseline_budgets": [25, 50, 100]}


def test_multiplier_line_uses_the_docs_notation_and_says_what_it_means():
    below = describe(_row("below", 1.0, [1.0, 4.0], above_fraction=0.3))
    assert "is worth <= 1.00x its queries, 95% interval [1.00, >= 4.00]" in below
    assert "below the baseline at its smallest budget (25)" in below
    assert "at most 1.00 baseline queries" in below and "cannot tell a gain from none" in below
    above = describe(_row("above", 4.0, [2.1, 4.0]))
    assert "is worth >= 4.00x its queries, 95% interval [2.10, 4.00]" in above
    assert "at least 4.00 baseline queries" in above and "above 1: a gain" in above
    inside = describe(_row("", 2.39, [1.0, 3.75]))
    assert "worth 2.39x its queries" in inside and "did what 2.39 baseline queries did" in inside
    assert "over 5 seeds paired (baseline budgets 25, 50, 100)" in inside


def _help(command, capsys) -> str:
    with pytest.raises(SystemExit):
        cli.main([command, "--help"])
    return " ".join(capsys.readouterr().out.split())


def test_help_gives_the_default_envs_real_defaults(capsys):
    text = _help("compare", capsys)  # compare's default env is target, whose head is linear
    assert ("--pref.reward-output STR" in text and "(default with --env target --preset paper: "
            "'linear'; the code's: 'tanh')" in text)
    train = _help("train", capsys)  # train: reacher, smoke preset
    assert "shown for --env reacher --preset smoke" in train


def test_a_setting_with_a_short_flag_is_listed_once_and_accepted_under_both(capsys):
    from predilect_jax.cli.parser import build_parser

    text = _help("sweep", capsys)
    assert "--ensemble ENSEMBLE" in text and "--pref.ensemble" not in text
    assert "--num-envs" in text and "--ppo.num-envs" not in text
    args = build_parser().parse_args(["sweep", "--pref.ensemble", "3"])
    assert getattr(args, "pref.ensemble") == 3


def test_plot_bands_are_a_standard_error_below_six_seeds_and_a_ci_from_six():
    from predilect_jax.analysis.plots import FEW_SEEDS, _band

    rng = np.random.default_rng(0)
    few = rng.normal(0, 1, (3, 40))
    mean, half, kind = _band(few)
    assert kind == "+-1 s.e."
    np.testing.assert_allclose(half, few.std(0, ddof=1) / np.sqrt(3))
    np.testing.assert_allclose(mean, few.mean(0))
    many = rng.normal(0, 1, (FEW_SEEDS, 40))
    _, half_many, kind = _band(many)
    assert kind == "95% CI"
    se = many.std(0, ddof=1) / np.sqrt(FEW_SEEDS)
    np.testing.assert_allclose(half_many / se, 2.571, rtol=1e-3)  # t(0.975, 5 dof)
    assert _band(few[:1])[2] == ""


def test_reacher_frames_draw_the_target_and_the_physics_model_is_left_alone():
    import envs
    import mujoco
    from predilect_jax.feedback.render import MARKED_GEOMS, drawn_model

    model = envs.make("reacher").mj_model
    before_rgba, before_size = model.geom_rgba.copy(), model.geom_size.copy()
    drawn = drawn_model(model)
    target = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "target")
    np.testing.assert_allclose(drawn.geom_rgba[target], MARKED_GEOMS["target"][0])
    np.testing.assert_allclose(drawn.geom_size[target], before_size[target] * 2.5)
    assert not np.allclose(drawn.geom_rgba[target], drawn.geom_rgba[0])  # unlike the arena's
    np.testing.assert_array_equal(model.geom_rgba, before_rgba)  # the physics' model as it was
    np.testing.assert_array_equal(model.geom_size, before_size)
    cheetah = envs.make("halfcheetah").mj_model
    assert drawn_model(cheetah) is cheetah  # nothing to mark


_MARK_JAX = """
import sys
class _Mark:  # says on stderr when jax is first imported
    def find_spec(self, name, path=None, target=None):
        if name == "jax":
            sys.meta_path.remove(self)
            sys.stderr.write("<jax imported>\\n")
        return None
sys.meta_path.insert(0, _Mark())
from predilect_jax.cli.main import main
sys.exit(main(sys.argv[1:]))
"""


def _on_a_terminal(argv: list[str]) -> tuple[bytes, int]:
    """What a command writes to a terminal (a pseudo-terminal for stdout and stderr)."""
    import pty
    import subprocess

    leader, follower = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-c", _MARK_JAX, *argv], stdin=subprocess.DEVNULL,
                            stdout=follower, stderr=follower, cwd=ROOT)
    os.close(follower)
    out = b""
    while True:
        try:
            chunk = os.read(leader, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        out += chunk
    os.close(leader)
    return out, proc.wait(timeout=120)


def _screen(raw: bytes) -> list[str]:
    """The lines a terminal shows: a carriage return goes back to the line's start, ESC [K
    erases from there."""
    lines = []
    for line in raw.decode().replace("\r\n", "\n").split("\n"):
        shown = ""
        for part in line.split("\r"):
            shown = "" if part.startswith("\x1b[K") else shown
            part = part.removeprefix("\x1b[K")
            shown = part + shown[len(part):]
        lines.append(shown)
    return [line for line in lines if line]


def test_a_slow_command_says_it_started_before_jax_loads_and_a_bad_input_stays_one_line():
    raw, rc = _on_a_terminal(["train", "--env", "target", "--preset", "smoke",
                              "--env-kwargs", "no_such_setting=1", "--out", "/tmp/unused"])
    assert rc == 2
    text = raw.decode()
    started = text.index("predilect train: starting")
    assert started < text.index("<jax imported>")  # on screen before the heavy imports
    screen = _screen(raw)  # the status line erased: what stays is the marker and the error
    assert screen[0] == "<jax imported>", screen
    assert len(screen) == 2 and screen[1].startswith("predilect: error: ") and \
        "no_such_setting" in screen[1], screen


def test_no_status_line_where_stderr_is_not_a_terminal(capsys):
    assert cli.main(["train", "--env", "target", "--preset", "smoke", "--env-kwargs",
                     "no_such_setting=1"]) == 2
    err = capsys.readouterr().err
    assert "starting" not in err and err.count("\n") == 1


def test_the_compiling_line_gives_the_last_compile_time_of_the_same_program(tmp_path):
    from predilect_jax.cli.display import COMPILE_TIMES, compile_key, compiling_line, record_compile

    key, other = compile_key({"env": "target"}, 40), compile_key({"env": "target"}, 41)
    assert key != other
    assert "a first compile takes about a minute" in compiling_line("sweep", tmp_path, key)
    record_compile(tmp_path, key, 52.4)
    assert "(last time here: 52 s)" in compiling_line("sweep", tmp_path, key)
    assert "a first compile" in compiling_line("sweep", tmp_path, other)  # another program
    (tmp_path / COMPILE_TIMES).write_text("{not json")  # a damaged record is a first run
    assert "a first compile" in compiling_line("sweep", tmp_path, key)
    blocked = tmp_path / "file"
    blocked.write_text("")
    record_compile(blocked, key, 1.0)  # a cache that cannot be written: nothing raised


def test_the_status_line_leaves_a_redirect_alone_and_the_real_streams_in_place(monkeypatch):
    import contextlib
    import io

    from predilect_jax.cli.main import _StatusLine

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    out, err = io.StringIO(), Terminal()
    monkeypatch.setattr(sys, "stdout", out)
    monkeypatch.setattr(sys, "stderr", err)
    line = _StatusLine.show("train")
    assert "predilect train: starting" in err.getvalue() and sys.stdout is not out
    hidden = io.StringIO()
    with contextlib.redirect_stdout(hidden):  # as an import that silences a notice does
        print("a warning", file=sys.stderr)  # the first output: erases the line
        assert sys.stdout is hidden  # the redirect in progress is kept
        print("hidden")
    line.clear()
    line.restore()  # main's finally
    assert sys.stdout is out and sys.stderr is err
    assert hidden.getvalue() == "hidden\n" and out.getvalue() == ""
    assert err.getvalue().endswith("\r\x1b[Ka warning\n")
