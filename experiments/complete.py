"""Hydra entry point: one completion run (the main job), e.g. one row of a completion table.

    .venv/bin/python experiments/complete.py experiment=complete complete.input=examples/chair_no_backrest.ldr
    .venv/bin/python experiments/complete.py experiment=complete case=chair_missing_2   # a library variant by name
    .venv/bin/python experiments/complete.py experiment=table1                          # a whole table (multirun)

The job (:func:`assemblycomplete.protocols.completion.completion_job`) runs the same
composition as ``assemblycomplete complete``, with the outputs and the episode log in
``complete.out`` or, by default, ``completion/`` in the job's Hydra output directory, and writes
the job's ``metrics.json`` there (the flat row of
:data:`assemblycomplete.evaluation.metrics.JOB_ROW` among them);
:mod:`assemblycomplete.protocols.collect` turns a multirun directory into a table. ``case``
names a library object (usually an incomplete variant); its file becomes ``complete.input``.
"""

from __future__ import annotations

import logging

import _signals  # noqa: F401 - before hydra and NumPy: blocks the stop signals before any thread starts
import assemblycomplete.core  # noqa: F401 - first: pins the BLAS kernels (core.blas)
import hydra
from omegaconf import DictConfig

from assemblycomplete.pipeline.tracking import hydra_job

log = logging.getLogger(__name__)

STABILITY = {True: "stable", False: "not stable", None: "stability not analysed"}
"""The log line's words for the result's stability verdict."""


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
@hydra_job("complete")  # a run of the run store (docs/tracking.md)
def main(cfg: DictConfig) -> float:
    from assemblycomplete.protocols.completion import completion_job

    m = completion_job(cfg)
    log.info("%s -> %s: S_com %.4f -> %.4f, +%d bricks, %s%s", m["input"], m["reference"], m["initial_s_com"],
             m["final_s_com"], m["bricks_added"], STABILITY[m["stable"]],
             f", timed out ({m['time_limit']:g} s)" if m["timed_out"] else "")
    return float(m["final_s_com"])


if __name__ == "__main__":
    main()
