"""The workcell seen from outside: obstacles, both robots, the camera and its frustum,
the task (the paper's Fig. 1 main panel), drawn with matplotlib's 3D axes."""

from __future__ import annotations

import numpy as np
import trimesh
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

from viewplan.geometry.transforms import transform_points
from viewplan.render.colours import COLOURS
from viewplan.render.figures import blank_figure
from viewplan.render.solids import camera_body_mesh

#: Direction of the light used to shade faces (world frame, unit length).
LIGHT = np.array([0.3, -0.5, 0.81]) / np.linalg.norm([0.3, -0.5, 0.81])


def frustum_segments(scene, cam2world, depth: float) -> np.ndarray:
    """(8, 2, 3) world segments of the camera's view pyramid out to ``depth`` metres:
    four edges from the optical centre and the four sides of the far rectangle."""
    width, height = scene.camera.image_size
    pixels = np.array([[0, 0, 1], [width, 0, 1], [width, height, 1], [0, height, 1]], float)
    rays_cam = pixels @ np.linalg.inv(scene.camera.matrix()).T
    corners = transform_points(np.asarray(cam2world, dtype=float), rays_cam * depth)
    centre = np.asarray(cam2world, dtype=float)[:3, 3]
    edges = [(centre, corner) for corner in corners]
    sides = [(corners[i], corners[(i + 1) % 4]) for i in range(4)]
    return np.array(edges + sides)


#: Faces are split until no edge is longer than this (m), so that matplotlib's
#: per-face depth sort (by centroid) does not draw big table faces over small parts.
MAX_EDGE = 0.12


def view_direction(elev: float, azim: float) -> np.ndarray:
    """(3,) unit vector from the scene toward a viewer at ``elev``, ``azim`` degrees."""
    e, a = np.radians(elev), np.radians(azim)
    return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def _shaded_faces(mesh, colour: str, toward_viewer) -> tuple[np.ndarray, np.ndarray]:
    """Front-facing triangles (k, 3, 3) of ``mesh`` and their shaded RGB (k, 3)."""
    vertices, faces = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, MAX_EDGE)
    triangles = vertices[faces]
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    front = normals @ toward_viewer > 0.0
    triangles, normals = triangles[front], normals[front]
    light = np.clip(normals @ LIGHT, -1.0, 1.0)
    rgb = np.array([int(colour[i : i + 2], 16) for i in (1, 3, 5)]) / 255.0
    shade = 0.55 + 0.45 * (0.5 * (light + 1.0))
    return triangles, np.clip(rgb[None, :] * shade[:, None], 0.0, 1.0)


#: Colour of the joint path's camera track (the 3-D viewer uses the same).
PATH_COLOUR = "#7b2fbe"


def render_scene(
    scene, cam2world, solids, task_world, *, title=None, elev=30.0, azim=-115.0, path_track=None
):
    """A new figure of the workcell; returns it.

    Parameters
    ----------
    scene : the Scene.
    cam2world : (4, 4) the camera pose to show (metres).
    solids : :class:`viewplan.render.solids.Solid` list (world meshes).
    task_world : (n, 3) task vertices (metres).
    elev, azim : viewing angles of the 3D axes (degrees).
    path_track : (k, 3) camera centres along the planned joint path (m), or ``None``.
    """
    figure = blank_figure(8.0, 6.5)
    ax = figure.add_subplot(1, 1, 1, projection="3d", computed_zorder=False)
    toward_viewer = view_direction(elev, azim)
    triangles, colours = [], []
    for solid in solids:
        faces, shades = _shaded_faces(solid.mesh, solid.colour, toward_viewer)
        triangles.append(faces)
        colours.append(shades)
    body = camera_body_mesh(scene, cam2world)
    faces, shades = _shaded_faces(body, "#222222", toward_viewer)
    triangles.append(faces)
    colours.append(shades)
    ax.add_collection3d(
        Poly3DCollection(
            np.concatenate(triangles),
            facecolors=np.concatenate(colours),
            edgecolors=np.concatenate(colours),  # hides the seams between split faces
            linewidths=0.3,
            zorder=1,
        )
    )

    task_world = np.asarray(task_world, dtype=float)
    task_centre = task_world.mean(axis=0)
    distance = float(np.linalg.norm(np.asarray(cam2world)[:3, 3] - task_centre))
    ax.add_collection3d(
        Line3DCollection(
            frustum_segments(scene, cam2world, distance),
            colors="#111111",
            linewidths=0.9,
            linestyles="--",
            zorder=3,
        )
    )
    ax.add_collection3d(
        Line3DCollection(_hull_edges(task_world), colors=COLOURS["task"], linewidths=2.0, zorder=4)
    )
    ax.scatter(*np.asarray(cam2world)[:3, 3], color="black", s=25, depthshade=False, zorder=5)
    handles = []
    if path_track is not None:
        track = np.asarray(path_track, dtype=float)
        ax.plot(*track.T, color=PATH_COLOUR, linewidth=1.8, linestyle=":", zorder=6)
        ax.scatter(*track[0], color=PATH_COLOUR, s=18, depthshade=False, zorder=6)
        handles.append(
            Line2D([], [], color=PATH_COLOUR, linestyle=":", label="joint path (camera)")
        )

    everything = np.concatenate([t.reshape(-1, 3) for t in triangles] + [task_world])
    low, high = everything.min(axis=0), everything.max(axis=0)
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])
    ax.set_zlim(low[2], high[2])
    ax.set_box_aspect(tuple(np.maximum(high - low, 1e-3)))
    ax.view_init(elev=elev, azim=azim)
    # About 5 ticks per axis (default 9): less crowded, and every tick is a handful of
    # artists to build and draw (~0.03 s of the demo's CPU).
    ax.locator_params(nbins=5)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(title or f"Workcell '{scene.name}' with the planned camera pose", fontsize=11)
    ax.legend(
        handles=[
            Patch(color=COLOURS["obstacle"], label="obstacles"),
            Patch(color=COLOURS["camera robot"], label=f"camera robot ({scene.camera.robot})"),
            Patch(color=COLOURS["robot"], label="other robots"),
            Line2D([], [], color=COLOURS["task"], linewidth=2, label="task region"),
            Line2D([], [], color="#111111", linestyle="--", label="camera view pyramid"),
            *handles,
        ],
        loc="upper left",
        fontsize=8,
    )
    return figure


def _hull_edges(points: np.ndarray) -> np.ndarray:
    """(m, 2, 3) edges of the convex hull of ``points`` (n, 3), coplanar facets merged."""
    hull = trimesh.convex.convex_hull(points)
    return hull.vertices[hull.face_adjacency_edges[~_coplanar(hull)]]


def _coplanar(hull) -> np.ndarray:
    normals = hull.face_normals[hull.face_adjacency]
    return np.einsum("ij,ij->i", normals[:, 0], normals[:, 1]) > 1.0 - 1e-9
