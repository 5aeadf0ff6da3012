"""kinedex-bench: collectors."""
