"""The predicted camera image (the paper's Fig. 1 inset).

Every solid is drawn as its projected convex silhouette, filled, in painter's order
(farthest first). The task silhouette is outlined on top; the part of it hidden by
solids nearer the camera than the task is hatched red, and the part falling outside
the image border is hatched brown. The worst occluder is labelled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from matplotlib.patches import Patch

from viewplan.geometry.projection import image_polygon, silhouette
from viewplan.geometry.transforms import invert, transform_points
from viewplan.render.figures import COLOURS, new_figure, polygon_patch

#: Extra border (fraction of the image size) drawn around the image to show clipping.
MARGIN = 0.25


@dataclass(frozen=True)
class ImageRegion:
    """One solid's silhouette in the predicted image.

    polygon : convex silhouette (pixels).  far : depth of its farthest point (m),
    the painter's key.  mean : mean vertex depth (m), compared with the task's to
    decide in front / behind.
    """

    name: str
    group: str
    polygon: shapely.Polygon
    far: float
    mean: float


def project_solid(vertices_world, world2cam, camera_matrix, name="", group=""):
    """:class:`ImageRegion` of a solid (its vertices (n, 3), metres), or None if unseen."""
    points_cam = transform_points(world2cam, np.asarray(vertices_world, dtype=float))
    polygon = silhouette(points_cam, camera_matrix)
    if polygon.is_empty:
        return None
    depth = points_cam[:, 2]
    return ImageRegion(name, group, polygon, float(depth.max()), float(depth.mean()))


def draw_predicted(ax, scene, cam2world, solids, task_world, *, worst_occluder=None) -> dict:
    """Draw the predicted image of ``scene`` from ``cam2world`` on ``ax``.

    Parameters
    ----------
    ax : matplotlib axes.
    scene : the Scene (camera intrinsics and image size).
    cam2world : (4, 4) camera pose.
    solids : :class:`viewplan.render.solids.Solid` list (world meshes).
    task_world : (n, 3) task region vertices in the world (metres).
    worst_occluder : name to label, e.g. the evaluation's ``worst_occluder``.

    Returns
    -------
    dict with the task's ``visible``, ``occluded`` and ``clipped`` fractions of its
    silhouette area (0..1) as drawn.
    """
    camera_matrix = scene.camera.matrix()
    width, height = scene.camera.image_size
    world2cam = invert(np.asarray(cam2world, dtype=float))
    image = image_polygon((width, height))
    task = project_solid(task_world, world2cam, camera_matrix, "task", "task")
    regions = [
        region
        for solid in solids
        if (
            region := project_solid(
                solid.mesh.vertices, world2cam, camera_matrix, solid.name, solid.group
            )
        )
        is not None
    ]
    regions.sort(key=lambda region: -region.far)

    mx, my = MARGIN * width, MARGIN * height
    window = shapely.box(-mx, -my, width + mx, height + my)
    ax.add_patch(polygon_patch(window.difference(image), facecolor="#eeeeee", edgecolor="none"))
    ax.add_patch(polygon_patch(image, facecolor="#fbfbf7", edgecolor="none"))
    for region in regions:
        shade = 0.35 + 0.65 * _depth_shade(region.far, regions)
        patch = polygon_patch(
            region.polygon.intersection(window),
            facecolor=_shaded(COLOURS[region.group], shade),
            edgecolor="#333333",
            linewidth=0.5,
        )
        if patch is not None:
            ax.add_patch(patch)

    fractions = {"visible": 0.0, "occluded": 0.0, "clipped": 0.0}
    if task is not None:
        in_front = [r.polygon for r in regions if r.mean < task.mean]
        hidden = task.polygon.intersection(shapely.union_all(in_front)) if in_front else None
        clipped = task.polygon.difference(image)
        for geometry, colour, hatch in (
            (hidden, COLOURS["occluded"], "xxx"),
            (clipped, COLOURS["clipped"], "///"),
        ):
            if geometry is not None and not geometry.is_empty:
                patch = polygon_patch(
                    geometry.intersection(window),
                    facecolor="none",
                    edgecolor=colour,
                    hatch=hatch,
                    linewidth=0.0,
                )
                if patch is not None:
                    ax.add_patch(patch)
        ax.add_patch(
            polygon_patch(task.polygon, facecolor="none", edgecolor=COLOURS["task"], linewidth=2.2)
        )
        area = task.polygon.area
        if area > 0:
            fractions["occluded"] = 0.0 if hidden is None else hidden.area / area
            fractions["clipped"] = clipped.area / area
            visible = task.polygon.intersection(image)
            if hidden is not None:
                visible = visible.difference(hidden)
            fractions["visible"] = visible.area / area
    ax.add_patch(polygon_patch(image, facecolor="none", edgecolor="black", linewidth=1.5))

    if worst_occluder:
        _label_occluder(ax, regions, worst_occluder, window)
    ax.set_xlim(-mx, width + mx)
    ax.set_ylim(height + my, -my)  # image v axis points down
    ax.set_aspect("equal")
    ax.set_xlabel("u (pixels)")
    ax.set_ylabel("v (pixels)")
    ax.legend(
        handles=_legend_handles(),
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=8,
        frameon=False,
    )
    return fractions


def render_predicted(scene, cam2world, solids, task_world, *, worst_occluder=None, title=None):
    """A new figure holding :func:`draw_predicted`; returns ``(figure, fractions)``."""
    width, height = scene.camera.image_size
    figure, ax = new_figure(7.5, 7.5 * height / width * 0.9 + 0.6)
    fractions = draw_predicted(
        ax, scene, cam2world, solids, task_world, worst_occluder=worst_occluder
    )
    summary = (
        f"task visible {100 * fractions['visible']:.0f} %, occluded "
        f"{100 * fractions['occluded']:.0f} %, clipped {100 * fractions['clipped']:.0f} %"
    )
    ax.set_title(f"{title or 'Predicted camera image'}\n{summary}", fontsize=10)
    return figure, fractions


def _depth_shade(far: float, regions) -> float:
    depths = [r.far for r in regions]
    span = max(depths) - min(depths)
    return 1.0 - (far - min(depths)) / span if span > 0 else 1.0


def _shaded(colour: str, shade: float) -> tuple[float, float, float]:
    rgb = np.array([int(colour[i : i + 2], 16) for i in (1, 3, 5)]) / 255.0
    return tuple(np.clip(1.0 - (1.0 - rgb) * shade, 0.0, 1.0))


def _label_occluder(ax, regions, name: str, window) -> None:
    # Evaluator names robot shapes "<robot>.link<i>.<shape index>"; ours "<robot>.link<i>".
    matching = [
        r.polygon
        for r in regions
        if r.name == name or r.name.startswith(f"{name}.") or name.startswith(f"{r.name}.")
    ]
    if not matching:
        return
    shape = shapely.union_all(matching).intersection(window)
    if shape.is_empty:
        return
    point = shape.representative_point()
    ax.annotate(
        f"worst occluder: {name}",
        xy=(point.x, point.y),
        xytext=(0.5, 0.04),
        textcoords="axes fraction",
        ha="center",
        fontsize=9,
        color=COLOURS["occluded"],
        arrowprops={"arrowstyle": "->", "color": COLOURS["occluded"]},
        bbox={"boxstyle": "round", "facecolor": "white", "edgecolor": COLOURS["occluded"]},
    )


def _legend_handles() -> list[Patch]:
    return [
        Patch(facecolor=COLOURS["obstacle"], edgecolor="#333333", label="obstacle"),
        Patch(facecolor=COLOURS["camera robot"], edgecolor="#333333", label="camera robot"),
        Patch(facecolor=COLOURS["robot"], edgecolor="#333333", label="other robot"),
        Patch(facecolor="none", edgecolor=COLOURS["task"], linewidth=2, label="task outline"),
        Patch(facecolor="none", edgecolor=COLOURS["occluded"], hatch="xxx", label="task occluded"),
        Patch(
            facecolor="none", edgecolor=COLOURS["clipped"], hatch="///", label="task outside image"
        ),
        Patch(facecolor="#eeeeee", edgecolor="black", label="outside image border"),
    ]
