"""kinedex-bench: retargeting."""
