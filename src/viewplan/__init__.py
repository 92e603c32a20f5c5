"""viewplan: automatic camera placement for robot vision tasks.

After Triggs & Laugier, "Automatic Camera Placement for Robot Vision Tasks" (ICRA 1995).
"""

from __future__ import annotations

from viewplan.errors import SceneError, ViewplanError

__version__ = "0.1.0"

__all__ = [
    "SceneError",
    "ViewplanError",
    "__version__",
    "demo_scene",
    "load_scene",
    "plan",
    "plan_views",
]


def load_scene(path):
    """Load and validate a scene YAML file; raises SceneError naming file and field."""
    from viewplan.scene.io import load_scene as _load

    return _load(path)


def demo_scene():
    """The built-in demo workcell (the paper's Fig. 1)."""
    from viewplan.scene.io import demo_scene as _demo

    return _demo()


def plan(scene, *, views=None, coverage=None, **options):
    """Plan a camera pose for ``scene`` (:func:`viewplan.planner.plan`), or, as
    ``viewplan plan`` does, a view set (:func:`viewplan.view_sets.plan_views`, returning
    a ``ViewSet``) when ``views`` or ``coverage`` is given or the scene has several
    tasks."""
    if views is not None or coverage is not None or len(scene.task_list()) > 1:
        return plan_views(scene, views, coverage=coverage, **options)
    from viewplan.planner import plan as _plan

    return _plan(scene, **options)


def plan_views(scene, views=None, **options):
    """Plan a set of views (several tasks, coverage, camera networks); see
    :func:`viewplan.view_sets.plan_views`."""
    from viewplan.view_sets import plan_views as _plan_views

    return _plan_views(scene, views, **options)
