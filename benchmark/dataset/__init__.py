"""Episode store: Diffusion-Policy-layout zarr with per-episode metadata and atomic appends.

``from benchmark.dataset import EpisodeStore, Episode, StoreError, store_summary``
"""

from ._format import FORMAT_VERSION, StoreError, StoreLockedError
from .store import META_DEFAULTS, Episode, EpisodeError, EpisodeStore
from .summary import store_summary

__all__ = [
    "FORMAT_VERSION",
    "META_DEFAULTS",
    "Episode",
    "EpisodeError",
    "EpisodeStore",
    "StoreError",
    "StoreLockedError",
    "store_summary",
]
