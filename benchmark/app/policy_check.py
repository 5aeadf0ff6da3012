"""Does the Diffusion Policy learn a task from demonstrations? And does force control make the sensed
fingertip force follow the predicted one? (issue #6, bars 1 and 2)

One reproducible experiment, every stage resumable (a rerun with the same ``--out`` reuses the demo
store, a finished training run and finished evaluations):

1. collect ``--demos`` oracle demonstrations of ``--task`` (seeds ``--demo-seed`` ...);
2. train the ``full`` variant for ``--steps`` steps, and the same configuration for 0 steps
   (initial weights, same seed, same normaliser);
3. evaluate both checkpoints on the same paired seeds (``--eval-seed`` ..., disjoint from the
   demo seeds) exactly as the benchmark's eval stage does: ``run_policy_episodes`` (trials in
   lockstep, batched sampling, each trial's own seeded noise) with
   ``TemporalEnsembler.from_adaptation_rate(-0.01)``, the task's own time limit;
4. evaluate the trained checkpoint again with force control off (``no_force_control``: the env made
   with ``force_control=False``) on the same seeds, and compare force tracking
   (:func:`reports.force_tracking.force_tracking_stats`) with and without force control;
5. the same comparison with a perfect policy: every demo's recorded actions replayed open loop
   with force control on and off (:func:`demo_replay`).

Writes ``<out>/results.json`` (and per-trial force traces under ``<out>/traces/``).

    OMP_NUM_THREADS=1 kinedex-bench policy-check \
        --task bottle_picking --demos 20 --steps 3000 --lr 5e-4 --trials 10 --out runs/policy_learning

Measured results: ``docs/results.md`` ("Does the policy learn?").
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from policies.diffusion.configuration import EXECUTIONS, OBS_MODES
from policies.probes import ApproachProbe

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("OMP_NUM_THREADS", "1")


def log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def collect_demos(task: str, hand: str, n: int, seed0: int, height: int, width: int, path: Path,
                  action_noise_m: float = 0.0, action_noise_contact_m: float = 0.0) -> dict:
    """Oracle demonstrations into an episode store (``action_noise_m``, ``action_noise_contact_m``: the
    oracle collector's DART noise before and after the hand's first contact); seeds already in the
    store are skipped."""
    from benchmark.dataset import EpisodeStore
    from collectors import make_collection_env, make_collector

    collector = make_collector("oracle", action_noise_m=action_noise_m, action_noise_contact_m=action_noise_contact_m)
    store = EpisodeStore.open(path, "a") if path.exists() else EpisodeStore.create(path)
    have = {int(m["seed"]) for m in store.metas()}
    todo = [s for s in range(seed0, seed0 + n) if s not in have]
    if todo:
        env = make_collection_env(collector, task, hand, height, width)
        for s in todo:
            t0 = time.perf_counter()
            ep = collector.record(env, task, s)
            store.append(ep)
            log(f"demo seed {s}: {'success' if ep.meta['success'] else ep.meta.get('failure_reason')} "
                f"({ep.meta['duration_s']:.1f} s simulated, {time.perf_counter() - t0:.1f} s wall)")
        env.close()
    metas = [m for m in store.metas() if seed0 <= int(m["seed"]) < seed0 + n]
    return {"attempts": len(metas), "successes": int(sum(bool(m["success"]) for m in metas)),
            "seeds": [seed0, seed0 + n - 1],
            "mean_duration_s": float(np.mean([m["duration_s"] for m in metas])) if metas else None}


def make_trainer(store_path: Path, out: Path, cfg, steps: int | None, seed: int, demo_seeds: range,
                 epochs: int | None = None):
    from benchmark.dataset import EpisodeStore
    from policies.trainer import Trainer

    src = EpisodeStore.open(store_path)
    idx = [i for i in src.indices(success_only=True) if int(src.episode_meta(i)["seed"]) in demo_seeds]
    if not idx:
        raise SystemExit("no successful demonstrations to train on")
    keys = [k for k in src.keys if k in set(cfg.obs_keys) | {"action"} or k.endswith("_rgb_inpainted")]
    arrays, ends = src.training_arrays(keys, indices=idx)
    meta0 = src.episode_meta(idx[0])
    h, w = src.schema["front_rgb"][0][:2]   # the size evaluation renders at (rgb mode: what it trained on)
    metadata = {"task": meta0["task"], "hand": meta0["hand"], "collector": meta0["collector"],
                "demos": int(len(ends)), "height": int(h), "width": int(w)}
    return Trainer(cfg, arrays, ends, out, "full", seed=seed, max_steps=steps, num_epochs=epochs,
                   checkpoint_every=250, log_every=1, progress=False, metadata=metadata)


def parse_sets(items: list[str]) -> dict:
    """``FIELD=VALUE`` strings (VALUE as JSON, else a plain string) -> DiffusionConfig overrides."""
    from policies.diffusion.configuration import DiffusionConfig

    fields = {f.name for f in dataclasses.fields(DiffusionConfig)}
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or name not in fields:
            raise SystemExit(f"--set {item!r}: expected FIELD=VALUE with FIELD one of {', '.join(sorted(fields))}")
        try:
            v = json.loads(value)
        except json.JSONDecodeError:
            v = value
        out[name] = tuple(v) if isinstance(v, list) else v
    return out


def train(trainer, label: str, report_every: int = 50) -> dict:
    t_last = [time.perf_counter()]

    def on_step(tr, info):
        if info["step"] % report_every == 0 or info["step"] == tr.total_steps:
            dt = time.perf_counter() - t_last[0]
            t_last[0] = time.perf_counter()
            log(f"{label}: step {info['step']}/{tr.total_steps} loss {info['loss']:.4f} lr {info['lr']:.2e} "
                f"({dt / report_every:.2f} s/step)")

    trainer.hooks["step"].append(on_step)
    done = trainer.checkpoint_path.exists()
    if done:
        from policies.checkpoint import read_checkpoint

        done = int(read_checkpoint(trainer.checkpoint_path)["step"]) >= trainer.total_steps
    cpu0 = time.process_time()
    if not done:
        trainer.train(resume=True)
    cpu_file = trainer.out_dir / "train_cpu_s.txt"   # CPU seconds of training, summed over resumes
    cpu = (float(cpu_file.read_text()) if cpu_file.exists() else 0.0) + time.process_time() - cpu0
    cpu_file.write_text(f"{cpu:.1f}")
    text = trainer.log_path.read_text() if trainer.log_path.exists() else ""
    rows = [json.loads(ln) for ln in text.splitlines() if ln]
    losses = [r["loss"] for r in rows]
    k = min(20, len(losses))
    el = [r["elapsed_s"] for r in rows]
    return {
        "checkpoint": str(trainer.checkpoint_path), "steps": trainer.total_steps, "samples": len(trainer.dataset),
        "demos": int(len(trainer.dataset.episode_ends)),
        "loss_first": losses[0] if losses else None, "loss_last": losses[-1] if losses else None,
        f"loss_mean_first_{k}": float(np.mean(losses[:k])) if k else None,
        f"loss_mean_last_{k}": float(np.mean(losses[-k:])) if k else None,
        "loss_curve": {int(r["step"]): r["loss"] for r in rows[:: max(1, len(rows) // 50)]},
        # elapsed_s restarts on a resume: s/step from the median step-to-step time of the log
        "s_per_step": float(np.median(np.diff(el)[np.diff(el) > 0])) if len(el) > 2 else None,
        "cpu_s": cpu,
    }


def _rollouts(ckpt: Path, force_control: bool, seeds: list[int], max_s: float | None, batch: int,
              instrument=None, execution: str | None = None, action_steps: int | None = None) -> list[dict]:
    """The checkpoint's trials on ``seeds`` exactly as the eval stage runs them
    (:func:`policies.evaluate.evaluate_checkpoint`, lockstep blocks of ``batch``); ``instrument(env)``
    may wrap each env before its block runs. Results in seed order."""
    import torch

    from policies.evaluate import evaluate_checkpoint

    torch.set_num_threads(1)
    t0 = time.perf_counter()
    ev = evaluate_checkpoint(ckpt, seeds, "full" if force_control else "no_force_control", batch=batch, max_s=max_s,
                             wrap_env=instrument, execution=execution, n_action_steps=action_steps,
                             on_block=lambda ev, block, envs: log(f"{ev.variant.name}: {len(block)} trials, "
                                                                  f"{time.perf_counter() - t0:.0f} s wall so far"))
    return ev.runs


def evaluate(ckpt: Path, label: str, force_control: bool, seeds: list[int], out: Path, max_s: float | None,
             batch: int = 10, execution: str | None = None, action_steps: int | None = None) -> list:
    """Trials of one checkpoint on ``seeds`` (:func:`_rollouts`); cached per seed in
    ``out/traces/<label>/<seed>.npz``."""
    tdir = out / "traces" / label
    tdir.mkdir(parents=True, exist_ok=True)
    todo = [s for s in seeds if not (tdir / f"{s}.npz").exists()]
    if todo:
        for seed, r in zip(todo, _rollouts(ckpt, force_control, todo, max_s, batch, execution=execution,
                                           action_steps=action_steps)):
            reason = r["failure_reason"] or ""
            np.savez_compressed(tdir / f"{seed}.npz", success=r["success"], reason=reason, steps=r["steps"],
                                predicted=r["predicted_force"], sensed=r["sensed_force"])
            log(f"eval {label} seed {seed}: {'success' if r['success'] else reason} after {r['steps']} steps")
    trials = []
    for seed in seeds:
        z = np.load(tdir / f"{seed}.npz", allow_pickle=False)
        trials.append({"seed": int(seed), "success": bool(z["success"]), "failure_reason": str(z["reason"]),
                       "steps": int(z["steps"]), "predicted": z["predicted"], "sensed": z["sensed"]})
    return trials


def approach(ckpt: Path, label: str, force_control: bool, seeds: list[int], out: Path, max_s: float | None,
             body: str, batch: int = 10) -> list:
    """The rollouts of :func:`evaluate` again (same seeds, same blocks, same sampling noise),
    recording every step's :class:`ApproachProbe` reading; cached in ``out/approach/<label>/<seed>.npz``."""
    adir = out / "approach" / label
    adir.mkdir(parents=True, exist_ok=True)
    todo = [s for s in seeds if not (adir / f"{s}.npz").exists()]
    if todo:
        records: list[list] = []

        def instrument(env):
            probe, rec = ApproachProbe(env.world.model, body, env.world.hand.tip_bodies), []
            records.append(rec)

            def step(action, _step=env.step):
                res = _step(action)
                rec.append(probe(env.world.model, env.world.data))
                return res

            env.step = step
            return env

        runs = _rollouts(ckpt, force_control, todo, max_s, batch, instrument)
        for seed, r, rec in zip(todo, runs, records):
            a = np.asarray(rec, dtype=np.float64).reshape(-1, 2)
            np.savez_compressed(adir / f"{seed}.npz", gap=a[:, 0], rise=a[:, 1], success=r["success"])
            log(f"approach {label} seed {seed}: closest {a[:, 0].min() * 1e3:.1f} mm, "
                f"rise {a[:, 1].max() * 1e3:.1f} mm")
    rows = []
    for seed in seeds:
        z = np.load(adir / f"{seed}.npz")
        rows.append({"seed": int(seed), "gap": z["gap"], "rise": z["rise"]})
    return rows


def demo_approach(store_path: Path, task: str, hand: str, body: str, demo_seeds: range) -> list:
    """:class:`ApproachProbe` on the recorded demonstrations (each frame's ``qpos`` replayed with
    ``mj_forward``): what closest approach and lift a successful grasp shows."""
    import mujoco

    import benchmark.env as E
    from benchmark.dataset import EpisodeStore

    src = EpisodeStore.open(store_path)
    env = E.make(task, hand=hand, render=False)
    m, d = env.world.model, env.world.data
    rows = []
    for i in src.indices(success_only=True):
        seed = int(src.episode_meta(i)["seed"])
        if seed not in demo_seeds:
            continue
        arrays, _ = src.training_arrays(["qpos"], indices=[i])
        probe = ApproachProbe(m, body, env.world.hand.tip_bodies)
        rec = []
        for q in arrays["qpos"]:
            d.qpos[:] = q
            mujoco.mj_forward(m, d)
            rec.append(probe(m, d))
        a = np.asarray(rec, dtype=np.float64).reshape(-1, 2)
        rows.append({"seed": seed, "gap": a[:, 0], "rise": a[:, 1]})
    env.close()
    return rows


def approach_summary(rows: list, touch_m: float = 0.005) -> dict:
    closest = np.array([r["gap"].min() for r in rows])
    rise = np.array([r["rise"].max() for r in rows])
    return {"closest_mm_median": float(np.median(closest) * 1e3), "closest_mm_min": float(closest.min() * 1e3),
            "start_gap_mm_median": float(np.median([r["gap"][0] for r in rows]) * 1e3),
            f"within_{touch_m * 1e3:g}mm": int((closest < touch_m).sum()), "trials": len(rows),
            "max_rise_mm_median": float(np.median(rise) * 1e3),
            "per_trial": [{"seed": r["seed"], "closest_mm": float(c * 1e3), "closest_step": int(np.argmin(r["gap"])),
                           "max_rise_mm": float(z * 1e3)} for r, c, z in zip(rows, closest, rise)]}


def demo_replay(store_path: Path, task: str, hand: str, demo_seeds: range, out: Path) -> dict:
    """The force-control mechanism with a perfect policy: each successful demo's recorded action
    sequence (EE pose, joint targets, fingertip normal forces) replayed open loop from its own
    seed, with force control on (``full``) and off (``no_force_control``); the recorded forces
    play the predicted ones. Trials cached in ``out/traces/replay_<fc|nofc>/<seed>.npz``."""
    import benchmark.env as E
    from benchmark.dataset import EpisodeStore

    src = EpisodeStore.open(store_path)
    idx = [i for i in src.indices(success_only=True) if int(src.episode_meta(i)["seed"]) in demo_seeds]
    res = {}
    for label, fc in (("replay_fc", True), ("replay_nofc", False)):
        tdir = out / "traces" / label
        tdir.mkdir(parents=True, exist_ok=True)
        env = None
        trials = []
        for i in idx:
            seed = int(src.episode_meta(i)["seed"])
            f = tdir / f"{seed}.npz"
            if not f.exists():
                env = env or E.make(task, hand=hand, render=False, force_control=fc)
                acts = src.training_arrays(["action"], indices=[i])[0]["action"]
                env.reset(seed=seed)
                sensed, status = [], "running"
                for a in acts:
                    _, _, term, trunc, info = env.step(a)
                    sensed.append(info["fingertip_force"])
                    status = info["status"]
                    if term or trunc:
                        break
                np.savez_compressed(f, success=status == "success", reason=status, steps=len(sensed),
                                    predicted=acts[: len(sensed), -5:], sensed=np.asarray(sensed))
            z = np.load(f, allow_pickle=False)
            trials.append({"seed": seed, "success": bool(z["success"]), "failure_reason": str(z["reason"]),
                           "steps": int(z["steps"]), "predicted": z["predicted"], "sensed": z["sensed"]})
        if env is not None:
            env.close()
        res[label] = trials
    return res


def summary(trials: list) -> dict:
    reasons: dict[str, int] = {}
    for t in trials:
        if not t["success"]:
            reasons[t["failure_reason"]] = reasons.get(t["failure_reason"], 0) + 1
    return {"successes": int(sum(t["success"] for t in trials)), "trials": len(trials),
            "success_seeds": [t["seed"] for t in trials if t["success"]], "failures": reasons,
            "mean_steps": float(np.mean([t["steps"] for t in trials])) if trials else None}


def tracking(trials: list, threshold: float) -> dict:
    from reports.force_tracking import aggregate_tracking, force_tracking_stats

    per = [force_tracking_stats(t["predicted"], t["sensed"], threshold) for t in trials]
    # every step, in contact or not: does the sensed force rise and fall with the predicted one?
    every = [force_tracking_stats(t["predicted"], t["sensed"], -np.inf) for t in trials]
    return {"aggregate": aggregate_tracking(per), "aggregate_all_steps": aggregate_tracking(every),
            "per_trial": [{"seed": t["seed"], "thumb": p["thumb"], "overall": p["overall"]}
                          for t, p in zip(trials, per)]}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(prog="kinedex-bench policy-check", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--task", default="bottle_picking")
    ap.add_argument("--hand", default="xhand")
    ap.add_argument("--demos", type=int, default=20)
    ap.add_argument("--demo-seed", type=int, default=0)
    ap.add_argument("--demo-noise", type=float, default=0.0,
                    help="m: std of the position noise the oracle's executed commands get while its clean ones are "
                         "recorded (DART), up to the hand's first contact; 0 = noiseless demos")
    ap.add_argument("--demo-noise-contact", type=float, default=0.0,
                    help="m: the DART noise's std after the hand's first contact (default 0: what the bottle "
                         "survives, the cup does not)")
    ap.add_argument("--height", type=int, default=48)
    ap.add_argument("--width", type=int, default=64)
    ap.add_argument("--preset", default="quick")
    ap.add_argument("--obs-mode", default="rgb", choices=tuple(OBS_MODES),
                    help="rgb: cameras + tactile + proprioception; state: the true scene instead of the cameras")
    budget = ap.add_mutually_exclusive_group()
    budget.add_argument("--steps", type=int, default=None, help="training steps (default 1500 unless --epochs)")
    budget.add_argument("--epochs", type=int, default=None, help="training budget in passes over the demos")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="any DiffusionConfig field, VALUE as JSON (e.g. --set execution='\"receding\"' "
                         "--set proprio_noise=0.1); repeatable")
    ap.add_argument("--skip-untrained", action="store_true", help="skip the 0-step baseline")
    ap.add_argument("--eval-execution", default=None, choices=EXECUTIONS,
                    help="execute the trained weights this way instead of as the config says")
    ap.add_argument("--eval-action-steps", type=int, default=None,
                    help="receding execution: actions executed per chunk instead of the config's n_action_steps")
    ap.add_argument("--skip-replay", action="store_true", help="skip replaying the demos' actions")
    ap.add_argument("--batch-size", type=int, default=32)
    ap.add_argument("--lr", type=float, default=None, help="default: the preset's")
    ap.add_argument("--warmup-steps", type=int, default=50)
    ap.add_argument("--prediction-type", default=None, choices=("epsilon", "sample"), help="default: the preset's")
    ap.add_argument("--proprio-min-range", type=float, default=None, help="default: the preset's")
    ap.add_argument("--crop-ratio", type=float, default=None, help="default: the preset's")
    ap.add_argument("--train-seed", type=int, default=0)
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--eval-seed", type=int, default=1000)
    ap.add_argument("--max-s", type=float, default=None, help="trial time limit (default: the task's)")
    ap.add_argument("--force-threshold", type=float, default=0.5, help="N; contact = predicted force above it")
    ap.add_argument("--skip-force", action="store_true", help="skip the no_force_control evaluation")
    ap.add_argument("--approach-body", default=None,
                    help="also rerun the trained and 0-step rollouts recording the fingertips' closest distance "
                         "to this body and its lift (and the same on the demos), e.g. bottle")
    ap.add_argument("--out", default="runs/policy_learning")
    args = ap.parse_args(argv)

    import torch

    from policies.diffusion.configuration import make_config

    torch.set_num_threads(1)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    if args.eval_seed < args.demo_seed + args.demos and args.eval_seed + args.trials > args.demo_seed:
        raise SystemExit("evaluation seeds overlap the demonstration seeds")
    from benchmark.provenance import provenance

    res: dict = {"args": vars(args), "command": "kinedex-bench policy-check " + " ".join(argv or sys.argv[1:]),
                 "provenance": provenance()}

    noise = (f"_dart{args.demo_noise * 1e3:g}mm" if args.demo_noise else "") + (
        f"_contact{args.demo_noise_contact * 1e3:g}mm" if args.demo_noise_contact else "")
    store = out / f"demos_{args.task}_{args.hand}_{args.height}x{args.width}{noise}.zarr"
    log(f"collecting {args.demos} oracle demos of {args.task} ({args.hand}, {args.height}x{args.width})")
    res["demos"] = collect_demos(args.task, args.hand, args.demos, args.demo_seed, args.height, args.width, store,
                                 args.demo_noise, args.demo_noise_contact)
    log(f"demos: {res['demos']}")

    over = {"image_shape": (args.height, args.width), "batch_size": args.batch_size,
            "warmup_steps": args.warmup_steps}
    for name in ("lr", "prediction_type", "proprio_min_range", "crop_ratio"):
        if getattr(args, name) is not None:
            over[name] = getattr(args, name)
    over.update(parse_sets(args.set))
    cfg = make_config(args.preset, obs_mode=args.obs_mode, **over)
    demo_seeds = range(args.demo_seed, args.demo_seed + args.demos)
    if args.steps is None and args.epochs is None:
        args.steps = 1500
    budget = f"{args.steps}" if args.steps is not None else f"{args.epochs}ep"
    # the tag names the run's directories: readable, plus a hash of everything that shapes training
    ident = json.dumps({"config": cfg.to_dict(), "seed": args.train_seed}, sort_keys=True, default=str)
    tag = (f"{args.preset}_{args.obs_mode}_b{args.batch_size}_lr{cfg.lr:g}_s{args.train_seed}_"
           f"{hashlib.sha256(ident.encode()).hexdigest()[:8]}")
    trained = make_trainer(store, out / f"train_{tag}_{budget}", cfg, args.steps, args.train_seed, demo_seeds,
                           args.epochs)
    res["config"] = {k: v for k, v in trained.config.to_dict().items()}
    res["params"] = int(sum(p.numel() for p in trained.policy.parameters()))
    log(f"training full ({args.preset}, {args.obs_mode}, {res['params']} params, {len(trained.dataset)} samples) "
        f"for {trained.total_steps} steps")
    res["train"] = train(trained, "train")
    if not args.skip_untrained:
        untrained = make_trainer(store, out / f"train_{tag}_0", cfg, 0, args.train_seed, demo_seeds)
        res["train_0"] = train(untrained, "train-0")
    log(f"loss {res['train']['loss_first']:.4f} -> {res['train']['loss_last']:.4f}; "
        f"{res['train']['s_per_step']} s/step, {res['train']['cpu_s']:.0f} CPU-s")

    seeds = list(range(args.eval_seed, args.eval_seed + args.trials))
    res["eval_seeds"] = seeds
    ex, sfx = args.eval_execution, f"_{args.eval_execution}" if args.eval_execution else ""
    na = args.eval_action_steps
    sfx += f"_na{na}" if na else ""
    evals = {"trained": evaluate(Path(res["train"]["checkpoint"]), f"{tag}_{budget}{sfx}", True, seeds, out,
                                 args.max_s, execution=ex, action_steps=na)}
    if not args.skip_untrained:
        evals["untrained"] = evaluate(Path(res["train_0"]["checkpoint"]), f"{tag}_0{sfx}", True, seeds, out,
                                      args.max_s, execution=ex, action_steps=na)
    if not args.skip_force:
        evals["trained_no_force_control"] = evaluate(Path(res["train"]["checkpoint"]), f"{tag}_{budget}_nofc{sfx}",
                                                     False, seeds, out, args.max_s, execution=ex, action_steps=na)
    res["eval"] = {k: summary(v) for k, v in evals.items()}
    if "untrained" in evals:
        res["paired"] = {
            "trained_only": [a["seed"] for a, b in zip(evals["trained"], evals["untrained"]) if a["success"]
                             and not b["success"]],
            "untrained_only": [a["seed"] for a, b in zip(evals["trained"], evals["untrained"]) if b["success"]
                               and not a["success"]],
        }
    res["force_tracking"] = {k: tracking(v, args.force_threshold) for k, v in evals.items()
                             if k in ("trained", "trained_no_force_control")}
    res["replay"] = {}
    if not args.skip_replay:
        replays = demo_replay(store, args.task, args.hand, demo_seeds, out)
        res["replay"] = {k: summary(v) for k, v in replays.items()}
        res["force_tracking"].update({k: tracking(v, args.force_threshold) for k, v in replays.items()})
    if args.approach_body and "untrained" in evals:
        body = args.approach_body
        rows = {"demos": demo_approach(store, args.task, args.hand, body, demo_seeds),
                "trained": approach(Path(res["train"]["checkpoint"]), f"{tag}_{budget}", True, seeds, out,
                                    args.max_s, body),
                "untrained": approach(Path(res["train_0"]["checkpoint"]), f"{tag}_0", True, seeds, out, args.max_s,
                                      body)}
        res["approach"] = {"body": body, **{k: approach_summary(v) for k, v in rows.items()}}
        for k, v in res["approach"].items():
            if k != "body":
                log(f"approach {k}: closest {v['closest_mm_median']:.1f} mm median (start "
                    f"{v['start_gap_mm_median']:.1f}), {v['within_5mm']}/{v['trials']} within 5 mm, "
                    f"lift {v['max_rise_mm_median']:.1f} mm median")
    res["wall_s"] = time.perf_counter() - t_start
    (out / "results.json").write_text(json.dumps(res, indent=2, default=float))
    for k, v in {**res["eval"], **res["replay"]}.items():
        log(f"{k}: {v['successes']}/{v['trials']} {v['failures']}")
    for k, v in res["force_tracking"].items():
        a = v["aggregate"]
        log(f"force tracking {k}: thumb r {a['thumb']['r_mean']:.2f} mae {a['thumb']['mae']:.2f} N; "
            f"overall r {a['overall']['r_mean']:.2f} mae {a['overall']['mae']:.2f} N")
    log(f"results in {out / 'results.json'}")
    return res


if __name__ == "__main__":
    main()
