"""Optimisation runs by name, their records, checkpoints and Dask dispatch: the runner's public names.

The run machinery lives in one module per responsibility; this module re-exports their names
(``gearmod.problems.runner.RunSpec`` etc. stay importable):

- :mod:`gearmod.problems.runspec`     :class:`RunSpec` (plain, picklable data) and :func:`build_problem`;
- :mod:`gearmod.problems.algorithms`  the algorithm registry (:data:`ALGORITHMS`, :func:`build_algorithm`):
  ``ga`` (the method's GA, :class:`~gearmod.problems.ga.MethodGA`), ``nsga2``, ``sweep``
  (:class:`~gearmod.problems.sweep.HeuristicSweep`), ``de``, ``cmaes``, ``pso``; ``encoding``
  ``binary`` (Gray-coded, :class:`~gearmod.problems.gray.GrayBinaryProblem`; the default for ``ga``)
  or ``real`` (the default otherwise; the only one for sweep/de/cmaes/pso); budgets: ``ga`` 50
  generations of 50 by default; ``nsga2`` 50 generations of ``pop`` (50); ``de``/``cmaes``/``pso``
  2 500 evaluations by default (``evals``), or ``generations``; the sweep is fixed (8 362);
- :mod:`gearmod.problems.optimise`    :func:`run_optimisation` and :func:`resume_run`;
- :mod:`gearmod.problems.records`     the run record, ``record.json``, ``history.csv``, ``designs.csv``,
  ``best_design.toml`` (a DESIGN file), :func:`comparable`;
- :mod:`gearmod.problems.checkpoint`  :class:`RunMonitor`, ``checkpoint.pkl`` (the pickled pymoo
  algorithm, its ``random_state`` included, the kernel model not, written atomically after every
  generation) and ``spec.json``;
- :mod:`gearmod.problems.distributed` :func:`run_many`: whole runs on a Dask cluster
  (``LocalCluster(processes=True, n_workers=2, threads_per_worker=1)`` without an address).

Atomic writes and strict JSON are :mod:`gearmod.io`.
"""

from __future__ import annotations

from ..io import atomic_write_bytes, atomic_write_text
from .algorithms import ALGORITHMS, DEFAULT_EVALS, ENCODINGS, RERUN_ON_RESUME, build_algorithm
from .checkpoint import CHECKPOINT, SPEC_FILE, RunInterrupted, RunMonitor, _nondominated
from .distributed import _run_remote, run_many
from .optimise import resume_run, run_optimisation
from .records import _entry, comparable, design_columns, make_record, reference_point, versions, write_outputs
from .runspec import RunSpec, build_problem

__all__ = [
    "RunSpec",
    "run_optimisation",
    "resume_run",
    "run_many",
    "build_problem",
    "build_algorithm",
    "comparable",
    "RunInterrupted",
    "RunMonitor",
    "make_record",
    "write_outputs",
    "design_columns",
    "reference_point",
    "versions",
    "atomic_write_text",
    "atomic_write_bytes",
    "ALGORITHMS",
    "ENCODINGS",
    "DEFAULT_EVALS",
    "RERUN_ON_RESUME",
    "CHECKPOINT",
    "SPEC_FILE",
    "_entry",
    "_nondominated",
    "_run_remote",
]
