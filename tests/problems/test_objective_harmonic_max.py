"""The ``harmonic-max`` objective: registered by its own file, optimised, mapped and recorded like
the others (real kernel at the method's M = 15 samples)."""

import csv
import json

import numpy as np
import pytest

from gearmod import objectives as registry
from gearmod.cli import main


def test_registered_with_its_key_unit_needs_and_label():
    o = registry.get("harmonic-max")
    assert (o.key, o.unit, o.needs, o.computed_from) == ("harmonic_max_um", "um", ("ste_harmonics_m",),
                                                         "uniform samples")
    assert o.evaluation("converged") == "sampled" and o.min_samples == 15
    assert "harmonic-max" in registry.names() and "harmonic_max_um" in registry.keys()


def test_value_is_the_largest_kernel_harmonic(tractor, real_model):
    from gearmod.problems import make_problem

    p = make_problem(tractor, "harmonic-max", samples=15, model=real_model)
    X = np.vstack([p.space.baseline_x(), 0.5 * (p.xl + p.xu)])
    rows, kinds = p.space.decode(X)
    res = real_model.evaluate_rows(np.ascontiguousarray(rows), kinds)
    F = p.evaluate(X, return_values_of=["F"])
    # the kernel's harmonics 1..7 of the same designs: the objective is their maximum, in µm
    assert F[:, 0] == pytest.approx(res.ste_harmonics_m.max(axis=1) * 1e6, rel=1e-12)
    assert np.all(F[:, 0] >= p.metrics(X)["harmonic_objective_um"])  # max >= mean


def test_optimised_and_recorded_through_the_runner(tractor, real_model, tmp_path):
    from gearmod.problems.runner import RunSpec, run_optimisation

    spec = RunSpec(case="tractor28x43", objective="harmonic-max", algorithm="ga", samples=15,
                   generations=3, pop=10, seed=5)
    rec = run_optimisation(spec, out_dir=tmp_path)
    assert rec["history"]["objective"] == "harmonic_max_um"
    assert rec["best"]["harmonic_max_um"] == pytest.approx(rec["history"]["best"][-1], rel=1e-12)
    assert rec["objective_evaluation"]["harmonic_max_um"] == "sampled"
    with open(tmp_path / "designs.csv", newline="") as f:
        header, row = list(csv.reader(f))[:2]
    assert float(row[header.index("harmonic_max_um")]) == rec["best"]["harmonic_max_um"]


def test_cli_map_and_optimize_accept_it(capsys, tmp_path):
    code = main(["map", "tractor28x43", "--objective", "harmonic-max", "--samples", "15", "--grid", "3", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    doc = json.loads(out)
    assert doc["value_key"] == "harmonic_max_um" and len(doc["values_um"]) == 3
    code = main(["optimize", "tractor28x43", "--objective", "harmonic-max", "--algorithm", "de", "--evals", "20",
                 "--pop", "10", "--samples", "15", "--out", str(tmp_path / "run"), "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert json.loads(out)["best"]["harmonic_max_um"] is not None
