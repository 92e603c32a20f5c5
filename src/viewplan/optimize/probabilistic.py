"""Probabilistic recursive search over a Delaunay triangulation (paper section 5)."""

from __future__ import annotations
