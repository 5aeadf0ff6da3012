"""Masked PSNR / SSIM of inpainters against the replay render on recorded kinesthetic episodes.

    MUJOCO_GL=egl OMP_NUM_THREADS=1 python tools/inpainting_quality.py STORE [STORE ...] [--inpainters telea,temporal]

Per store (one task, one resolution) and view: the frame-weighted mean over its episodes of the
pipeline's own measurement (:func:`benchmark.preprocess.measure.measure_episode`: masked region =
segmenter mask | simulator mask), with the segmenter the pipeline uses (``oracle``,
``dilation_px=2``, ``boundary_noise_px=1.0``, seeded by the episode). Throughput per inpainter is
``make perf``'s (``--only inpainters``). Prints one JSON object per (store, inpainter, view).
"""

from __future__ import annotations

import argparse
import json

import cv2

from benchmark.dataset import EpisodeStore
from benchmark.preprocess import make_inpainter, make_segmenter
from benchmark.preprocess.measure import VIEWS, measure_episode, quality_rows
from collectors.replay import SimReplayContext


def measure(store: str, inpainters: list[str], seg_params: dict) -> list[dict]:
    st = EpisodeStore.open(store)
    seg = make_segmenter("oracle", **seg_params)
    results: dict[str, list] = {n: [] for n in inpainters}
    shape = None
    for i in range(len(st)):
        ep = st.get_episode(i)
        frames = {v: ep.data[f"{v}_rgb"] for v in VIEWS}
        shape = frames["front"].shape[1:3]
        ctx = SimReplayContext(ep, seed=int(ep.meta["seed"]))
        for name in inpainters:
            results[name].append(measure_episode(frames, seg, make_inpainter(name), ctx)[2])
        ctx.close()
    return [row for name in inpainters
            for row in quality_rows(results[name], store=store, size=f"{shape[0]}x{shape[1]}", episodes=len(st),
                                    inpainter=name)]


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
