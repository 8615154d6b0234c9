"""Backends chosen by name: one registry type for frame sources, transports and segmenters.

A :class:`Registry` maps a name to a class or factory. Backends of the package itself register
with the :meth:`Registry.register` decorator; other packages add theirs through an entry-point
group (``[project.entry-points."<group>"]`` / ``entry_points={'<group>': ['name = mod:obj']}``),
so a product package never imports the package that extends it (the simulator registers its
frame source with the driver, not the other way round). Entry points are listed on first use and
loaded only when their name is looked up. ROS-free.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from importlib import metadata
from typing import Any, Generic, TypeVar

T = TypeVar('T')


class UnknownName(KeyError, ValueError):
    """No backend of that name; the message lists the known ones."""

    def __str__(self) -> str:
        return str(self.args[0])


class Registry(Mapping[str, T], Generic[T]):
    """``name -> backend``; ``kind`` names what is registered in error messages."""

    def __init__(self, kind: str, entry_point_group: str | None = None) -> None:
        self.kind = kind
        self.entry_point_group = entry_point_group
        self._items: dict[str, T] = {}
        self._entry_points: dict[str, metadata.EntryPoint] | None = None

    def register(self, name: str) -> Callable[[T], T]:
        """Decorator: register ``obj`` as ``name`` (a class also gets ``obj.name = name``)."""
        def deco(obj: T) -> T:
            if name in self._items:
                raise ValueError(f"{self.kind} '{name}' is registered twice")
            if isinstance(obj, type):
                obj.name = name
            self._items[name] = obj
            return obj
        return deco

    def _plugins(self) -> dict[str, metadata.EntryPoint]:
        if self._entry_points is None:
            found = metadata.entry_points(group=self.entry_point_group) \
                if self.entry_point_group else ()
            self._entry_points = {ep.name: ep for ep in found if ep.name not in self._items}
        return self._entry_points

    def __getitem__(self, name: str) -> T:
        if name not in self._items:
            ep = self._plugins().get(name)
            if ep is None:
                raise UnknownName(f"unknown {self.kind} '{name}' (known: "
                                  f"{', '.join(sorted(self))})")
            obj: Any = ep.load()
            if isinstance(obj, type):
                obj.name = name
            self._items[name] = obj
        return self._items[name]

    def __iter__(self) -> Iterator[str]:
        return iter(sorted({*self._items, *self._plugins()}))

    def __len__(self) -> int:
        return len({*self._items, *self._plugins()})

    def __contains__(self, name: object) -> bool:
        return name in self._items or name in self._plugins()
