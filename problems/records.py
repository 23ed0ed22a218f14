"""Run records: the JSON document of a run and its files (record.json, history.csv, designs.csv).

The record (a JSON-ready dict, docs/contract.md ``optimize --json`` keys plus more) holds case,
objective, algorithm, settings, seed, versions (gearmod, pymoo, numpy), ``n_evals`` (designs
evaluated by the algorithm), ``seconds`` (wall time, summed over resumed segments), ``best``
(params in deg/µm and one value per registered objective under its key — ``ppte_um``,
``harmonic_objective_um``, ... from :mod:`gearmod.objectives` —, ``max_pressure_MPa``,
``extended_load_fraction``, ``status``, ``reason``), ``front`` (two objectives: the
non-dominated feasible designs seen, sorted by the first objective; ``best`` is then its first
member), ``baseline`` (the case's own design, same keys), ``history`` (best-so-far objective
against evaluations, or the hypervolume of the front so far with its reference point
1.1·max(F_baseline, F_unmodified) per objective, ``pymoo.indicators.hv.HV``), kernel status
counts, ``design_file``, ``evaluation`` (the run's) and ``objective_evaluation`` (per
objective key: ``converged`` or ``sampled``; a value computed from uniform samples, such as a
harmonic of the coarse grid, is ``sampled`` even in a converged run). The best/baseline
metrics are re-evaluations outside the algorithm's count.

designs.csv has the columns ``rank``, the design parameters, then :func:`design_columns`
(the registry's objective keys, then the constraint/status columns).
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
from pathlib import Path

import numpy as np

from .. import objectives as registry
from ..io import atomic_write_text, to_json
from ..spec import GearModifications, Modifications
from .problems import GearDesignProblem
from .sweep import HeuristicSweep

EXTRA_COLUMNS = ("max_pressure_MPa", "extended_load_fraction", "status")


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


def design_columns() -> tuple[str, ...]:
    """The value columns of designs.csv (and keys of a design entry): objectives, then the rest."""
    return registry.keys() + EXTRA_COLUMNS


def entries(problem: GearDesignProblem, X) -> list[dict]:
    """Records of design vectors (params in deg/µm and the kernel metrics)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    m = problem.metrics(X)
    out = []
    for i, x in enumerate(X):
        ok = int(m["status"][i]) == 0

        def val(key, i=i, ok=ok):
            if key not in m:  # an objective whose need this kernel result does not meet
                return None
            v = float(m[key][i])
            return v if ok and math.isfinite(v) else None

        e = {"params": problem.params(x)}
        e.update({k: val(k) for k in registry.keys()})
        e["max_pressure_MPa"] = val("max_pressure_MPa")
        e["extended_load_fraction"] = val("extended_load_fraction")
        e["status"] = int(m["status"][i])
        e["reason"] = m["reasons"][i] or None
        if "sigma_H_max_MPa" in m:  # --sigma-h (problems/rating.py)
            e["sigma_H_max_MPa"] = val("sigma_H_max_MPa")
        if "flagged_draws" in m:  # a robust problem (problems/robust.py): its objectives are a statistic
            e["robust"] = {"statistic": problem.stat, "flagged_draws": int(m["flagged_draws"][i]),
                           **{k: val(k) for k in m if k.rsplit("_", 1)[-1] in ("mean", "q50", "q95", "max")}}
        out.append(e)
    return out


_entry = entries  # the runner's former name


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


def make_record(spec, problem: GearDesignProblem, algorithm, monitor) -> dict:
    """The record of a finished run (module docstring); strict-JSON values (non-finite -> None)."""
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
        "objective_evaluation": problem.objective_evaluation(),
        "samples_per_cycle": problem.samples,
        "versions": versions(),
        "n_evals": int(algorithm.evaluator.n_eval),
        "n_generations": int(monitor.generation),
        "seconds": float(monitor.seconds()),
    }
    rec["baseline"] = entries(problem, problem.space.baseline_x())[0]
    if problem.n_obj == 1:
        rec["best"] = None if monitor.best_X is None else entries(problem, monitor.best_X)[0]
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
            order = np.lexsort(tuple(monitor.archive_F[:, j] for j in reversed(range(problem.n_obj))))
            rec["front"] = entries(problem, monitor.archive_X[order])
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
    return to_json(rec, nonfinite="null")


def write_outputs(record: dict, problem: GearDesignProblem, monitor, out: Path) -> None:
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
    rows = record["front"] if problem.n_obj > 1 else ([record["best"]] if record["best"] else [])
    buf = io.StringIO()
    w = csv.writer(buf)
    cols = design_columns()
    w.writerow(["rank", *problem.space.names, *cols])
    for i, e in enumerate(rows):
        w.writerow(
            [
                i,
                *[repr(e["params"][n]) for n in problem.space.names],
                *["" if e.get(c) is None else repr(e[c]) for c in cols],
            ]
        )
    atomic_write_text(out / "designs.csv", buf.getvalue())
    atomic_write_text(out / "record.json", json.dumps(record, indent=2, allow_nan=False))


def comparable(record: dict) -> dict:
    """A record without its wall times and versions (what must agree between equal runs)."""
    return {k: v for k, v in record.items() if k not in ("seconds", "versions", "design_file")}
