"""`DiffusionConfig`: every hyper-parameter of the Diffusion Policy, plus named presets as data.

Presets (``PRESETS``) are plain dicts of overrides on top of the dataclass defaults, so a run's
configuration is always ``DiffusionConfig(**PRESETS[name], **overrides)`` and is saved, as a dict,
inside every checkpoint:

* ``tiny``  - for tests: a network that trains a step in milliseconds on one CPU core;
* ``quick`` - a two-level U-Net, down dims (64, 128), small ResNet, 96x128 frames, x0 prediction:
  CPU-friendly benchmark runs (<= 60 ms per chunk on one core);
* ``paper`` - down dims (256, 512, 1024), ResNet-18 with GroupNorm, 240x320 frames (random
  216x288 crops in training, as DP's real-robot config), obs horizon 2,
  chunk 16, 100 DDPM training steps, 16 DDIM inference steps (KineDex / Diffusion Policy).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from .schedulers import PREDICTION_TYPES

IMAGE_ENCODERS = ("resnet18", "resnet_small")
#: observation modes (ManiSkill / robomimic): what the policy is conditioned on, as config overrides.
#: ``rgb``: the cameras, tactile and proprioception (what a real robot has); ``state``: the true
#: scene (``object_state``: every object's pose and the task's values, and each object's offset from
#: the tcp, ``object_relative``) instead of the cameras - the harness's self-check, since a recipe
#: that cannot learn from perfect state will not from pixels
OBS_MODES: dict[str, dict[str, Any]] = {
    "rgb": dict(cameras=("front", "wrist"), proprio_keys=("ee_pose", "hand_qpos")),
    "state": dict(cameras=(), proprio_keys=("object_state", "ee_pose", "hand_qpos"), object_relative=True),
}
#: the robot's own state among the proprioceptive keys (what ``proprio_noise`` perturbs)
ROBOT_STATE_KEYS = ("ee_pose", "hand_qpos")
#: how a policy's chunks are executed: ``ensemble`` (ACT temporal ensembling, a chunk every step,
#: KineDex's choice) or ``receding`` (Diffusion Policy's: the first ``n_action_steps`` of a chunk,
#: then a new one - n_action_steps times fewer denoiser calls)
EXECUTIONS = ("ensemble", "receding")
# (channels per stage, BasicBlocks per stage) of each image encoder kind
RESNET_LAYOUTS: dict[str, tuple[tuple[int, ...], tuple[int, ...]]] = {
    "resnet18": ((64, 128, 256, 512), (2, 2, 2, 2)),
    "resnet_small": ((16, 32, 64, 128), (1, 1, 1, 1)),
}


@dataclass(frozen=True)
class DiffusionConfig:
    # horizons (DP convention: obs window ends at the current step t; the action chunk starts at t)
    obs_horizon: int = 2
    action_horizon: int = 16  # chunk length
    n_action_steps: int = 8  # actions executed per chunk when no temporal ensembling is used
    # diffusion
    num_train_timesteps: int = 100  # DDPM
    num_inference_steps: int = 16  # DDIM
    beta_schedule: str = "squaredcos_cap_v2"
    clip_sample: bool = True
    clip_sample_range: float = 1.0
    prediction_type: str = "epsilon"  # "epsilon" (DP default) | "sample" (x0); see schedulers.DDIMScheduler
    # conditional 1-D U-Net
    down_dims: tuple[int, ...] = (256, 512, 1024)
    kernel_size: int = 5
    n_groups: int = 8
    diffusion_step_embed_dim: int = 128
    # vision
    cameras: tuple[str, ...] = ("front", "wrist")
    image_encoder: str = "resnet18"  # "resnet18" | "resnet_small"
    image_channels: tuple[int, ...] | None = None  # override of the kind's stage widths
    image_blocks: tuple[int, ...] | None = None  # override of the kind's blocks per stage
    image_shape: tuple[int, int] = (240, 320)  # (H, W) frames are resized to
    # crop augmentation (Diffusion Policy / robomimic CropRandomizer): the encoder sees a
    # crop_ratio-sized crop, random per image while training, the centre one at inference; 1 = off
    crop_ratio: float = 1.0
    spatial_softmax_keypoints: int = 32
    image_feature_dim: int = 64  # per camera and frame
    # touch
    use_tactile: bool = True
    n_fingers: int = 5
    n_taxels: int = 120
    taxel_channels: int = 3
    tactile_channels: tuple[int, ...] = (32, 64, 64)  # 1-D conv widths, shared over fingers
    tactile_finger_dim: int = 32  # per-finger feature F
    tactile_hidden_dim: int = 256
    tactile_embed_dim: int = 64
    # proprioception (concatenated in this order) and action, both read from the data
    obs_mode: str = "rgb"  # a key of OBS_MODES; make_config applies its overrides
    proprio_keys: tuple[str, ...] = ("ee_pose", "hand_qpos")
    # std (in normalised units, where the demos span [-1, 1]) of Gaussian noise added to the robot's
    # own state (ROBOT_STATE_KEYS) while training: against the copycat failure of behaviour cloning
    # with proprioception (the policy repeating its own pose instead of reading the scene)
    proprio_noise: float = 0.0
    execution: str = "ensemble"  # one of EXECUTIONS
    # the chunk's tcp pose (the action's first 6 dims: position, rotation vector) relative to the
    # current ee_pose (the last observed frame), as UMI does, instead of absolute: the copy of its
    # own pose is then no shortcut, and one motion means one action wherever the object stands
    relative_actions: bool = False
    # state mode: also condition on each object's position relative to the tcp (object_state's
    # positions minus ee_pose's, world frame; ManiSkill's ``tcp_to_obj_pos``), so the offset a grasp
    # closes is one input, not the difference of two the network must learn to subtract.
    # ``object_pos_dims``: where each object's position starts in object_state (the trainer reads
    # it from the task, :meth:`benchmark.tasks.Task.state_layout`)
    object_relative: bool = False
    object_pos_dims: tuple[int, ...] = ()
    action_dim: int | None = None
    proprio_dim: int | None = None
    # smallest range (key units: m, rad) min-max normalisation gives a proprioceptive dimension, so
    # a joint the demos held still maps rollout jitter of a few mrad to ~0.1, not to 10+
    proprio_min_range: float = 0.05
    # the fingertip-force dims of the action (its last n_fingers) are normalised over the (100 - p)-th
    # to p-th percentile of the demos, not min to max (None: min-max), so one transient frame does not
    # set the force scale; predictions stay within that range (clip_sample)
    force_range_percentile: float | None = 99.5
    # optimisation
    lr: float = 1e-4
    betas: tuple[float, float] = (0.95, 0.999)
    weight_decay: float = 1e-6
    batch_size: int = 64
    lr_scheduler: str = "cosine"  # "cosine" (linear warm-up, cosine decay to 0) | "constant" (warm-up only)
    warmup_steps: int = 500
    num_epochs: int = 100
    max_steps: int | None = None  # overrides num_epochs when set
    grad_clip_norm: float | None = None
    # EMA (Diffusion Policy's EMAModel power schedule)
    use_ema: bool = True
    ema_power: float = 0.75
    ema_inv_gamma: float = 1.0
    ema_min_decay: float = 0.0
    ema_max_decay: float = 0.9999
    ema_update_after_step: int = 0
    preset: str = field(default="custom", compare=False)

    def __post_init__(self) -> None:
        if self.image_encoder not in IMAGE_ENCODERS:
            raise ValueError(f"image_encoder must be one of {IMAGE_ENCODERS}, got {self.image_encoder!r}")
        if not 1 <= self.num_inference_steps <= self.num_train_timesteps:
            raise ValueError("need 1 <= num_inference_steps <= num_train_timesteps")
        if not 0.5 <= self.crop_ratio <= 1.0:
            raise ValueError(f"crop_ratio must be in [0.5, 1], got {self.crop_ratio}")
        if self.cameras and min(self.feature_map_shape) < 2:
            raise ValueError(
                f"image_shape {self.image_shape} leaves a {self.feature_map_shape} feature map for the "
                "spatial softmax (needs >= 2x2): use larger frames or fewer ResNet stages"
            )
        if self.obs_mode not in OBS_MODES:
            raise ValueError(f"obs_mode must be one of {tuple(OBS_MODES)}, got {self.obs_mode!r}")
        if self.execution not in EXECUTIONS:
            raise ValueError(f"execution must be one of {EXECUTIONS}, got {self.execution!r}")
        if self.force_range_percentile is not None and not 50 < self.force_range_percentile <= 100:
            raise ValueError(f"force_range_percentile must be in (50, 100] or None, got {self.force_range_percentile}")
        if self.relative_actions and "ee_pose" not in self.proprio_keys:
            raise ValueError("relative_actions needs ee_pose among proprio_keys (the pose they are relative to)")
        if self.object_relative and not {"object_state", "ee_pose"} <= set(self.proprio_keys):
            raise ValueError("object_relative needs object_state and ee_pose among proprio_keys (obs_mode 'state')")
        if self.proprio_noise < 0:
            raise ValueError(f"proprio_noise must be >= 0, got {self.proprio_noise}")
        if self.lr_scheduler not in ("cosine", "constant"):
            raise ValueError(f"lr_scheduler must be 'cosine' or 'constant', got {self.lr_scheduler!r}")
        if self.prediction_type not in PREDICTION_TYPES:
            raise ValueError(f"prediction_type must be one of {PREDICTION_TYPES}, got {self.prediction_type!r}")
        if not 1 <= self.n_action_steps <= self.action_horizon:
            raise ValueError("need 1 <= n_action_steps <= action_horizon")

    # --- derived -------------------------------------------------------------------------------
    @property
    def resnet_layout(self) -> tuple[tuple[int, ...], tuple[int, ...]]:
        channels, blocks = RESNET_LAYOUTS[self.image_encoder]
        return tuple(self.image_channels or channels), tuple(self.image_blocks or blocks)

    @property
    def crop_shape(self) -> tuple[int, int]:
        """(H, W) the image encoder sees: ``image_shape`` scaled by ``crop_ratio``."""
        return tuple(max(1, int(round(n * self.crop_ratio))) for n in self.image_shape)

    @property
    def feature_map_shape(self) -> tuple[int, int]:
        """(h, w) the spatial softmax sees: every stride-2 layer rounds up (stem, max-pool, stages 2..)."""
        f = 2 ** (len(self.resnet_layout[0]) + 1)
        return tuple(-(-n // f) for n in self.crop_shape)

    @property
    def object_rel_dim(self) -> int:
        """Per-frame width of the object offsets (``object_relative``; 0 when off or no layout is known)."""
        return 3 * len(self.object_pos_dims) if self.object_relative else 0

    @property
    def image_keys(self) -> tuple[str, ...]:
        return tuple(f"{cam}_rgb" for cam in self.cameras)

    @property
    def obs_keys(self) -> tuple[str, ...]:
        """Observation keys the policy reads (and the dataset must provide)."""
        return self.image_keys + (("tactile",) if self.use_tactile else ()) + tuple(self.proprio_keys)

    def with_data_dims(self, action_dim: int, proprio_dim: int) -> DiffusionConfig:
        return dataclasses.replace(self, action_dim=int(action_dim), proprio_dim=int(proprio_dim))

    def replace(self, **changes: Any) -> DiffusionConfig:
        return dataclasses.replace(self, **changes)

    # --- (de)serialisation: plain python types only, so torch.load(weights_only=True) works ------
    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> DiffusionConfig:
        names = {f.name: f for f in dataclasses.fields(cls)}
        unknown = set(d) - set(names)
        if unknown:
            raise ValueError(f"unknown DiffusionConfig fields: {sorted(unknown)}")
        kw = {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}
        return cls(**kw)


PRESETS: dict[str, dict[str, Any]] = {
    # tiny: one U-Net level - with Chi's U-Net the top-level skip is unused, so deeper nets sit at
    # loss ~1 for the first ~100 steps; a single level learns a toy problem within a test's budget
    "tiny": dict(
        down_dims=(32,),
        kernel_size=3,
        diffusion_step_embed_dim=32,
        image_encoder="resnet_small",
        image_channels=(8, 16, 16),  # three stages: 32x48 frames -> 2x3 keypoint map
        image_blocks=(1, 1, 1),
        image_shape=(32, 48),
        spatial_softmax_keypoints=4,
        image_feature_dim=8,
        tactile_channels=(8, 8),
        tactile_finger_dim=4,
        tactile_hidden_dim=16,
        tactile_embed_dim=8,
        batch_size=8,
        warmup_steps=5,
        num_epochs=1,
        ema_update_after_step=0,
    ),
    # quick: sized for <= 60 ms per chunk (16 DDIM steps, batch 1, one CPU core). At batch 1 and a
    # 16-step chunk the U-Net's cost is its number of ops, not its width: two levels (8 residual
    # blocks instead of 12) cut a chunk from ~90 ms (64, 128, 256) to ~40 ms; 48x64 and 96x128 frames
    # cost about the same (the encoders run once per chunk, the U-Net 16 times)
    # x0 ("sample") prediction: on the CPU budget an epsilon model does not learn the conditioning
    # of the high-noise steps that choose the mode (bottle picking, 20 demos, 3000 steps: the hand
    # stops 24-68 mm short of the bottle; with sample prediction it touches it in 9 of 10 trials;
    # benchmark/app/policy_check.py). The paper preset keeps Diffusion Policy's epsilon
    "quick": dict(
        prediction_type="sample",
        down_dims=(64, 128),
        diffusion_step_embed_dim=64,
        image_encoder="resnet_small",
        image_shape=(96, 128),
        batch_size=64,
        warmup_steps=200,
    ),
    "paper": dict(
        down_dims=(256, 512, 1024),
        diffusion_step_embed_dim=128,
        image_encoder="resnet18",
        image_shape=(240, 320),
        crop_ratio=0.9,  # Diffusion Policy's real-robot image config: random 216x288 crops of 240x320
        obs_horizon=2,
        action_horizon=16,
        num_train_timesteps=100,
        num_inference_steps=16,
        batch_size=64,
        warmup_steps=500,
    ),
}


def make_config(preset: str = "quick", obs_mode: str = "rgb", **overrides: Any) -> DiffusionConfig:
    """``DiffusionConfig`` of a named preset in observation mode ``obs_mode`` (``OBS_MODES``),
    with ``overrides`` applied last."""
    if preset not in PRESETS:
        raise KeyError(f"unknown preset {preset!r}; valid presets: {', '.join(sorted(PRESETS))}")
    if obs_mode not in OBS_MODES:
        raise KeyError(f"unknown obs_mode {obs_mode!r}; valid: {', '.join(OBS_MODES)}")
    return DiffusionConfig(**{**PRESETS[preset], **OBS_MODES[obs_mode], "preset": preset, "obs_mode": obs_mode,
                              **overrides})
