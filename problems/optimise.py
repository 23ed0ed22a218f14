"""Running one optimisation (:func:`run_optimisation`) and continuing one (:func:`resume_run`).

A run is a :class:`~gearmod.problems.runspec.RunSpec` executed through ``pymoo.optimize.minimize``
with the algorithm of :mod:`gearmod.problems.algorithms` and the monitor of
:mod:`gearmod.problems.checkpoint`; its record and files are :mod:`gearmod.problems.records`.
pymoo checks ``n_eval`` after whole generations: a budget can overshoot, and the record holds the
actual count. :func:`resume_run` continues from ``checkpoint.pkl`` and ends with the same result
as an uninterrupted run with the same seed: the run is a deterministic function of the pickled
algorithm state (checked for ga, nsga2, sweep, de, pso; cmaes is re-run from its seed).
"""

from __future__ import annotations

from pathlib import Path

from ..spec import GearPair
from .algorithms import RERUN_ON_RESUME, build_algorithm
from .checkpoint import CHECKPOINT, SPEC_FILE, RunMonitor, load_checkpoint, read_spec, write_spec
from .gray import GrayBinaryProblem
from .records import make_record, reference_point, write_outputs
from .runspec import RunSpec, build_problem


def run_optimisation(
    spec: RunSpec,
    *,
    out_dir: str | Path | None = None,
    progress: bool = False,
    model=None,
    resume: bool = False,
    _stop_after: int | None = None,
) -> dict:
    """Run one optimisation and return its record (:mod:`gearmod.problems.records`).

    ``resume=True`` continues from ``out_dir/checkpoint.pkl`` when it exists.
    """
    problem, algo_problem = build_problem(spec, model)
    decode = algo_problem.decode if isinstance(algo_problem, GrayBinaryProblem) else (lambda X: X)
    fresh = None
    out = None if out_dir is None else Path(out_dir)
    # CMA-ES (pymoo's vendored cma) does not continue correctly from an unpickled state: it is
    # resumed by re-running from its seed, which gives the same result (the run is deterministic)
    if spec.algorithm in RERUN_ON_RESUME:
        resume = False
    if not (resume and out is not None and (out / CHECKPOINT).exists()):
        fresh = build_algorithm(spec, problem)  # validates everything before anything is written
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        # a writer killed between mkstemp and os.replace leaves ".<name>.<random>.tmp": no live
        # writer can own one now (one run per directory), so they are removed
        for stale in out.glob(".*.tmp"):
            stale.unlink(missing_ok=True)
        if not resume or not (out / SPEC_FILE).exists():
            write_spec(out, spec)
    ckpt = None if out is None else out / CHECKPOINT
    from pymoo.optimize import minimize

    if resume and ckpt is not None and ckpt.exists():
        algorithm = load_checkpoint(ckpt)
        algorithm.problem = algo_problem
        algorithm.n_iter += 1  # the checkpoint was taken inside _post_advance, before its increment
        monitor = algorithm.callback
        monitor._bind(out, decode, progress, _stop_after)
        problem.status_counts.update(getattr(monitor, "status_before", {}))
        try:
            res = minimize(algo_problem, algorithm, copy_algorithm=False)
        finally:
            monitor.close()
    else:
        algorithm, termination = fresh
        ref = reference_point(problem) if problem.n_obj > 1 else None
        if termination is None:
            total, unit = len(algorithm.steps), "grid"
        elif termination[0] == "n_gen":
            total, unit = termination[1], "gen"
        else:
            total, unit = None, "gen"
        monitor = RunMonitor(spec, problem.n_obj, ref, total, unit)
        monitor._bind(out, decode, progress, _stop_after)
        kw = {"termination": termination} if termination is not None else {}
        try:
            res = minimize(algo_problem, algorithm, seed=int(spec.seed), callback=monitor, **kw)
        finally:
            monitor.close()
    algorithm = res.algorithm
    record = make_record(spec, problem, algorithm, monitor)
    if out is not None:
        write_outputs(record, problem, monitor, out)
    return record


def resume_run(
    out_dir: str | Path,
    *,
    progress: bool = False,
    model=None,
    case: GearPair | None = None,
    _stop_after: int | None = None,
) -> dict:
    """Continue the checkpointed run in ``out_dir`` (``--resume DIR``)."""
    out = Path(out_dir)
    spec = read_spec(out, case=case)
    return run_optimisation(
        spec, out_dir=out, progress=progress, model=model, resume=True, _stop_after=_stop_after
    )
