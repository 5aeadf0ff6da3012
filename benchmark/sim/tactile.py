"""Fingertip tactile arrays from MuJoCo's native contact sensor.

Each pad carries a ``contact`` sensor (geom1 = pad, up to 8 contacts, reduce = maxforce) with the
fields found, force (contact frame), pos, normal, tangent (13 numbers per slot). At the
observation rate these are turned, for all five pads at once and without a Python loop over
contacts, into a 10 x 12 grid of 3-D forces per pad: each contact's force is spread onto the
taxels with a Gaussian kernel normalised to sum to one, so the taxel forces of a pad add up to
exactly the force on the pad (force conserving).

Pad frame (site ``pad_<finger>``): +x points out of the pad (palmar normal), +z along the finger
towards the tip, +y across it. Channels per taxel: normal (compression, >= 0 for a push),
shear-x (along +z of the pad, towards the tip), shear-y (along +y).
"""

from __future__ import annotations

import mujoco
import numpy as np

from .robots import FINGERS, HandSpec

ROWS, COLS = 10, 12            # along the finger, across it
N_TAXELS = ROWS * COLS
SLOTS = 8
FIELDS = 13                    # found(1) force(3) pos(3) normal(3) tangent(3)


class TactileArray:
    """Reads five pads' contact sensors and returns taxel forces.

    ``read(data) -> (tactile (5, 120, 3), fingertip_force (5, 3))`` in newtons, pad frames.
    """

    def __init__(self, model: mujoco.MjModel, hand: HandSpec, sigma: float | None = None):
        hx, hy, hz = hand.pad_size
        self.site_ids = np.array([model.site(f"pad_{f}").id for f in FINGERS])
        adr = [model.sensor_adr[model.sensor(f"contact_{f}").id] for f in FINGERS]
        self.sensor_idx = (np.asarray(adr)[:, None] + np.arange(SLOTS * FIELDS)[None, :]).reshape(-1)
        # taxel centres in the pad plane: (120, 2) as (y, z) in the pad frame
        zs = (np.arange(ROWS) + 0.5) / ROWS * 2 * hz - hz
        ys = (np.arange(COLS) + 0.5) / COLS * 2 * hy - hy
        zz, yy = np.meshgrid(zs, ys, indexing="ij")
        self.taxel_yz = np.stack([yy.ravel(), zz.ravel()], axis=1)
        self.half = np.array([hy, hz])
        self.sigma = sigma if sigma is not None else 1.2 * (2 * hz / ROWS)
        self.taxel_area = (2 * hy / COLS) * (2 * hz / ROWS)

    def _raw(self, data: mujoco.MjData) -> np.ndarray:
        return data.sensordata[self.sensor_idx].reshape(len(FINGERS), SLOTS, FIELDS)

    def contacts(self, data: mujoco.MjData):
        """Per-slot world-frame forces on each pad and their positions: (5, 8, 3), (5, 8, 3), (5, 8)."""
        raw = self._raw(data)
        found = raw[..., 0] > 0
        f = raw[..., 1:4]
        n = raw[..., 7:10]
        t1 = raw[..., 10:13]
        # contact-frame force (normal, t1, t2) -> world. The normal points from geom1 (the pad) to
        # the other geom and the force acts on the other geom: the force on the pad is its negative
        fw = -(f[..., 0:1] * n + f[..., 1:2] * t1 + f[..., 2:3] * np.cross(n, t1))
        fw[~found] = 0.0
        return fw, raw[..., 4:7], found

    def read(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        fw, pos, found = self.contacts(data)
        tactile = np.zeros((len(FINGERS), N_TAXELS, 3), dtype=np.float32)
        if not found.any():
            return tactile, np.zeros((len(FINGERS), 3), dtype=np.float32)
        R = data.site_xmat[self.site_ids].reshape(-1, 3, 3)          # (5, 3, 3) columns = pad axes
        origin = data.site_xpos[self.site_ids]                         # (5, 3)
        f_local = fw @ R                                               # (5, 8, 3) pad (x, y, z)
        p_local = (pos - origin[:, None, :]) @ R
        # channels: normal compression, shear along the finger (z), shear across (y)
        chan = np.stack([-f_local[..., 0], f_local[..., 2], f_local[..., 1]], axis=-1)
        pads, slots = np.nonzero(found)
        yz = np.clip(p_local[pads, slots, 1:3], -self.half, self.half)            # (k, 2)
        d2 = ((yz[:, None, :] - self.taxel_yz[None]) ** 2).sum(-1)              # (k, 120)
        w = np.exp(d2 * (-0.5 / self.sigma**2))
        w /= w.sum(-1, keepdims=True)
        contrib = w[:, :, None] * chan[pads, slots][:, None, :]                   # (k, 120, 3)
        np.add.at(tactile, pads, contrib.astype(np.float32))
        return tactile, chan.sum(1).astype(np.float32)

    def pressure_centre(self, tactile: np.ndarray) -> np.ndarray:
        """Normal-force-weighted centre of each pad's taxels, (5, 2) as (y, z) metres in the pad frame."""
        w = np.clip(tactile[..., 0], 0, None)
        s = w.sum(-1, keepdims=True)
        return np.where(s > 0, (w @ self.taxel_yz) / np.maximum(s, 1e-12), np.nan)
