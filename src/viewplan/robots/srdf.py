"""The ``disable_collisions`` pairs of a MoveIt SRDF file."""

from __future__ import annotations

from pathlib import Path

from viewplan.errors import SceneError
from viewplan.robots.xml import read_xml


def disabled_pairs(path: Path, links: set[str]) -> set[frozenset[str]]:
    """Link-name pairs an SRDF's ``<disable_collisions link1= link2=/>`` entries name.

    Parameters
    ----------
    path : the SRDF file.
    links : the URDF's link names; every named link must be one of them.

    Raises
    ------
    SceneError : unreadable or malformed file, an entry without both links, or a
        link the URDF does not have (one line naming the file).
    """
    _, root = read_xml(path, "SRDF")
    pairs = set()
    for entry in root.iter("disable_collisions"):
        first, second = entry.get("link1"), entry.get("link2")
        if first is None or second is None:
            raise SceneError(
                "disable_collisions needs link1 and link2", file=str(path), field="srdf"
            )
        pair = (first, second)
        unknown = sorted(name for name in pair if name not in links)
        if unknown:
            raise SceneError(
                f"disable_collisions names link(s) {', '.join(map(repr, unknown))} that the "
                f"URDF does not have",
                file=str(path),
                field="srdf",
            )
        pairs.add(frozenset(pair))
    return pairs
