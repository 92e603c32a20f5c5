"""Resolving the mesh file names of a URDF: ``package://`` URIs, ``file://`` and paths.

``package://NAME/rest`` is looked up, in this order, in

1. the scene's ``package_dirs`` (each a package folder or a folder holding packages),
2. the folders of the ``ROS_PACKAGE_PATH`` environment variable (same rule),
3. the folders above the URDF file, nearest first.

A folder *is* package NAME when its name is NAME or its ``package.xml`` declares
``<name>NAME</name>``; a folder *holds* it when it has such a subfolder. Relative
paths resolve against the URDF's folder.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from functools import cache
from pathlib import Path

from viewplan.errors import SceneError

PACKAGE_NAME = re.compile(rb"<name>\s*([^<\s]+)\s*</name>")


@cache
def declared_name(folder: Path) -> str | None:
    """The ``<name>`` in ``folder/package.xml``, or None (no readable file, no name)."""
    try:
        text = (folder / "package.xml").read_bytes()[:65536]
    except OSError:
        return None
    match = PACKAGE_NAME.search(text)
    return match.group(1).decode("utf-8", "replace") if match else None


def is_package(folder: Path, name: str) -> bool:
    """True when ``folder`` is package ``name`` (its folder name or package.xml)."""
    return folder.is_dir() and (folder.name == name or declared_name(folder) == name)


def package_folder(name: str, search: Sequence[Path]) -> Path | None:
    """The first folder of ``search`` that is package ``name`` or holds it, or None."""
    for folder in search:
        if is_package(folder, name):
            return folder
        if is_package(folder / name, name):
            return folder / name
        if folder.is_dir():
            for child in sorted(folder.iterdir()):
                if child.is_dir() and declared_name(child) == name:
                    return child
    return None


def search_folders(urdf_path: Path, package_dirs: Sequence[Path] = ()) -> list[Path]:
    """Where ``package://`` URIs are looked up, in order (see the module docstring)."""
    ros_path = [Path(p) for p in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep) if p]
    return [*map(Path, package_dirs), *ros_path, *urdf_path.absolute().parents]


def resolve_mesh_file(uri: str, urdf_path: Path, package_dirs: Sequence[Path] = ()) -> Path:
    """The file a URDF ``<mesh filename=...>`` names.

    Raises
    ------
    SceneError : one line naming the URDF file and the URI when a ``package://``
        package is not found, or the file is missing.
    """
    if uri.startswith("package://"):
        name, _, rest = uri[len("package://") :].partition("/")
        folder = package_folder(name, search_folders(urdf_path, package_dirs)) if name else None
        if folder is None:
            raise SceneError(
                f"cannot resolve {uri!r}: package {name!r} is not in package_dirs, "
                "ROS_PACKAGE_PATH or a folder above the URDF",
                file=str(urdf_path),
                field="mesh",
            )
        path = folder / rest
    elif uri.startswith("file://"):
        path = Path(uri[len("file://") :])
    else:
        path = Path(uri)
        if not path.is_absolute():
            path = urdf_path.parent / path
    if not path.is_file():
        raise SceneError(
            f"mesh file of {uri!r} not found: {path}", file=str(urdf_path), field="mesh"
        )
    return path
