"""kinedex-bench: policies."""

from __future__ import annotations

from importlib import import_module

# name -> submodule; resolved lazily so that ``import policies`` stays light (no torch import)
_EXPORTS = {
    "Policy": "base",
    "DiffusionConfig": "diffusion.configuration",
    "PRESETS": "diffusion.configuration",
    "make_config": "diffusion.configuration",
    "DiffusionPolicy": "diffusion.modeling",
    "Normalizer": "normalizer",
    "EMA": "ema",
    "SequenceDataset": "data",
    "dataset_fingerprint": "data",
    "load_replay_buffer": "data",
    "Trainer": "trainer",
    "TrainResult": "trainer",
    "load_policy": "checkpoint",
    "TemporalEnsembler": "ensembling",
    "Variant": "variants",
    "VARIANTS": "variants",
    "get_variant": "variants",
    "run_policy_episode": "rollout",
    "perf_policy": "perf",
}
__all__ = [*_EXPORTS, "__version__"]


def __getattr__(name: str):
    if name == "__version__":
        from benchmark.provenance import package_version

        return package_version()
    if name in _EXPORTS:
        value = getattr(import_module(f"{__name__}.{_EXPORTS[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
