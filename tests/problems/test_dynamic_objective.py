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


def _children_left():
    """Child processes of this test process, except multiprocessing's resource tracker (one per
    interpreter, started by the first 'spawn' pool and kept until the interpreter exits, by design)."""
    import time

    import psutil

    deadline = time.monotonic() + 10.0
    while True:
        left = [c for c in psutil.Process().children(recursive=True)
                if c.is_running() and "resource_tracker" not in " ".join(c.cmdline())]
        if not left or time.monotonic() > deadline:
            return left
        time.sleep(0.2)


def _spec():
    from gearmod.problems.runspec import RunSpec

    return RunSpec(case="kahraman1997", objective="dynamic", algorithm="de", evals=4, pop=4, samples=20)


def test_run_reuses_the_optimisers_values_and_leaves_no_processes(monkeypatch):
    """The best design's peak is the value the optimiser's workers computed (no sweep in this process),
    the baseline's comes from a worker; both equal a fresh serial evaluation exactly."""
    from gearmod.problems.dynamic import run_dynamic_optimisation
    from gearmod.problems.dynamic_problem import DynamicDesignProblem

    def no_sweep_here(self, x):
        raise AssertionError("a sweep ran in the main process")

    monkeypatch.setattr(DynamicDesignProblem, "peak", no_sweep_here)
    rec = run_dynamic_optimisation(_spec(), omega_range=(0.9, 1.05), n_points=3, processes=2)
    monkeypatch.undo()
    assert _children_left() == []
    prob = _problem()
    x_best = np.array([rec["best"]["params"][n] for n in prob.space.names])  # params: x, named
    x0 = prob.space.baseline_x()
    assert rec["baseline"]["dynamic_peak"] == prob.peak(x0)[0]
    assert rec["best"]["dynamic_peak"] == prob.peak(x_best)[0]
    assert rec["best"]["dynamic_peak"] <= rec["history"][0]["best"] + 1e-12


def test_known_peak_records_every_evaluated_design():
    prob = _problem()
    rng = np.random.default_rng(3)
    X = prob.xl + rng.random((2, prob.n_var)) * (prob.xu - prob.xl)
    F, G = prob.evaluate(X, return_values_of=["F", "G"])
    for k in range(2):
        f, g, reason = prob.known_peak(X[k])
        assert f == F[k, 0] and g == max(G[k, 0], 0.0)
        assert (f, g, reason) == prob.peak(X[k])
    assert prob.known_peak(X[0] + 1e-9) is None
    import pickle

    assert pickle.loads(pickle.dumps(prob)).evaluated is None  # the record is not sent to workers


@pytest.mark.slow
def test_dask_run_closes_cluster_and_workers():
    import dask.distributed  # noqa: F401 - the distributed extra is in the README test install
    from gearmod.problems.dynamic import run_dynamic_optimisation

    rec = run_dynamic_optimisation(_spec(), omega_range=(0.9, 1.05), n_points=2, dask="local", processes=2)
    assert rec["dynamic"]["backend"] == "dask"
    assert _children_left() == []


def test_dask_run_many_closes_cluster_and_workers():
    import dask.distributed  # noqa: F401 - the distributed extra is in the README test install
    from gearmod.problems.distributed import run_many
    from gearmod.problems.runspec import RunSpec

    recs = run_many([RunSpec(case="kahraman1997", algorithm="ga", evals=4, pop=4, samples=15)], n_workers=1)
    assert len(recs) == 1 and recs[0]["n_evals"] >= 4
    assert _children_left() == []
