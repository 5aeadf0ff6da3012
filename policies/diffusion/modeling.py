"""`DiffusionPolicy`: visuo-tactile Diffusion Policy (DDPM training, DDIM inference).

Batch layout (raw, un-normalised values, as produced by :class:`policies.data.SequenceDataset`):
    ``{cam}_rgb`` (B, To, H, W, 3) uint8 per camera, ``tactile`` (B, To, 5, 120, 3) float N,
    ``ee_pose`` (B, To, 6), ``hand_qpos`` (B, To, J), ``action`` (B, Ta, A).
Global conditioning (B, To * D) concatenates over the To observation frames
    [image feature of each camera, tactile embedding (if ``use_tactile``), normalised proprio].
The action chunk starts at the current step: row 0 of ``predict_chunk`` is the action for now.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from ..base import Policy
from ..data import object_relative
from ..normalizer import Normalizer
from .configuration import ROBOT_STATE_KEYS, DiffusionConfig
from .encoders import ResNetImageEncoder, TactileEncoder
from .schedulers import DDIMScheduler
from .unet import ConditionalUnet1D


class DiffusionPolicy(nn.Module, Policy):
    def __init__(self, config: DiffusionConfig, normalizer: Normalizer):
        super().__init__()
        if config.action_dim is None or config.proprio_dim is None:
            raise ValueError("config.action_dim / proprio_dim unset: use config.with_data_dims(...)")
        self.config, self.normalizer = config, normalizer
        channels, blocks = config.resnet_layout
        self.image_encoders = nn.ModuleDict(
            {
                cam: ResNetImageEncoder(channels, blocks, config.spatial_softmax_keypoints, config.image_feature_dim)
                for cam in config.cameras
            }
        )
        self.tactile_encoder = None
        if config.use_tactile:
            self.tactile_encoder = TactileEncoder(
                config.n_fingers, config.n_taxels, config.taxel_channels, config.tactile_channels,
                config.tactile_finger_dim, config.tactile_hidden_dim, config.tactile_embed_dim,
            )  # fmt: skip
        per_frame = len(config.cameras) * config.image_feature_dim + config.proprio_dim
        per_frame += config.tactile_embed_dim if config.use_tactile else 0
        self.global_cond_dim = config.obs_horizon * per_frame
        self.unet = ConditionalUnet1D(
            config.action_dim, self.global_cond_dim, config.diffusion_step_embed_dim,
            config.down_dims, config.kernel_size, config.n_groups,
        )  # fmt: skip
        self.scheduler = DDIMScheduler(
            config.num_train_timesteps, config.beta_schedule, config.clip_sample, config.clip_sample_range,
            config.prediction_type,
        )
        self._generator: torch.Generator | None = None
        self._generators: list[torch.Generator] = []

    @property
    def device(self) -> torch.device:
        return next(self.parameters()).device

    # --- conditioning ------------------------------------------------------------------------------
    def encode_obs(self, obs: Mapping[str, torch.Tensor], generator: torch.Generator | None = None) -> torch.Tensor:
        """Batch of observation windows (B, To, ...) -> global conditioning (B, To * D); while
        training, ``config.proprio_noise`` perturbs the robot's own state (drawn with ``generator``)."""
        cfg = self.config
        b, to = obs[cfg.proprio_keys[0]].shape[:2]
        feats = []
        for cam, enc in self.image_encoders.items():
            key = f"{cam}_rgb"
            img = self.normalizer.normalize(key, obs[key].to(self.device))  # (B, To, H, W, 3) in [0, 1]
            img = img.reshape(b * to, *img.shape[2:]).permute(0, 3, 1, 2)
            if tuple(img.shape[-2:]) != tuple(cfg.image_shape):
                img = F.interpolate(img, size=tuple(cfg.image_shape), mode="bilinear", align_corners=False)
            feats.append(enc(self.crop(img)).reshape(b, to, -1))
        if self.tactile_encoder is not None:
            tac = self.normalizer.normalize("tactile", obs["tactile"].to(self.device))
            feats.append(self.tactile_encoder(tac.reshape(b * to, *tac.shape[2:])).reshape(b, to, -1))
        for key in cfg.proprio_keys:
            x = self.normalizer.normalize(key, obs[key].to(self.device))
            if self.training and cfg.proprio_noise > 0 and key in ROBOT_STATE_KEYS:
                x = x + cfg.proprio_noise * torch.randn(x.shape, generator=generator).to(self.device)
            feats.append(x.reshape(b, to, -1))
        if cfg.object_rel_dim:
            rel = object_relative(obs["object_state"].to(self.device), obs["ee_pose"].to(self.device),
                                  cfg.object_pos_dims)
            feats.append(self.normalizer.normalize("object_rel", rel).reshape(b, to, -1))
        return torch.cat(feats, dim=-1).reshape(b, -1)

    def crop(self, img: torch.Tensor) -> torch.Tensor:
        """(N, 3, H, W) -> (N, 3, h, w) of ``config.crop_shape``: a random crop per image while
        training (drawn from torch's global generator, seeded by the trainer), the centre crop
        otherwise."""
        (h, w), (H, W) = self.config.crop_shape, img.shape[-2:]
        if (h, w) == (H, W):
            return img
        if not self.training:
            y, x = (H - h) // 2, (W - w) // 2
            return img[..., y : y + h, x : x + w]
        n = img.shape[0]
        ys = torch.randint(0, H - h + 1, (n,)).tolist()
        xs = torch.randint(0, W - w + 1, (n,)).tolist()
        return torch.stack([img[i, :, y : y + h, x : x + w] for i, (y, x) in enumerate(zip(ys, xs))])

    # --- training ----------------------------------------------------------------------------------
    def compute_loss(self, batch: Mapping[str, torch.Tensor], generator: torch.Generator | None = None) -> torch.Tensor:
        """MSE of the network's noise (or clean-chunk, per ``prediction_type``) prediction on a batch;
        ``generator`` (on the CPU) fixes noise and steps."""
        cond = self.encode_obs(batch, generator)
        action = self.to_relative(batch["action"].to(self.device), batch)
        action = self.normalizer.normalize("action", action)  # (B, Ta, A)
        b = action.shape[0]
        noise = torch.randn(action.shape, generator=generator).to(self.device)
        t = torch.randint(0, self.scheduler.num_train_timesteps, (b,), generator=generator).to(self.device)
        pred = self.unet(self.scheduler.add_noise(action, noise, t), t, cond)
        return F.mse_loss(pred, self.scheduler.target(action, noise))

    # --- inference ---------------------------------------------------------------------------------
    @torch.no_grad()
    def sample_actions(self, obs: Mapping[str, torch.Tensor], generator: torch.Generator | None = None,
                       noise: torch.Tensor | None = None) -> torch.Tensor:
        """DDIM sampling: (B, To, ...) observations -> (B, Ta, A) un-normalised actions, starting
        from ``noise`` (B, Ta, A) when given, else from normal noise drawn with ``generator``."""
        cond = self.encode_obs(obs)
        b, cfg = cond.shape[0], self.config
        if noise is None:
            noise = torch.randn((b, cfg.action_horizon, cfg.action_dim), generator=generator)
        x = noise.to(self.device)
        self.scheduler.set_timesteps(cfg.num_inference_steps)
        for t in self.scheduler.timesteps:
            pred = self.unet(x, torch.full((b,), int(t), device=self.device), cond)
            x = self.scheduler.step(pred, int(t), x)
        return self.to_relative(self.normalizer.unnormalize("action", x), obs, sign=1.0)

    def to_relative(self, action: torch.Tensor, obs: Mapping[str, torch.Tensor], sign: float = -1.0) -> torch.Tensor:
        """With ``relative_actions``: (B, Ta, A) chunks with the current ee_pose (the last frame of
        the obs window) subtracted from (``sign`` -1) or added back to (+1) their first 6 dims;
        otherwise ``action`` unchanged."""
        if not self.config.relative_actions:
            return action
        ee = torch.as_tensor(obs["ee_pose"]).to(action.device, action.dtype)[:, -1:, :6]
        out = action.clone()
        out[..., :6] = out[..., :6] + sign * ee
        return out

    def stack_history(self, obs_history: Sequence[Mapping[str, np.ndarray]] | Mapping[str, np.ndarray]) -> dict:
        """A list of obs dicts (oldest first) or a dict of (To, ...) arrays -> batch of one window."""
        to = self.config.obs_horizon
        if isinstance(obs_history, Mapping):
            stacked = {k: np.asarray(obs_history[k]) for k in self.config.obs_keys}
        else:
            hist = list(obs_history)[-to:]
            if not hist:
                raise ValueError("empty observation history")
            stacked = {k: np.stack([np.asarray(o[k]) for o in hist]) for k in self.config.obs_keys}
        out = {}
        for k, v in stacked.items():
            if len(v) < to:  # pad by repeating the first frame, like the training sampler
                v = np.concatenate([np.repeat(v[:1], to - len(v), axis=0), v])
            out[k] = torch.from_numpy(np.ascontiguousarray(v[-to:]))[None]
        return out

    def reset(self, seed: int | None = None) -> None:
        self._generator = None if seed is None else torch.Generator().manual_seed(int(seed))

    def predict_chunk(self, obs_history, seed: int | None = None) -> np.ndarray:
        """(To observation frames) -> (action_horizon, A) float32; ``seed`` overrides the episode RNG."""
        gen = torch.Generator().manual_seed(int(seed)) if seed is not None else self._generator
        was_training = self.training
        self.eval()
        try:
            act = self.sample_actions(self.stack_history(obs_history), generator=gen)
        finally:
            self.train(was_training)
        return act[0].cpu().numpy().astype(np.float32)

    def predict(self, obs_history) -> np.ndarray:
        return self.predict_chunk(obs_history)

    # --- batched inference over parallel episodes (see policies.rollout.run_policy_episodes) -------
    def reset_batch(self, seeds: Sequence[int]) -> None:
        """Start len(seeds) parallel episodes, each with its own seeded sampling noise."""
        self._generators = [torch.Generator().manual_seed(int(s)) for s in seeds]

    def predict_batch(self, obs_histories: Sequence, rows: Sequence[int]) -> np.ndarray:
        """Histories of the episodes ``rows`` (indices into the last ``reset_batch``) -> (len(rows),
        action_horizon, A) float32, in one network pass per denoising step."""
        cfg = self.config
        windows = [self.stack_history(h) for h in obs_histories]
        obs = {k: torch.cat([w[k] for w in windows]) for k in windows[0]}
        noise = torch.cat([torch.randn((1, cfg.action_horizon, cfg.action_dim), generator=self._generators[r])
                           for r in rows])
        was_training = self.training
        self.eval()
        try:
            act = self.sample_actions(obs, noise=noise)
        finally:
            self.train(was_training)
        return act.cpu().numpy().astype(np.float32)
