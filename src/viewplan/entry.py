"""The console entry point (``viewplan`` and ``python -m viewplan``) around
:func:`viewplan.cli.main`: signals and library noise.

* SIGINT and SIGTERM at any moment end in one line on stderr and exit status 130: both
  raise :class:`KeyboardInterrupt` (:func:`viewplan.interrupts.interrupt`), which the
  search turns into "best plan so far", the output writer into "left as it was" and
  everything else (start-up, imports, argument parsing) into "interrupted" here. One
  that a library swallowed is raised again before the search's next batch.
* Library warnings (numpy RuntimeWarnings, ...) and log records (yourdfpy, trimesh)
  are silenced, so an error is the one line the CLI prints.
"""

from __future__ import annotations

import atexit
import contextlib
import logging
import os
import signal
import sys
import threading
import warnings
from pathlib import Path

from viewplan.interrupts import forget_interrupts, interrupt

EXIT_INTERRUPTED = 130


@contextlib.contextmanager
def _quiet_and_interruptible():
    """SIGINT/SIGTERM raise KeyboardInterrupt, warnings and log records are dropped;
    everything is restored on exit (the CLI also runs in-process, in tests)."""
    previous = {}
    if threading.current_thread() is threading.main_thread():
        for number in (signal.SIGINT, signal.SIGTERM):
            previous[number] = signal.signal(number, interrupt)
    root = logging.getLogger()
    silent = logging.NullHandler()  # keeps logging's last-resort stderr handler away
    root.addHandler(silent)
    level = logging.root.manager.disable
    logging.disable(logging.CRITICAL)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        logging.disable(level)
        root.removeHandler(silent)
        for number, handler in previous.items():
            signal.signal(number, handler)
        forget_interrupts()


def main(argv: list[str] | None = None) -> int:
    """Run :func:`viewplan.cli.main` quietly and interruptibly; returns the exit status."""
    try:
        with _quiet_and_interruptible():
            from viewplan.cli import main as cli_main

            return cli_main(argv)
    except KeyboardInterrupt:
        sys.stderr.write("viewplan: interrupted\n")
        return EXIT_INTERRUPTED


def run() -> None:
    """``viewplan`` console script (and ``python -m viewplan``): :func:`main`, then exit
    with its status.

    The interpreter's teardown (clearing every module, garbage collections over the heap
    that numba, matplotlib and the meshes leave) costs about 0.6 s of CPU after the demo
    and does nothing a finished command needs. So when the main thread is the only thread
    left and the process has no child processes (a worker pool's forkserver or resource
    tracker), it runs the :mod:`atexit` handlers, flushes stdout and stderr and ends with
    :func:`os._exit`; otherwise (or if the flush fails) it exits as usual. (Freezing the
    heap, :func:`gc.freeze`, saved as much but makes extensions built with nanobind, such
    as manifold3d 2.3, print leak reports on stderr.)
    """
    status = main()
    if threading.active_count() == 1 and not _has_child_processes():
        atexit._run_exitfuncs()
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except (OSError, ValueError):
            pass  # the interpreter's own exit reports it, as without the shortcut
        else:
            os._exit(status)
    sys.exit(status)


def _has_child_processes() -> bool:
    """Whether this process has live children (Linux ``/proc``; True if it cannot tell)."""
    try:
        tasks = os.listdir("/proc/self/task")
        return any(Path(f"/proc/self/task/{task}/children").read_text().split() for task in tasks)
    except OSError:
        return True
