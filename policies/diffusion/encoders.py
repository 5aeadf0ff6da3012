"""Observation encoders: a GroupNorm ResNet with a spatial-softmax head per camera, and a tactile
encoder whose 1-D conv net is shared by the five fingers.

Shapes (N = batch * obs_horizon frames):
* ``ResNetImageEncoder``:  (N, 3, H, W) float in [0, 1] -> (N, feature_dim)
* ``TactileEncoder``:      (N, 5, 120, 3) normalised taxel forces -> (N, embed_dim);
  ``per_finger``:          (N, 5, 120, 3) -> (N, 5, F), the same weights applied to every finger.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


def group_norm(ch: int) -> nn.GroupNorm:
    """Diffusion Policy's BatchNorm replacement: ch // 16 groups (at least 1)."""
    return nn.GroupNorm(max(1, ch // 16), ch)


class BasicBlock(nn.Module):
    """ResNet BasicBlock (two 3x3 convs) with GroupNorm; (N, C_in, H, W) -> (N, C_out, H/s, W/s)."""

    def __init__(self, in_ch: int, out_ch: int, stride: int = 1):
        super().__init__()
        self.conv1 = nn.Conv2d(in_ch, out_ch, 3, stride, 1, bias=False)
        self.norm1 = group_norm(out_ch)
        self.conv2 = nn.Conv2d(out_ch, out_ch, 3, 1, 1, bias=False)
        self.norm2 = group_norm(out_ch)
        self.downsample = None
        if stride != 1 or in_ch != out_ch:
            self.downsample = nn.Sequential(nn.Conv2d(in_ch, out_ch, 1, stride, bias=False), group_norm(out_ch))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        out = F.relu(self.norm1(self.conv1(x)))
        out = self.norm2(self.conv2(out))
        identity = x if self.downsample is None else self.downsample(x)
        return F.relu(out + identity)


class SpatialSoftmax(nn.Module):
    """Keypoint head: (N, C, h, w) -> (N, 2K) expected (x, y) in [-1, 1] of K learned heat maps."""

    def __init__(self, in_ch: int, num_keypoints: int):
        super().__init__()
        self.keypoints = nn.Conv2d(in_ch, num_keypoints, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        heat = self.keypoints(x)
        n, k, h, w = heat.shape
        attn = torch.softmax(heat.reshape(n, k, h * w), dim=-1)
        ys, xs = torch.meshgrid(
            torch.linspace(-1, 1, h, device=x.device),
            torch.linspace(-1, 1, w, device=x.device),
            indexing="ij",
        )
        grid = torch.stack([xs.reshape(-1), ys.reshape(-1)], dim=-1).to(attn.dtype)  # (h*w, 2)
        return (attn @ grid).reshape(n, 2 * k)


class ResNetImageEncoder(nn.Module):
    """ResNet (7x7 stem, max-pool, one stage per width) -> spatial softmax -> Linear.

    ``channels=(64, 128, 256, 512), blocks=(2, 2, 2, 2)`` is ResNet-18 (8 BasicBlocks) without its
    average pool and classifier; BatchNorm is replaced by GroupNorm as in Diffusion Policy.

    The keypoints are projected by a plain Linear with no activation, as robomimic's ``VisualCore``
    (``SpatialSoftmax`` -> flatten -> ``Linear``) used by Diffusion Policy does: a ReLU here zeroed
    most of the image feature (66-79 % of its entries exactly 0 on the bottle-picking demos), and
    the policy's conditioning lost the image. Checkpoints made with the ReLU head (``out.0.*``
    parameters) no longer load (``out.*``): they were trained with a different network.
    """

    def __init__(
        self,
        channels: tuple[int, ...] = (64, 128, 256, 512),
        blocks: tuple[int, ...] = (2, 2, 2, 2),
        num_keypoints: int = 32,
        feature_dim: int = 64,
    ):
        super().__init__()
        stem = channels[0]
        self.stem = nn.Sequential(
            nn.Conv2d(3, stem, 7, 2, 3, bias=False), group_norm(stem), nn.ReLU(), nn.MaxPool2d(3, 2, 1)
        )
        layers, in_ch = [], stem
        for i, (ch, n) in enumerate(zip(channels, blocks)):
            for j in range(n):
                layers.append(BasicBlock(in_ch, ch, stride=2 if (i > 0 and j == 0) else 1))
                in_ch = ch
        self.layers = nn.Sequential(*layers)
        self.pool = SpatialSoftmax(in_ch, num_keypoints)
        self.out = nn.Linear(2 * num_keypoints, feature_dim)  # no activation: see the class docstring
        self.feature_dim = feature_dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(self.pool(self.layers(self.stem(x))))


class TactileEncoder(nn.Module):
    """One 1-D conv net over the taxels of a finger, shared by all fingers, then an MLP over 5 * F."""

    def __init__(
        self,
        n_fingers: int = 5,
        n_taxels: int = 120,
        taxel_channels: int = 3,
        channels: tuple[int, ...] = (32, 64, 64),
        finger_dim: int = 32,
        hidden_dim: int = 256,
        embed_dim: int = 64,
    ):
        super().__init__()
        self.n_fingers, self.n_taxels, self.taxel_channels = n_fingers, n_taxels, taxel_channels
        convs, in_ch = [], taxel_channels
        for ch in channels:
            convs += [nn.Conv1d(in_ch, ch, 5, stride=2, padding=2), group_norm(ch), nn.Mish()]
            in_ch = ch
        self.finger_net = nn.Sequential(*convs, nn.AdaptiveAvgPool1d(1), nn.Flatten(), nn.Linear(in_ch, finger_dim))
        self.mlp = nn.Sequential(
            nn.Linear(n_fingers * finger_dim, hidden_dim), nn.Mish(), nn.Linear(hidden_dim, embed_dim)
        )
        self.embed_dim = embed_dim

    def per_finger(self, x: torch.Tensor) -> torch.Tensor:
        """(N, fingers, taxels, 3) -> (N, fingers, F)."""
        n, f, t, c = x.shape
        if (f, t, c) != (self.n_fingers, self.n_taxels, self.taxel_channels):
            raise ValueError(f"tactile shape {(f, t, c)} != {(self.n_fingers, self.n_taxels, self.taxel_channels)}")
        feats = self.finger_net(x.reshape(n * f, t, c).transpose(1, 2))
        return feats.reshape(n, f, -1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.mlp(self.per_finger(x).flatten(1))
