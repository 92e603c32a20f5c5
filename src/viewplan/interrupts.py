"""The CLI's SIGINT/SIGTERM handler, and sections a signal must not cut in two (writing
a result folder, removing a staging folder, recording that a plan finished).

The handler raises :class:`KeyboardInterrupt` and also remembers the signal, because a
library may swallow the exception: trimesh's optional imports catch ``BaseException``,
so a Ctrl-C during ``import trimesh`` would otherwise be lost and the search run to its
end. The search calls :func:`raise_if_interrupted` before each batch. Nor does the
handler raise while numba's Python code runs: an exception raised where compiled code
boxes its results (``numba.core.serialize._numba_unpickle``) comes out of the kernel
call as ``SystemError``, and one raised while numba compiles a kernel (the first run on
a machine) may come out as ``numba.TypingError``; no ``except KeyboardInterrupt``
catches either. The signal is only remembered, and the next batch's check raises (after
the compilation under way, on a first run).

SIGINT and SIGTERM arriving inside :func:`deferred_interrupts` are held and delivered
again, to the handlers that were in place, when the section ends: the CLI's handler
then raises :class:`KeyboardInterrupt` there, a default SIGTERM ends the process there.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

DEFERRED_SIGNALS = (signal.SIGINT, signal.SIGTERM)

#: Signals :func:`interrupt` took since :func:`forget_interrupts`.
_taken: list[int] = []


def interrupt(signum: int, frame: FrameType | None) -> None:
    """Signal handler: remember ``signum``; raise :class:`KeyboardInterrupt` unless
    ``frame`` (the code the signal came in) is inside numba."""
    _taken.append(signum)
    if not _inside_numba(frame):
        raise KeyboardInterrupt


def _inside_numba(frame: FrameType | None) -> bool:
    """True if ``frame`` or one of its callers belongs to a ``numba`` module."""
    while frame is not None:
        if frame.f_globals.get("__name__", "").startswith("numba."):
            return True
        frame = frame.f_back
    return False


def raise_if_interrupted() -> None:
    """Raise :class:`KeyboardInterrupt` if :func:`interrupt` has taken a signal (again:
    whether or not its first exception reached the caller)."""
    if _taken:
        raise KeyboardInterrupt


def forget_interrupts() -> None:
    """Forget the signals taken (the CLI runs in-process too, e.g. in tests)."""
    _taken.clear()


@contextlib.contextmanager
def deferred_interrupts() -> Iterator[None]:
    """Hold SIGINT/SIGTERM for the block, then deliver the first one that came.

    Outside the main thread (where Python cannot set handlers) the block runs as is."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []
    previous = {number: signal.getsignal(number) for number in DEFERRED_SIGNALS}
    for number in DEFERRED_SIGNALS:
        signal.signal(number, lambda signum, frame: held.append(signum))
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        if held:
            signal.raise_signal(held[0])
