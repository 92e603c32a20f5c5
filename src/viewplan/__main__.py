"""``python -m viewplan``: the command line."""

from viewplan.entry import run

run()
