"""A one-page HTML report of a plan: pose, joints, breakdown and the three pictures
(referenced by relative path, so the page sits beside them in the output directory)."""

from __future__ import annotations

import html

import numpy as np


def report_html(plan) -> str:
    """HTML text for ``plan`` (a :class:`viewplan.planner.Plan`)."""
    position = np.asarray(plan.cam2world)[:3, 3]
    axis = np.asarray(plan.cam2world)[:3, 2]
    joints = "unreachable" if plan.joints is None else _numbers(plan.joints, "rad")
    rows = "\n".join(
        f"<tr><td>{html.escape(name)}</td><td>{value:.4g}</td></tr>"
        for name, value in plan.breakdown.items()
    )
    facts = [
        ("scene", f"{plan.scene_name} ({plan.scene_file or 'built in memory'})"),
        ("search", f"{plan.method} in the {plan.space} space, seed {plan.seed}"),
        ("effort", f"{plan.evaluations} evaluations in {plan.seconds:.2f} s ({plan.message})"),
        ("camera position", _numbers(position, "m")),
        ("optical axis", _numbers(axis, "")),
        ("joints", joints),
        ("feasible", "yes" if plan.feasible else "NO"),
        ("badness", f"{plan.badness:.4g}"),
        ("worst occluder", plan.worst_occluder or "none"),
    ]
    fact_rows = "\n".join(
        f"<tr><th>{html.escape(key)}</th><td>{html.escape(value)}</td></tr>" for key, value in facts
    )
    title = html.escape(f"viewplan: {plan.scene_name}")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; max-width: 70em; }}
table {{ border-collapse: collapse; margin-bottom: 1.5em; }}
th, td {{ border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; }}
img {{ max-width: 100%; border: 1px solid #ddd; margin: 0.5em 0; }}
</style></head><body>
<h1>{title}</h1>
<table>{fact_rows}</table>
<h2>Why: weighted badness per view test (0 ideal, 1 marginal)</h2>
<table><tr><th>test</th><th>weighted badness</th></tr>
{rows}
<tr><th>total</th><th>{plan.badness:.4g}</th></tr></table>
<h2>Predicted camera image</h2><img src="predicted.png" alt="predicted camera image">
<h2>Workcell</h2><img src="scene.png" alt="workcell with the planned camera pose">
<h2>Search convergence</h2><img src="convergence.png" alt="convergence plot">
</body></html>
"""


def _numbers(values, unit: str) -> str:
    text = "(" + ", ".join(f"{v:+.3f}" for v in np.asarray(values, dtype=float)) + ")"
    return f"{text} {unit}".rstrip()
