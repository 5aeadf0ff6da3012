"""kinedex-bench: policies."""
