"""Name -> class registries (search drivers, search spaces), refusing name collisions."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Generic, TypeVar, cast

from viewplan.errors import ViewplanValueError

T = TypeVar("T", bound=type)


class Registry(Generic[T]):
    """Classes registered by name with the :meth:`register` decorator.

    Parameters
    ----------
    kind : what is registered, for messages (``"method"``, ``"search space"``).
    """

    def __init__(self, kind: str):
        self.kind = kind
        self._classes: dict[str, T] = {}

    def register(self, name: str) -> Callable[[T], T]:
        """Class decorator: add the class as ``name`` and set its ``name`` attribute."""

        def add(cls: T) -> T:
            if name in self._classes:
                raise ViewplanValueError(f"{self.kind} name {name!r} is already registered")
            cast(Any, cls).name = name
            self._classes[name] = cls
            return cls

        return add

    def names(self) -> list[str]:
        """Registered names, sorted."""
        return sorted(self._classes)

    def get(self, name: str) -> T:
        """The class registered as ``name``; ViewplanValueError naming the known ones."""
        try:
            return self._classes[name]
        except KeyError:
            known = ", ".join(self.names())
            raise ViewplanValueError(f"unknown {self.kind} {name!r}; known: {known}") from None
