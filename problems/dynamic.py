"""The dynamic design objective (``optimize --objective dynamic``; docs/theory.md#objectives, "beyond the method").

F(x) = peak of a response metric (semi-amplitude of x̄ = x/b, or the dynamic factor) over a
speed range of the nonlinear one-degree-of-freedom model, for the design vector x of one of the
design spaces of :mod:`gearmod.problems.variables`. Each evaluation runs the contact analysis of
the design (k(t) from ``samples`` positions per mesh cycle, ``n_harmonics`` harmonics), builds the
CasADi model and sweeps it up and down (:class:`gearmod.problems.dynamic_problem.DynamicDesignProblem`).

The problem is an ``ElementwiseProblem``: evaluations are independent and costly (a fraction of
a second each), so they are dispatched with pymoo's parallelisation — a process pool
(``StarmapParallelization``) by default, or a Dask cluster (``DaskParallelization``) with
``--dask``. Every worker process keeps one contact model and one CasADi integrator per model
structure (module-level caches), built on its first design. Results do not depend on the
back-end: each design's value is a deterministic function of x.

A run has the static runs' contract (:mod:`gearmod.problems.dynamic_run`): its options are validated
and the baseline's model is built before any evaluation; ``--out`` is locked and holds ``spec.json``
(with the raw ``options``) and ``identity.json`` from the start; signed checkpoints are written as the
run goes and ``--resume`` continues one (the same result as an uninterrupted run); a run whose best design
is not feasible (every design failed or was flagged) writes its record and ends with status 4 (infeasible).
The run record holds the same keys as the other objectives, plus ``dynamic`` settings.
"""

from __future__ import annotations

import contextlib
import math
import numbers
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..contact import ContactModel, ContactSettings
from ..errors import GearmodInputError
from ..io import atomic_write_text, to_json
from ..spec import GearPair, load_case
from .variables import make_space

_MODELS: dict = {}  # per process: (pair, settings) -> ContactModel
DEFAULT_DYNAMIC_EVALS = 200


@dataclass(frozen=True)
class DesignDynamics:
    """Picklable map design vector → :class:`~gearmod.dynamics.inputs.DynamicInputs`."""

    pair: GearPair
    variables: str = "8"
    relief: str | None = "linear"
    n_harmonics: int = 7
    samples: int = 20
    torque_Nm: float | None = None
    stiffness: str = "analytical"
    face_coupling: str = "independent"

    def _model(self) -> ContactModel:
        st = ContactSettings(samples=self.samples, stiffness=self.stiffness, face_coupling=self.face_coupling)
        key = (self.pair, st)
        if key not in _MODELS:
            _MODELS[key] = ContactModel(self.pair, st)
        return _MODELS[key]

    def __call__(self, x):
        from ..dynamics.inputs import dynamic_inputs

        space = make_space(self.pair, self.variables, self.relief)
        mods = space.to_modifications(np.asarray(x, dtype=float))
        model = self._model()
        return dynamic_inputs(self.pair, mods, n_harmonics=self.n_harmonics, samples=self.samples,
                              torque_Nm=self.torque_Nm, settings=model.settings, model=model)


def make_dynamic_problem(pair: GearPair | str, *, variables: str = "8", relief: str | None = "linear",
                         rpm_range=None, omega_range=None, n_points: int = 20, metric: str = "semi_amplitude",
                         n_harmonics: int | None = None, samples: int | None = None, zeta: float = 0.01,
                         torque_Nm: float | None = None, stiffness: str = "analytical", elementwise_runner=None,
                         face_coupling: str = "independent"):
    """The dynamic design problem of a case (default range: the method's 500–22000 rpm)."""
    from .dynamic_problem import DynamicDesignProblem

    pair = load_case(pair)
    if n_harmonics is None:
        n_harmonics = pair.dynamic_harmonics
    if samples is None:
        samples = max(20, 2 * n_harmonics + 1)
    if rpm_range is None and omega_range is None:
        rpm_range = (500.0, 22000.0)
    ContactSettings(samples=samples, stiffness=stiffness, face_coupling=face_coupling)  # refused here, not per design
    if torque_Nm is not None and (isinstance(torque_Nm, bool) or not isinstance(torque_Nm, numbers.Real)
                                  or not math.isfinite(float(torque_Nm)) or not float(torque_Nm) > 0):
        raise GearmodInputError("torque_Nm", f"must be None (the case's) or a finite number > 0 [N m], got "
                                             f"{torque_Nm!r}")
    space = make_space(pair, variables, relief)
    kw = {"elementwise_runner": elementwise_runner} if elementwise_runner is not None else {}
    prob = DynamicDesignProblem(
        DesignDynamics(pair, str(variables), relief, int(n_harmonics), int(samples), torque_Nm, stiffness,
                       face_coupling),
        space.xl, space.xu, omega_range=omega_range, rpm_range=rpm_range, n_points=n_points, metric=metric,
        zeta=zeta, n_harmonics=n_harmonics, **kw)
    prob.space = space  # for the Gray wrapper and the records
    return prob


def _finite(x):
    """JSON-safe copy: non-finite floats become None (strict JSON; :func:`gearmod.io.to_json`)."""
    return to_json(x, nonfinite="null")


def _open_backend(stack: contextlib.ExitStack, dask: str | None, processes: int):
    """(pymoo elementwise runner, submit(fn, *args) -> result getter) of the back-end, closed by ``stack``.

    Every process, cluster and client is entered into ``stack``: they are shut down when the run
    ends, also on an error or an interrupt (a process pool is terminated, not joined, after an error).
    """
    if dask:
        from dask.distributed import Client, LocalCluster
        from pymoo.parallelization.dask import DaskParallelization

        from .dask_client import connect, guarded_runner

        if dask == "local":
            cluster = stack.enter_context(LocalCluster(n_workers=processes, threads_per_worker=1, processes=True,
                                                       dashboard_address=":0"))
            client = stack.enter_context(Client(cluster))

            def submit(fn, *args):
                return client.submit(fn, *args, pure=False).result

            return DaskParallelization(client), submit
        import logging

        # a lost scheduler is the one line of guarded_runner, not distributed's tracebacks (its loggers have levels
        # of their own, from dask's logging configuration: each is silenced, and restored when the run ends)
        names = ["distributed", *(n for n in list(logging.root.manager.loggerDict) if n.startswith("distributed."))]
        saved = [(lg, lg.level) for lg in map(logging.getLogger, names)]
        for lg, _ in saved:
            lg.setLevel(logging.CRITICAL)
        stack.callback(lambda: [lg.setLevel(level) for lg, level in saved])  # after the client closes (LIFO)
        client = stack.enter_context(connect(dask))
        return guarded_runner(client, dask)
    import multiprocessing as mp

    from pymoo.parallelization.starmap import StarmapParallelization

    pool = mp.get_context("spawn").Pool(processes)
    stack.push(lambda exc_type, exc, tb: _close_pool(pool, failed=exc_type is not None))

    def submit(fn, *args):
        return pool.apply_async(fn, args).get

    return StarmapParallelization(pool.starmap), submit


def _peak(prob, x):
    """``prob.peak(x)`` (a module-level function: what a worker runs is found by name, not by method)."""
    return prob.peak(x)


def _close_pool(pool, failed: bool) -> bool:
    """Close and join ``pool``; terminate it instead when the run is left on an exception (not suppressed)."""
    if failed:
        pool.terminate()
    else:
        pool.close()
    pool.join()
    return False


def run_dynamic_optimisation(spec, *, rpm_range=None, omega_range=None, n_points: int = 20,
                             metric: str = "semi_amplitude", n_harmonics: int | None = None, zeta: float = 0.01,
                             out_dir: str | Path | None = None, progress: bool = False, dask: str | None = None,
                             processes: int = 2, options: dict | None = None, resume: bool = False,
                             trust: bool = False, _stop_after: int | None = None) -> dict:
    """Run ``spec`` (a :class:`~gearmod.problems.runner.RunSpec` with objective "dynamic").

    ``options``: the raw CLI options (:func:`gearmod.problems.dynamic_run.raw_options`); without them
    the keyword arguments are used. ``resume`` continues the checkpoint in ``out_dir``.
    """
    from ..exit_status import INFEASIBLE, GearmodExit
    from ..paths import RunLock, prepare_out_dir
    from . import dynamic_run as dr
    from .checkpoint import CHECKPOINT, remove_previous_run, write_spec
    from .gray import GrayBinaryProblem
    from .identity import check_identity, read_identity, run_identity, write_identity
    from .runner import build_algorithm, versions

    if spec.algorithm in ("nsga2", "sweep"):
        raise GearmodInputError("--algorithm", f"{spec.algorithm} does not apply to the single dynamic objective: "
                                               "use ga, de, cmaes or pso")
    pair = load_case(spec.case)
    if options is None:
        options = {"rpm": rpm_range, "omega": omega_range, "points": n_points, "metric": metric,
                   "harmonics": n_harmonics, "zeta": zeta}
        options = {k: (list(v) if isinstance(v, tuple) else v) for k, v in options.items()}
    opt = dr.parse_options(options, pair, spec.samples)  # validation first
    rpm_range, omega_range, n_points, metric = opt["rpm_range"], opt["omega_range"], opt["n_points"], opt["metric"]
    n_harmonics, zeta = opt["n_harmonics"], opt["zeta"]
    build_algorithm(spec, make_dynamic_problem(pair, variables=spec.variables, relief=spec.relief,
                                               rpm_range=rpm_range, omega_range=omega_range, n_points=n_points,
                                               metric=metric, n_harmonics=n_harmonics, samples=spec.samples,
                                               zeta=zeta, stiffness=spec.stiffness,
                                               face_coupling=spec.face_coupling))  # validates the algorithm
    ident = run_identity(spec, extra=options, pair=pair)
    out = lock = None
    if out_dir is not None:
        flag = "--resume" if resume else "--out"
        out = prepare_out_dir(out_dir, flag)
        lock = RunLock(out, flag).acquire()
    stack = contextlib.ExitStack()
    try:
        if out is not None:
            for stale in out.glob(".*.tmp"):  # this process holds the lock: no live writer owns one
                stale.unlink(missing_ok=True)
            stored = read_identity(out) if resume else None
            if resume and stored is None and (out / CHECKPOINT).exists() and not trust:
                raise GearmodInputError("--resume", f"{out} has a checkpoint but no identity.json: delete "
                                                    f"{CHECKPOINT} to restart it from its seed")
            if stored is not None:
                check_identity(stored, ident, out)
            if not resume:  # a new run replaces the folder's run: its outputs go first (checkpoint.pkl first)
                remove_previous_run(out)
            if not resume or stored is None:
                write_spec(out, spec, options)
                write_identity(out, ident)
        runner, submit = _open_backend(stack, dask, processes)
        prob = make_dynamic_problem(pair, variables=spec.variables, relief=spec.relief, rpm_range=rpm_range,
                                    omega_range=omega_range, n_points=n_points, metric=metric,
                                    n_harmonics=n_harmonics, samples=spec.samples, zeta=zeta,
                                    torque_Nm=(spec.torques_Nm[0] if spec.torques_Nm else None),
                                    stiffness=spec.stiffness, elementwise_runner=runner,
                                    face_coupling=spec.face_coupling)
        dr.check_model(prob)  # a setting the model refuses is an input error, not a penalty value
        x0 = prob.space.baseline_x()
        baseline = submit(_peak, prob, x0)  # the baseline's sweeps run on a worker beside the optimisation
        algo_problem = GrayBinaryProblem(prob) if spec.resolved_encoding == "binary" else prob
        algorithm, termination = build_algorithm(spec, prob)
        if spec.evals is None and spec.generations is None:
            termination = ("n_eval", DEFAULT_DYNAMIC_EVALS)
        res, monitor = dr.minimize_resumable(algo_problem, algorithm, termination, seed=int(spec.seed),
                                             monitor=dr.DynamicMonitor(spec.algorithm, ident["spec_hash"]),
                                             out=out, resume=resume, trust=trust, progress=progress,
                                             stop_after=_stop_after)
        history, flagged = monitor.history, {"count": monitor.flagged}
        X = res.X if res.X is not None else res.pop.get("X")[0]
        x = algo_problem.decode(np.atleast_2d(X))[0] if isinstance(algo_problem, GrayBinaryProblem) else np.asarray(X)
        n_evals = int(res.algorithm.evaluator.n_eval)
        peak, g, reason = prob.peak_of(x)  # evaluated by the optimiser: no new sweep
        peak0, g0, _ = baseline()
    except BaseException:
        stack.__exit__(*sys.exc_info())  # pool terminated, cluster and client closed
        if lock is not None:  # an error: free the folder now
            lock.release()
        raise
    else:
        stack.close()
    space = prob.space
    mods = space.to_modifications(x, label="best")
    model = ContactModel(pair, ContactSettings(samples=spec.samples, stiffness=spec.stiffness,
                                               face_coupling=spec.face_coupling))
    br = model.evaluate_rows(*model.rows_of(mods), torque_Nm=(spec.torques_Nm[0] if spec.torques_Nm else None))
    br0 = model.evaluate_rows(*model.rows_of(space.to_modifications(x0, label="baseline")),
                              torque_Nm=(spec.torques_Nm[0] if spec.torques_Nm else None))
    record = {
        "case": pair.name, "algorithm": spec.algorithm, "encoding": spec.resolved_encoding,
        "objective": "dynamic", "seed": int(spec.seed), "n_evals": n_evals,
        "seconds": monitor.seconds(), "versions": versions(),
        "evaluation": "sampled" if spec.samples is not None else "converged",
        "face_coupling": spec.face_coupling,
        "best": {"params": space.params(x), "dynamic_peak": peak, "dynamic_failed_fraction": g,
                 "dynamic_reason": reason or None,
                 "ppte_um": float(br.ppte_m[0]) * 1e6,
                 "harmonic_objective_um": float(br.harmonic_objective_m[0]) * 1e6},
        "baseline": {"params": space.params(x0), "dynamic_peak": peak0, "dynamic_failed_fraction": g0,
                     "ppte_um": float(br0.ppte_m[0]) * 1e6,
                     "harmonic_objective_um": float(br0.harmonic_objective_m[0]) * 1e6},
        "history": history,
        "status_counts": ({"invalid design or failed dynamic integration (G > 0)": flagged["count"]}
                          if flagged["count"] else {}),
        "dynamic": {"metric": metric, "rpm_range": rpm_range, "omega_range": omega_range, "n_points": n_points,
                    "zeta": zeta, "n_harmonics": prob.model_kwargs["n_harmonics"],
                    "backend": "dask" if dask else f"processes({processes})"},
        "design_file": None,
    }
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        if g <= 0 and res.X is not None:  # an infeasible "best" is no design to write
            f = out / "best_design.toml"
            atomic_write_text(f, space.design_toml(x, label="best"))
            record["design_file"] = str(f)
        import json

        atomic_write_text(out / "record.json", json.dumps(_finite(record), indent=1, default=str, allow_nan=False))
    if lock is not None:
        lock.release()
    if g > 0 or res.X is None:
        raise GearmodExit(INFEASIBLE, f"no feasible design: {reason or 'every design was flagged'} "
                                      f"(record{'' if out_dir is None else ' in ' + str(out_dir)})")
    return _finite(record)
