"""Strict, safe XML reading for robot description files (URDF, SRDF)."""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from pathlib import Path

from viewplan.errors import SceneError

MAX_BYTES = 64 * 2**20
"""Largest description file read (bytes)."""


def read_xml(path: Path, kind: str) -> tuple[bytes, ElementTree.Element]:
    """The bytes and root element of the XML file ``path``.

    No recovery from syntax errors and no DTD (so no entities, no external files):
    a truncated file, an undefined entity or an entity definition is an error.

    Raises
    ------
    SceneError : missing, unreadable, empty, too large or malformed file, one line
        naming the file (``kind``, e.g. ``"URDF"``, names the file type).
    """

    def fail(message: str) -> SceneError:
        return SceneError(f"{kind} {message}", file=str(path), field=kind.lower())

    try:
        too_large = Path(path).stat().st_size > MAX_BYTES
        data = b"" if too_large else Path(path).read_bytes()
    except FileNotFoundError:
        raise fail("file not found") from None
    except OSError as error:
        raise fail(f"file cannot be read: {error.strerror or error}") from None
    if too_large:
        raise fail(f"file is larger than {MAX_BYTES // 2**20} MB")
    if not data.strip():
        raise fail("file is empty")
    if b"<!DOCTYPE" in data or b"<!ENTITY" in data:
        raise fail("file has a DOCTYPE or entity definitions (not supported)")
    try:
        root = ElementTree.fromstring(data)
    except ElementTree.ParseError as error:
        raise fail(f"file is not well-formed XML: {' '.join(str(error).split())}") from None
    return data, root
