"""kinedex-bench policy-check [--task T] [--demos N] [--steps S] ... (see --help): does the policy learn?"""

from __future__ import annotations

NAME = "policy-check"
HELP = ("does the Diffusion Policy learn a task from oracle demos, and does force control make the sensed force "
        "follow the predicted one? (trained vs untrained on paired seeds; resumable; writes results.json)")


def add_arguments(p) -> None:
    p.set_defaults(_accepts_extra=True)     # the experiment's own options: kinedex-bench policy-check -- --help


def run(args) -> int:
    from benchmark.app.policy_check import main

    main(list(args._extra))
    return 0
