"""The catalogue lists built-in drivers and spaces from source, as importing them would."""

from __future__ import annotations

import importlib

import pytest

from viewplan import catalogue
from viewplan.optimize import get_method, methods
from viewplan.spaces import get_space, space_names


def _first_docstring_line(cls: type) -> str:
    return (cls.__doc__ or "").strip().splitlines()[0].strip()


def test_builtin_spaces_are_the_registered_ones_with_their_docstrings():
    listed = catalogue.builtin_spaces()
    assert list(listed) == space_names()
    assert listed == {name: _first_docstring_line(get_space(name)) for name in space_names()}


def test_builtin_drivers_are_registered_with_the_summaries_of_their_classes():
    assert set(catalogue.builtin_drivers()) <= set(methods())
    for name in catalogue.builtin_drivers():
        assert catalogue.driver_summary(name) == _first_docstring_line(get_method(name))


@pytest.mark.parametrize(
    "module", ["viewplan", "viewplan.spaces", "viewplan.optimize", "viewplan.optimize.tree"]
)
def test_source_is_the_file_the_import_system_loads(module):
    assert str(catalogue._source(module)) == importlib.import_module(module).__file__


def test_unknown_modules_and_classes_have_no_summary():
    assert catalogue._source("viewplan.no_such_module") is None
    assert catalogue.class_summary("viewplan.spaces", "NoSuchClass") == ""
    assert catalogue.first_line("  \n  Two words.\n more") == "Two words."
    assert catalogue.first_line(None) == ""
