"""Probabilistic recursive search over a 2^d-tree of cuboids (paper section 5)."""

from __future__ import annotations
