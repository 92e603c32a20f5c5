"""The predicted camera image (the paper's Fig. 1 inset).

Every solid is drawn as its projected silhouette, filled, in painter's order (farthest
first): convex solids as their hull, other meshes (an arch, a bin) as the union of
their front faces, as the image tests see them. The task is drawn as the evaluator
judged it: its visible part filled and outlined on top, the part its occlusion test
found hidden (``occluded_polygon``) left under the solids in front, hatched red with a
dashed outline, and the part falling outside the image border hatched brown. The worst
occluder is labelled.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from matplotlib.patches import Patch

from viewplan.geometry.convexity import images_as_hull
from viewplan.geometry.projection import Z_NEAR, image_polygon, silhouette, triangle_silhouettes
from viewplan.geometry.transforms import invert, transform_points
from viewplan.render.colours import COLOURS
from viewplan.render.figures import TITLE_Y, new_figure, polygon_patch

#: Extra border (fraction of the image size) drawn around the image to show clipping.
MARGIN = 0.25


@dataclass(frozen=True)
class ImageRegion:
    """One solid's silhouette in the predicted image.

    polygon : convex silhouette (pixels).  far : depth of its farthest point (m),
    the painter's key.  colour : face colour.
    """

    name: str
    colour: str
    polygon: shapely.Polygon
    far: float


def project_solid(vertices_world, world2cam, camera_matrix, name="", colour=""):
    """:class:`ImageRegion` of a solid (its vertices (n, 3), metres), or None if unseen."""
    points_cam = transform_points(world2cam, np.asarray(vertices_world, dtype=float))
    polygon = silhouette(points_cam, camera_matrix)
    if polygon.is_empty:
        return None
    return ImageRegion(name, colour, polygon, float(points_cam[:, 2].max()))


def project_mesh(mesh, world2cam, camera_matrix, name="", colour=""):
    """:class:`ImageRegion` of a world mesh: its hull's silhouette when the evaluator
    images it so (:func:`~viewplan.geometry.convexity.images_as_hull`), else the union
    of its front faces' images (all faces if it is not closed); None if unseen."""
    if images_as_hull(mesh):
        return project_solid(mesh.vertices, world2cam, camera_matrix, name, colour)
    triangles = np.asarray(mesh.triangles, dtype=float)
    if mesh.is_watertight:
        camera_position = invert(world2cam)[:3, 3]
        toward = np.einsum("pi,pi->p", mesh.face_normals, triangles.mean(axis=1) - camera_position)
        triangles = triangles[toward < 0]
    triangles_cam = transform_points(world2cam, triangles.reshape(-1, 3)).reshape(-1, 3, 3)
    _, outlines = triangle_silhouettes(triangles_cam, camera_matrix, Z_NEAR)
    polygon = shapely.union_all(outlines.geometries()) if len(outlines) else shapely.Polygon()
    if polygon.is_empty or polygon.area <= 0:
        return None
    return ImageRegion(name, colour, polygon, float(triangles_cam[..., 2].max()))


def draw_predicted(ax, scene, evaluation, solids, task_world) -> None:
    """Draw the predicted image of ``scene`` for a full ``evaluation`` on ``ax``.

    Parameters
    ----------
    ax : matplotlib axes.
    scene : the Scene (camera intrinsics and image size).
    evaluation : an ``Evaluation`` made with ``full=True`` (its ``cam2world``, the
        occlusion test's ``occluded_polygon`` and ``worst_occluder`` are drawn).
    solids : :class:`viewplan.render.solids.Solid` list (world meshes).
    task_world : (n, 3) task region vertices in the world (metres).
    """
    camera_matrix = scene.camera.matrix()
    width, height = scene.camera.image_size
    world2cam = invert(np.asarray(evaluation.cam2world, dtype=float))
    image = image_polygon((width, height))
    task = project_solid(task_world, world2cam, camera_matrix, "task", COLOURS["task"])
    regions = [
        region
        for solid in solids
        if (region := project_mesh(solid.mesh, world2cam, camera_matrix, solid.name, solid.colour))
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
            facecolor=_shaded(region.colour, shade),
            edgecolor="#333333",
            linewidth=0.5,
        )
        if patch is not None:
            ax.add_patch(patch)

    if task is not None:
        hidden = evaluation.details.get("occlusion", {}).get("occluded_polygon")
        hidden = None if hidden is None else hidden.geometry
        visible = task.polygon if hidden is None else task.polygon.difference(hidden)
        patch = polygon_patch(
            visible.intersection(window),
            facecolor=_shaded(COLOURS["task"], 0.35),
            edgecolor=COLOURS["task"],
            linewidth=2.2,
        )
        if patch is not None:
            ax.add_patch(patch)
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
            polygon_patch(task.polygon, facecolor="none", edgecolor=COLOURS["task"], linestyle="--")
        )
    ax.add_patch(polygon_patch(image, facecolor="none", edgecolor="black", linewidth=1.5))

    if evaluation.worst_occluder:
        _label_occluder(ax, regions, evaluation.worst_occluder, window)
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


def render_predicted(scene, evaluation, solids, task_world, *, title=None):
    """A new figure holding :func:`draw_predicted`, titled with the evaluator's
    clipped and occluded fractions of the task and the total badness."""
    width, height = scene.camera.image_size
    # 1.7 in on the right for the legend beside the axes (save_figure keeps only the canvas)
    figure, ax = new_figure(9.2, 7.5 * height / width * 0.9 + 0.6)
    figure.subplots_adjust(left=0.1, right=0.76)
    draw_predicted(ax, scene, evaluation, solids, task_world)
    details = evaluation.details
    clipped = details.get("visibility", {}).get("clipped_fraction", 0.0)
    occluded = details.get("occlusion", {}).get("occluded_fraction", 0.0)
    verdict = "feasible" if evaluation.feasible else "INFEASIBLE"
    summary = (
        f"task clipped {100 * clipped:.0f} %, occluded {100 * occluded:.0f} %; "
        f"badness {evaluation.badness:.3g} ({verdict})"
    )
    ax.set_title(f"{title or 'Predicted camera image'}\n{summary}", fontsize=10, y=TITLE_Y)
    return figure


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
