"""Search settings: each from the caller, else the scene's ``search`` section, else the
built-in default (:func:`resolve_search`).

Importing this module is cheap (the command line reads the defaults for its help):
numpy, the driver registry and the spaces are imported by the functions that use them.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

from viewplan.errors import SceneError, ViewplanValueError

if TYPE_CHECKING:
    import numpy as np

#: Built-in search defaults, used when neither the caller nor the scene's ``search``
#: section sets a value.
DEFAULT_METHOD = "probabilistic"
DEFAULT_SPACE = "upright"
DEFAULT_SEED = 0
#: Default evaluation budget, chosen by measurement on the demo (benchmarks/plan_demo.py):
#: the probabilistic search reaches its final plan after a median 113 evaluations (5
#: seeds) and 250 evaluations take ~1.2 s on one core.
DEFAULT_MAX_EVALS = 250


@dataclass(frozen=True)
class SearchChoice:
    """The search :func:`plan` runs, each setting resolved by :func:`resolve_search`.

    bounds : (d, 2) box overriding the space's derived one, or ``None``.
    space_options : keyword options for the space (``distance_margin``, ...).
    from_scene : the settings taken from the scene's ``search`` section.
    target : stop at the first view of badness <= target, or ``None``.
    gain_tol : driver option (probabilistic, tree): stop when the largest expected gain
        falls to ``gain_tol`` times the model's scale, or ``None`` (the driver's default).
    staged : search a space that has a stage plan (pose, joints) in stages, the upright
        space first (:mod:`viewplan.staging`); False: the whole box in one stage.
    """

    method: str
    space: str
    max_evals: int
    seed: int
    bounds: np.ndarray | None
    space_options: dict[str, Any]
    from_scene: frozenset[str]
    target: float | None = None
    gain_tol: float | None = None
    staged: bool = True


def resolve_search(
    scene,
    *,
    method: str | None = None,
    space: str | None = None,
    max_evals: int | None = None,
    seed: int | None = None,
    bounds=None,
    space_options: dict[str, Any] | None = None,
    target: float | None = None,
    gain_tol: float | None = None,
    staged: bool | None = None,
) -> SearchChoice:
    """Each search setting from the caller (not ``None``), else from ``scene.search``,
    else the built-in default (:data:`DEFAULT_METHOD`, :data:`DEFAULT_SPACE`,
    :data:`DEFAULT_MAX_EVALS`, :data:`DEFAULT_SEED`, the space's own defaults;
    ``staged`` True).

    The scene's ``bounds`` are in the coordinates of its own space (``search.space``,
    else ``upright``) and apply only when that space is searched. Its
    ``distance_margin`` and ``max_rotation`` apply when the space searched takes them
    (keys of ``space_options`` win); a key the space does not take is an error unless
    the caller chose the space, when it is ignored.

    Raises
    ------
    SceneError
        (naming ``search.<key>``) for an unknown method or space name, or an option the
        space does not take, coming from the scene.
    ViewplanValueError
        for an unknown method or space name, a bad budget, seed, target, gain_tol or staged given
        by the caller.
    """
    import numpy as np

    from viewplan.optimize.api import check_max_evals, get_method
    from viewplan.spaces import get_space, space_names

    section = scene.search
    taken: set[str] = set()

    def pick(key: str, given, default):
        if given is not None:
            return given
        value = getattr(section, key)
        if value is None:
            return default
        taken.add(key)
        return value

    method = pick("method", method, DEFAULT_METHOD)
    space_chosen = space is not None
    # A fixed camera (camera.mount) has no robot to search an upright box with.
    default_space = "mount" if scene.camera.mount is not None else DEFAULT_SPACE
    space = pick("space", space, default_space)
    max_evals = check_max_evals(pick("max_evals", max_evals, DEFAULT_MAX_EVALS))
    seed = _check_seed(pick("seed", seed, DEFAULT_SEED))
    for key, name, lookup in (("method", method, get_method), ("space", space, get_space)):
        try:
            lookup(name)
        except ViewplanValueError as error:
            if key not in taken:
                raise
            raise SceneError(str(error), file=scene_file(scene), field=f"search.{key}") from None

    if bounds is None and section.bounds is not None and space == (section.space or default_space):
        bounds = np.asarray(section.bounds, dtype=float)
        taken.add("bounds")
    options = dict(space_options or {})
    takes = get_space(space).option_names()
    for key in ("distance_margin", "max_rotation"):
        value = getattr(section, key)
        if value is None or key in options:
            continue
        if key in takes:
            options[key] = value
            taken.add(key)
        elif not space_chosen:
            which = [name for name in space_names() if key in get_space(name).option_names()]
            raise SceneError(
                f"the {space} space takes no {key} (it applies to the {' and '.join(which)} "
                f"space{'s' if len(which) > 1 else ''}; set search.space)",
                file=scene_file(scene),
                field=f"search.{key}",
            )
    target = _check_number("target", target, lambda value: True, "a finite number")
    gain_tol = _check_number("gain_tol", gain_tol, lambda value: value >= 0, "a number >= 0")
    if gain_tol is not None and not _takes_option(method, "gain_tol"):
        raise ViewplanValueError(
            f"gain_tol needs a driver with an expected gain (probabilistic, tree), not {method}"
        )
    if staged is not None and not isinstance(staged, bool):
        raise ViewplanValueError(f"staged must be True or False, got {staged!r}")
    return SearchChoice(
        method, space, max_evals, seed, bounds, options, frozenset(taken), target, gain_tol,
        True if staged is None else staged,
    )  # fmt: skip


def _takes_option(method: str, option: str) -> bool:
    from viewplan.optimize.api import get_method

    return option in inspect.signature(get_method(method)._configure).parameters


def _check_seed(seed) -> int:
    import numpy as np

    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ViewplanValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def _check_number(name: str, value, accept, wanted: str) -> float | None:
    if value is None:
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if isinstance(value, bool) or not math.isfinite(number) or not accept(number):
        raise ViewplanValueError(f"{name} must be {wanted}, got {value!r}")
    return number


def check_scene_bounds(scene, choice: SearchChoice, robot) -> None:
    """The scene's ``search.bounds`` must have one ``[low, high]`` per space parameter."""
    from viewplan.spaces import get_space

    names = get_space(choice.space).parameter_names(robot)
    bounds = cast("np.ndarray", choice.bounds)  # set when taken from the scene
    if "bounds" in choice.from_scene and len(bounds) != len(names):
        raise SceneError(
            f"has {len(bounds)} [low, high] pair(s) but the {choice.space} space "
            f"has {len(names)} parameters ({', '.join(names)})",
            file=scene_file(scene),
            field="search.bounds",
        )


def scene_file(scene) -> str | None:
    """The file a scene was loaded from, or ``None`` for one built in memory."""
    return None if scene.source is None else str(scene.source)
