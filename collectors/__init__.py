"""kinedex-bench: collectors — the collector contract and registry, the simulated human operator,
the kinesthetic and teleop collectors and the privileged oracle.

``COLLECTORS`` holds the built-ins (``kinesthetic``, ``teleop``, ``oracle``) and, found through the
entry-point group ``kinedex_bench.collectors``, third-party collectors: the entry point's value is
a :class:`Collector` subclass (or a factory with the same signature,
``(operator: OperatorParams | None = None, **params) -> Collector``).
"""

from __future__ import annotations

from .base import Collector, OracleCollector, make_collection_env
from .operator.params import OperatorParams
from .registry import COLLECTORS, make_collector, register_collector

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
