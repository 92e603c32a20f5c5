"""A one-page, self-contained HTML report of a plan: pose, joints, breakdown, the joint
path, an orbitable 3-D view (:mod:`viewplan.render.viewer`) and the three pictures
embedded as data URIs, so the page works moved, mailed or offline."""

from __future__ import annotations

import base64
import html
from pathlib import Path

import numpy as np

from viewplan.render.viewer import viewer_html

PICTURES = (
    ("Predicted camera image", "predicted.png", "predicted camera image"),
    ("Workcell", "scene.png", "workcell with the planned camera pose"),
    ("Search convergence", "convergence.png", "convergence plot"),
)


def report_html(plan, viewer_data: dict, pictures) -> str:
    """HTML text for ``plan`` (a :class:`viewplan.plan_result.Plan`).

    Parameters
    ----------
    viewer_data : the 3-D scene (:func:`viewplan.render.viewer.viewer_data`).
    pictures : the directory holding predicted.png, scene.png, convergence.png (each
        embedded if present).
    """
    position = np.asarray(plan.cam2world)[:3, 3]
    axis = np.asarray(plan.cam2world)[:3, 2]
    joints = "unreachable" if plan.joints is None else _numbers(plan.joints, "rad")
    rows = "\n".join(
        f"<tr><td>{html.escape(name)}</td><td>{value:.4g}</td></tr>"
        for name, value in plan.breakdown.items()
    )
    path = getattr(plan, "path", None)
    path_text = (
        "not planned (plan with --require-path)"
        if path is None
        else f"{len(path.waypoints)} waypoints, {path.length:.3f} rad, {path.planner}, "
        f"{path.seconds:.2f} s, clearance kept {path.clearance * 1000:.0f} mm"
    )
    facts = [
        ("scene", f"{plan.scene_name} ({plan.scene_file or 'built in memory'})"),
        ("search", f"{plan.method} in the {plan.space} space, seed {plan.seed}"),
        ("effort", f"{plan.evaluations} evaluations in {plan.seconds:.2f} s ({plan.message})"),
        ("camera position", _numbers(position, "m")),
        ("optical axis", _numbers(axis, "")),
        ("joints", joints),
        ("joint path", path_text),
        ("feasible", "yes" if plan.feasible else "NO"),
        ("badness", f"{plan.badness:.4g}"),
        ("worst occluder", plan.worst_occluder or "none"),
    ]
    fact_rows = "\n".join(
        f"<tr><th>{html.escape(key)}</th><td>{html.escape(value)}</td></tr>" for key, value in facts
    )
    figures = "\n".join(
        f'<h2>{heading}</h2><img src="{_data_uri(Path(pictures) / name)}" alt="{alt}">'
        for heading, name, alt in PICTURES
        if (Path(pictures) / name).is_file()
    )
    title = html.escape(f"viewplan: {plan.scene_name}")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<link rel="icon" href="data:,">
<style>
body {{ font-family: sans-serif; margin: 2em; max-width: 70em; }}
table {{ border-collapse: collapse; margin-bottom: 1.5em; }}
th, td {{ border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; }}
img {{ max-width: 100%; border: 1px solid #ddd; margin: 0.5em 0; }}
</style></head><body>
<h1>{title}</h1>
<table>{fact_rows}</table>
<h2>The workcell in 3-D</h2>
{viewer_html(viewer_data)}
<h2>Why: weighted badness per view test (0 ideal, 1 marginal)</h2>
<table><tr><th>test</th><th>weighted badness</th></tr>
{rows}
<tr><th>total</th><th>{plan.badness:.4g}</th></tr></table>
{figures}
</body></html>
"""


def _data_uri(png: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(png.read_bytes()).decode("ascii")


def _numbers(values, unit: str) -> str:
    text = "(" + ", ".join(f"{v:+.3f}" for v in np.asarray(values, dtype=float)) + ")"
    return f"{text} {unit}".rstrip()
