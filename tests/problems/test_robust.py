"""problems/robust.py (issue 15): the robust objective is the statistic of the objective over common draws."""

from __future__ import annotations

import numpy as np
import pytest
from gearmod.problems.problems import make_problem
from gearmod.problems.robust import RobustProblem, make_robust_problem
from gearmod.problems.runspec import RunSpec, build_problem

from gearmod.errors import GearmodInputError
from gearmod.scatter import ScatterEvaluator
from gearmod.spec import load_case

PAIR = load_case("tractor28x43")
SPEC = "magnitude=2um,start=0.3deg,torque=0.9:1.1"


@pytest.fixture(scope="module")
def prob():
    return make_robust_problem(PAIR, "both", scatter=SPEC, stat="q95", draws=12, scatter_seed=3, samples=15)


def _X(p, n=5, seed=0):
    rng = np.random.default_rng(seed)
    return p.xl + rng.random((n, p.n_var)) * (p.xu - p.xl)


def test_objectives_are_the_statistic_over_the_draws(prob):
    X = _X(prob)
    F = prob.evaluate(X, return_values_of=["F"])
    nominal = make_problem(PAIR, "both", samples=15)
    ev = ScatterEvaluator(PAIR, SPEC, 12, 3, model=nominal.model)
    rows, kinds = nominal.space.decode(X)
    res = ev.evaluate(np.ascontiguousarray(rows), kinds)
    ppte = (res.ppte_m * 1e6).reshape(len(X), 12)
    harm = (res.harmonic_objective_m * 1e6).reshape(len(X), 12)
    np.testing.assert_allclose(F[:, 0], np.quantile(ppte, 0.95, axis=1), rtol=1e-12)
    np.testing.assert_allclose(F[:, 1], np.quantile(harm, 0.95, axis=1), rtol=1e-12)
    # the statistic is not the nominal value
    assert not np.allclose(F, nominal.evaluate(X, return_values_of=["F"]))


def test_common_random_numbers_make_the_value_a_function_of_x(prob):
    X = _X(prob, 4, 1)
    a = prob.evaluate(X, return_values_of=["F"])
    b = prob.evaluate(X[::-1], return_values_of=["F"])[::-1]  # another population order
    c = prob.evaluate(X[:2], return_values_of=["F"])
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a[:2], c)


def test_statistics_ordered(prob):
    m = prob.metrics(_X(prob, 3, 2))
    assert np.all(m["ppte_um_q50"] <= m["ppte_um_q95"]) and np.all(m["ppte_um_q95"] <= m["ppte_um_max"])
    assert np.all(m["flagged_draws"] == 0)


def test_pickle_rebuilds_the_same_draws(prob):
    import pickle

    X = _X(prob, 3, 4)
    q = pickle.loads(pickle.dumps(prob))
    assert q._evaluator is None
    np.testing.assert_array_equal(q.evaluate(X, return_values_of=["F"]), prob.evaluate(X, return_values_of=["F"]))


def test_options_validated():
    with pytest.raises(GearmodInputError, match="--robust-stat"):
        RobustProblem(PAIR, scatter=SPEC, stat="median")
    with pytest.raises(GearmodInputError) as e:
        RobustProblem(PAIR, scatter="mag=1um")
    assert e.value.field == "--robust-scatter"
    with pytest.raises(GearmodInputError, match="--draws"):
        RobustProblem(PAIR, scatter=SPEC, draws=0)


def test_runspec_round_trip_and_build():
    spec = RunSpec(case="tractor28x43", objective="ppte", algorithm="de", robust_scatter=SPEC, robust_stat="mean",
                   draws=6, seed=2, samples=15)
    again = RunSpec.from_json(spec.to_json())
    assert again.to_json() == spec.to_json()
    assert (again.robust_scatter, again.robust_stat, again.draws) == (SPEC, "mean", 6)
    problem, _ = build_problem(again)
    assert isinstance(problem, RobustProblem) and problem.stat == "mean" and problem.n_draws == 6
    assert problem.scatter_seed == 2
    assert problem.settings()["robust_scatter"] == SPEC
    nominal, _ = build_problem(RunSpec(case="tractor28x43", samples=15))
    assert not isinstance(nominal, RobustProblem)


def test_robust_run_resumes_identically(tmp_path):
    from gearmod.problems.optimise import run_optimisation

    spec = RunSpec(case="tractor28x43", objective="ppte", algorithm="de", pop=8, generations=4, seed=5,
                   robust_scatter="magnitude=2um", draws=4, samples=15)
    full = run_optimisation(spec, out_dir=tmp_path / "a")
    from gearmod.problems.checkpoint import RunInterrupted

    with pytest.raises(RunInterrupted):
        run_optimisation(spec, out_dir=tmp_path / "b", _stop_after=2)
    resumed = run_optimisation(spec, out_dir=tmp_path / "b", resume=True)
    assert resumed["best"]["ppte_um"] == full["best"]["ppte_um"]
    assert resumed["best"]["params"] == full["best"]["params"]
    assert full["best"]["robust"]["statistic"] == "q95"
