"""Imports every built-in driver module so that their ``@register`` decorators run."""

from viewplan.optimize import baselines, probabilistic, tree  # noqa: F401
