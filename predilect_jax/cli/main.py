"""The ``predilect`` command line's entry point: parses (``parser``), dispatches to the
commands (``commands``: training, sweeps, plots; ``run_commands``: evaluate, export;
``language_commands``: explain, llm-eval; ``feedback_commands``: the labelling study's) and
turns every error into one line. Nothing imports this module but the console script and
``python -m predilect_jax.cli`` (``__main__``): the commands take their names from the modules
below it (``argtypes``, ``run_options``, ``parser``)."""

from __future__ import annotations

import argparse
import os
import sys
import time

from predilect_jax.cli.argtypes import UsageError
from predilect_jax.cli.parser import build_parser


def command(name: str):
    """The function that runs command ``name`` (imported on demand: ``--help`` stays fast)."""
    from predilect_jax.cli import commands, compare, run_commands
    from predilect_jax.cli import language_commands as language

    return {"train": commands.cmd_train, "sweep": commands.cmd_sweep,
            "compare": compare.cmd_compare, "plot": commands.cmd_plot,
            "merge": commands.cmd_merge,
            "evaluate": run_commands.cmd_evaluate, "export": run_commands.cmd_export, "reward-bench": commands.cmd_reward_bench,
            "explain": language.cmd_explain,
            "llm-eval": language.cmd_llm_eval, "feedback": commands.cmd_feedback}[name]


def _one_line(e: BaseException) -> tuple[str, int]:
    """(message, exit status) of an error that reached the top: 2 for bad input (a value, a
    file, a folder), 1 for anything else, which names its type and points to --debug."""
    from predilect_jax.runs.checkpoint import CheckpointError
    from predilect_jax.config import ConfigError
    from predilect_jax.runs.faults import DiskFullError, is_disk_full

    if isinstance(e, (ConfigError, CheckpointError)):
        text, status = str(e), 2
    elif isinstance(e, DiskFullError):
        text, status = str(e), 1
    elif is_disk_full(e):  # a write outside the sweep's own (a summary, a plot, a store)
        where = getattr(e, "filename", None) or "a write"
        text, status = (f"{where}: no space left on device; free some space and run the "
                        "command again"), 1
    elif isinstance(e, OSError) and e.filename is not None:
        text, status = f"{e.filename}: {e.strerror or e}", 2
    else:
        text, status = (f"{type(e).__name__}: {e} (unexpected; rerun with --debug for the "
                        "traceback)"), 1
    text = " ".join(text.split())
    return (text if len(text) <= 600 else text[:597] + "..."), status


# commands whose first line comes after the settings check and jax's import (seconds)
_SLOW_START = ("train", "sweep", "compare", "reward-bench", "evaluate", "export")


class _StatusLine:
    """A line on a terminal's stderr that says the command has started, shown while the heavy
    imports and the settings check run and erased by the first output of any kind, so a bad
    input still ends as one line. Nothing is written where stderr is not a terminal."""

    def __init__(self, text: str):
        self.streams = (sys.stdout, sys.stderr)
        self.real_err = sys.stderr
        self.real_err.write(text)
        self.real_err.flush()
        self.wrappers = tuple(_Erasing(s, self) for s in self.streams)
        sys.stdout, sys.stderr = self.wrappers

    def clear(self) -> None:
        """Erases the line (once) and puts the real streams back where ours still stand."""
        self.restore()
        if self.real_err is None:
            return
        err, self.real_err = self.real_err, None
        err.write("\r\033[K")
        err.flush()

    def restore(self) -> None:
        """Each stream back to the real one where it is still our wrapper; a stream someone
        else set (a ``redirect_stdout`` in progress) is theirs to put back."""
        if sys.stdout is self.wrappers[0]:
            sys.stdout = self.streams[0]
        if sys.stderr is self.wrappers[1]:
            sys.stderr = self.streams[1]

    @classmethod
    def show(cls, command: str) -> "_StatusLine | None":
        try:
            tty = sys.stderr.isatty()
        except (AttributeError, ValueError):
            tty = False
        return cls(f"predilect {command}: starting (loading jax, checking the settings)") \
            if tty else None


class _Erasing:
    """A stream that erases the status line before its first write, then is the stream."""

    def __init__(self, stream, line: _StatusLine):
        self._stream, self._line = stream, line

    def write(self, text: str) -> int:
        if text:
            self._line.clear()
        return self._stream.write(text)

    def writelines(self, lines) -> None:
        for line in lines:
            self.write(line)

    def __getattr__(self, name):
        return getattr(self._stream, name)


def main(argv: list[str] | None = None) -> int:
    started = time.time()
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv or os.environ.get("PREDILECT_DEBUG", "") not in ("", "0")
    argv = [a for a in argv if a != "--debug"]
    parser = build_parser()
    starting = None
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        if hasattr(args, "vocab"):  # also clears one an earlier in-process call loaded
            from predilect_jax.cli.language_commands import use_vocab_file

            use_vocab_file(args.vocab)
        args.started = started
        if args.command in _SLOW_START:
            starting = _StatusLine.show(args.command)
        return command(args.command)(args)
    except UsageError as e:
        cause = e.__cause__ or e.__context__  # e.g. the tracer error of an env of one's own
        if debug and cause is not None:
            import traceback

            traceback.print_exception(cause)
        print(f"predilect: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("predilect: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`, which stopped reading
        sys.stderr.close()
        return 0
    except Exception as e:  # noqa: BLE001 - the one place every other error becomes a line
        if debug:
            raise
        text, status = _one_line(e)
        print(f"predilect: error: {text}", file=sys.stderr)
        return status
    finally:
        if starting is not None:  # erased, and the streams back even where a redirect that
            starting.clear()  # saved our wrapper put it back after the line was erased
            starting.restore()
