"""Compiled (numba) kernel of :func:`viewplan.geometry.separation.triangle_planes`.

One loop per triangle over its candidate axes in the order the separating axis theorem
lists them (the triangle's normal, the polytope's face normals, then each triangle side
crossed with each polytope edge), keeping the first axis of largest gap, so no (T, A, V)
projection array is ever built.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numpy as np
from numba import njit

Array = np.ndarray[Any, Any]
_F = TypeVar("_F", bound=Callable[..., Any])


def _compiled(function: _F) -> _F:
    """``numba.njit(cache=True)``, typed for mypy (numba ships no type hints)."""
    return cast(_F, njit(cache=True)(function))


@_compiled
def triangle_planes_into(
    triangles: Array, vertices: Array, normals: Array, edges: Array, parallel: float,
    normal: Array, offset: Array,
) -> None:  # fmt: skip
    """Fill ``normal`` (T, 3) and ``offset`` (T,) with each triangle's plane
    (see :func:`viewplan.geometry.separation.triangle_planes`); axes whose squared
    length is at most ``parallel`` are skipped."""
    n_normals, n_edges = normals.shape[0], edges.shape[0]
    n_axes = 1 + n_normals + 3 * n_edges
    for t in range(triangles.shape[0]):
        tri = triangles[t]
        best_gap = -math.inf
        bx, by, bz, best_offset = 0.0, 0.0, 1.0, 0.0
        for a in range(n_axes):
            if a == 0:  # the triangle's normal: (c1 - c0) x (c2 - c1)
                ux, uy, uz = tri[1, 0] - tri[0, 0], tri[1, 1] - tri[0, 1], tri[1, 2] - tri[0, 2]
                vx, vy, vz = tri[2, 0] - tri[1, 0], tri[2, 1] - tri[1, 1], tri[2, 2] - tri[1, 2]
                ax, ay, az = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
            elif a <= n_normals:
                ax, ay, az = normals[a - 1, 0], normals[a - 1, 1], normals[a - 1, 2]
            else:  # triangle side k x polytope edge e
                k, e = divmod(a - 1 - n_normals, n_edges)
                j = (k + 1) % 3
                ux, uy, uz = tri[j, 0] - tri[k, 0], tri[j, 1] - tri[k, 1], tri[j, 2] - tri[k, 2]
                vx, vy, vz = edges[e, 0], edges[e, 1], edges[e, 2]
                ax, ay, az = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
            length2 = ax * ax + ay * ay + az * az
            if length2 <= parallel:
                continue
            scale = 1.0 / math.sqrt(length2)
            ax, ay, az = ax * scale, ay * scale, az * scale
            low_t, high_t = math.inf, -math.inf
            for c in range(3):
                p = ax * tri[c, 0] + ay * tri[c, 1] + az * tri[c, 2]
                low_t, high_t = min(low_t, p), max(high_t, p)
            low_p, high_p = math.inf, -math.inf
            for v in range(vertices.shape[0]):
                p = ax * vertices[v, 0] + ay * vertices[v, 1] + az * vertices[v, 2]
                low_p, high_p = min(low_p, p), max(high_p, p)
            ahead = low_t - high_p  # triangle on the + side
            behind = low_p - high_t  # triangle on the - side
            if max(ahead, behind) > best_gap:
                best_gap = max(ahead, behind)
                if behind > ahead:
                    bx, by, bz, best_offset = -ax, -ay, -az, -0.5 * (low_p + high_t)
                else:
                    bx, by, bz, best_offset = ax, ay, az, 0.5 * (low_t + high_p)
        normal[t, 0], normal[t, 1], normal[t, 2] = bx, by, bz
        offset[t] = best_offset
