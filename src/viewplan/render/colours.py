"""Colours of the pictures (no matplotlib import: the evaluator imports solids)."""

#: Face colours of the drawn groups (obstacles, camera robot, other robots, task).
COLOURS = {
    "obstacle": "#9aa3ad",
    "camera robot": "#e08a2c",
    "robot": "#4f7fc0",
    "task": "#2e9e4f",
    "occluded": "#d62728",
    "clipped": "#8c564b",
}

#: Obstacle colours, one per name prefix (``right_box.wall_+x`` -> ``right_box``), in
#: order of first appearance; robots use :data:`viewplan.render.figures.COLOURS`.
OBSTACLE_PALETTE = ("#c8c8c4", "#a9825a", "#8fa3b8", "#b9a650", "#9c8fb5", "#7fa88a")
