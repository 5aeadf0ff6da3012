"""kinedex-bench: the simulated world, tasks, episode store, preprocessing, pipeline and CLI."""

__version__ = "0.1.0"
