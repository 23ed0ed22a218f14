"""Optimisation runs by name, their records, checkpoints and Dask dispatch.

A run is described by a :class:`RunSpec` (plain, picklable data) and executed by
:func:`run_optimisation` through ``pymoo.optimize.minimize``:

- algorithms: ``ga`` (the method's GA, :class:`~gearmod.problems.ga.MethodGA`), ``nsga2``,
  ``sweep`` (:class:`~gearmod.problems.sweep.HeuristicSweep`), ``de``, ``cmaes``, ``pso``;
  ``encoding`` ``binary`` (Gray-coded, :class:`~gearmod.problems.gray.GrayBinaryProblem`; the
  default for ``ga``) or ``real`` (the default otherwise; the only one for sweep/de/cmaes/pso);
- budget: ``ga`` 50 generations of 50 by default; ``nsga2`` 50 generations of ``pop`` (50);
  ``de``/``cmaes``/``pso`` 2 500 evaluations by default (``evals``), or ``generations``; the
  sweep is fixed (8 362). pymoo checks ``n_eval`` after whole generations: it can overshoot,
  and the record holds the actual count.

The record (a JSON-ready dict, INTERFACE.md ``optimize --json`` keys plus more) holds case,
objective, algorithm, settings, seed, versions (gearmod, pymoo, numpy), ``n_evals`` (designs
evaluated by the algorithm), ``seconds`` (wall time, summed over resumed segments), ``best``
(params in deg/µm, ``ppte_um``, ``harmonic_objective_um``, ...), ``front`` (two objectives: the
non-dominated feasible designs seen, sorted by PPTE; ``best`` is then its least-PPTE member),
``baseline`` (the case's own design, same keys), ``history`` (best-so-far objective against
evaluations, or the hypervolume of the front so far with its reference point
1.1·max(F_baseline, F_unmodified) per objective, ``pymoo.indicators.hv.HV``), kernel status
counts, and ``design_file``. The best/baseline metrics are re-evaluations outside the
algorithm's count.

With ``out_dir`` a run writes ``record.json``, ``history.csv``, ``designs.csv``,
``best_design.toml`` (a DESIGN file) and, after every generation, ``checkpoint.pkl``: the pickled
pymoo algorithm (its ``random_state`` included; the kernel model is not pickled) written
atomically (temporary file + ``os.replace``), with ``spec.json``. :func:`resume_run` continues
from it and ends with the same result as an uninterrupted run with the same seed: the run is a
deterministic function of the pickled algorithm state (checked for ga, nsga2, sweep, de, pso).
CMA-ES (pymoo's vendored ``cma``) does not continue correctly from an unpickled state, so a
``cmaes`` run is resumed by re-running it from its seed (same result, the time is spent again).

:func:`run_many` dispatches whole runs to a Dask cluster (``dask.distributed``, the optional
``distributed`` extra): a ``LocalCluster(processes=True, n_workers=2, threads_per_worker=1)``
when no address is given. Each run is a pure function of its spec, so the records equal the
serial ones (up to ``seconds``).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import pickle
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..errors import GearmodInputError
from ..spec import GearModifications, GearPair, Modifications, load_case
from .ga import MethodGA
from .gray import GrayBinaryProblem
from .problems import GearDesignProblem, make_problem
from .sweep import SWEEP_STEPS, HeuristicSweep

ALGORITHMS = ("ga", "nsga2", "sweep", "de", "cmaes", "pso")
ENCODINGS = ("binary", "real")
DEFAULT_EVALS = 2500
CHECKPOINT = "checkpoint.pkl"
SPEC_FILE = "spec.json"
RERUN_ON_RESUME = ("cmaes",)


# --------------------------------------------------------------------------- files
def atomic_write_bytes(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same directory + os.replace)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    return atomic_write_bytes(path, text.encode("utf-8"))


def versions() -> dict:
    import pymoo

    try:
        from importlib.metadata import version

        gm = version("gearmod")
    except Exception:  # not installed (a source checkout)
        gm = "0.1.0+src"
    return {
        "gearmod": gm,
        "pymoo": pymoo.__version__,
        "numpy": np.__version__,
        "python": sys.version.split()[0],
    }


# --------------------------------------------------------------------------- the spec
@dataclass(frozen=True)
class RunSpec:
    """One optimisation run (picklable; JSON-ready through :meth:`to_json`)."""

    case: str | GearPair = "tractor28x43"
    objective: str = "ppte"
    algorithm: str = "ga"
    encoding: str | None = None  # None: binary for ga, real otherwise
    variables: str = "8"
    relief: str | None = "linear"
    torques_Nm: tuple | None = None
    robust: str = "mean"
    samples: int | None = None
    stiffness: str = "analytical"
    max_pressure_MPa: float | None = None
    seed: int = 1
    pop: int | None = None
    generations: int | None = None
    evals: int | None = None
    start: tuple | None = None  # start design vector (sweep, cmaes); default the baseline
    label: str = field(default="")

    def __post_init__(self):
        if self.algorithm not in ALGORITHMS:
            raise GearmodInputError(
                "--algorithm", f"must be one of {', '.join(ALGORITHMS)}, got {self.algorithm!r}"
            )
        enc = self.resolved_encoding
        if enc not in ENCODINGS:
            raise GearmodInputError("--encoding", f"must be 'binary' or 'real', got {self.encoding!r}")
        if enc == "binary" and self.algorithm not in ("ga", "nsga2"):
            raise GearmodInputError(
                "--encoding", f"binary encoding is for ga and nsga2, not {self.algorithm}"
            )
        for name in ("pop", "generations", "evals"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1):
                raise GearmodInputError(f"--{name}", f"must be an integer >= 1, got {v!r}")
        if self.pop is not None and self.pop < 2:
            raise GearmodInputError("--pop", f"must be >= 2, got {self.pop}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise GearmodInputError("--seed", f"must be an integer >= 0, got {self.seed!r}")

    @property
    def resolved_encoding(self) -> str:
        return self.encoding or ("binary" if self.algorithm == "ga" else "real")

    @property
    def case_name(self) -> str:
        return self.case.name if isinstance(self.case, GearPair) else str(self.case)

    def to_json(self) -> dict:
        d = (
            asdict(self)
            if not isinstance(self.case, GearPair)
            else {
                **{k: getattr(self, k) for k in self.__dataclass_fields__ if k != "case"},
                "case": self.case.name,
            }
        )
        d["encoding"] = self.resolved_encoding
        if d.get("torques_Nm") is not None:
            d["torques_Nm"] = list(d["torques_Nm"])
        if d.get("start") is not None:
            d["start"] = [float(v) for v in d["start"]]
        return d

    @classmethod
    def from_json(cls, d: dict, case: GearPair | None = None) -> RunSpec:
        d = dict(d)
        if case is not None:
            d["case"] = case
        for k in ("torques_Nm", "start"):
            if d.get(k) is not None:
                d[k] = tuple(d[k])
        return cls(**d)


# --------------------------------------------------------------------------- building blocks
def build_problem(spec: RunSpec, model=None) -> tuple[GearDesignProblem, object]:
    """The real-coded problem and the one the algorithm sees (Gray wrapper for binary)."""
    pair = load_case(spec.case)
    problem = make_problem(
        pair,
        spec.objective,
        variables=spec.variables,
        relief=spec.relief,
        torques_Nm=spec.torques_Nm,
        robust=spec.robust,
        samples=spec.samples,
        stiffness=spec.stiffness,
        max_pressure_MPa=spec.max_pressure_MPa,
        model=model,
    )
    if spec.algorithm in ("ga", "de", "cmaes", "pso", "sweep") and problem.n_obj != 1:
        raise GearmodInputError(
            "--algorithm", f"{spec.algorithm} is single-objective: use nsga2 for --objective both"
        )
    algo_problem = GrayBinaryProblem(problem) if spec.resolved_encoding == "binary" else problem
    return problem, algo_problem


def build_algorithm(spec: RunSpec, problem: GearDesignProblem):
    """(algorithm, termination) of a spec."""
    from pymoo.operators.crossover.pntx import SinglePointCrossover
    from pymoo.operators.mutation.bitflip import BitflipMutation
    from pymoo.operators.sampling.rnd import BinaryRandomSampling

    a = spec.algorithm
    start = np.asarray(spec.start, dtype=float) if spec.start is not None else problem.space.baseline_x()

    def budget(default_gen=None, default_evals=None):
        if spec.evals is not None:
            return ("n_eval", int(spec.evals))
        if spec.generations is not None:
            return ("n_gen", int(spec.generations))
        return ("n_gen", default_gen) if default_gen is not None else ("n_eval", default_evals)

    if a == "ga":
        alg = MethodGA(spec.pop or 50, encoding=spec.resolved_encoding)
        return alg, budget(default_gen=50)
    if a == "nsga2":
        from pymoo.algorithms.moo.nsga2 import NSGA2

        if spec.resolved_encoding == "binary":
            alg = NSGA2(
                pop_size=spec.pop or 50,
                sampling=BinaryRandomSampling(),
                crossover=SinglePointCrossover(prob=0.6),
                mutation=BitflipMutation(prob=1.0, prob_var=0.033),
                eliminate_duplicates=True,
            )
        else:
            alg = NSGA2(pop_size=spec.pop or 50)
        return alg, budget(default_gen=50)
    if a == "sweep":
        missing = [n for s in SWEEP_STEPS for n in s[:2] if n not in problem.space.names]
        if missing:
            raise GearmodInputError("--variables", f"the sweep needs the method's parameters "
                                                   f"({', '.join(missing)} missing): use --variables 8 or 10")
        if spec.generations is not None or spec.evals is not None or spec.pop is not None:
            raise GearmodInputError(
                "--algorithm",
                "the sweep has a fixed budget (8362 evaluations): --generations/--evals/--pop do not apply",
            )
        return HeuristicSweep(start=start), None
    if a == "de":
        from pymoo.algorithms.soo.nonconvex.de import DE

        return DE(pop_size=spec.pop or 20), budget(default_evals=DEFAULT_EVALS)
    if a == "cmaes":
        from pymoo.algorithms.soo.nonconvex.cmaes import CMAES

        kw = {"popsize": spec.pop} if spec.pop is not None else {}
        return CMAES(x0=np.clip(start, problem.xl, problem.xu), **kw), budget(default_evals=DEFAULT_EVALS)
    from pymoo.algorithms.soo.nonconvex.pso import PSO

    return PSO(pop_size=spec.pop or 25), budget(default_evals=DEFAULT_EVALS)


def _entry(problem: GearDesignProblem, X) -> list[dict]:
    """Records of design vectors (params in deg/µm and the kernel metrics)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    m = problem.metrics(X)
    out = []
    for i, x in enumerate(X):
        ok = int(m["status"][i]) == 0

        def val(key, i=i, ok=ok):
            v = float(m[key][i])
            return v if ok and math.isfinite(v) else None

        out.append(
            {
                "params": problem.params(x),
                "ppte_um": val("ppte_um"),
                "harmonic_objective_um": val("harmonic_objective_um"),
                "k_harmonic_objective_N_per_um": val("k_harmonic_objective_N_per_um"),
                "max_pressure_MPa": val("max_pressure_MPa"),
                "extended_load_fraction": val("extended_load_fraction"),
                "status": int(m["status"][i]),
                "reason": m["reasons"][i] or None,
            }
        )
    return out


def reference_point(problem: GearDesignProblem) -> np.ndarray:
    """1.1·max(F(baseline), F(unmodified)) per objective (the hypervolume reference)."""
    base = problem.space.baseline_x()
    pair = problem.pair
    unmod = problem.space.from_modifications(
        Modifications(
            GearModifications(crowning_m=pair.baseline.pinion.crowning_m),
            GearModifications(crowning_m=pair.baseline.gear.crowning_m),
        )
    )
    F = problem.evaluate(np.vstack([base, unmod]), return_values_of=["F"])
    F = np.where(F >= 1e3, np.nan, F)  # flagged designs carry the penalty
    ref = 1.1 * np.nanmax(F, axis=0)
    return np.where(np.isfinite(ref), ref, 1e3)


def _nondominated(F: np.ndarray) -> np.ndarray:
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    if len(F) == 0:
        return np.zeros(0, dtype=int)
    return np.asarray(NonDominatedSorting().do(F, only_non_dominated_front=True), dtype=int)


# --------------------------------------------------------------------------- the monitor
class RunMonitor:
    """pymoo callback: history, front archive, tqdm progress and checkpoints after each generation."""

    def __init__(self, spec: RunSpec, n_obj: int, ref_point=None, total=None, unit="gen"):
        self.spec = spec
        self.n_obj = n_obj
        self.ref_point = None if ref_point is None else np.asarray(ref_point, dtype=float)
        self.total, self.unit = total, unit
        self.n_evals: list[int] = []
        self.values: list[float] = []
        self.best_F = None
        self.best_X = None
        self.archive_X = None
        self.archive_F = None
        self.generation = 0
        self.seconds_before = 0.0
        self._bind(None, None, False, None)

    def _bind(self, out_dir, decode, progress, stop_after):
        self.out_dir = None if out_dir is None else Path(out_dir)
        self.decode = decode
        self.progress = progress
        self.stop_after = stop_after
        self.bar = None
        self.t0 = time.perf_counter()

    def __getstate__(self):
        d = self.__dict__.copy()
        for k in ("bar", "decode", "out_dir", "stop_after", "t0"):
            d[k] = None
        return d

    def seconds(self) -> float:
        return self.seconds_before + (time.perf_counter() - self.t0)

    def __call__(self, algorithm):
        self.generation += 1
        n_eval = int(algorithm.evaluator.n_eval)
        opt = algorithm.opt
        feas = opt.get("feas") if opt is not None else np.zeros(0, bool)
        if opt is not None and np.any(feas):
            X = self.decode(opt.get("X")[feas])
            F = opt.get("F")[feas]
            if self.n_obj == 1:
                i = int(np.argmin(F[:, 0]))
                if self.best_F is None or F[i, 0] < self.best_F:
                    self.best_F, self.best_X = float(F[i, 0]), X[i].copy()
            else:
                AX = X if self.archive_X is None else np.vstack([self.archive_X, X])
                AF = F if self.archive_F is None else np.vstack([self.archive_F, F])
                _, uniq = np.unique(np.round(AF, 12), axis=0, return_index=True)
                AX, AF = AX[np.sort(uniq)], AF[np.sort(uniq)]
                keep = _nondominated(AF)
                self.archive_X, self.archive_F = AX[keep], AF[keep]
        if self.n_obj == 1:
            value = math.nan if self.best_F is None else self.best_F
        else:
            from pymoo.indicators.hv import HV

            value = 0.0 if self.archive_F is None else float(HV(ref_point=self.ref_point)(self.archive_F))
        self.n_evals.append(n_eval)
        self.values.append(value)
        if self.progress:
            if self.bar is None:
                from tqdm import tqdm

                self.bar = tqdm(
                    total=self.total,
                    unit=self.unit,
                    file=sys.stderr,
                    leave=False,
                    desc=f"{self.spec.algorithm} {self.spec.objective}",
                    initial=self.generation - 1,
                )
            self.bar.update(1)
            self.bar.set_postfix_str(f"evals={n_eval} {'best' if self.n_obj == 1 else 'hv'}={value:.4g}")
        if self.out_dir is not None:
            self.checkpoint(algorithm)
        if self.stop_after is not None and self.generation >= self.stop_after:
            raise RunInterrupted(self.generation)

    def checkpoint(self, algorithm):
        """Pickle the algorithm (without its problem) atomically to ``out_dir/checkpoint.pkl``."""
        problem = algorithm.problem
        real = getattr(problem, "problem", problem)  # the Gray wrapper holds the real problem
        self.status_before = dict(getattr(real, "status_counts", {}))
        saved = self.seconds_before
        self.seconds_before = self.seconds()
        algorithm.problem = None
        try:
            blob = pickle.dumps(algorithm, protocol=pickle.HIGHEST_PROTOCOL)
        finally:
            algorithm.problem = problem
            self.seconds_before = saved
        atomic_write_bytes(self.out_dir / CHECKPOINT, blob)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


class RunInterrupted(RuntimeError):
    """Raised by the monitor when a test stops a run after a number of generations."""


# --------------------------------------------------------------------------- running
def run_optimisation(
    spec: RunSpec,
    *,
    out_dir: str | Path | None = None,
    progress: bool = False,
    model=None,
    resume: bool = False,
    _stop_after: int | None = None,
) -> dict:
    """Run one optimisation and return its record (module docstring).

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
            atomic_write_text(out / SPEC_FILE, json.dumps(spec.to_json(), indent=2))
    ckpt = None if out is None else out / CHECKPOINT
    from pymoo.optimize import minimize

    if resume and ckpt is not None and ckpt.exists():
        try:
            algorithm = pickle.loads(ckpt.read_bytes())
        except Exception as e:  # a truncated or foreign file: say so, never a traceback
            raise GearmodInputError("--resume", f"{ckpt} is damaged ({type(e).__name__}: {e}); "
                                                "delete it to restart the run from its seed") from None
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
        ref = reference_point(problem) if problem.n_obj == 2 else None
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
    if not (out / SPEC_FILE).exists():
        raise GearmodInputError("--resume", f"{out} holds no checkpointed run ({SPEC_FILE} missing)")
    try:
        spec = RunSpec.from_json(json.loads((out / SPEC_FILE).read_text()), case=case)
    except GearmodInputError:
        raise
    except (OSError, UnicodeDecodeError, ValueError, TypeError, KeyError) as e:
        raise GearmodInputError("--resume", f"{out / SPEC_FILE} is damaged or not a gearmod run spec: "
                                            f"{type(e).__name__}: {e}") from None
    return run_optimisation(
        spec, out_dir=out, progress=progress, model=model, resume=True, _stop_after=_stop_after
    )


def make_record(spec: RunSpec, problem: GearDesignProblem, algorithm, monitor: RunMonitor) -> dict:
    rec = {
        "case": problem.pair.name,
        "algorithm": spec.algorithm,
        "encoding": spec.resolved_encoding,
        "objective": spec.objective,
        "seed": int(spec.seed),
        "settings": {
            **problem.settings(),
            "pop": spec.pop,
            "generations": spec.generations,
            "evals": spec.evals,
            "algorithm_class": type(algorithm).__name__,
        },
        "evaluation": problem.evaluation,
        "samples_per_cycle": problem.samples,
        "versions": versions(),
        "n_evals": int(algorithm.evaluator.n_eval),
        "n_generations": int(monitor.generation),
        "seconds": float(monitor.seconds()),
    }
    rec["baseline"] = _entry(problem, problem.space.baseline_x())[0]
    if problem.n_obj == 1:
        rec["best"] = None if monitor.best_X is None else _entry(problem, monitor.best_X)[0]
        rec["front"] = None
        rec["history"] = {
            "n_evals": monitor.n_evals,
            "best": monitor.values,
            "objective": problem.objective_names[0],
        }
    else:
        if monitor.archive_X is None:
            rec["front"], rec["best"] = [], None
        else:
            order = np.lexsort((monitor.archive_F[:, 1], monitor.archive_F[:, 0]))
            rec["front"] = _entry(problem, monitor.archive_X[order])
            rec["best"] = rec["front"][0]
        rec["history"] = {
            "n_evals": monitor.n_evals,
            "hypervolume": monitor.values,
            "reference_point": [float(v) for v in monitor.ref_point],
            "objectives": list(problem.objective_names),
        }
    rec["status_counts"] = dict(problem.status_counts)
    if isinstance(algorithm, HeuristicSweep):
        rec["maps"] = [
            {
                "x": m["x"],
                "y": m["y"],
                "x_values": m["x_values"].tolist(),
                "y_values": m["y_values"].tolist(),
                "values": np.where(m["feasible"], m["values"], np.nan).tolist(),
                "best": problem.params(m["best"]),
                "best_value": m["best_value"],
            }
            for m in algorithm.maps
        ]
    rec["design_file"] = None
    return _jsonable(rec)


def _jsonable(o):
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, np.ndarray):
        return _jsonable(o.tolist())
    if isinstance(o, (np.floating, float)):
        v = float(o)
        return v if math.isfinite(v) else None
    if isinstance(o, np.integer):
        return int(o)
    return o


def write_outputs(record: dict, problem: GearDesignProblem, monitor: RunMonitor, out: Path) -> None:
    """record.json, history.csv, designs.csv and best_design.toml in ``out`` (atomic writes)."""
    if record.get("best") is not None:
        x = np.array([record["best"]["params"][n] for n in problem.space.names])
        path = problem.write_design(x, out / "best_design.toml", label=f"{record['algorithm']}-best")
        record["design_file"] = str(path)
    buf = io.StringIO()
    w = csv.writer(buf)
    key = "best" if problem.n_obj == 1 else "hypervolume"
    w.writerow(["n_evals", key])
    for n, v in zip(record["history"]["n_evals"], record["history"][key], strict=True):
        w.writerow([n, "" if v is None else repr(v)])
    atomic_write_text(out / "history.csv", buf.getvalue())
    rows = record["front"] if problem.n_obj == 2 else ([record["best"]] if record["best"] else [])
    buf = io.StringIO()
    w = csv.writer(buf)
    cols = [
        "ppte_um",
        "harmonic_objective_um",
        "k_harmonic_objective_N_per_um",
        "max_pressure_MPa",
        "extended_load_fraction",
        "status",
    ]
    w.writerow(["rank", *problem.space.names, *cols])
    for i, e in enumerate(rows):
        w.writerow(
            [
                i,
                *[repr(e["params"][n]) for n in problem.space.names],
                *["" if e[c] is None else repr(e[c]) for c in cols],
            ]
        )
    atomic_write_text(out / "designs.csv", buf.getvalue())
    atomic_write_text(out / "record.json", json.dumps(record, indent=2))


# --------------------------------------------------------------------------- Dask
def _run_remote(spec: RunSpec, out_dir=None) -> dict:
    return run_optimisation(spec, out_dir=out_dir, progress=False)


def run_many(
    specs, address: str | None = None, *, out_dirs=None, n_workers: int = 2, worker_setup=None
) -> list[dict]:
    """Run whole optimisations on a Dask cluster; records in the order of ``specs``.

    ``address=None`` starts a ``LocalCluster(processes=True, n_workers=2, threads_per_worker=1)``
    for the duration of the call; otherwise connects to the scheduler at ``address``.
    ``out_dirs`` (one per spec, or None) must be visible to the workers (a shared file system).
    ``worker_setup``: a callable run once on every worker before the runs (``Client.run``).
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - the optional extra
        raise GearmodInputError(
            "--dask", "needs the 'distributed' extra: pip install gearmod[distributed]"
        ) from None
    specs = list(specs)
    dirs = [None] * len(specs) if out_dirs is None else [None if d is None else str(d) for d in out_dirs]
    if len(dirs) != len(specs):
        raise GearmodInputError("out_dirs", f"need one per run ({len(specs)}), got {len(dirs)}")

    def dispatch(client):
        if worker_setup is not None:
            client.run(worker_setup)
        return client.gather(client.map(_run_remote, specs, dirs, pure=False))

    if address is None:
        with (
            LocalCluster(
                processes=True, n_workers=n_workers, threads_per_worker=1, dashboard_address=":0"
            ) as cluster,
            Client(cluster) as client,
        ):
            return dispatch(client)
    with Client(address) as client:
        return dispatch(client)


def comparable(record: dict) -> dict:
    """A record without its wall times and versions (what must agree between equal runs)."""
    return {k: v for k, v in record.items() if k not in ("seconds", "versions", "design_file")}


__all__ = [
    "RunSpec",
    "run_optimisation",
    "resume_run",
    "run_many",
    "build_problem",
    "build_algorithm",
    "comparable",
    "RunInterrupted",
    "atomic_write_text",
    "atomic_write_bytes",
    "ALGORITHMS",
]
