"""Evaluation: episode metrics, MCAP episode logs, Rerun recordings and results tables.

Modules (import what you need; none of them is imported here, so that writing a log does
not load Rerun or pandas):

- :mod:`.metrics`: the one set of result names (:data:`~.metrics.EPISODE_METRICS`,
  :data:`~.metrics.JOB_ROW`), :func:`~.metrics.episode_metrics`, :func:`~.metrics.log_metrics`,
  :func:`~.metrics.job_row`;
- :mod:`.log_records`: the ``/episode``, ``/step``, ``/result`` records, their JSON schemas
  and the brick record (:func:`~.log_records.brick_record`);
- :mod:`.episode_log`: :class:`~.episode_log.EpisodeWriter`, :func:`~.episode_log.read_episode`;
- :mod:`.scene`: Foxglove ``SceneUpdate`` messages (one cube per brick);
- :mod:`.rerun_recording`: :func:`~.rerun_recording.record_episode` (a Rerun ``.rrd`` from a log);
- :mod:`.figures`: results figures from episode logs, and a completion's before/after figure;
- :mod:`.boxes`: brick and voxel boxes in studs or metres, colours by type and score;
- :mod:`.runs`: the run store (a record of every run; listing, comparing, exporting);
- :mod:`.tables`: results tables from the runs of a sweep (the run store or a multirun folder);
- :mod:`.instructions`: building instructions (step pictures by LeoCAD or matplotlib, an HTML
  page) and parts lists (``parts.csv``, a BrickLink wanted list).

Only :mod:`assemblycomplete.geometry` of the project is imported (import-linter checks it).
"""
