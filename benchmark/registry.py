"""A small explicit registry with entry-point discovery for third-party plugins.

Built-ins register themselves with ``@REGISTRY.register("name")``; third parties declare an
entry point in the registry's group (e.g. ``kinedex_bench.collectors``) whose value is the
object to register. Unknown names raise :class:`UnknownNameError`, which lists the valid ones.
"""

from __future__ import annotations

import logging
from collections.abc import Iterator
from importlib.metadata import entry_points
from typing import Generic, TypeVar

T = TypeVar("T")
log = logging.getLogger(__name__)


class UnknownNameError(KeyError, ValueError):
    """An unknown name was asked of a registry; the message names every valid one."""

    def __init__(self, kind: str, name: str, valid: list[str]):
        self.kind, self.name, self.valid = kind, name, valid
        super().__init__(f"unknown {kind} {name!r}; valid {kind}s: {', '.join(valid) or '(none)'}")

    def __str__(self) -> str:  # KeyError would quote the message
        return self.args[0]


class Registry(Generic[T]):
    """Name -> object, built-ins first, then entry points of ``group`` (loaded lazily, once)."""

    def __init__(self, kind: str, group: str | None = None):
        self.kind = kind
        self.group = group
        self._items: dict[str, T] = {}
        self._sources: dict[str, str] = {}
        self._loaded_entry_points = False

    def register(self, name: str, obj: T | None = None, *, source: str = "builtin"):
        """Register ``obj`` under ``name``; usable as a decorator when ``obj`` is omitted."""

        def add(o: T) -> T:
            if name in self._items and self._items[name] is not o:
                raise ValueError(f"{self.kind} {name!r} is already registered ({self._sources[name]})")
            self._items[name] = o
            self._sources[name] = source
            return o

        return add(obj) if obj is not None else add

    def unregister(self, name: str) -> None:
        self._items.pop(name, None)
        self._sources.pop(name, None)

    def _load_entry_points(self) -> None:
        if self._loaded_entry_points or self.group is None:
            return
        self._loaded_entry_points = True
        for ep in entry_points(group=self.group):
            if ep.name in self._items:
                continue
            try:
                self.register(ep.name, ep.load(), source=f"plugin:{ep.value}")
            except Exception as exc:  # a broken plugin must not take the benchmark down
                log.warning("could not load %s plugin %r (%s): %s", self.kind, ep.name, ep.value, exc)

    def reload_entry_points(self) -> None:
        self._loaded_entry_points = False
        self._load_entry_points()

    def get(self, name: str) -> T:
        self._load_entry_points()
        try:
            return self._items[name]
        except KeyError:
            raise UnknownNameError(self.kind, name, self.names()) from None

    def source(self, name: str) -> str:
        self.get(name)
        return self._sources[name]

    def names(self) -> list[str]:
        self._load_entry_points()
        return sorted(self._items)

    def __contains__(self, name: str) -> bool:
        self._load_entry_points()
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def items(self) -> list[tuple[str, T]]:
        return [(n, self._items[n]) for n in self.names()]

