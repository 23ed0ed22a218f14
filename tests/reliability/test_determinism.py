"""Reproducibility (issue 8, item 4): the same seed gives bit-identical JSON results.

- two real ``gearmod optimize`` subprocesses with the same seed and *different* PYTHONHASHSEED
  (a result must not depend on set/dict hash order) give identical JSON apart from
  ``seconds``/``versions``/paths; a different seed gives a different history (the seed matters);
- serial vs ``--dask`` (a local cluster of worker processes) for ``optimize``: identical;
- serial vs a process pool (pymoo ``StarmapParallelization``, spawn context) for the dynamic
  ``ElementwiseProblem`` over real gear designs: identical F and G, and an identical pymoo GA run
  on it with the same seed.

Equality is exact (``==`` on floats parsed from JSON, ``np.array_equal``): no tolerance.
"""

from __future__ import annotations

import multiprocessing as mp
import subprocess

import numpy as np
import pytest

from .conftest import assert_finite_json, subprocess_env

# "dask" says where the run computed (the one intended difference between the two runs compared below)
IGNORE = ("seconds", "versions", "design_file", "out_dir", "plot_file", "dask")
RUN = ["gearmod", "optimize", "tractor28x43", "--samples", "15", "--json"]


def _comparable(doc):
    return {k: v for k, v in doc.items() if k not in IGNORE}


def _run(argv, cwd, hashseed=None):
    env = subprocess_env()
    if hashseed is not None:
        env["PYTHONHASHSEED"] = str(hashseed)
    r = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=900, env=env)
    assert r.returncode == 0, r.stderr[-3000:]
    return assert_finite_json(r.stdout)


@pytest.mark.parametrize("algo", [
    ["--algorithm", "ga", "--generations", "8", "--seed", "3"],
    ["--algorithm", "nsga2", "--objective", "both", "--generations", "4", "--pop", "12", "--seed", "5"],
    ["--algorithm", "de", "--evals", "120", "--seed", "7", "--max-pressure", "6000"],
], ids=["ga", "nsga2-both", "de-constrained"])
def test_same_seed_two_processes_bit_identical(tmp_path, algo):
    a = _run(RUN + algo + ["--out", str(tmp_path / "a")], tmp_path, hashseed=1)
    b = _run(RUN + algo + ["--out", str(tmp_path / "b")], tmp_path, hashseed=2)
    assert _comparable(a) == _comparable(b)
    # and the files the runs wrote (record, designs, history) agree byte for byte where no path/time enters
    for name in ("history.csv", "designs.csv", "best_design.toml"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_a_different_seed_gives_a_different_run(tmp_path):
    a = _run(RUN + ["--algorithm", "ga", "--generations", "3", "--seed", "3", "--out", str(tmp_path / "a")], tmp_path)
    b = _run(RUN + ["--algorithm", "ga", "--generations", "3", "--seed", "4", "--out", str(tmp_path / "b")], tmp_path)
    assert a["history"] != b["history"]


def test_serial_equals_dask_local_cluster(tmp_path):
    argv = RUN + ["--algorithm", "ga", "--generations", "6", "--pop", "20", "--seed", "11"]
    serial = _run(argv + ["--out", str(tmp_path / "serial")], tmp_path)
    dask = _run(argv + ["--out", str(tmp_path / "dask"), "--dask"], tmp_path)
    assert _comparable(dask) == _comparable(serial)
    d, s = (tmp_path / w / "best_design.toml" for w in ("dask", "serial"))
    assert d.read_bytes() == s.read_bytes()


# --------------------------------------------------------------------------- dynamic ElementwiseProblem
def _dynamic_problem(**kw):
    from gearmod.problems.dynamic import make_dynamic_problem

    return make_dynamic_problem("kahraman1997", omega_range=(0.9, 1.05), n_points=3, samples=20, **kw)


def _designs(prob):
    rng = np.random.default_rng(2026)
    X = prob.xl + rng.random((3, prob.n_var)) * (prob.xu - prob.xl)
    return np.vstack([X, prob.xl, prob.xu])  # random, and both corners of the bounds


def test_dynamic_problem_serial_equals_process_pool():
    from pymoo.parallelization.starmap import StarmapParallelization

    prob = _dynamic_problem()
    X = _designs(prob)
    F1, G1 = prob.evaluate(X, return_values_of=["F", "G"])
    with mp.get_context("spawn").Pool(2) as pool:
        par = _dynamic_problem(elementwise_runner=StarmapParallelization(pool.starmap))
        F2, G2 = par.evaluate(X, return_values_of=["F", "G"])
    assert np.array_equal(F1, F2) and np.array_equal(G1, G2)
    assert np.all(np.isfinite(F1)) and np.all(np.isfinite(G1))
    F3, G3 = _dynamic_problem().evaluate(X, return_values_of=["F", "G"])  # and again, serially
    assert np.array_equal(F1, F3) and np.array_equal(G1, G3)


def test_dynamic_ga_run_serial_equals_process_pool():
    """A whole (tiny) pymoo GA on the dynamic problem: same seed, serial vs pool → identical result."""
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.optimize import minimize
    from pymoo.parallelization.starmap import StarmapParallelization

    def run(prob):
        res = minimize(prob, GA(pop_size=4), ("n_gen", 2), seed=9, verbose=False)
        return res.X, res.F, res.algorithm.pop.get("F"), res.algorithm.pop.get("X")

    serial = run(_dynamic_problem())
    with mp.get_context("spawn").Pool(2) as pool:
        parallel = run(_dynamic_problem(elementwise_runner=StarmapParallelization(pool.starmap)))
    for a, b in zip(serial, parallel, strict=True):
        assert np.array_equal(np.asarray(a), np.asarray(b))
