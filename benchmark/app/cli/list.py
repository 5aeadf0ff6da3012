"""kinedex-bench list [tasks|hands|collectors|variants|segmenters|inpainters] [--json]"""

from __future__ import annotations

from ._common import add_json_flag, emit_json

HELP = "list the registered tasks, hands, collectors, variants, segmenters and inpainters"
KINDS = ("tasks", "hands", "collectors", "variants", "segmenters", "inpainters")


def registries() -> dict[str, list[str]]:
    from benchmark.sim.robots import HANDS
    from benchmark.tasks import TASKS

    out = {"tasks": TASKS.names(), "hands": HANDS.names(), "collectors": [], "variants": [],
           "segmenters": [], "inpainters": []}
    try:
        from collectors import COLLECTORS

        out["collectors"] = COLLECTORS.names()
    except ImportError:
        pass
    try:
        from policies.variants import VARIANTS

        out["variants"] = VARIANTS.names()
    except ImportError:
        pass
    try:
        from benchmark.preprocess import INPAINTERS, SEGMENTERS

        out["segmenters"], out["inpainters"] = SEGMENTERS.names(), INPAINTERS.names()
    except ImportError:
        pass
    return out


def add_arguments(p) -> None:
    p.add_argument("kind", nargs="?", choices=KINDS, help="only this kind")
    add_json_flag(p)


def run(args) -> int:
    reg = registries()
    if args.kind:
        reg = {args.kind: reg[args.kind]}
    if args.json:
        emit_json(reg)
        return 0
    for kind, names in reg.items():
        print(f"{kind}: {', '.join(names) if names else '(none yet)'}")
    return 0
