"""kinedex-bench train --dataset D --variant V --profile P --out DIR [--resume] [--steps N]"""

from __future__ import annotations

from ._common import add_json_flag, emit_json

HELP = "train a policy variant on an episode store (successful episodes); writes DIR/last.pt and a loss log"


def add_arguments(p) -> None:
    p.add_argument("--dataset", required=True, help="episode store (zarr) written by collect/preprocess")
    p.add_argument("--variant", default="full")
    p.add_argument("--profile", default="quick", help="decides the network preset and the training length")
    p.add_argument("--out", required=True, help="output folder for last.pt and train_log.jsonl")
    p.add_argument("--resume", action="store_true", help="continue from OUT/last.pt")
    p.add_argument("--steps", type=int, help="override the number of optimisation steps")
    p.add_argument("--seed", type=int, default=0)
    add_json_flag(p)


def run(args) -> int:
    import sys
    from pathlib import Path

    from benchmark.app.pipeline.profiles import get_profile
    from benchmark.dataset import EpisodeStore
    from policies.diffusion.configuration import make_config
    from policies.trainer import Trainer
    from policies.variants import get_variant

    prof = get_profile(args.profile)
    variant = get_variant(args.variant)
    if not variant.needs_training:
        raise ValueError(f"variant {variant.name!r} reuses the checkpoint of {variant.checkpoint_variant!r}; "
                         f"train that one instead")
    store = EpisodeStore.open(args.dataset)
    cfg = make_config(prof.policy_preset, **prof.policy_overrides)
    keys = [k for k in store.keys if k in set(cfg.obs_keys) | {"action"} or k.endswith("_rgb_inpainted")]
    arrays, ends = store.training_arrays(keys, success_only=True)
    if len(ends) == 0:
        raise ValueError(f"{args.dataset} holds no successful episodes to train on")
    m = store.episode_meta(store.indices(success_only=True)[0])
    out = Path(args.out)
    if (out / "last.pt").exists() and not args.resume:
        raise ValueError(f"{out}/last.pt exists: pass --resume to continue it, or choose another --out")
    trainer = Trainer(cfg, arrays, ends, out, variant, seed=args.seed,
                      max_steps=args.steps if args.steps else prof.train_steps,
                      num_epochs=None if (args.steps or prof.train_steps) else prof.train_epochs,
                      progress=sys.stderr.isatty(),
                      metadata={"task": m["task"], "hand": m["hand"], "collector": m["collector"],
                                "demos": int(len(ends)), "height": int(arrays["front_rgb"].shape[1]),
                                "width": int(arrays["front_rgb"].shape[2]), "dataset": str(args.dataset)})
    res = trainer.train(resume=args.resume)
    summary = {"checkpoint": str(res.checkpoint_path), "log": str(res.log_path), "step": res.step,
               "epoch": res.epoch, "demos": int(len(ends)), "variant": variant.name,
               "first_loss": res.losses[0] if res.losses else None, "last_loss": res.losses[-1] if res.losses else None}
    if args.json:
        emit_json(summary)
    else:
        print(f"trained {variant.name} for {res.step} steps on {len(ends)} demos -> {res.checkpoint_path}")
    return 0
