"""The built-in search drivers and search spaces, listed without importing them.

``viewplan methods`` prints every name with the first line of its class's docstring.
Importing the classes would load numpy (and a driver's back-end, e.g. ``cma``), which
costs more CPU than the rest of the command; so the names and docstrings are read
from the modules' source with :mod:`ast` (this module imports only the standard
library). The drivers are declared here, ``name -> (module:class, optional package)``;
the spaces are the classes :mod:`viewplan.spaces` decorates with
``@register_space("name")``.
"""

from __future__ import annotations

import ast
import functools
import importlib.util
from pathlib import Path

# Built-in drivers, name -> (module:class, optional package it needs). Declared once
# here; a module is imported the first time one of its drivers is asked for
# (:func:`viewplan.optimize.get_method`).
BUILTIN_DRIVERS: dict[str, tuple[str, str | None]] = {
    "annealing": ("viewplan.optimize.baselines:SimulatedAnnealing", None),
    "bfgs": ("viewplan.optimize.quasi_newton:QuasiNewton", None),
    "cma": ("viewplan.optimize.adapters:CMAES", "cma"),
    "gradient": ("viewplan.optimize.local:GradientDescent", None),
    "neldermead": ("viewplan.optimize.local:NelderMead", None),
    "probabilistic": ("viewplan.optimize.probabilistic:DelaunaySearch", None),
    "random": ("viewplan.optimize.baselines:RandomSearch", None),
    "scipy-da": ("viewplan.optimize.adapters:ScipyDualAnnealing", None),
    "scipy-de": ("viewplan.optimize.adapters:ScipyDifferentialEvolution", None),
    "scipy-direct": ("viewplan.optimize.adapters:ScipyDirect", None),
    "sobol": ("viewplan.optimize.baselines:SobolSearch", None),
    "tree": ("viewplan.optimize.tree:TreeSearch", None),
}

SPACES_MODULE = "viewplan.spaces"
SPACE_DECORATOR = "register_space"


def driver_available(name: str) -> bool:
    """Whether built-in driver ``name``'s optional package is installed."""
    needs = BUILTIN_DRIVERS[name][1]
    return needs is None or importlib.util.find_spec(needs) is not None


def builtin_drivers() -> list[str]:
    """Names of the built-in drivers whose optional package is installed, sorted."""
    return sorted(name for name in BUILTIN_DRIVERS if driver_available(name))


def driver_summary(name: str) -> str:
    """The first docstring line of built-in driver ``name``'s class."""
    module, attribute = BUILTIN_DRIVERS[name][0].split(":")
    return class_summary(module, attribute)


def class_summary(module: str, attribute: str) -> str:
    """The first line of the docstring of class ``attribute`` defined at the top level
    of ``module``'s source ("" if there is none)."""
    for node in _classes(module):
        if node.name == attribute:
            return first_line(ast.get_docstring(node))
    return ""


def builtin_spaces() -> dict[str, str]:
    """Built-in search spaces: name -> the first docstring line of its class."""
    spaces = {}
    for node in _classes(SPACES_MODULE):
        for name in _decorated_names(node, SPACE_DECORATOR):
            spaces[name] = first_line(ast.get_docstring(node))
    return dict(sorted(spaces.items()))


def first_line(doc: str | None) -> str:
    """The first line of ``doc``, stripped ("" for none)."""
    lines = (doc or "").strip().splitlines()
    return lines[0].strip() if lines else ""


def _decorated_names(node: ast.ClassDef, decorator: str) -> list[str]:
    """The string arguments of ``@decorator("name")`` decorations of class ``node``."""
    return [
        call.args[0].value
        for call in node.decorator_list
        if isinstance(call, ast.Call)
        and isinstance(call.func, ast.Name)
        and call.func.id == decorator
        and call.args
        and isinstance(call.args[0], ast.Constant)
        and isinstance(call.args[0].value, str)
    ]


@functools.cache
def _classes(module: str) -> tuple[ast.ClassDef, ...]:
    """The top-level class definitions of ``module``'s source (not imported)."""
    source = _source(module)
    tree = ast.parse(source.read_text(encoding="utf-8") if source else "")
    return tuple(node for node in tree.body if isinstance(node, ast.ClassDef))


def _source(module: str) -> Path | None:
    """The source file of ``module`` (``a.b.c`` -> ``<a's folder>/b/c.py``), found
    without importing its parent packages (``importlib.util.find_spec`` of a submodule
    imports them: ``viewplan.optimize``'s would load numpy)."""
    top, *rest = module.split(".")
    spec = importlib.util.find_spec(top)
    if spec is None or not rest:
        return None if spec is None or spec.origin is None else Path(spec.origin)
    for folder in spec.submodule_search_locations or ():
        for path in (Path(folder, *rest).with_suffix(".py"), Path(folder, *rest, "__init__.py")):
            if path.is_file():
                return path
    return None
