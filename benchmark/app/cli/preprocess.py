"""kinedex-bench preprocess --dataset IN --segmenter S --inpainter P --out OUT [--json]"""

from __future__ import annotations

from ._common import add_json_flag, emit_json

HELP = ("mask the operator's body and inpaint it: writes a new store with <cam>_rgb_inpainted frames "
        "(the input is never modified) and reports quality against the clean re-render")
VIEWS = ("front", "wrist")


def add_arguments(p) -> None:
    p.add_argument("--dataset", required=True, help="input episode store")
    p.add_argument("--segmenter", default="oracle")
    p.add_argument("--inpainter", default="temporal")
    p.add_argument("--out", required=True, help="output store (must not exist)")
    p.add_argument("--dilation-px", type=int, default=None, help="oracle segmenter dilation")
    p.add_argument("--no-quality", action="store_true", help="skip the comparison against the replay render")
    add_json_flag(p)


def run(args) -> int:
    import sys
    from pathlib import Path

    import numpy as np
    from tqdm import tqdm

    from benchmark.dataset import EpisodeStore
    from benchmark.preprocess import make_inpainter, make_segmenter, preprocess_episode
    from benchmark.preprocess.base import ArrayContext, ContextError
    from benchmark.preprocess.measure import measure_episode
    from benchmark.preprocess.quality import aggregate_episodes

    src = EpisodeStore.open(args.dataset)
    if Path(args.out).exists():
        raise ValueError(f"{args.out} exists; preprocessing writes a new store")
    seg_kw = {"dilation_px": args.dilation_px} if args.dilation_px is not None else {}
    seg, inp = make_segmenter(args.segmenter, **seg_kw), make_inpainter(args.inpainter)
    has_state = {"qpos", "qvel"} <= set(src.keys)
    results = []

    def transform(ep):
        if has_state:
            from collectors.replay import SimReplayContext

            ctx = SimReplayContext(ep, seed=int(ep.meta.get("seed", 0)))
        else:   # recorded masks still serve the oracle segmenter; `replay` will say what is missing
            masks = {v: ep.data[f"operator_mask_{v}"] for v in VIEWS if f"operator_mask_{v}" in ep.data}
            ctx = ArrayContext(operator_masks=masks or None, seed=int(ep.meta.get("seed", 0)), views=VIEWS)
        frames = {v: ep.data[f"{v}_rgb"] for v in VIEWS}
        if has_state and not args.no_quality:
            filled, _, result = measure_episode(frames, seg, inp, ctx)
            results.append(result)
        else:
            filled, _ = preprocess_episode(frames, seg, inp, ctx)
        for v in VIEWS:
            ep.data[f"{v}_rgb_inpainted"] = np.ascontiguousarray(filled[v])
        if has_state:
            ctx.close()
        bar.update(1)
        return ep

    bar = tqdm(total=len(src), desc="preprocess", file=sys.stderr, disable=not sys.stderr.isatty())
    try:
        src.copy_to(args.out, transform=transform,
                    extra_meta={"preprocess": {"segmenter": args.segmenter, "inpainter": args.inpainter, **seg_kw}})
    except ContextError as exc:   # e.g. replay asked of a store without simulator states
        raise ValueError(f"{args.inpainter}/{args.segmenter} cannot run on {args.dataset}: {exc}") from exc
    finally:
        bar.close()
    frames = int(sum(ep_len for ep_len in src.episode_lengths()))
    out = {"frames": frames, "episodes": len(src), "out": args.out}
    if results:
        agg = aggregate_episodes(results)
        out.update({k: {v: float(agg[k][v]) for v in VIEWS} for k in ("psnr_masked", "ssim_masked", "mask_iou",
                                                                         "psnr_full", "ssim_full")})
    elif not args.no_quality:
        out["quality"] = "not computed: the store has no per-frame simulator states (qpos/qvel)"
    if args.json:
        emit_json(out)
    else:
        print(", ".join(f"{k}={v}" for k, v in out.items()))
    return 0
