"""The lines that head every committed result table: command, date, versions, commit."""

from __future__ import annotations

import datetime
import platform
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import scipy


def provenance(script: str, argv: list[str] | None) -> list[str]:
    """Markdown lines naming how, when and from which tree a table was made."""
    command = shlex.join(["python", f"benchmarks/{script}", *(argv or sys.argv[1:])])
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    try:
        commit = subprocess.run(
            ["git", "describe", "--always", "--dirty"],
            cwd=Path(__file__).parent,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = "unknown"
    return [
        f"Command: `{command}`  ",
        f"Date: {now}; commit {commit}; Python {platform.python_version()}, "
        f"numpy {np.__version__}, scipy {scipy.__version__}; 2 cores shared with other "
        "jobs (times indicative only).",
    ]
