"""kinedex-bench: reports."""
