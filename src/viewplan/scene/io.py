"""Scene files: load (YAML -> validated :class:`Scene`), dump, JSON Schema.

Every user error becomes one :class:`~viewplan.errors.SceneError` line naming the file
and the dotted field path (``robots.1.base.xyz``); pydantic and YAML errors never
escape raw. An unknown key names the allowed keys and the likeliest one meant. Files
named in the scene (URDF, meshes) are checked at load time against the scene file's
directory.
"""

from __future__ import annotations

import difflib
import os
import reprlib
import stat
import typing
from collections.abc import Hashable, Mapping
from importlib.resources import as_file, files
from pathlib import Path

import yaml
from pydantic import BaseModel, ValidationError

from viewplan.errors import SceneError
from viewplan.scene.model import MAX_COORDINATE, FieldError, MeshShape, Scene

_short = reprlib.Repr()  # keyword arguments need Python 3.12
_short.maxstring = _short.maxother = 40
_short.maxlist = 6


def load_scene(path: str | Path) -> Scene:
    """Read and validate the YAML scene file at ``path``.

    Raises
    ------
    SceneError
        For a missing, unreadable, empty or malformed file, any invalid field, or a
        URDF/mesh file it names that is missing or unreadable.
    """
    file = str(path)
    path = Path(path).expanduser()
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise SceneError("file not found", file=file) from None
    except OSError as exc:
        raise SceneError(f"cannot read file: {exc.strerror or exc}", file=file) from None
    if stat.S_ISDIR(mode):
        raise SceneError("is a directory, expected a YAML scene file", file=file)
    if not stat.S_ISREG(mode):
        # A FIFO would block, /dev/zero or /dev/urandom never end.
        raise SceneError("is not a regular file, expected a YAML scene file", file=file)
    limit = max_scene_bytes()
    try:
        with path.open("rb") as stream:
            raw = stream.read(limit + 1)
    except OSError as exc:
        raise SceneError(f"cannot read file: {exc.strerror or exc}", file=file) from None
    if len(raw) > limit:
        raise SceneError(
            f"is larger than {limit} bytes (raise the limit with {MAX_BYTES_VARIABLE})",
            file=file,
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SceneError(f"cannot read file: not UTF-8 text ({exc.reason})", file=file) from None
    return scene_from_text(text, file=file, source=path)


#: Environment variable overriding :data:`MAX_SCENE_BYTES`.
MAX_BYTES_VARIABLE = "VIEWPLAN_MAX_SCENE_BYTES"
#: Largest scene file read, bytes (10 MB; meshes and URDFs are separate files).
MAX_SCENE_BYTES = 10_000_000
#: Deepest nesting of lists and mappings in a scene (a 4x4 matrix in a list is 4 deep).
MAX_NESTING = 32
#: Most lists, mappings and values in a scene, aliases counted at each use (so an
#: alias "billion laughs" is refused before it is expanded).
MAX_NODES = 1_000_000


def max_scene_bytes() -> int:
    """The scene size cap: ``$VIEWPLAN_MAX_SCENE_BYTES`` if set, else MAX_SCENE_BYTES."""
    text = os.environ.get(MAX_BYTES_VARIABLE)
    if text is None:
        return MAX_SCENE_BYTES
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value <= 0:
        raise SceneError(f"{MAX_BYTES_VARIABLE} must be a positive integer, got {text!r}")
    return value


def scene_from_text(text: str, *, file: str = "<stdin>", source: str | Path | None = None) -> Scene:
    """Parse and validate scene YAML ``text``; ``file`` names it in errors, relative
    URDF/mesh paths resolve against ``source`` (``None``: the current directory)."""
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader)
    except yaml.MarkedYAMLError as exc:
        raise SceneError(_yaml_message(exc), file=file) from None
    except yaml.YAMLError as exc:
        raise SceneError(f"invalid YAML: {exc}", file=file) from None
    except RecursionError:
        raise SceneError(f"nested deeper than {MAX_NESTING} levels", file=file) from None
    if data is None:
        raise SceneError("file is empty, expected a scene mapping", file=file)
    _check_size(data, file)
    try:
        return scene_from_dict(data, source=source)
    except SceneError as error:
        if error.file is not None:
            raise
        raise SceneError(error.message, file=file, field=error.field) from None


def demo_scene() -> Scene:
    """The built-in demo workcell (``viewplan/scene/builtin/demo.yaml``)."""
    resource = files("viewplan.scene").joinpath("builtin/demo.yaml")
    if not resource.is_file():
        raise SceneError("the built-in demo scene is missing from the installation")
    with as_file(resource) as path:
        return load_scene(path)


def scene_from_dict(data: Mapping, source: str | Path | None = None) -> Scene:
    """Validate a scene mapping (as parsed from YAML).

    Parameters
    ----------
    data : the scene mapping.
    source : the file it came from (or a directory): named in errors, and relative
        URDF/mesh paths resolve against its directory. ``None``: the current directory.
    """
    file = None if source is None else str(source)
    if not isinstance(data, Mapping):
        raise SceneError(
            f"top level must be a mapping of scene keys (camera, robots, task, ...), "
            f"got {_kind(data)}",
            file=file,
        )
    try:
        scene = Scene.model_validate(data)
    except ValidationError as exc:
        raise _scene_error(exc, file) from None
    scene = scene.with_source(source)
    _check_files(scene, file)
    return scene


def dump_scene(scene: Scene) -> str:
    """YAML text of ``scene`` (defaults omitted); ``scene_from_dict(yaml.safe_load(text),
    scene.source) == scene``."""
    data = scene.model_dump(mode="json", by_alias=True, exclude_defaults=True)
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None)


def scene_schema() -> dict:
    """JSON Schema (draft 2020-12) of a scene file."""
    schema = Scene.model_json_schema(by_alias=True)
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        **schema,
        "title": "viewplan scene",
        "description": (
            "A viewplan workcell: the camera and the robot carrying it, other robots, "
            "obstacles, workspace clipping planes, the task region to view and evaluator "
            "settings. Units: metres, radians, pixels; world z up. See docs/scene-format.md."
        ),
    }


def _check_size(data, file: str | None) -> None:
    """Refuse data nested deeper than MAX_NESTING or with more than MAX_NODES nodes
    (walked without recursion, stopping at the first excess)."""
    stack = [(data, 1, "")]
    nodes = 0
    while stack:
        value, depth, where = stack.pop()
        nodes += 1
        if nodes > MAX_NODES:
            raise SceneError(f"has more than {MAX_NODES} values", file=file)
        if isinstance(value, Mapping):
            children = [(item, f"{where}.{key}".lstrip(".")) for key, item in value.items()]
        elif isinstance(value, list):
            children = [(item, f"{where}.{i}".lstrip(".")) for i, item in enumerate(value)]
        else:
            continue
        if depth > MAX_NESTING:
            raise SceneError(f"nested deeper than {MAX_NESTING} levels", file=file, field=where)
        stack.extend((item, depth + 1, path) for item, path in children)


# --- files named in the scene ----------------------------------------------------------


def _check_files(scene: Scene, file: str | None) -> None:
    """Every URDF and mesh file must exist; meshes must load as non-empty meshes."""
    for index, robot in enumerate(scene.robots):
        if robot.urdf is not None:
            _require_file(scene, robot.urdf, file, f"robots.{index}.urdf", "URDF")
    for index, obstacle in enumerate(scene.obstacles):
        if obstacle.mesh is not None:
            _check_mesh(scene, obstacle.mesh, file, f"obstacles.{index}.mesh.file")
    for index, task in enumerate(scene.task_list()):
        if task.mesh is not None:
            prefix = "task" if scene.task is not None else f"tasks.{index}"
            _check_mesh(scene, task.mesh, file, f"{prefix}.mesh.file")


def _check_mesh(scene: Scene, shape: MeshShape, file: str | None, field: str) -> None:
    """The mesh file loads as a non-empty mesh whose scaled vertices lie within
    +-MAX_COORDINATE metres (larger ones overflow fcl and Qhull natively)."""
    from viewplan.scene.shapes import read_mesh_file  # trimesh: imported only when needed

    path = _require_file(scene, shape.file, file, field, "mesh")
    try:
        mesh = read_mesh_file(path)
    except SceneError as exc:
        message = f"mesh file {shape.file!r} {exc.message}"
        raise SceneError(message, file=file, field=field) from None
    extent = float(abs(mesh.vertices).max()) * shape.scale
    if extent > MAX_COORDINATE:
        raise SceneError(
            f"mesh file {shape.file!r} has vertices {extent:.3g} m from its origin after "
            f"scale {shape.scale:g} (at most {MAX_COORDINATE:g} m)",
            file=file,
            field=field,
        )


def _require_file(scene: Scene, name: str, file: str | None, field: str, what: str) -> Path:
    path = scene.resolve_path(name)
    if not path.exists():
        raise SceneError(
            f"{what} file {name!r} not found (looked for {path})", file=file, field=field
        )
    if not path.is_file():
        raise SceneError(f"{what} file {name!r} is not a file ({path})", file=file, field=field)
    return path


# --- YAML ------------------------------------------------------------------------------


class _UniqueKeyLoader(yaml.SafeLoader):
    """pyyaml's SafeLoader, but a key repeated in one mapping is an error (pyyaml
    silently keeps the last). Merge keys (``<<: *defaults``) work as in YAML 1.1: the
    mapping's own keys win over merged ones."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue  # `<<: *anchor` merge keys: SafeLoader merges them below
            key = self.construct_object(key_node, deep=deep)
            if not isinstance(key, Hashable):
                continue  # SafeLoader reports unhashable keys itself
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _yaml_message(exc: yaml.MarkedYAMLError) -> str:
    mark = exc.problem_mark or exc.context_mark
    problem = exc.problem or exc.context or "syntax error"
    if mark is None:
        return f"invalid YAML: {problem}"
    return f"invalid YAML at line {mark.line + 1}, column {mark.column + 1}: {problem}"


# --- pydantic errors -> one line -------------------------------------------------------


def _scene_error(exc: ValidationError, file: str | None) -> SceneError:
    """The first error of ``exc`` as a SceneError, "(and N more)" when there are more."""
    errors = exc.errors()
    first = errors[0]
    loc = [str(part) for part in first["loc"]]
    cause = first.get("ctx", {}).get("error")
    if isinstance(cause, FieldError):
        loc += cause.field.split(".")
    message = _error_message(first, loc, cause)
    if len(errors) > 1:
        message += f" (and {len(errors) - 1} more)"
    return SceneError(message, file=file, field=".".join(loc) or None)


def _error_message(error: Mapping, loc: list[str], cause: BaseException | None) -> str:
    kind = error["type"]
    if kind == "missing":
        return f"required key {loc[-1]!r} is missing"
    if kind == "extra_forbidden":
        allowed = _allowed_keys(loc[:-1])
        guess = closest_key(loc[-1], allowed)
        message = f"unknown key {loc[-1]!r}" + (f"; did you mean {guess!r}?" if guess else "")
        return message + (f" (allowed: {', '.join(allowed)})" if allowed else "")
    if cause is not None:
        return str(cause)
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return f"must be a mapping of keys to values, got {_short.repr(error.get('input'))}"
    if kind in ("tuple_type", "list_type"):
        return f"must be a list, got {_short.repr(error.get('input'))}"
    if kind == "too_short":
        return f"must have at least {error['ctx']['min_length']} item(s)"
    message = error["msg"]
    if message.startswith("Input should be "):
        message = "must be " + message.removeprefix("Input should be ")
    else:
        message = message[0].lower() + message[1:]
    value = error.get("input")
    if isinstance(value, Mapping):
        return f"{message}, got a mapping"
    return f"{message}, got {_short.repr(value)}"


def _allowed_keys(loc: list[str]) -> list[str]:
    """Keys of the model at ``loc`` (a path of field names and list indices), or []."""
    model: type[BaseModel] | None = Scene
    for part in loc:
        if model is None:
            return []
        if part.isdigit():
            continue
        field = next(
            (f for name, f in model.model_fields.items() if (f.alias or name) == part), None
        )
        model = None if field is None else _model_in(field.annotation)
    if model is None:
        return []
    return [field.alias or name for name, field in model.model_fields.items()]


def closest_key(key: str, allowed: list[str]) -> str | None:
    """The allowed key ``key`` was most likely meant to be, or ``None``: the closest by
    spelling (difflib ratio >= 0.6), else one with the same ``_``-separated words in
    another order (``flange_to_camera`` -> ``camera_to_flange``)."""
    by_spelling = difflib.get_close_matches(key, allowed, n=1)
    if by_spelling:
        return by_spelling[0]
    words = {_sorted_words(name): name for name in allowed}
    by_words = difflib.get_close_matches(_sorted_words(key), list(words), n=1)
    return words[by_words[0]] if by_words else None


def _sorted_words(key: str) -> str:
    return "_".join(sorted(key.lower().split("_")))


def _model_in(annotation) -> type[BaseModel] | None:
    """The pydantic model inside ``annotation`` (through Optional, tuple, Annotated)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for argument in typing.get_args(annotation):
        model = _model_in(argument)
        if model is not None:
            return model
    return None


def _kind(value) -> str:
    if isinstance(value, list):
        return "a list"
    return f"{type(value).__name__} {_short.repr(value)}"
