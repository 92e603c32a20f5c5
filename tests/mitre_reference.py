"""An independent reference for the mitred outward offset of a convex polygon, built with
shapely half-planes (shared by the polygon-kernel and image-test cross-checks)."""

from __future__ import annotations

import numpy as np
import shapely

from viewplan.geometry.polygons import MITRE_LIMIT


def mitred_half_planes(corners: np.ndarray, distance: float, big: float) -> shapely.Geometry:
    """The intersection of every edge's half-plane offset outward by ``distance`` and every
    corner's half-plane cut at ``MITRE_LIMIT * distance`` along its bisector.

    corners : (m, 2) counter-clockwise convex polygon, no repeated first point.
    big : half-planes are squares of this half-extent (well beyond the polygon).
    """
    half_planes = []
    for i, start in enumerate(corners):
        end = corners[(i + 1) % len(corners)]
        along = (end - start) / np.linalg.norm(end - start)
        normal = np.array([along[1], -along[0]])
        base = start + distance * normal  # the offset edge line, kept side inward
        half_planes.append(
            shapely.Polygon(
                [base - big * along, base + big * along, base + big * (along - normal)]
                + [base - big * (along + normal)]
            )
        )
        before = (start - corners[i - 1]) / np.linalg.norm(start - corners[i - 1])
        bisector = np.array([before[1], -before[0]]) + normal
        bisector /= np.linalg.norm(bisector)
        tip = start + MITRE_LIMIT * distance * bisector
        side = np.array([-bisector[1], bisector[0]])
        half_planes.append(
            shapely.Polygon(
                [tip - big * side, tip + big * side, tip + big * (side - bisector)]
                + [tip - big * (side + bisector)]
            )
        )
    return shapely.intersection_all(half_planes)
