"""Masked PSNR / SSIM of inpainters against the replay render on recorded kinesthetic episodes.

    MUJOCO_GL=egl OMP_NUM_THREADS=1 python tools/inpainting_quality.py STORE [STORE ...] [--inpainters telea,temporal]

Per store (one task, one resolution) and view: the frame-weighted mean over its episodes of
:func:`benchmark.preprocess.quality.evaluate_episode` (masked region = segmenter mask | simulator mask),
with the segmenter the pipeline uses (``oracle``, ``dilation_px=2``, ``boundary_noise_px=1.0``, seeded
by the episode), and each inpainter's throughput on one core (frames of both views / process CPU
time). The replay render is used only here, to measure; the inpainters get no context. Prints one
JSON object per (store, inpainter, view).
"""

from __future__ import annotations

import argparse
import json
import time

import cv2

from benchmark.dataset import EpisodeStore
from benchmark.preprocess import make_inpainter, make_segmenter
from benchmark.preprocess.quality import aggregate_episodes, evaluate_episode
from collectors.recording import SimReplayContext

VIEWS = ("front", "wrist")


def measure(store: str, inpainters: list[str], seg_params: dict) -> list[dict]:
    st = EpisodeStore.open(store)
    seg = make_segmenter("oracle", **seg_params)
    res: dict[str, list] = {n: [] for n in inpainters}
    cpu = dict.fromkeys(inpainters, 0.0)
    n_frames, shape = 0, None
    for i in range(len(st)):
        ep = st.get_episode(i)
        ctx = SimReplayContext(ep, seed=int(ep.meta["seed"]))
        frames = {v: ep.data[f"{v}_rgb"] for v in VIEWS}
        clean = {v: ctx.render_clean(v) for v in VIEWS}
        oracle = {v: ctx.operator_mask(v) for v in VIEWS}
        masks = {v: seg.segment(frames[v], ctx, view=v) for v in VIEWS}
        ctx.close()
        shape = frames["front"].shape[1:3]
        n_frames += sum(len(f) for f in frames.values())
        for name in inpainters:
            inp, filled = make_inpainter(name), {}
            for v in VIEWS:
                t0 = time.process_time()
                filled[v] = inp.inpaint(frames[v], masks[v], view=v)  # no context: not privileged
                cpu[name] += time.process_time() - t0
            res[name].append(evaluate_episode(frames, clean, masks, oracle, filled))
    rows = []
    for name in inpainters:
        agg = aggregate_episodes(res[name])
        for v in VIEWS:
            rows.append({"store": store, "size": f"{shape[0]}x{shape[1]}", "episodes": len(st),
                         "frames": agg["n_frames"][v], "inpainter": name, "view": v,
                         "psnr_masked": round(agg["psnr_masked"][v], 2), "ssim_masked": round(agg["ssim_masked"][v], 3),
                         "fps_one_core": round(n_frames / max(cpu[name], 1e-9), 1)})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("stores", nargs="+")
    ap.add_argument("--inpainters", default="telea,temporal")
    ap.add_argument("--dilation-px", type=int, default=2)
    ap.add_argument("--boundary-noise-px", type=float, default=1.0)
    args = ap.parse_args()
    cv2.setNumThreads(1)
    seg_params = {"dilation_px": args.dilation_px, "boundary_noise_px": args.boundary_noise_px}
    for store in args.stores:
        for row in measure(store, args.inpainters.split(","), seg_params):
            print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
