"""One error root for the package.

Every error a user can cause derives from :class:`ViewplanError`; the CLI turns
these into one line on stderr and exit status 2. Anything else is a bug.
"""

from __future__ import annotations


class ViewplanError(Exception):
    """Root of every error viewplan raises on purpose."""


class ViewplanValueError(ViewplanError, ValueError):
    """A bad argument value (unknown method, bad bounds, bad option)."""


class SceneError(ViewplanError, ValueError):
    """A scene file or scene model is invalid.

    Parameters
    ----------
    message : what is wrong, in one line.
    file : the scene file (or ``None`` for a scene built in memory).
    field : dotted path of the offending field, e.g. ``robots.0.base.xyz``.
    """

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None):
        self.message = message
        self.file = file
        self.field = field
        super().__init__(str(self))

    def __str__(self) -> str:
        where = ": ".join(part for part in (self.file, self.field) if part)
        return f"{where}: {self.message}" if where else self.message


class ViewplanNotImplementedError(ViewplanError, NotImplementedError):
    """An operation this component does not support (e.g. ``ask`` on a driver that only
    runs to completion)."""


class OutputError(ViewplanError, OSError):
    """The output folder (``--out``) is refused or cannot be written; the message names
    the folder as given, never the hidden staging folder beside it."""
