"""The view tests by name, in cascade order: declared here, once.

:data:`CASCADE` lists every view test cheapest first (the order the evaluator asks
them, paper section 4). A name is also its module: ``viewplan.evaluation.<name>``
defines the test class and registers it with ``@register("<name>")``. Adding a test is
one new module (a :class:`~viewplan.evaluation.base.ViewTest` subclass with that
decorator), its name in :data:`CASCADE` where its cost puts it, and its paragraph in
docs/scene-format.md; the evaluator, the scene's weight check, the CLI tables and the
contract tests read this registry.

This module imports nothing heavy (the scene model checks weight names against it).
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING

from viewplan.errors import ViewplanValueError
from viewplan.registry import Registry

if TYPE_CHECKING:
    from viewplan.evaluation.base import ViewTest

CASCADE: tuple[str, ...] = (
    "kinematics",
    "workspace",
    "focus",
    "resolution",
    "axis_offset",
    "task_view",
    "visibility",
    "occlusion",
    "clutter",
    "coverage",
    "collision",
)
"""Every view test's name, in the order the evaluator runs them (cheapest first)."""

_TESTS: Registry[type] = Registry("view test")


def register(name: str):
    """Class decorator adding a view test as ``name`` (which must be in
    :data:`CASCADE`); refuses name collisions."""
    check_test_name(name)
    return _TESTS.register(name)


def check_test_name(name: str) -> str:
    """``name`` if it is a view test; else ViewplanValueError listing them in order."""
    if name not in CASCADE:
        raise ViewplanValueError(f"unknown view test {name!r}; known: {', '.join(CASCADE)}")
    return name


def view_test(name: str) -> type[ViewTest]:
    """The view-test class registered as ``name`` (its module imported on first use)."""
    check_test_name(name)
    import_module(f"viewplan.evaluation.{name}")
    return _TESTS.get(name)


def view_tests() -> list[type[ViewTest]]:
    """Every view-test class, in :data:`CASCADE` order."""
    return [view_test(name) for name in CASCADE]
