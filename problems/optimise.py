"""Running one optimisation (:func:`run_optimisation`) and continuing one (:func:`resume_run`).

A run is a :class:`~gearmod.problems.runspec.RunSpec` executed through ``pymoo.optimize.minimize``
with the algorithm of :mod:`gearmod.problems.algorithms` and the monitor of
:mod:`gearmod.problems.checkpoint`; its record and files are :mod:`gearmod.problems.records`.
pymoo checks ``n_eval`` after whole generations: a budget can overshoot, and the record holds the
actual count. :func:`resume_run` continues from ``checkpoint.pkl`` and ends with the same result
as an uninterrupted run with the same seed: the run is a deterministic function of the pickled
algorithm state (checked for ga, nsga2, sweep, de, pso; cmaes is re-run from its seed).

A run folder is locked for the life of the run (:class:`gearmod.paths.RunLock`); it holds the run's
identity (:mod:`gearmod.problems.identity`), checked before anything is resumed: a checkpoint, spec or
CASE of another run is refused, and so is an unsigned or foreign checkpoint unless ``trust``.
A fresh run into a folder replaces the run that was there: the previous run's outputs
(:data:`~gearmod.problems.checkpoint.RUN_OUTPUTS`, the checkpoint first) are removed before anything else.
"""

from __future__ import annotations

from pathlib import Path

from ..paths import RunLock, prepare_out_dir
from ..spec import GearPair
from .algorithms import RERUN_ON_RESUME, build_algorithm
from .checkpoint import CHECKPOINT, RunMonitor, load_checkpoint, read_spec, remove_previous_run, write_spec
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
    trust: bool = False,
    _stop_after: int | None = None,
) -> dict:
    """Run one optimisation and return its record (:mod:`gearmod.problems.records`).

    ``resume=True`` continues from ``out_dir/checkpoint.pkl`` when it exists (its identity and
    signature checked; ``trust`` accepts a checkpoint signed with another key).
    """
    problem, algo_problem = build_problem(spec, model)  # validates the spec before any folder is made
    from_checkpoint = (resume and out_dir is not None and spec.algorithm not in RERUN_ON_RESUME
                       and (Path(out_dir) / CHECKPOINT).exists())
    fresh = None if from_checkpoint else build_algorithm(spec, problem)  # validates the algorithm's options
    flag = "--resume" if resume else "--out"
    out = None if out_dir is None else prepare_out_dir(out_dir, flag)
    lock = None if out is None else RunLock(out, flag).acquire()
    try:
        return _run_locked(spec, out, progress, resume, trust, _stop_after, problem, algo_problem, fresh)
    finally:
        if lock is not None:
            lock.release()


def _run_locked(spec, out, progress, resume, trust, _stop_after, problem, algo_problem, fresh) -> dict:
    from .identity import check_identity, read_identity, run_identity, write_identity

    decode = algo_problem.decode if isinstance(algo_problem, GrayBinaryProblem) else (lambda X: X)
    # CMA-ES (pymoo's vendored cma) does not continue correctly from an unpickled state: it is
    # resumed by re-running from its seed, which gives the same result (the run is deterministic)
    resuming = resume  # the identity is checked even when the run is re-run from its seed
    if spec.algorithm in RERUN_ON_RESUME:
        resume = False
    ident = None
    if out is not None:
        ident = run_identity(spec, pair=problem.pair)
        # a writer killed between mkstemp and os.replace leaves ".<name>.<random>.tmp": no live
        # writer can own one now (this process holds the folder's lock), so they are removed
        for stale in out.glob(".*.tmp"):
            stale.unlink(missing_ok=True)
        stored = read_identity(out) if resuming else None
        if resume and stored is None and (out / CHECKPOINT).exists() and not trust:
            from ..errors import GearmodInputError
            from .identity import TRUST_FLAG

            raise GearmodInputError("--resume", f"{out} has a checkpoint but no identity.json (an older gearmod's "
                                                f"run): pass {TRUST_FLAG} to resume it anyway, or delete "
                                                f"{CHECKPOINT} to restart it from its seed")
        if stored is not None:
            check_identity(stored, ident, out)
        if not resuming:  # a new run replaces the folder's run: its outputs go first (checkpoint.pkl first)
            remove_previous_run(out)
        elif not resume:  # cmaes, re-run from its seed: never resume the old checkpoint later
            (out / CHECKPOINT).unlink(missing_ok=True)
        if not resuming or stored is None:
            write_spec(out, spec)
            write_identity(out, ident)
    ckpt = None if out is None else out / CHECKPOINT
    from pymoo.optimize import minimize

    if resume and ckpt is not None and ckpt.exists():
        algorithm = load_checkpoint(ckpt, ident["spec_hash"], trust=trust)
        algorithm.problem = algo_problem
        algorithm.n_iter += 1  # the checkpoint was taken inside _post_advance, before its increment
        monitor = algorithm.callback
        if not isinstance(monitor, RunMonitor):
            from ..errors import GearmodInputError

            raise GearmodInputError("--resume", f"{ckpt} is not a checkpoint of this kind of run")
        monitor.spec_hash = ident["spec_hash"]
        monitor._bind(out, decode, progress, _stop_after)
        problem.status_counts.update(getattr(monitor, "status_before", {}))
        try:
            res = minimize(algo_problem, algorithm, copy_algorithm=False)
        finally:
            monitor.close()
    else:
        algorithm, termination = fresh if fresh is not None else build_algorithm(spec, problem)
        ref = reference_point(problem) if problem.n_obj > 1 else None
        if termination is None:
            total, unit = len(algorithm.steps), "grid"
        elif termination[0] == "n_gen":
            total, unit = termination[1], "gen"
        else:
            total, unit = None, "gen"
        monitor = RunMonitor(spec, problem.n_obj, ref, total, unit)
        monitor.spec_hash = "" if ident is None else ident["spec_hash"]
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
    trust: bool = False,
    _stop_after: int | None = None,
) -> dict:
    """Continue the checkpointed run in ``out_dir`` (``--resume DIR``); ``case`` (the CASE given) must be
    the run's own (its digest is part of the run's identity)."""
    out = Path(out_dir)
    if not out.is_dir():
        from ..errors import GearmodInputError

        raise GearmodInputError("--resume", f"{out} is not a run folder")
    spec = read_spec(out, case=case)
    return run_optimisation(
        spec, out_dir=out, progress=progress, model=model, resume=True, trust=trust, _stop_after=_stop_after
    )
