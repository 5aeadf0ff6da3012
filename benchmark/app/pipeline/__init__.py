"""The benchmark pipeline: profiles, a keyed job graph, executors, results and reports."""

from .bench import make_executor, run_bench
from .plan import build_plan
from .profiles import PROFILES, Profile, get_profile

__all__ = ["PROFILES", "Profile", "build_plan", "get_profile", "make_executor", "run_bench"]
