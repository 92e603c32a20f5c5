"""Convex polygons in the image plane, compiled (numba): hulls, clipping, mitred offsets,
areas, and the exact area of a union of convex polygons.

The image tests need, per candidate, a few dozen convex-convex intersections and two
or three union areas; GEOS (shapely) costs ~1 ms for that, these kernels a few us.

Storage: k polygons as one flat (CSR) pair, ``vertices`` (N, 2) float and ``offsets``
(k + 1,) int; polygon i is ``vertices[offsets[i]:offsets[i + 1]]``, counter-clockwise
in the (u, v) axes (positive shoelace area). Fewer than three vertices is a degenerate
polygon of zero area. :class:`ConvexPolygons` wraps a pair.

Union area (:func:`union_area`) is exact, by vertical slabs: cut the plane at the x of
every vertex and of every crossing of two edges of different polygons. Inside one
slab every polygon is a trapezoid (or absent) and no two of their upper or lower
sides cross, so the length of the union of the polygons' y-intervals at x is linear
in x there, and the slab's area is its width times that length at the slab's middle.
Shared, collinear or nested edges need no tie rule: they only give equal intervals.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cached_property
from typing import Any, TypeVar, cast

import numpy as np
import shapely
from numba import njit

Array = np.ndarray[Any, Any]
_F = TypeVar("_F", bound=Callable[..., Any])

CONTAINS_SLACK = 1.0e-12
"""A polygon whose vertices lie within this fraction of another's size inside it (or
on its edges) counts as inside it for union areas (shared, clipped edges are equal
only up to rounding)."""

FEW = 64
"""Up to this many polygons, a union area first drops contained and isolated ones."""

MITRE_LIMIT = 5.0
"""shapely's (GEOS's) default mitre limit: a mitred corner reaching farther than this
many offset distances from its vertex is cut square at that distance."""


SNAP = 1.0e-6
"""A mitred offset ignores polygon edges shorter than this many offset distances."""


def compiled(function: _F) -> _F:
    """``numba.njit(cache=True)``, typed for mypy (numba ships no type hints)."""
    return cast(_F, njit(cache=True)(function))


@compiled
def _sort_lexicographic(points: Array) -> Array:
    """(n, 2) ``points`` sorted by x, then y."""
    order = np.argsort(points[:, 0])
    result = points[order].copy()
    for i in range(1, len(result)):  # ties in x only: nearly sorted
        x, y = result[i, 0], result[i, 1]
        j = i - 1
        while j >= 0 and (result[j, 0] > x or (result[j, 0] == x and result[j, 1] > y)):
            result[j + 1] = result[j]
            j -= 1
        result[j + 1, 0], result[j + 1, 1] = x, y
    return result  # type: ignore[no-any-return]


@compiled
def hull_into(points: Array, out: Array, start: int) -> int:
    """Convex hull of (n, 2) ``points`` written counter-clockwise into ``out[start:]``
    (Andrew's monotone chain, collinear and repeated points dropped); returns its
    vertex count (< 3 for a degenerate hull). ``out`` needs n + 1 free rows."""
    n = len(points)
    if n < 3:
        out[start : start + n] = points
        return n
    p = _sort_lexicographic(points)
    size = 0
    for i in range(n):  # lower chain
        size = _push_turning_left(out, start, size, 2, p[i])
    lower = size + 1
    for i in range(n - 2, -1, -1):  # upper chain
        size = _push_turning_left(out, start, size, lower, p[i])
    return size - 1  # the last point repeats the first


@compiled
def _push_turning_left(out: Array, start: int, size: int, floor: int, point: Array) -> int:
    """Append ``point`` to the chain ``out[start : start + size]`` after dropping its last
    points while it holds at least ``floor`` and does not turn left (counter-clockwise)
    into ``point``; returns the chain's new size."""
    while size >= floor:
        o, a = out[start + size - 2], out[start + size - 1]
        if (a[0] - o[0]) * (point[1] - o[1]) - (a[1] - o[1]) * (point[0] - o[0]) > 0:
            break
        size -= 1
    out[start + size] = point
    return size + 1


@compiled
def convex_hulls(points: Array, offsets: Array) -> tuple[Array, Array]:
    """Convex hulls of k point groups (``points`` (N, 2), ``offsets`` (k + 1,)) as
    (vertices, offsets) polygons."""
    k = len(offsets) - 1
    vertices = np.empty((len(points) + k, 2))
    out_offsets = np.zeros(k + 1, dtype=np.int64)
    for i in range(k):
        start = out_offsets[i]
        count = hull_into(points[offsets[i] : offsets[i + 1]], vertices, start)
        out_offsets[i + 1] = start + count
    return vertices[: out_offsets[k]], out_offsets


@compiled
def convex_hull(points: Array) -> Array:
    """(m, 2) counter-clockwise convex hull of (n, 2) points (m < 3: degenerate)."""
    out = np.empty((len(points) + 1, 2))
    return out[: hull_into(points, out, 0)].copy()  # type: ignore[no-any-return]


@compiled
def _clip_half_plane(src: Array, n: int, dst: Array, a: float, b: float, c: float) -> int:
    """Sutherland-Hodgman step: the part of polygon ``src[:n]`` with a x + b y <= c
    into ``dst``; returns its vertex count."""
    count = 0
    for i in range(n):
        h = i - 1 if i else n - 1
        px, py, qx, qy = src[h, 0], src[h, 1], src[i, 0], src[i, 1]
        fp, fq = a * px + b * py - c, a * qx + b * qy - c
        if fq <= 0:
            if fp > 0:
                t = fp / (fp - fq)
                dst[count, 0], dst[count, 1] = px + t * (qx - px), py + t * (qy - py)
                count += 1
            dst[count, 0], dst[count, 1] = qx, qy
            count += 1
        elif fp <= 0:
            t = fp / (fp - fq)
            dst[count, 0], dst[count, 1] = px + t * (qx - px), py + t * (qy - py)
            count += 1
    return count


@compiled
def clip_convex_into(subject: Array, clip: Array, work: Array, spare: Array) -> int:
    """``subject`` (n, 2) cut by every edge of the convex counter-clockwise ``clip``
    (m, 2); the result is left in ``work`` (its vertex count returned). ``work`` and
    ``spare`` need n + m rows."""
    n, m = len(subject), len(clip)
    work[:n] = subject
    src, dst = work, spare
    swaps = 0
    for j in range(m):
        if n == 0:
            break
        ax, ay = clip[j, 0], clip[j, 1]
        bx, by = clip[(j + 1) % m, 0], clip[(j + 1) % m, 1]
        # inside: left of a -> b, i.e. (b - a) x (p - a) >= 0
        n = _clip_half_plane(src, n, dst, by - ay, ax - bx, (by - ay) * ax + (ax - bx) * ay)
        src, dst = dst, src
        swaps += 1
    if swaps % 2 == 1:
        work[:n] = spare[:n]
    return n


@compiled
def clip_polygons(vertices: Array, offsets: Array, clip: Array) -> tuple[Array, Array]:
    """Every polygon of (``vertices``, ``offsets``) intersected with the convex
    counter-clockwise ``clip`` (m, 2) (m >= 3), as (vertices, offsets) polygons."""
    k, m = len(offsets) - 1, len(clip)
    largest = 0
    for i in range(k):
        largest = max(largest, offsets[i + 1] - offsets[i])
    work, spare = np.empty((largest + m, 2)), np.empty((largest + m, 2))
    out = np.empty((len(vertices) + k * m, 2))
    out_offsets = np.zeros(k + 1, dtype=np.int64)
    for i in range(k):
        count = clip_convex_into(vertices[offsets[i] : offsets[i + 1]], clip, work, spare)
        start = out_offsets[i]
        out[start : start + count] = work[:count]
        out_offsets[i + 1] = start + count
    return out[: out_offsets[k]], out_offsets


@compiled
def clip_polygon(subject: Array, clip: Array) -> Array:
    """(p, 2) convex ``subject`` (n, 2) intersected with convex ``clip`` (m, 2)."""
    size = len(subject) + len(clip)
    work, spare = np.empty((size, 2)), np.empty((size, 2))
    return work[: clip_convex_into(subject, clip, work, spare)].copy()  # type: ignore[no-any-return]


@compiled
def _area(polygon: Array) -> float:
    """Shoelace area of (n, 2) ``polygon`` (positive counter-clockwise)."""
    total = 0.0
    n = len(polygon)
    for i in range(n):
        j = (i + 1) % n
        total += polygon[i, 0] * polygon[j, 1] - polygon[j, 0] * polygon[i, 1]
    return 0.5 * total


@compiled
def polygon_areas(vertices: Array, offsets: Array) -> Array:
    """(k,) shoelace areas of (``vertices``, ``offsets``) polygons (0 if degenerate)."""
    k = len(offsets) - 1
    areas = np.zeros(k)
    for i in range(k):
        if offsets[i + 1] - offsets[i] >= 3:
            areas[i] = _area(vertices[offsets[i] : offsets[i + 1]])
    return areas


@compiled
def polygon_area(polygon: Array) -> float:
    """Shoelace area of one (n, 2) polygon (0 if degenerate)."""
    return _area(polygon) if len(polygon) >= 3 else 0.0


@compiled
def mitre_offset(polygon: Array, distance: float, limit: float) -> Array:
    """(p, 2) outward offset of the convex counter-clockwise ``polygon`` (m, 2) by
    ``distance`` with mitred corners, each cut square at ``limit * distance`` from its
    vertex (GEOS's rule, as ``shapely.buffer(join_style="mitre", mitre_limit=limit)``):
    the intersection of the offset edge half-planes and those corner half-planes."""
    # Vertices within SNAP * distance of the previous kept one are dropped: the edge
    # between them has no reliable direction (GEOS drops them likewise).
    kept = np.empty((len(polygon), 2))
    m = 0
    for i in range(len(polygon)):
        if m == 0 or np.hypot(polygon[i, 0] - kept[m - 1, 0], polygon[i, 1] - kept[m - 1, 1]) > (
            SNAP * distance
        ):
            kept[m] = polygon[i]
            m += 1
    while m > 1 and np.hypot(kept[m - 1, 0] - kept[0, 0], kept[m - 1, 1] - kept[0, 1]) <= (
        SNAP * distance
    ):
        m -= 1
    if m < 3:
        return np.empty((0, 2))
    polygon = kept[:m]
    normals = np.zeros((m, 2))
    for i in range(m):
        ex, ey = polygon[(i + 1) % m, 0] - polygon[i, 0], polygon[(i + 1) % m, 1] - polygon[i, 1]
        length = np.hypot(ex, ey)
        if length > 0:
            normals[i, 0], normals[i, 1] = ey / length, -ex / length
    low_x, high_x = polygon[:, 0].min(), polygon[:, 0].max()
    low_y, high_y = polygon[:, 1].min(), polygon[:, 1].max()
    reach = (limit + 1.0) * distance
    size = 4 + 2 * m
    work, spare = np.empty((size, 2)), np.empty((size, 2))
    work[0, 0], work[0, 1] = low_x - reach, low_y - reach
    work[1, 0], work[1, 1] = high_x + reach, low_y - reach
    work[2, 0], work[2, 1] = high_x + reach, high_y + reach
    work[3, 0], work[3, 1] = low_x - reach, high_y + reach
    n = 4
    src, dst = work, spare
    for i in range(m):
        a, b = normals[i, 0], normals[i, 1]
        if a == 0 and b == 0:
            continue
        c = a * polygon[i, 0] + b * polygon[i, 1] + distance
        n = _clip_half_plane(src, n, dst, a, b, c)
        src, dst = dst, src
        # the corner at vertex i + 1, between edges i and i + 1
        j = (i + 1) % m
        bx, by = normals[i, 0] + normals[j, 0], normals[i, 1] + normals[j, 1]
        length = np.hypot(bx, by)
        if length > 0:
            bx, by = bx / length, by / length
            c = bx * polygon[j, 0] + by * polygon[j, 1] + limit * distance
            n = _clip_half_plane(src, n, dst, bx, by, c)
            src, dst = dst, src
    return src[:n].copy()  # type: ignore[no-any-return]


@compiled
def _bounds(vertices: Array, offsets: Array, chosen: Array) -> Array:
    """(c, 4) xmin, xmax, ymin, ymax of the polygons ``chosen`` (indices)."""
    boxes = np.empty((len(chosen), 4))
    for slot in range(len(chosen)):
        part = vertices[offsets[chosen[slot]] : offsets[chosen[slot] + 1]]
        boxes[slot, 0], boxes[slot, 1] = part[:, 0].min(), part[:, 0].max()
        boxes[slot, 2], boxes[slot, 3] = part[:, 1].min(), part[:, 1].max()
    return boxes


@compiled
def _boxes_meet(boxes: Array, a: int, b: int) -> bool:
    """Whether the boxes (xmin, xmax, ymin, ymax) ``a`` and ``b`` overlap."""
    return not (
        boxes[a, 0] > boxes[b, 1]
        or boxes[b, 0] > boxes[a, 1]
        or boxes[a, 2] > boxes[b, 3]
        or boxes[b, 2] > boxes[a, 3]
    )


@compiled
def _contains(
    vertices: Array, offsets: Array, chosen: Array, boxes: Array, outer: int, inner: int
) -> bool:
    """Whether convex polygon ``chosen[outer]`` contains every vertex of
    ``chosen[inner]`` (to ``CONTAINS_SLACK`` times the outer box's size), so
    ``inner`` adds nothing to their union but at most that slack along its edges.
    Of two equal polygons the later one counts as inside."""
    if not (
        boxes[inner, 0] >= boxes[outer, 0]
        and boxes[inner, 1] <= boxes[outer, 1]
        and boxes[inner, 2] >= boxes[outer, 2]
        and boxes[inner, 3] <= boxes[outer, 3]
    ):
        return False
    size = max(boxes[outer, 1] - boxes[outer, 0], boxes[outer, 3] - boxes[outer, 2])
    slack = CONTAINS_SLACK * size
    start, stop = offsets[chosen[outer]], offsets[chosen[outer] + 1]
    n = stop - start
    equal = True
    for v in range(offsets[chosen[inner]], offsets[chosen[inner] + 1]):
        px, py = vertices[v, 0], vertices[v, 1]
        for i in range(n):
            ax, ay = vertices[start + i, 0], vertices[start + i, 1]
            bx, by = vertices[start + (i + 1) % n, 0], vertices[start + (i + 1) % n, 1]
            length = np.hypot(bx - ax, by - ay)
            side = (bx - ax) * (py - ay) - (by - ay) * (px - ax)  # length * distance
            if side < -slack * length:
                return False
            if side > slack * length:
                equal = False
    # two polygons each inside the other: drop only the later one
    return not equal or inner > outer


@compiled
def _crossings(
    vertices: Array, offsets: Array, chosen: Array, boxes: Array, order: Array, out: Array
) -> int:
    """x of every crossing of two edges of different ``chosen`` polygons whose boxes
    overlap (``order``: their slots by xmin), written to ``out`` if it has room; returns
    how many there are."""
    count = 0
    c = len(order)
    for s in range(c):
        a = order[s]
        for r in range(s + 1, c):
            b = order[r]
            if boxes[b, 0] > boxes[a, 1]:
                break
            if boxes[b, 2] > boxes[a, 3] or boxes[b, 3] < boxes[a, 2]:
                continue
            pa, pb = offsets[chosen[a]], offsets[chosen[b]]
            na, nb = offsets[chosen[a] + 1] - pa, offsets[chosen[b] + 1] - pb
            for i in range(na):
                px, py = vertices[pa + i, 0], vertices[pa + i, 1]
                rx = vertices[pa + (i + 1) % na, 0] - px
                ry = vertices[pa + (i + 1) % na, 1] - py
                for j in range(nb):
                    qx, qy = vertices[pb + j, 0], vertices[pb + j, 1]
                    sx = vertices[pb + (j + 1) % nb, 0] - qx
                    sy = vertices[pb + (j + 1) % nb, 1] - qy
                    denominator = rx * sy - ry * sx
                    if denominator == 0:
                        continue  # parallel: collinear overlaps end at vertices
                    t = ((qx - px) * sy - (qy - py) * sx) / denominator
                    u = ((qx - px) * ry - (qy - py) * rx) / denominator
                    if 0 <= t <= 1 and 0 <= u <= 1:
                        if count < len(out):
                            out[count] = px + t * rx
                        count += 1
    return count


@compiled
def _span_at(vertices: Array, start: int, stop: int, x: float) -> tuple[float, float]:
    """(low, high) y of the convex polygon ``vertices[start:stop]`` at ``x`` (strictly
    inside its x-range)."""
    low, high = np.inf, -np.inf
    n = stop - start
    for i in range(n):
        ax, ay = vertices[start + i, 0], vertices[start + i, 1]
        bx, by = vertices[start + (i + 1) % n, 0], vertices[start + (i + 1) % n, 1]
        if (ax < x) != (bx < x):
            y = ay + (x - ax) * (by - ay) / (bx - ax)
            low, high = min(low, y), max(high, y)
    return low, high


@compiled
def union_area(vertices: Array, offsets: Array, chosen: Array) -> float:
    """Exact area of the union of the convex polygons ``chosen`` ((k,) bool) of
    (``vertices``, ``offsets``), by vertical slabs (module docstring)."""
    picked = np.empty(len(chosen), dtype=np.int64)
    c = 0
    single = 0.0
    for i in range(len(chosen)):
        if chosen[i] and offsets[i + 1] - offsets[i] >= 3:
            area = _area(vertices[offsets[i] : offsets[i + 1]])
            if area > 0:
                picked[c] = i
                c += 1
                single = area
    if c <= 1:
        return single if c == 1 else 0.0
    picked = picked[:c]
    boxes = _bounds(vertices, offsets, picked)
    # Polygons inside another one add nothing; polygons meeting no other add their area
    # (checked pairwise, so only for a few polygons; the slabs are exact for any).
    keep = np.ones(c, dtype=np.bool_)
    for a in range(c if c <= FEW else 0):
        for b in range(c):
            if a != b and keep[b] and _contains(vertices, offsets, picked, boxes, b, a):
                keep[a] = False
                break
    alone = 0.0
    for a in range(c if c <= FEW else 0):
        if not keep[a]:
            continue
        touching = False
        for b in range(c):
            if a != b and keep[b] and _boxes_meet(boxes, a, b):
                touching = True
                break
        if not touching:
            keep[a] = False
            alone += _area(vertices[offsets[picked[a]] : offsets[picked[a] + 1]])
    if not keep.any():
        return alone
    picked, boxes = picked[keep], boxes[keep]
    c = len(picked)
    order = np.argsort(boxes[:, 0])
    corners = 0
    for slot in range(c):
        corners += offsets[picked[slot] + 1] - offsets[picked[slot]]
    found = _crossings(vertices, offsets, picked, boxes, order, np.empty(0))
    xs = np.empty(corners + found)
    _crossings(vertices, offsets, picked, boxes, order, xs[corners:])
    at = 0
    for slot in range(c):
        for v in range(offsets[picked[slot]], offsets[picked[slot] + 1]):
            xs[at] = vertices[v, 0]
            at += 1
    xs.sort()
    active = np.empty(c, dtype=np.int64)
    n_active, entering = 0, 0
    lows, highs = np.empty(c), np.empty(c)
    total = 0.0
    for s in range(len(xs) - 1):
        x0, x1 = xs[s], xs[s + 1]
        if x1 <= x0:
            continue
        x = 0.5 * (x0 + x1)
        while entering < c and boxes[order[entering], 0] < x:
            active[n_active] = order[entering]
            n_active += 1
            entering += 1
        kept, spans = 0, 0
        for a in range(n_active):
            slot = active[a]
            if boxes[slot, 1] <= x:
                continue  # passed: drop it
            active[kept] = slot
            kept += 1
            low, high = _span_at(vertices, offsets[picked[slot]], offsets[picked[slot] + 1], x)
            if high > low:  # insert sorted by low
                j = spans
                while j > 0 and lows[j - 1] > low:
                    lows[j], highs[j] = lows[j - 1], highs[j - 1]
                    j -= 1
                lows[j], highs[j] = low, high
                spans += 1
        n_active = kept
        if spans == 0:
            continue
        length, top, bottom = 0.0, highs[0], lows[0]
        for j in range(1, spans):
            if lows[j] > top:
                length += top - bottom
                bottom, top = lows[j], highs[j]
            elif highs[j] > top:
                top = highs[j]
        length += top - bottom
        total += (x1 - x0) * length
    return total + alone


@compiled
def hulls_and_overlaps(
    points: Array, offsets: Array, clip: Array
) -> tuple[Array, Array, Array, Array, Array]:
    """:func:`convex_hulls` of the point groups, each hull clipped by the convex
    counter-clockwise ``clip`` (m, 2), and the clipped areas: (hull vertices, offsets,
    clipped vertices, offsets, (k,) areas)."""
    vertices, hull_offsets = convex_hulls(points, offsets)
    clipped, clipped_offsets = clip_polygons(vertices, hull_offsets, clip)
    return vertices, hull_offsets, clipped, clipped_offsets, polygon_areas(clipped, clipped_offsets)


@compiled
def clutter_areas(
    vertices: Array, offsets: Array, overlaps: Array, overlap_offsets: Array,
    surround: Array, clutters: Array, behind: Array,
) -> tuple[float, float, Array]:  # fmt: skip
    """Areas of the union of the ``behind`` ((k,) bool) overlaps, and of the union of
    the ``clutters`` polygons within the ring ``surround`` minus the task (whose
    overlaps are ``overlaps``; the task lies inside ``surround``), and (k,) which
    clutter polygons cover some area of ``surround``."""
    inside, inside_offsets = clip_polygons(vertices, offsets, surround)
    near = clutters & (polygon_areas(inside, inside_offsets) > 0)
    behind_area = union_area(overlaps, overlap_offsets, behind)
    around = union_area(inside, inside_offsets, near) - union_area(overlaps, overlap_offsets, near)
    return behind_area, max(around, 0.0), near


@compiled
def image_areas(
    outlines: Array, outline_offsets: Array, overlaps: Array, overlap_offsets: Array,
    part_offsets: Array, surround: Array, surround_offsets: Array, in_front: Array,
    clutters: Array, overlap_area: Array,
) -> tuple[Array, Array, Array, Array]:  # fmt: skip
    """For n views whose parts are grouped by ``part_offsets`` (n + 1,): (n,) the union
    area of each view's ``in_front`` overlaps, and :func:`clutter_areas`'s (n,) behind
    and (n,) around areas and (parts,) near flags, the touching parts
    (``overlap_area`` > 0) not in front being behind."""
    n = len(part_offsets) - 1
    covered, behind, around = np.zeros(n), np.zeros(n), np.zeros(n)
    near = np.zeros(part_offsets[n], dtype=np.bool_)
    for c in range(n):
        a, b = part_offsets[c], part_offsets[c + 1]
        if b == a:
            continue
        vertices = outlines[outline_offsets[a] : outline_offsets[b]]
        offsets = outline_offsets[a : b + 1] - outline_offsets[a]
        clipped = overlaps[overlap_offsets[a] : overlap_offsets[b]]
        clipped_offsets = overlap_offsets[a : b + 1] - overlap_offsets[a]
        front = in_front[a:b]
        covered[c] = union_area(clipped, clipped_offsets, front)
        touching = (overlap_area[a:b] > 0) & clutters[a:b]
        behind[c], around[c], near[a:b] = clutter_areas(
            vertices, offsets, clipped, clipped_offsets,
            surround[surround_offsets[c] : surround_offsets[c + 1]], clutters[a:b],
            touching & ~front,
        )  # fmt: skip
    return covered, behind, around, near


class ConvexPolygons:
    """k convex image polygons (pixels) stored flat (module docstring).

    vertices : (N, 2) counter-clockwise per polygon. offsets : (k + 1,) int.
    """

    def __init__(self, vertices: Array, offsets: Array):
        self.vertices = vertices
        self.offsets = offsets

    @classmethod
    def empty(cls) -> ConvexPolygons:
        """No polygons."""
        return cls(np.empty((0, 2)), np.zeros(1, dtype=np.int64))

    @classmethod
    def of(cls, polygons: list[Array]) -> ConvexPolygons:
        """From a list of (n_i, 2) counter-clockwise convex polygons."""
        sizes = [len(p) for p in polygons]
        offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        vertices = np.concatenate(polygons) if polygons else np.empty((0, 2))
        return cls(np.asarray(vertices, dtype=float).reshape(-1, 2), offsets)

    def __len__(self) -> int:
        return len(self.offsets) - 1

    def __getitem__(self, index: int) -> Array:
        """(n, 2) vertices of polygon ``index``."""
        return self.vertices[self.offsets[index] : self.offsets[index + 1]]

    def range(self, start: int, stop: int) -> ConvexPolygons:
        """The polygons ``start`` to ``stop - 1`` (views of the vertices)."""
        first = self.offsets[start]
        return ConvexPolygons(
            self.vertices[first : self.offsets[stop]], self.offsets[start : stop + 1] - first
        )

    def select(self, chosen: Array) -> ConvexPolygons:
        """The polygons ``chosen`` ((k,) bool or indices), in order."""
        picked = np.arange(len(self))[chosen]
        sizes = np.diff(self.offsets)[picked]
        offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        rows = np.repeat(self.offsets[picked] - offsets[:-1], sizes) + np.arange(offsets[-1])
        return ConvexPolygons(self.vertices[rows], offsets)

    def concat(self, other: ConvexPolygons) -> ConvexPolygons:
        """``self``'s polygons, then ``other``'s."""
        offsets = np.concatenate([self.offsets, other.offsets[1:] + len(self.vertices)])
        return ConvexPolygons(np.concatenate([self.vertices, other.vertices]), offsets)

    def clipped(self, clip: Array) -> ConvexPolygons:
        """Each polygon intersected with the convex counter-clockwise ``clip`` (m, 2)."""
        if len(clip) < 3:
            return ConvexPolygons(np.empty((0, 2)), np.zeros(len(self) + 1, dtype=np.int64))
        return ConvexPolygons(*clip_polygons(self.vertices, self.offsets, clip))

    def areas(self) -> Array:
        """(k,) areas (pixels^2)."""
        return polygon_areas(self.vertices, self.offsets)

    def union_area(self, chosen: Array) -> float:
        """Exact area of the union of the polygons ``chosen`` ((k,) bool)."""
        return float(union_area(self.vertices, self.offsets, np.asarray(chosen, dtype=bool)))

    def geometries(self) -> Array:
        """(k,) shapely polygons (empty ones for degenerate polygons), for drawing."""
        shapes = np.full(len(self), shapely.Polygon(), dtype=object)
        full = np.flatnonzero(np.diff(self.offsets) >= 3)
        for index in full:
            shapes[index] = shapely.Polygon(self[int(index)])
        return shapes


class PolygonUnion:
    """The union of some convex image polygons (pixels): its area is exact and already
    known, its shapely geometry (for drawing and JSON) is built on first use.

    pieces : the polygons, or one (m, 2) convex outline; chosen : (k,) bool, the pieces
    that make the union (default all); area : the union's area (pixels^2).
    Other attributes (``bounds``, ``is_empty``, ``difference`` ...) are the geometry's.
    """

    def __init__(self, pieces: ConvexPolygons | Array, area: float, chosen: Array | None = None):
        self._pieces, self._chosen = pieces, chosen
        self.area = area

    @cached_property
    def geometry(self) -> shapely.Geometry:
        """The union as one shapely geometry (an empty polygon for no pieces)."""
        pieces = self._pieces
        if not isinstance(pieces, ConvexPolygons):
            pieces = ConvexPolygons.of([pieces])
        if self._chosen is not None:
            pieces = pieces.select(self._chosen)
        shapes = pieces.geometries()
        if len(shapes) == 0:
            return shapely.Polygon()
        return shapes[0] if len(shapes) == 1 else shapely.union_all(shapes)

    @property
    def __geo_interface__(self) -> dict[str, Any]:
        return cast(dict[str, Any], self.geometry.__geo_interface__)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__") or name in ("_pieces", "_chosen"):
            raise AttributeError(name)
        return getattr(self.geometry, name)
