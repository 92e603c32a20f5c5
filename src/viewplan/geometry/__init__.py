"""Rigid transforms, camera projection and collision queries."""
