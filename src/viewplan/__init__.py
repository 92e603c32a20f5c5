"""viewplan: automatic camera placement for robot vision tasks.

After Triggs & Laugier, "Automatic Camera Placement for Robot Vision Tasks" (ICRA 1995).
"""

from __future__ import annotations

from viewplan.errors import SceneError, ViewplanError

__version__ = "0.1.0"

__all__ = ["SceneError", "ViewplanError", "__version__", "demo_scene", "load_scene", "plan"]


def load_scene(path):
    """Load and validate a scene YAML file; raises SceneError naming file and field."""
    from viewplan.scene.io import load_scene as _load

    return _load(path)


def demo_scene():
    """The built-in demo workcell (the paper's Fig. 1)."""
    from viewplan.scene.io import demo_scene as _demo

    return _demo()


def plan(scene, **options):
    """Plan a camera pose for ``scene``; see :func:`viewplan.planner.plan`."""
    from viewplan.planner import plan as _plan

    return _plan(scene, **options)
