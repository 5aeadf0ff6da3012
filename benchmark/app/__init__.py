"""The application layer: the pipeline (profiles, jobs, executors, results), the command line and
the performance probes. It alone may import every package; nothing in the world layer
(``benchmark.sim``, ``tasks``, ``env``, ``dataset``, ``preprocess``) nor in the actors
(``collectors``, ``retargeting``, ``policies``) imports it (``tests/test_layers.py``)."""
