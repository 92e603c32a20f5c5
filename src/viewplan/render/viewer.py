"""The self-contained 3-D view of a plan: workcell, robot at the planned joints, view
frustum, task and joint path, orbitable in any browser without network access.

The page carries its own renderer (``viewer.js`` beside this module: a painter's
algorithm on a 2-D canvas, no WebGL, no libraries) and the scene as JSON inside the
page (:func:`viewer_data`). Faces are split to edges of at most ``MAX_EDGE`` (as in
``scene.png``) so the per-face depth sort does not draw a big face over small parts.
"""

from __future__ import annotations

import html
import json
from importlib import resources

import numpy as np
import trimesh

from viewplan.render.colours import COLOURS
from viewplan.render.scene_view import (
    LIGHT,
    MAX_EDGE,
    PATH_COLOUR,
    _hull_edges,
    frustum_segments,
)
from viewplan.render.solids import camera_body_mesh

#: Colours of the drawn lines; the frustum's is a magenta used nowhere else, so a
#: screenshot can be checked for it.
FRUSTUM_COLOUR = "#e6007e"
CAMERA_COLOUR = "#222222"
#: Decimal places of the coordinates written into the page (0.1 mm).
DECIMALS = 4


def viewer_data(scene, solids, cam2world, task_world, path_track=None) -> dict:
    """The JSON the viewer draws.

    Parameters
    ----------
    scene : the Scene (camera intrinsics for the frustum).
    solids : :class:`~viewplan.render.solids.Solid` list (robot at the planned joints).
    cam2world : (4, 4) planned camera pose (m).
    task_world : (n, 3) task vertices (m).
    path_track : (k, 3) camera centres along the joint path (m), or ``None``.
    """
    colours = [solid.colour for solid in solids] + [CAMERA_COLOUR]
    meshes = [solid.mesh for solid in solids] + [camera_body_mesh(scene, cam2world)]
    rows_per_mesh = []
    for index, mesh in enumerate(meshes):
        vertices, faces = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, MAX_EDGE)
        corners = np.asarray(vertices, dtype=float)[np.asarray(faces)].reshape(-1, 9)
        rows = np.column_stack([np.round(corners, DECIMALS), np.full(len(corners), index)])
        rows_per_mesh.append(rows)
    triangles = np.concatenate(rows_per_mesh)
    task_world = np.asarray(task_world, dtype=float)
    distance = float(np.linalg.norm(np.asarray(cam2world)[:3, 3] - task_world.mean(axis=0)))
    lines = [
        _line(segment, FRUSTUM_COLOUR, 3.0)
        for segment in frustum_segments(scene, cam2world, distance)
    ]
    lines += [_line(edge, COLOURS["task"], 2.5) for edge in _hull_edges(task_world)]
    if path_track is not None and len(path_track) > 1:
        lines.append(_line(path_track, PATH_COLOUR, 2.5, dash=True))
    points = triangles[:, :9].reshape(-1, 3)
    low, high = points.min(axis=0), points.max(axis=0)
    return {
        "triangles": [[*map(float, row[:9]), int(row[9])] for row in triangles],
        "colours": colours,
        "lines": lines,
        "centre": np.round(0.5 * (low + high), DECIMALS).tolist(),
        "radius": float(0.5 * np.linalg.norm(high - low)),
        "light": LIGHT.tolist(),
    }


def _line(points, colour: str, width: float, dash: bool = False) -> dict:
    return {
        "points": np.round(np.asarray(points, dtype=float), DECIMALS).tolist(),
        "colour": colour,
        "width": width,
        "dash": dash,
    }


def viewer_html(data: dict, *, height: str = "34em") -> str:
    """HTML fragment: the canvas, the scene JSON and the renderer, all inline."""
    script = resources.files("viewplan.render").joinpath("viewer.js").read_text()
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    legend = " ".join(
        f'<span style="color:{colour}">&#9632; {html.escape(name)}</span>'
        for name, colour in (
            ("view frustum", FRUSTUM_COLOUR),
            ("task", COLOURS["task"]),
            ("joint path (camera centre)", PATH_COLOUR),
            ("camera robot", COLOURS["camera robot"]),
            ("other robots", COLOURS["robot"]),
        )
    )
    return f"""<div class="viewer">
<canvas id="viewplan-canvas" style="width:100%;height:{height};border:1px solid #ccc;\
cursor:grab;display:block" aria-label="3-D workcell view"></canvas>
<p class="legend">{legend}<br><small>drag: orbit &middot; shift-drag: pan &middot;
wheel: zoom &middot; double-click: reset</small></p>
<script type="application/json" id="viewplan-scene">{payload}</script>
<script>{script}</script>
</div>"""
