"""The stage functions: collect -> preprocess (and inpainting quality) -> train -> evaluate.

Each is ``fn(params, inputs, work_dir) -> result`` (see :mod:`benchmark.app.pipeline.jobs`): it reads
only its parameters and its inputs' folders, and writes only into ``work_dir``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .jobs import stage

STORE = "episodes.zarr"


def _clips(work: Path, episodes) -> list[dict]:
    """Write the clips of the first success and the first failure among ``episodes`` (an iterable of
    ``(seed, success, failure_reason, load)`` where ``load()`` gives ``(front, tactile)``) into
    ``work/clips/``; the report shows them beside the cell's numbers."""
    from benchmark.clips import write_clip

    out, seen = [], set()
    for seed, success, reason, load in episodes:
        if bool(success) in seen:
            continue
        seen.add(bool(success))
        front, tactile = load()
        if front is None:
            continue
        rel = f"clips/{int(seed)}.mp4"
        write_clip(work / rel, front, tactile)
        out.append({"seed": int(seed), "success": bool(success), "failure_reason": reason or "", "file": rel})
        if len(seen) == 2:
            break
    return out


def _only(inputs: dict) -> dict:
    if len(inputs) != 1:
        raise ValueError(f"expected exactly one input, got {len(inputs)}")
    return next(iter(inputs.values()))


def _attempt_row(meta: dict) -> dict:
    """What the results keep of an attempt: seed, outcome, duration (s), its CPU seconds (``cpu_s``,
    where recorded) and, for collectors with a simulated human operator, the seconds per activity
    (``collector_info["time_by_activity"]``)."""
    row = {"seed": int(meta["seed"]), "success": bool(meta["success"]),
           "failure_reason": meta.get("failure_reason") or "", "duration_s": float(meta["duration_s"])}
    if meta.get("cpu_s") is not None:
        row["cpu_s"] = float(meta["cpu_s"])
    times = (meta.get("collector_info") or {}).get("time_by_activity")
    if times:
        row["time_by_activity"] = {str(k): float(v) for k, v in times.items()}
    return row


@stage("collect")
def collect(params: dict, inputs: dict, work: Path) -> dict:
    """Collection attempts of one (task, hand, collector, operator overrides) on a block of seeds."""
    from benchmark.dataset import EpisodeStore
    from collectors import make_collection_env, make_collector

    collector = make_collector(params["collector"], params.get("operator") or {}, **params.get("collector_params", {}))
    env = make_collection_env(collector, params["task"], params["hand"], params["height"], params["width"])
    path = work / STORE
    store = EpisodeStore.open(path, "a") if path.exists() else EpisodeStore.create(path)
    have = {int(m["seed"]) for m in store.metas()}
    for seed in params["seeds"]:
        if seed not in have:   # an interrupted job resumes after its last committed attempt
            store.append(collector.record(env, params["task"], int(seed)))
    attempts = [_attempt_row(m) for m in store.metas()]
    env.close()
    keys = [k for k in ("front_rgb", "tactile") if k in store.keys]

    def load(i):
        d = store.get_episode(i, keys=keys).data
        return d.get("front_rgb"), d.get("tactile")
    clips = _clips(work, ((a["seed"], a["success"], a["failure_reason"], lambda i=i: load(i))
                          for i, a in enumerate(attempts)))
    return {"store": STORE, "attempts": attempts, "clips": clips}


@stage("preprocess")
def preprocess(params: dict, inputs: dict, work: Path) -> dict:
    """Merge the collect blocks of one task into one store and add inpainted frames
    (``<cam>_rgb_inpainted``) with the profile's segmenter and inpainter."""
    from benchmark.dataset import EpisodeStore
    from benchmark.preprocess import make_inpainter, make_segmenter, preprocess_episode
    from collectors.replay import SimReplayContext

    out_path = work / STORE
    if out_path.exists():        # an interrupted merge is redone from scratch
        import shutil

        shutil.rmtree(out_path)
    seg = make_segmenter(params["segmenter"], **params.get("segmenter_params", {}))
    inp = make_inpainter(params["inpainter"])
    out = None
    n = k = 0
    def first_seed(dep):
        attempts = inputs[dep]["result"]["attempts"]
        return attempts[0]["seed"] if attempts else 0

    for dep in sorted(inputs, key=first_seed):
        src = EpisodeStore.open(Path(inputs[dep]["dir"]) / STORE)
        for i in range(len(src)):
            ep = src.get_episode(i)
            frames = {v: ep.data[f"{v}_rgb"] for v in ("front", "wrist")}
            if ep.data.get("operator_mask_front") is not None and ep.data["operator_mask_front"].any():
                ctx = SimReplayContext(ep, seed=int(ep.meta["seed"]))
                filled, _ = preprocess_episode(frames, seg, inp, ctx)
                ctx.close()
            else:
                filled = frames
            for v in frames:
                ep.data[f"{v}_rgb_inpainted"] = np.ascontiguousarray(filled[v])
            ep.meta.setdefault("extra", {})["preprocess"] = {"segmenter": params["segmenter"],
                                                             "inpainter": params["inpainter"]}
            if out is None:
                out = EpisodeStore.create(out_path, attrs=src.attrs)
            out.append(ep)
            n += 1
            k += bool(ep.meta["success"])
    return {"store": STORE, "episodes": n, "successes": k}


@stage("quality")
def quality(params: dict, inputs: dict, work: Path) -> dict:
    """Inpainting quality against the clean re-render, per segmenter x inpainter x view
    (:func:`benchmark.preprocess.measure.measure_episode`)."""
    from benchmark.dataset import EpisodeStore
    from benchmark.preprocess import make_inpainter, make_segmenter
    from benchmark.preprocess.measure import VIEWS, measure_episode, quality_rows
    from collectors.replay import SimReplayContext

    src = EpisodeStore.open(Path(_only(inputs)["dir"]) / STORE)
    rows = []
    idx = list(range(min(len(src), params["episodes"])))
    for seg_name in params["segmenters"]:
        for inp_name in params["inpainters"]:
            seg = make_segmenter(seg_name, **params.get("segmenter_params", {}).get(seg_name, {}))
            inp = make_inpainter(inp_name)
            results = []
            for i in idx:
                ep = src.get_episode(i)
                ctx = SimReplayContext(ep, seed=int(ep.meta["seed"]))
                results.append(measure_episode({v: ep.data[f"{v}_rgb"] for v in VIEWS}, seg, inp, ctx)[2])
                ctx.close()
            rows += quality_rows(results, task=params["task"], segmenter=seg_name, inpainter=inp_name)
    return {"rows": rows}


@stage("train")
def train(params: dict, inputs: dict, work: Path) -> dict:
    """Train one variant on one preprocessed store; resumes from ``work/last.pt`` if interrupted."""
    from benchmark.dataset import EpisodeStore
    from policies.diffusion.configuration import make_config
    from policies.trainer import Trainer
    from policies.variants import get_variant

    src = EpisodeStore.open(Path(_only(inputs)["dir"]) / STORE)
    variant = get_variant(params["variant"])
    cfg = make_config(params["preset"], obs_mode=params.get("obs_mode", "rgb"),
                      **{k: tuple(v) if isinstance(v, list) else v for k, v in params.get("overrides", {}).items()})
    keys = [k for k in src.keys if k in set(cfg.obs_keys) | {"action"} or k.endswith("_rgb_inpainted")]
    if not src.indices(success_only=True):
        # a legitimate outcome (e.g. no teleop attempt succeeded): no policy exists, and its
        # evaluation trials are recorded as failures with the reason ``no_demonstrations``
        return {"checkpoint": None, "steps": 0, "demos": 0, "final_loss": None,
                "reason": "no successful demonstrations"}
    arrays, ends = src.training_arrays(keys, success_only=True)
    meta0 = src.episode_meta(src.indices(success_only=True)[0])
    trainer = Trainer(cfg, arrays, ends, work, variant, seed=params.get("seed", 0), max_steps=params.get("steps"),
                      num_epochs=params.get("epochs"), checkpoint_every=params.get("checkpoint_every", 200),
                      progress=False, metadata={"task": meta0["task"], "hand": meta0["hand"],
                                                "collector": meta0["collector"], "demos": int(len(ends)),
                                                "height": int(src.schema["front_rgb"][0][0]),
                                                "width": int(src.schema["front_rgb"][0][1])})
    res = trainer.train(resume=(work / "last.pt").exists())
    return {"checkpoint": "last.pt", "steps": res.step, "demos": int(len(ends)),
            "final_loss": float(res.losses[-1]) if res.losses else None}


@stage("eval")
def evaluate(params: dict, inputs: dict, work: Path) -> dict:
    """Evaluate a checkpoint for a block of paired seeds (:func:`policies.evaluate.evaluate_checkpoint`,
    the block's trials in lockstep); keeps predicted vs sensed force traces and two clips."""
    from benchmark.sim.world import POLICY_HZ
    from policies.evaluate import evaluate_checkpoint, save_force_trace
    from policies.variants import get_variant

    variant = get_variant(params["variant"])
    trained = _only(inputs)["result"]
    if trained["checkpoint"] is None:
        return {"trials": [{"seed": int(s), "success": False, "failure_reason": "no_demonstrations", "duration_s": 0.0}
                           for s in params["seeds"]],
                "task": params["task"], "hand": params["hand"], "collector": params["collector"],
                "variant": variant.name}
    seeds = [int(s) for s in params["seeds"]]
    ev = evaluate_checkpoint(Path(_only(inputs)["dir"]) / trained["checkpoint"], seeds, variant.name,
                             max_s=params.get("max_s"), record=("front_rgb", "tactile"))
    trials = []
    for seed, r in zip(seeds, ev.runs):
        save_force_trace(work / "traces" / f"{seed}.npz", r)
        trials.append({"seed": seed, "success": r["success"], "failure_reason": r["failure_reason"] or "",
                       "duration_s": r["steps"] / POLICY_HZ})
    clips = _clips(work, ((s, r["success"], r["failure_reason"],
                           lambda r=r: (r["recorded"].get("front_rgb"), r["recorded"].get("tactile")))
                          for s, r in zip(seeds, ev.runs)))
    return {"trials": trials, "task": ev.task, "hand": ev.hand, "collector": ev.collector,
            "variant": variant.name, "pid": os.getpid(), "clips": clips}


@stage("attribute")
def attribute(params: dict, inputs: dict, work: Path) -> dict:
    """The factor attribution of one task (:func:`benchmark.app.attribute.attribution_result`) from
    the collect jobs of its configurations; writes ``attribution.json``."""
    from benchmark.app.attribute import attribution_result, configurations, write_json

    by_name = {(c.collector, c.name): c for c in configurations()}
    rows: dict[tuple, list[dict]] = {}
    wanted = set(params["seeds"])
    for dep, (collector, name) in params["configuration_of"].items():
        rows.setdefault((collector, name), []).extend(
            a for a in inputs[dep]["result"]["attempts"] if int(a["seed"]) in wanted)
    configs = [(by_name[k], sorted(v, key=lambda a: a["seed"])) for k, v in rows.items()]
    result = attribution_result(params["task"], params["hand"], params["seeds"], configs,
                                height=params["height"], width=params["width"])
    write_json(work / "attribution.json", result)
    return {"file": "attribution.json", "task": params["task"], "hand": params["hand"], "shares": result["shares"]}
