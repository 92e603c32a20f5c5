"""Live progress bars on a terminal (rich), for the command line.

Each update is O(1): it sets a few numbers; rich redraws at most 10 times a second from
its own thread. Rate and time left are rich's estimates from recent updates.
"""

from __future__ import annotations

import sys


class ProgressBar:
    """A bar on stderr: ``label done/total``, free-text fields, rate and time left.

    Parameters
    ----------
    total : the count that fills the bar (evaluations, plans).
    label : what is counted ("evaluations", "plans").
    unit : rate unit ("evals/s", "plans/min"); per minute when it ends in ``/min``.
    console : a ``rich.console.Console`` to draw on (default: stderr).
    """

    def __init__(self, total: int, label: str, unit: str, *, console=None):
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

        per_minute = unit.endswith("/min")
        self._progress = Progress(
            TextColumn(f"{label} {{task.completed}}/{{task.total}}"),
            BarColumn(),
            TextColumn("{task.fields[status]}"),
            TextColumn("{task.fields[rate]} " + unit),
            TimeRemainingColumn(),
            console=console or Console(file=sys.stderr),
        )
        self._scale = 60.0 if per_minute else 1.0
        self._task = self._progress.add_task(label, total=total, status="", rate="-")
        self._progress.start()

    def update(self, done: int, seconds: float, status: str = "") -> None:
        """``done`` of the total after ``seconds`` of work; ``status`` a short text."""
        rate = f"{self._scale * done / seconds:.3g}" if seconds > 0 else "-"
        self._progress.update(self._task, completed=done, status=status, rate=rate)

    def close(self) -> None:
        """Draw the final state and end the bar's line."""
        self._progress.stop()


class SearchProgress:
    """A search callback drawing a :class:`ProgressBar`: evaluations, best badness, the
    largest expected gain (drivers that report one), rate and time left."""

    def __init__(self, max_evals: int, *, console=None):
        self.bar = ProgressBar(max_evals, "evaluations", "evals/s", console=console)

    def __call__(self, result) -> None:
        gain = result.info.get("max_gain")
        status = f"best badness {result.fun:.4g}"
        if gain is not None:
            status += f"  max expected gain {gain:.3g}"
        self.bar.update(result.nfev, result.seconds, status)

    def close(self) -> None:
        self.bar.close()
