"""The pictures: geometry drawn where the camera model puts it, files written whole."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
import trimesh
from matplotlib.backends.backend_agg import FigureCanvasAgg

import viewplan
from viewplan.evaluation.evaluator import Evaluator
from viewplan.geometry.transforms import look_at
from viewplan.render.colours import COLOURS
from viewplan.render.convergence import FLOOR, render_convergence
from viewplan.render.figures import PAD, crop_margin, new_figure, polygon_patch, save_figure
from viewplan.render.outputs import scene_robots, task_world_vertices
from viewplan.render.predicted import draw_predicted, render_predicted
from viewplan.render.scene_view import _shaded_faces, frustum_segments, render_scene
from viewplan.render.solids import scene_solids
from viewplan.scene.io import scene_from_dict

TASK_CENTRE = np.array([0.3, -0.2, 0.08])


@pytest.fixture(scope="module")
def demo():
    return viewplan.demo_scene()


def full_evaluation(scene, eye):
    return Evaluator(scene).evaluate(look_at(np.asarray(eye, float), TASK_CENTRE), full=True)


def hand_projection(scene, cam2world, points):
    """Pixels of world points by the pinhole formula u = fx X/Z + cx, v = fy Y/Z + cy."""
    rotation, centre = cam2world[:3, :3], cam2world[:3, 3]
    camera = (points - centre) @ rotation  # world -> camera: R^T (p - c)
    k = scene.camera.matrix()
    return np.c_[
        k[0, 0] * camera[:, 0] / camera[:, 2] + k[0, 2],
        k[1, 1] * camera[:, 1] / camera[:, 2] + k[1, 2],
    ]


def drawn(ax, edgecolor=None, hatch=None):
    patches = []
    for patch in ax.patches:
        if edgecolor is not None and not np.allclose(patch.get_edgecolor()[:3], _rgb(edgecolor)):
            continue
        if hatch is not None and patch.get_hatch() != hatch:
            continue
        patches.append(patch)
    return patches


def _rgb(colour):
    return np.array([int(colour[i : i + 2], 16) for i in (1, 3, 5)]) / 255.0


def test_task_outline_is_the_hull_of_the_hand_projected_task_corners(demo):
    evaluation = full_evaluation(demo, [0.1, -0.55, 0.6])
    figure, ax = new_figure(6, 5)
    solids = scene_solids(demo, scene_robots(demo), evaluation.joints)
    draw_predicted(ax, demo, evaluation, solids, task_world_vertices(demo))
    (outline,) = [p for p in drawn(ax, COLOURS["task"]) if p.get_linewidth() > 2]
    expected = shapely.MultiPoint(
        hand_projection(demo, evaluation.cam2world, task_world_vertices(demo))
    ).convex_hull
    outline_polygon = shapely.Polygon(outline.get_path().vertices[:-1])
    assert outline_polygon.symmetric_difference(expected).area < 1e-6 * expected.area
    assert not drawn(ax, hatch="xxx")  # this view is unoccluded: nothing hatched


def test_occluded_task_is_hatched_and_the_worst_occluder_labelled(demo):
    data = demo.model_dump(mode="json", by_alias=True, exclude_defaults=True)
    data["obstacles"].append(
        {"name": "lid", "pose": {"xyz": [0.3, -0.2, 0.175]}, "box": {"size": [0.32, 0.32, 0.01]}}
    )
    sealed = scene_from_dict(data)
    evaluation = full_evaluation(sealed, [0.1, -0.55, 0.6])
    assert evaluation.worst_occluder == "lid"
    figure = render_predicted(
        sealed,
        evaluation,
        scene_solids(sealed, scene_robots(sealed), evaluation.joints),
        task_world_vertices(sealed),
    )
    ax = figure.axes[0]
    (hatched,) = drawn(ax, COLOURS["occluded"], hatch="xxx")
    hidden = shapely.Polygon(hatched.get_path().vertices[:-1])
    task = shapely.MultiPoint(
        hand_projection(sealed, evaluation.cam2world, task_world_vertices(sealed))
    ).convex_hull
    assert hidden.area == pytest.approx(task.area, rel=1e-3)
    assert any("worst occluder: lid" in text.get_text() for text in ax.texts)
    assert "occluded 100 %" in ax.get_title()


def test_polygon_patch_keeps_holes():
    ring = shapely.box(0, 0, 4, 4).difference(shapely.box(1, 1, 3, 3))
    figure, ax = new_figure(2, 2)
    ax.add_patch(polygon_patch(ring, facecolor="red", edgecolor="none"))
    ax.set_xlim(0, 4)
    ax.set_ylim(0, 4)
    ax.set_axis_off()
    figure.subplots_adjust(0, 0, 1, 1)
    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    pixels = np.asarray(canvas.buffer_rgba())
    height, width = pixels.shape[:2]
    np.testing.assert_array_equal(pixels[height // 2, width // 2, :3], [255, 255, 255])  # hole
    np.testing.assert_array_equal(pixels[int(0.9 * height), int(0.1 * width), :3], [255, 0, 0])
    assert polygon_patch(shapely.Polygon()) is None


def test_frustum_reaches_the_image_corners_at_the_given_depth(demo):
    cam2world = look_at(np.array([0.0, -0.5, 0.7]), TASK_CENTRE)
    segments = frustum_segments(demo, cam2world, depth=0.6)
    corners = segments[:4, 1]
    depth = (corners - cam2world[:3, 3]) @ cam2world[:3, 2]
    np.testing.assert_allclose(depth, 0.6)
    width, height = demo.camera.image_size
    np.testing.assert_allclose(
        hand_projection(demo, cam2world, corners),
        [[0, 0], [width, 0], [width, height], [0, height]],
        atol=1e-9,
    )


def test_scene_view_draws_only_faces_turned_toward_the_viewer():
    box = trimesh.creation.box(extents=(0.3, 0.2, 0.1))
    triangles, colours = _shaded_faces(box, "#808080", np.array([0.0, 0.0, 1.0]))
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    assert np.all(normals[:, 2] > 0)  # the top face only
    area = 0.5 * np.linalg.norm(normals, axis=1).sum()
    assert area == pytest.approx(0.3 * 0.2)
    assert colours.shape == (len(triangles), 3)


def test_scene_view_and_files_are_written_whole(demo, tmp_path):
    evaluation = full_evaluation(demo, [0.1, -0.55, 0.6])
    solids = scene_solids(demo, scene_robots(demo), evaluation.joints)
    figure = render_scene(demo, evaluation.cam2world, solids, task_world_vertices(demo))
    assert figure.axes[0].name == "3d" and figure.axes[0].get_title()
    path = save_figure(figure, tmp_path / "scene.png")
    assert path.read_bytes()[:4] == b"\x89PNG"
    assert [p.name for p in tmp_path.iterdir()] == ["scene.png"]


def test_crop_margin_keeps_every_non_white_pixel_and_the_pad():
    pixels = np.full((40, 50, 4), 255, dtype=np.uint8)
    pixels[10, 20, :3] = 0  # two marks: the box between them is rows 10..15, columns 8..20
    pixels[15, 8, 1] = 100
    np.testing.assert_array_equal(crop_margin(pixels, 3).shape, (6 + 6, 13 + 6, 4))
    assert crop_margin(pixels, 3)[3, 15, 0] == 0  # (10, 20) moved by (-7, -5)
    assert crop_margin(pixels, 30).shape == (40, 50, 4)  # the pad stops at the edges
    blank = np.full((5, 5, 4), 255, dtype=np.uint8)
    assert crop_margin(blank, 2).shape == (5, 5, 4)


def test_save_figure_crops_to_the_drawing_in_one_draw(tmp_path, monkeypatch):
    from PIL import Image

    figure, ax = new_figure(4, 3)  # 440 x 330 pixels at 110 dpi
    ax.set_axis_off()
    square = polygon_patch(shapely.box(0.4, 0.4, 0.6, 0.6), facecolor="k", edgecolor="none")
    ax.add_patch(square)
    draws = []
    draw = type(figure).draw

    def counted(self, renderer):
        draws.append(renderer)
        return draw(self, renderer)

    monkeypatch.setattr(type(figure), "draw", counted)
    save_figure(figure, tmp_path / "box.png")
    assert len(draws) == 1
    # the axes span 0.125..0.9 x 0.11..0.88 of the figure; the square is 0.2 of each
    pad = round(PAD * 110)
    width, height = Image.open(tmp_path / "box.png").size
    assert width == pytest.approx(0.2 * 0.775 * 440 + 2 * pad, abs=2)
    assert height == pytest.approx(0.2 * 0.77 * 330 + 2 * pad, abs=2)


def test_convergence_plots_the_running_minimum_on_a_log_axis():
    values = np.array([50.0, 80.0, 3.0, 0.0, 7.0])
    seconds = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    figure = render_convergence({"run": (values, seconds)})
    by_count, by_time = figure.axes
    assert by_count.get_yscale() == "log"
    (line,) = by_count.get_lines()
    np.testing.assert_allclose(line.get_ydata(), [50.0, 50.0, 3.0, FLOOR, FLOOR])
    np.testing.assert_allclose(by_time.get_lines()[0].get_xdata(), seconds)
