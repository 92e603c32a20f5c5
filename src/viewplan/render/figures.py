"""Small matplotlib helpers shared by the pictures.

Figures are built with :class:`matplotlib.figure.Figure` directly (the Agg canvas, no
pyplot state, no display needed). :func:`save_figure` draws a figure once and crops
the white margin from the pixels: ``savefig(bbox_inches="tight")`` gives the same crop
but lays the figure out twice (a second, hidden draw to measure it; about 0.2 s of the
demo's three pictures). So a figure must hold all it draws (a legend outside the axes
needs room on the canvas).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath


def blank_figure(width: float, height: float) -> Figure:
    """A fresh figure of ``width`` x ``height`` inches without axes, not tracked by
    pyplot's global state (for pictures that lay out their own axes)."""
    return Figure(figsize=(width, height), dpi=110)


def new_figure(width: float, height: float):
    """A fresh (figure, axes) pair not tracked by pyplot's global state."""
    figure = blank_figure(width, height)
    return figure, figure.add_subplot(1, 1, 1)


#: Height of the axes titles (axes fraction), given explicitly: matplotlib then skips
#: lifting a title above top tick labels (none in these pictures), which measures every
#: tick label once more per draw (a fifth of the convergence plot's drawing).
TITLE_Y = 1.0

#: White border kept around the drawn content by :func:`save_figure` (inches; the
#: ``pad_inches`` of matplotlib's tight crop).
PAD = 0.1
#: zlib level of the written PNGs (0-9).
PNG_LEVEL = 3


def save_figure(figure, path) -> Path:
    """Write ``figure`` as PNG to ``path``, cropped to its non-white pixels plus
    :data:`PAD` (callers stage it; see ``render.outputs``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    path = Path(path)
    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    pixels = np.asarray(canvas.buffer_rgba())
    # The canvas is opaque (white figure background): RGB loses nothing and, at zlib
    # level 3, encodes in half the time of matplotlib's RGBA at level 6, 5 % smaller.
    rgb = np.ascontiguousarray(crop_margin(pixels, round(PAD * figure.dpi))[..., :3])
    Image.fromarray(rgb).save(path, format="png", compress_level=PNG_LEVEL)
    return path


def crop_margin(pixels: np.ndarray, pad: int) -> np.ndarray:
    """The (h, w, 4) RGBA ``pixels`` cut to the box of their non-white ones, grown by
    ``pad`` pixels within the image; all of them if every pixel is white."""
    ink = np.any(pixels[..., :3] != 255, axis=2)
    rows, columns = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    if rows.size == 0:
        return pixels
    top, left = max(rows[0] - pad, 0), max(columns[0] - pad, 0)
    return pixels[top : rows[-1] + pad + 1, left : columns[-1] + pad + 1]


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
