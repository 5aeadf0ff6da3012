"""kinedex-bench: collectors — the collector contract and registry, the simulated human operator,
the kinesthetic and teleop collectors and the privileged oracle.

``COLLECTORS`` holds the built-ins (``kinesthetic``, ``teleop``, ``oracle``) and, found through the
entry-point group ``kinedex_bench.collectors``, third-party collectors: the entry point's value is
a :class:`Collector` subclass (or a factory with the same signature,
``(operator: OperatorParams | None = None, **params) -> Collector``).
"""

from __future__ import annotations

from benchmark.registry import Registry

from .base import Collector, OracleCollector, make_collection_env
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


register_collector(OracleCollector)

from .kinesthetic import KinestheticCollector  # noqa: E402

register_collector(KinestheticCollector)
try:
    from .teleop import TeleopCollector  # noqa: E402
except ImportError as _exc:  # retargeting not available
    import logging as _logging

    _logging.getLogger(__name__).debug("teleop collector unavailable: %s", _exc)
else:
    register_collector(TeleopCollector)

__all__ = ["COLLECTORS", "Collector", "OperatorParams", "make_collection_env", "make_collector",
           "register_collector"]
