"""The coverage picture: a part's faces coloured by how many views of a set see them.

Faces no view sees well are red; faces seen by 1, 2, 3 or more views go from light to
dark green. Each camera is drawn as a numbered dot on its line of sight to the part's
centre, at :data:`CAMERA_DISTANCE` part sizes from it (so the part stays large).
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from viewplan.render.figures import blank_figure

#: Distance (in part bounding-box diagonals) from the part centre at which the cameras'
#: directions are marked.
CAMERA_DISTANCE = 1.0
#: Colours by count of views seeing a face: none, 1, 2, 3 or more.
COUNT_COLOURS = ("#d62728", "#c7e9c0", "#74c476", "#238b45")


def render_coverage(triangles, counts, cam2world, *, title=None, elev=35.0, azim=-60.0):
    """A new figure of the part coloured by view count; returns it.

    Parameters
    ----------
    triangles : (F, 3, 3) the part's faces in the world (m).
    counts : (F,) int, how many views see each face well.
    cam2world : (K, 4, 4) the views' poses.
    title : figure title (default: the total coverage).
    elev, azim : viewing angles of the 3D axes (degrees).
    """
    triangles = np.asarray(triangles, dtype=float)
    counts = np.asarray(counts, dtype=int)
    cam2world = np.asarray(cam2world, dtype=float).reshape(-1, 4, 4)
    figure = blank_figure(7.5, 6.5)
    ax = figure.add_subplot(1, 1, 1, projection="3d")
    colours = ListedColormap(COUNT_COLOURS).colors
    faces = Poly3DCollection(
        triangles,
        facecolors=[colours[min(c, len(colours) - 1)] for c in counts],
        edgecolors="#555555",
        linewidths=0.2,
    )
    ax.add_collection3d(faces)
    vertices = triangles.reshape(-1, 3)
    centre = (vertices.min(axis=0) + vertices.max(axis=0)) / 2
    size = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    offsets = cam2world[:, :3, 3] - centre
    lengths = np.maximum(np.linalg.norm(offsets, axis=1, keepdims=True), 1e-12)
    cameras = centre + CAMERA_DISTANCE * size * offsets / lengths
    for index, position in enumerate(cameras):
        ax.plot(*np.stack([position, centre]).T, color="#1f77b4", linewidth=0.8)
        ax.scatter(*position, color="#1f77b4", s=25)
        ax.text(*position, f" {index + 1}", color="#1f77b4", fontsize=9)
    points = np.concatenate([triangles.reshape(-1, 3), cameras])
    low, high = points.min(axis=0), points.max(axis=0)
    middle, half = (low + high) / 2, (high - low).max() / 2 + 1e-9
    ax.set(xlim=(middle[0] - half, middle[0] + half), ylim=(middle[1] - half, middle[1] + half))
    ax.set_zlim(middle[2] - half, middle[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    labels = ["seen by no view", "1 view", "2 views", "3 or more"]
    ax.legend(
        handles=[Patch(color=c, label=t) for c, t in zip(COUNT_COLOURS, labels, strict=True)],
        loc="upper left",
        fontsize=8,
    )
    areas = 0.5 * np.linalg.norm(
        np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]), axis=1
    )
    total = areas[counts > 0].sum() / areas.sum() if areas.sum() > 0 else 0.0
    ax.set_title(title or f"Coverage by {len(cameras)} view(s): {100 * total:.1f} % of the area")
    return figure
