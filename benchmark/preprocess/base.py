"""Base classes, the preprocessing context and input validation.

Shapes used throughout (one episode, one camera view):

* ``frames``: ``(T, H, W, 3)`` ``uint8`` RGB.
* ``masks``: ``(T, H, W)`` ``bool``; ``True`` marks an operator pixel (forearm / hand) to remove.

A :class:`Segmenter` maps frames to masks, an :class:`Inpainter` maps (frames, masks) to frames.
Both take a :class:`PreprocessContext` that carries whatever privileged simulator information is
available for the episode (the oracle operator segmentation, clean re-renders); non-privileged
methods ignore it.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np

__all__ = [
    "ArrayContext",
    "ContextError",
    "Inpainter",
    "MissingOperatorMaskError",
    "MissingSimStateError",
    "PreprocessContext",
    "Segmenter",
    "check_frames",
    "check_masks",
]


# --------------------------------------------------------------------------- errors


class ContextError(RuntimeError):
    """The context cannot provide what a (privileged) segmenter / inpainter needs."""


class MissingSimStateError(ContextError):
    """Clean re-rendering needs the per-frame simulator state (``qpos``/``qvel``), which is missing."""


class MissingOperatorMaskError(ContextError):
    """The oracle segmenter needs the simulator's segmentation of the operator's bodies."""


def _missing_sim_state(view: str, why: str = "") -> MissingSimStateError:
    return MissingSimStateError(
        f"cannot re-render view {view!r} with the operator hidden: this needs the simulator state of "
        f"every frame (per-frame qpos/qvel, plus the scene model) and {why or 'the context has none'}; "
        "record episodes with simulator states, or use a non-privileged inpainter (telea, temporal)"
    )


# --------------------------------------------------------------------------- validation


def check_frames(frames: np.ndarray, name: str = "frames") -> np.ndarray:
    """Return ``frames`` if it is a ``(T, H, W, 3)`` uint8 array, else raise ``ValueError``."""
    if not isinstance(frames, np.ndarray):
        raise ValueError(f"{name}: expected a numpy array of shape (T, H, W, 3) uint8, got {type(frames)}")
    if frames.ndim != 4 or frames.shape[-1] != 3:
        raise ValueError(f"{name}: expected shape (T, H, W, 3) (RGB), got shape {frames.shape}")
    if frames.dtype != np.uint8:
        raise ValueError(f"{name}: expected dtype uint8, got {frames.dtype} (shape {frames.shape})")
    return frames


def check_masks(masks: np.ndarray, frames: np.ndarray, name: str = "masks") -> np.ndarray:
    """Return ``masks`` if it is a bool array of shape ``frames.shape[:3]``, else raise ``ValueError``."""
    expected = tuple(frames.shape[:3])
    if not isinstance(masks, np.ndarray):
        raise ValueError(f"{name}: expected a bool array of shape (T, H, W) = {expected}, got {type(masks)}")
    if masks.shape != expected:
        raise ValueError(
            f"{name}: expected shape (T, H, W) = {expected} to match frames of shape {tuple(frames.shape)}, "
            f"got shape {tuple(masks.shape)}"
        )
    if masks.dtype != np.bool_:
        raise ValueError(f"{name}: expected dtype bool, got {masks.dtype} (shape {tuple(masks.shape)})")
    return masks


# --------------------------------------------------------------------------- context


@runtime_checkable
class PreprocessContext(Protocol):
    """What the preprocessing stage may know about an episode beyond its RGB frames.

    Attributes / methods (all per camera ``view``):

    * ``views``: the camera names of the episode (e.g. ``("front", "wrist")``).
    * ``seed``: seed for every random choice (e.g. the oracle segmenter's boundary noise).
    * ``operator_mask(view) -> (T, H, W) bool``: *privileged*, the simulator's per-frame segmentation
      of the operator's bodies. Raises :class:`MissingOperatorMaskError` when unavailable.
    * ``render_clean(view) -> (T, H, W, 3) uint8``: *privileged*, each frame re-rendered from the
      stored simulator state with the operator's bodies hidden. Raises :class:`MissingSimStateError`
      (naming ``qpos``/``qvel``) when the episode has no per-frame simulator state.

    Implementations may subclass this protocol to inherit the raising defaults below.
    """

    views: Sequence[str]
    seed: int

    def operator_mask(self, view: str) -> np.ndarray:
        raise MissingOperatorMaskError(
            f"context {type(self).__name__} has no simulator segmentation of the operator ({view!r})"
        )

    def render_clean(self, view: str) -> np.ndarray:
        raise _missing_sim_state(view, f"context {type(self).__name__} cannot render")


@dataclass
class ArrayContext(PreprocessContext):
    """A context backed by precomputed arrays (tests, pipelines that rendered everything up front).

    ``operator_masks`` / ``clean_frames`` map view -> ``(T, H, W)`` bool / ``(T, H, W, 3)`` uint8, or
    are ``None`` when not available. ``views`` defaults to the union of their keys.
    """

    operator_masks: Mapping[str, np.ndarray] | None = None
    clean_frames: Mapping[str, np.ndarray] | None = None
    seed: int = 0
    views: Sequence[str] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        if not self.views:
            keys = list(self.operator_masks or {}) + list(self.clean_frames or {})
            self.views = tuple(dict.fromkeys(keys))

    def operator_mask(self, view: str) -> np.ndarray:
        if self.operator_masks is None or view not in self.operator_masks:
            have = sorted(self.operator_masks or {})
            raise MissingOperatorMaskError(
                f"no simulator segmentation of the operator for view {view!r} (context has: {have or 'none'})"
            )
        return np.asarray(self.operator_masks[view])

    def render_clean(self, view: str) -> np.ndarray:
        if self.clean_frames is None:
            raise _missing_sim_state(view, "this context holds no clean renders")
        if view not in self.clean_frames:
            have = sorted(self.clean_frames)
            raise _missing_sim_state(view, f"this context holds clean renders only for {have}")
        return np.asarray(self.clean_frames[view])


# --------------------------------------------------------------------------- base classes


def _resolve_view(ctx: PreprocessContext | None, view: str | None, who: str) -> str:
    if view is not None:
        return view
    views = tuple(getattr(ctx, "views", ()) or ())
    if len(views) == 1:
        return views[0]
    raise ValueError(f"{who}: pass view=... (context views: {list(views) or 'none'})")


class Segmenter(ABC):
    """``segment(frames (T,H,W,3) uint8, ctx, view=) -> masks (T,H,W) bool`` (True = operator)."""

    name: ClassVar[str] = "?"
    privileged: ClassVar[bool] = False  # uses simulator information from the context

    def segment(
        self, frames: np.ndarray, ctx: PreprocessContext | None = None, *, view: str | None = None
    ) -> np.ndarray:
        check_frames(frames)
        masks = self._segment(frames, ctx, view)
        masks = np.asarray(masks)
        if masks.dtype != np.bool_:
            masks = masks.astype(bool)
        return check_masks(masks, frames, name=f"{self.name} segmenter output")

    @abstractmethod
    def _segment(self, frames: np.ndarray, ctx: PreprocessContext | None, view: str | None) -> np.ndarray:
        """Return ``(T, H, W)`` masks for validated ``frames``."""


class Inpainter(ABC):
    """``inpaint(frames (T,H,W,3) uint8, masks (T,H,W) bool, ctx, view=) -> frames (T,H,W,3) uint8``.

    Pixels outside the mask are returned bit-identical to the input: :meth:`inpaint` composes
    ``where(mask, filled, frames)`` whatever :meth:`_fill` returns.
    """

    name: ClassVar[str] = "?"
    privileged: ClassVar[bool] = False

    def inpaint(
        self,
        frames: np.ndarray,
        masks: np.ndarray,
        ctx: PreprocessContext | None = None,
        *,
        view: str | None = None,
    ) -> np.ndarray:
        check_frames(frames)
        check_masks(masks, frames)
        filled = np.asarray(self._fill(frames, masks, ctx, view))
        if filled.shape != frames.shape:
            raise ValueError(
                f"{self.name} inpainter: produced shape {tuple(filled.shape)}, expected {tuple(frames.shape)}"
            )
        if filled.dtype != np.uint8:
            filled = np.clip(np.rint(filled), 0, 255).astype(np.uint8)
        return np.where(masks[..., None], filled, frames)

    @abstractmethod
    def _fill(
        self, frames: np.ndarray, masks: np.ndarray, ctx: PreprocessContext | None, view: str | None
    ) -> np.ndarray:
        """Return ``(T, H, W, 3)`` frames whose masked pixels are filled (others are ignored)."""
