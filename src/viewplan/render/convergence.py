"""Convergence plot: best badness so far against evaluations and against time."""

from __future__ import annotations

import numpy as np
from matplotlib.ticker import FuncFormatter, NullLocator

from viewplan.render.figures import TITLE_Y, blank_figure

#: Badness values are drawn on a log axis; values below this are drawn at it.
FLOOR = 1.0e-3


def render_convergence(
    runs: dict[str, tuple[np.ndarray, np.ndarray]], *, infeasible=None, title=None
):
    """A new figure with best-so-far badness vs evaluations and vs seconds (log y).

    Parameters
    ----------
    runs : label -> (values (n,), seconds (n,)), each run's evaluated badness in
        order and the time since its start at each evaluation (s).
    infeasible : badness from which a pose is infeasible, drawn as a dashed line.
    """
    figure = blank_figure(10.0, 4.2)
    by_count, by_time = figure.subplots(1, 2, sharey=True)
    for label, (values, seconds) in runs.items():
        values = np.maximum(np.asarray(values, dtype=float), FLOOR)
        best = np.minimum.accumulate(values)
        count = np.arange(1, len(values) + 1)
        (line,) = by_count.step(count, best, where="post", label=label, linewidth=1.8)
        by_count.scatter(count, values, s=4, alpha=0.25, color=line.get_color(), linewidths=0)
        by_time.step(
            np.asarray(seconds, dtype=float),
            best,
            where="post",
            label=label,
            color=line.get_color(),
            linewidth=1.8,
        )
    by_count.set_yscale("log")
    # Plain "0.01, 1, 100" labels: the default 10^k ones are mathtext, whose parser
    # costs ~0.3 s of CPU to start.
    by_count.yaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
    by_count.yaxis.set_minor_locator(NullLocator())  # minor log ticks: half the draw time
    by_count.set_xlabel("evaluations")
    by_count.set_ylabel("best badness so far (log)")
    by_count.set_title("vs evaluations (dots: every sample)", fontsize=10, y=TITLE_Y)
    by_time.set_xlabel("seconds")
    by_time.set_title("vs wall time", fontsize=10, y=TITLE_Y)
    for ax in (by_count, by_time):
        if infeasible is not None:
            ax.axhline(
                infeasible,
                color="#b22222",
                linestyle="--",
                linewidth=1.0,
                label=f"infeasible (>= {infeasible:g})",
            )
        ax.grid(True, alpha=0.3)
    by_time.legend(fontsize=8)  # one legend: both panels draw the same lines
    figure.suptitle(title or "Search convergence", fontsize=11)
    return figure
