"""Imports every built-in driver module so that their ``@register`` decorators run."""

from viewplan.optimize import adapters, baselines, local, probabilistic, tree  # noqa: F401
