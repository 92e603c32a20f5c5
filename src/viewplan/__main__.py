"""``python -m viewplan``: the command line."""

from viewplan.cli import main

raise SystemExit(main())
