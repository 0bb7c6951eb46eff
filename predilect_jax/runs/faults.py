"""Faults a long run meets at the host edge: a signal asking it to stop, a disk that fills.

``StopOnSignal`` turns the first SIGTERM or SIGINT into a request that the sweep polls between
chunks: it then writes a checkpoint and stops with the resume command, so a scheduler's SIGTERM
(or one Ctrl-C) loses nothing. A second signal of the same kind stops at once, as without it
(SIGINT: ``KeyboardInterrupt``; SIGTERM: the default action), leaving the last checkpoint. A
signal arriving while a compiled chunk runs is seen when the chunk returns.

``is_disk_full`` recognises "no space left on device" and "disk quota exceeded" however the
writer raised it: an ``OSError`` from Python's own files, or orbax/tensorstore's ``ValueError``
(``RESOURCE_EXHAUSTED ... [os_error_code='28']``), also when it is the cause of another error.
"""

from __future__ import annotations

import errno
import os
import signal
import threading
from typing import Callable

_FULL_ERRNOS = (errno.ENOSPC, errno.EDQUOT)
_FULL_TEXTS = ("No space left on device", "Disk quota exceeded", "os_error_code='28'",
               "os_error_code='122'")


class DiskFullError(RuntimeError):
    """A write failed for lack of space; the message says what is intact and how to go on."""


def is_disk_full(e: BaseException | None) -> bool:
    """Whether ``e`` (or an exception it was raised from) is a write refused for lack of space."""
    seen = set()
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, OSError) and e.errno in _FULL_ERRNOS:
            return True
        if any(t in str(e) for t in _FULL_TEXTS):
            return True
        e = e.__cause__ or e.__context__
    return False


class StopOnSignal:
    """Context manager: while inside, the first SIGTERM or SIGINT sets ``requested`` (the
    signal's name) and calls ``tell(text)``; handlers are put back on exit. Outside the main
    thread (where Python cannot take signals) it does nothing."""

    SIGNALS = (signal.SIGTERM, signal.SIGINT)

    def __init__(self, tell: Callable[[str], None] = lambda text: None):
        self.tell = tell
        self.requested: str | None = None
        self._old: dict[int, object] = {}

    def _handle(self, signum, frame) -> None:
        name = signal.Signals(signum).name
        if self.requested is not None:  # the second: stop at once, as without this handler
            signal.signal(signum, signal.SIG_DFL)
            if signum == signal.SIGINT:
                raise KeyboardInterrupt
            os.kill(os.getpid(), signum)
            return
        self.requested = name
        self.tell(f"{name}: stopping after the chunk in progress, with a checkpoint if one "
                  f"finishes (a second {name} stops at once, keeping the last checkpoint)")

    def __enter__(self) -> StopOnSignal:
        if threading.current_thread() is threading.main_thread():
            for s in self.SIGNALS:
                self._old[s] = signal.getsignal(s)
                signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for s, h in self._old.items():
            signal.signal(s, h)
        self._old.clear()
