"""Small matplotlib helpers shared by the pictures.

Figures are built with :class:`matplotlib.figure.Figure` directly (the Agg canvas, no
pyplot state, no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath


def new_figure(width: float, height: float):
    """A fresh (figure, axes) pair not tracked by pyplot's global state."""
    figure = Figure(figsize=(width, height), dpi=110)
    return figure, figure.add_subplot(1, 1, 1)


def save_figure(figure, path) -> Path:
    """Write ``figure`` as PNG to ``path`` (callers stage it; see ``render.outputs``)."""
    path = Path(path)
    figure.savefig(path, format="png", bbox_inches="tight")
    return path


def polygon_patch(geometry, **style) -> PathPatch | None:
    """A matplotlib patch of a shapely (Multi)Polygon, holes included; None if empty."""
    polygons = [g for g in getattr(geometry, "geoms", [geometry]) if isinstance(g, shapely.Polygon)]
    vertices, codes = [], []
    for polygon in polygons:
        if polygon.is_empty:
            continue
        for ring in (polygon.exterior, *polygon.interiors):
            xy = np.asarray(ring.coords)
            vertices.append(xy)
            codes.append([MplPath.MOVETO] + [MplPath.LINETO] * (len(xy) - 2) + [MplPath.CLOSEPOLY])
    if not vertices:
        return None
    return PathPatch(MplPath(np.concatenate(vertices), np.concatenate(codes)), **style)
