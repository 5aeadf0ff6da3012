"""The collector registry: built-ins (registered by :mod:`collectors`) and, through the entry-point
group ``kinedex_bench.collectors``, third-party collectors (a :class:`~collectors.base.Collector`
subclass, or a factory ``(operator: OperatorParams | None = None, **params) -> Collector``)."""

from __future__ import annotations

from benchmark.registry import Registry

from .base import Collector
from .operator.params import OperatorParams

COLLECTORS: Registry = Registry("collector", "kinedex_bench.collectors")


def register_collector(cls):
    """Class decorator registering a built-in collector under its ``name``."""
    COLLECTORS.register(cls.name, cls)
    return cls


def make_collector(name: str, operator: dict | OperatorParams | None = None, **params) -> Collector:
    """Instantiate the collector ``name`` with operator overrides (``{"operator.video_delay_ms": 0}``
    or an :class:`OperatorParams`) and collector parameters (e.g. ``max_demo_s``)."""
    cls = COLLECTORS.get(name)
    op = operator if isinstance(operator, OperatorParams) else OperatorParams.from_overrides(operator or {})
    return cls(operator=op, **params)
