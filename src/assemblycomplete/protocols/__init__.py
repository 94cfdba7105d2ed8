"""The measurement protocols behind the committed tables: the paper's Table 2 trials
(``table2``, their per-trial CSV ``table2_trials``), the matching benchmark's query sets
(``matching``, the cuts of ``cuts``), the completion job behind the completion tables
(``completion``), what every job of an experiment writes (``jobs``) and the
Hydra callback that builds a table from a sweep's runs (``collect``). ``experiments/*.py`` are
their ``@hydra.main`` entry points; configs name them by module path.
"""
