"""Sections that a signal must not cut in two (writing a result folder, removing a
staging folder, recording that a plan finished).

SIGINT and SIGTERM arriving inside :func:`deferred_interrupts` are held and delivered
again, to the handlers that were in place, when the section ends: the CLI's handler
then raises :class:`KeyboardInterrupt` there, a default SIGTERM ends the process there.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

DEFERRED_SIGNALS = (signal.SIGINT, signal.SIGTERM)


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
