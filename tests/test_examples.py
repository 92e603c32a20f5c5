"""Every example scene loads, and a small search plans a feasible view better than
the median of as many uniformly random candidates."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import viewplan
from viewplan.planner import plan

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: Evaluation budgets: the URDF arm's numerical IK makes its evaluations ~50x dearer.
BUDGETS = {
    "inspection_urdf.yaml": 30,
    "servoing.yaml": 120,
    "monitoring.yaml": 120,
    "path_round_wall.yaml": 60,
}


#: Examples of several tasks, coverage sets and fixed cameras: planned as view sets
#: (tests/test_view_sets.py checks what they plan), with (views, budget per view).
SET_EXAMPLES = {
    "inspection_coverage.yaml": (2, 40),
    "multi_task.yaml": (2, 40),
    "fixed_cameras.yaml": (2, 40),
}


def test_every_example_scene_is_covered():
    assert sorted(p.name for p in EXAMPLES.glob("*.yaml")) == sorted({**BUDGETS, **SET_EXAMPLES})


@pytest.mark.parametrize("name", sorted(SET_EXAMPLES))
def test_set_example_plans_feasible_views(name):
    from viewplan.view_sets import plan_views

    views, budget = SET_EXAMPLES[name]
    result = plan_views(viewplan.load_scene(EXAMPLES / name), views, max_evals=budget, rounds=0)
    assert result.feasible and len(result.views) == views


@pytest.mark.parametrize("name", sorted(BUDGETS))
def test_example_plans_a_feasible_view_better_than_random_sampling(name):
    scene = viewplan.load_scene(EXAMPLES / name)
    budget = BUDGETS[name]
    result = plan(scene, method="probabilistic", max_evals=budget, seed=0)
    assert result.feasible, result.breakdown
    random = plan(scene, method="random", max_evals=budget, seed=1, check=False)
    assert result.badness < np.median(random.history_f)
