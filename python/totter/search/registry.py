"""The search methods by name: one registry for ``METHODS``, CLI choices and validation.

``totter sprint --method`` lists it, and :class:`~totter.search.config.SearchConfig`
checks a method and its settings against it.

A method is registered as a name and the ``"module:Class"`` of its
:class:`~totter.search.base.Search` subclass, resolved only when a search uses it, so this
module imports no method (and no method module imports it back round a circle). The class
names everything else the core needs:

- ``name``: the registered name;
- ``settings``: its settings dataclass (with a ``validate()`` that raises
  :class:`~totter.search.config.SearchConfigError`), what ``--param`` fills in;
- ``first_finish``: whether it ends by itself at its first finish, so that a search of it
  goes on polishing that run unless told ``first`` (:mod:`totter.search.anytime`).

Adding a method is one module and one :func:`register` call (docs/architecture.md).
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping
from typing import Any


class MethodRegistry(Mapping[str, Any]):
    """Method name -> its ``Search`` class, each loaded from its entry point when asked for.

    Iterating gives the names in registration order without importing any method.
    """

    def __init__(self) -> None:
        self._entry_points: dict[str, str] = {}

    def register(self, name: str, entry_point: str) -> None:
        """Add method ``name``, whose class is ``entry_point`` (``"module:Class"``).

        Raises:
            ValueError: For a name given twice or an entry point without a ``:``.
        """
        if name in self._entry_points:
            raise ValueError(f"a search method {name!r} is already registered")
        if ":" not in entry_point:
            raise ValueError(f"an entry point is 'module:Class', got {entry_point!r}")
        self._entry_points[name] = entry_point

    def unregister(self, name: str) -> None:
        """Remove method ``name`` (for tests that add one for a while)."""
        del self._entry_points[name]

    def __getitem__(self, name: str) -> Any:
        module, _, attr = self._entry_points[name].partition(":")
        cls = getattr(importlib.import_module(module), attr)
        if getattr(cls, "name", None) != name or not isinstance(
            getattr(cls, "settings", None), type
        ):
            raise TypeError(
                f"{self._entry_points[name]} must be a Search class named {name!r} that "
                "names its settings class"
            )
        return cls

    def __contains__(self, name: object) -> bool:
        return name in self._entry_points

    def __iter__(self) -> Iterator[str]:
        return iter(self._entry_points)

    def __len__(self) -> int:
        return len(self._entry_points)


#: The registered methods, by name, in registration order (the CLI lists them so).
METHODS = MethodRegistry()


def register(name: str, entry_point: str) -> None:
    """Add a search method (see :meth:`MethodRegistry.register`)."""
    METHODS.register(name, entry_point)


register("beam", "totter.search.beam:BeamSearch")
register("archive", "totter.search.archive:ArchiveSearch")
register("horizon", "totter.search.horizon:HorizonSearch")
register("portfolio", "totter.search.portfolio:PortfolioSearch")
register("polish", "totter.search.polish:PolishSearch")
