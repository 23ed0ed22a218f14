"""The dynamic design objective (optimize --objective dynamic): elementwise, parallel, deterministic."""

import multiprocessing as mp

import numpy as np
import pytest
from gearmod.problems.dynamic import DesignDynamics, make_dynamic_problem
from pymoo.parallelization.starmap import StarmapParallelization

from gearmod.spec import load_case


def _problem(**kw):
    return make_dynamic_problem("kahraman1997", omega_range=(0.9, 1.05), n_points=3, samples=20, **kw)


def test_design_dynamics_follows_the_design():
    pair = load_case("tractor28x43")
    dd = DesignDynamics(pair, samples=20, n_harmonics=7)
    prob = make_dynamic_problem(pair, omega_range=(0.5, 0.6), n_points=2)
    x0 = prob.space.baseline_x()
    x1 = x0.copy()
    x1[1] = 0.0  # no pinion tip relief
    a, b = dd(x0), dd(x1)
    assert a.stiffness.n_harmonics == 7 and a.equivalent_mass_kg == b.equivalent_mass_kg
    assert not np.allclose(a.stiffness.amplitudes, b.stiffness.amplitudes)


def test_serial_equals_process_pool():
    prob = _problem()
    rng = np.random.default_rng(5)
    X = prob.xl + rng.random((2, prob.n_var)) * (prob.xu - prob.xl)
    serial = prob.evaluate(X, return_values_of=["F", "G"])
    with mp.get_context("spawn").Pool(2) as pool:
        par = _problem(elementwise_runner=StarmapParallelization(pool.starmap))
        parallel = par.evaluate(X, return_values_of=["F", "G"])
    assert np.array_equal(serial[0], parallel[0]) and np.array_equal(serial[1], parallel[1])
    assert np.all(np.isfinite(serial[0]))


@pytest.mark.slow
def test_cli_dynamic_objective(tmp_path, capsys):
    import json

    from gearmod.cli import main

    code = main(["optimize", "kahraman1997", "--objective", "dynamic", "--algorithm", "de", "--evals", "4",
                 "--pop", "4", "--omega", "0.9:1.05", "--points", "3", "--samples", "20", "--out", str(tmp_path),
                 "--json"])
    out = capsys.readouterr().out
    assert code == 0
    rec = json.loads(out)
    assert rec["objective"] == "dynamic" and rec["n_evals"] >= 4
    assert rec["best"]["dynamic_peak"] <= rec["history"][0]["best"] + 1e-12
    assert (tmp_path / "best_design.toml").exists()
