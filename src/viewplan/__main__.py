"""``python -m viewplan``: the command line."""

from viewplan.entry import main

raise SystemExit(main())
