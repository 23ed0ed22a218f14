"""The heuristic sweep: 2·50² + 2·41² evaluations, full grids with end points, best carried forward."""

import numpy as np
import pytest
from gearmod.problems.gray import GrayBinaryProblem
from gearmod.problems.problems import PPTEHarmonicProblem, PPTEProblem
from gearmod.problems.sweep import N_SWEEP_EVALS, HeuristicSweep, PerIndividualSweep
from pymoo.optimize import minimize

from gearmod.errors import GearmodInputError


class Counting:
    """Wraps a model and records every design row it is asked for."""

    def __init__(self, model):
        self.model, self.rows, self.calls = model, [], 0

    def evaluate_rows(self, rows, kinds, torque_Nm=None):
        self.calls += 1
        self.rows.append(np.array(rows))
        return self.model.evaluate_rows(rows, kinds, torque_Nm=torque_Nm)


def test_sweep_visits_exactly_8362_designs(tractor, fake_model):
    counting = Counting(fake_model)
    problem = PPTEProblem(tractor, model=counting, samples=15)
    res = minimize(problem, HeuristicSweep(), seed=1)
    alg = res.algorithm
    assert N_SWEEP_EVALS == 2 * 50**2 + 2 * 41**2 == 8362
    assert alg.evaluator.n_eval == 8362
    assert counting.calls == 4  # each grid one vectorised evaluation
    assert [len(r) for r in counting.rows] == [2500, 1681, 2500, 1681]
    assert len(alg.maps) == 4
    x0 = problem.space.baseline_x()
    prev = x0
    for m in alg.maps:
        ia, ib = problem.space.index(m["x"]), problem.space.index(m["y"])
        n = len(m["x_values"])
        assert m["values"].shape == (n, n)
        assert m["x_values"][0] == problem.xl[ia] and m["x_values"][-1] == problem.xu[ia]  # end points
        assert m["y_values"][0] == problem.xl[ib] and m["y_values"][-1] == problem.xu[ib]
        # the other parameters were held at the previous step's best
        others = np.setdiff1d(np.arange(8), [ia, ib])
        np.testing.assert_array_equal(m["best"][others], prev[others])
        assert m["best_value"] == pytest.approx(np.nanmin(m["values"]))
        prev = m["best"]
    assert float(res.F[0]) == pytest.approx(min(m["best_value"] for m in alg.maps))


def test_sweep_refuses_what_it_cannot_do(tractor, fake_model):
    with pytest.raises(GearmodInputError, match="single-objective"):
        minimize(PPTEHarmonicProblem(tractor, model=fake_model, samples=15), HeuristicSweep())
    with pytest.raises(GearmodInputError, match="real-coded"):
        minimize(GrayBinaryProblem(PPTEProblem(tractor, model=fake_model, samples=15)), HeuristicSweep())
    with pytest.raises(GearmodInputError, match="needs parameter"):
        minimize(PPTEProblem(tractor, variables="reparam", model=fake_model, samples=15), HeuristicSweep())


@pytest.mark.parametrize("which", ["fake", "real"])
def test_array_sweep_equals_the_per_individual_sweep(which, tractor, fake_model, request):
    model = fake_model if which == "fake" else request.getfixturevalue("real_model")
    new = minimize(PPTEProblem(tractor, model=model, samples=15), HeuristicSweep(), seed=1)
    old = minimize(PPTEProblem(tractor, model=model, samples=15), PerIndividualSweep(), seed=1)
    assert new.algorithm.evaluator.n_eval == old.algorithm.evaluator.n_eval == N_SWEEP_EVALS
    np.testing.assert_array_equal(np.atleast_2d(new.X), np.atleast_2d(old.X))
    np.testing.assert_array_equal(np.atleast_1d(new.F).ravel(), np.atleast_1d(old.F).ravel())
    for m_new, m_old in zip(new.algorithm.maps, old.algorithm.maps, strict=True):
        np.testing.assert_array_equal(m_new["values"], m_old["values"])
        np.testing.assert_array_equal(m_new["best"], m_old["best"])
        assert m_new["best_value"] == m_old["best_value"]


@pytest.mark.parametrize("steps, field", [(0, "steps"), ([("a", "b")], "steps"), ([("a", "b", 5.5)], "--grid"),
                                          ([("a", "b", "7")], "--grid"), ([("a", "b", True)], "--grid"),
                                          ([("a", "b", 1)], "--grid")])
def test_sweep_refuses_malformed_steps(steps, field):
    """steps=0 was a TypeError ('int' object is not iterable); 5.5 / '7' points were truncated / parsed."""
    with pytest.raises(GearmodInputError) as e:
        HeuristicSweep(steps=steps)
    assert e.value.field == field


def test_problem_takes_a_case_name_and_refuses_other_types():
    """make_problem('tractor28x43') was an AttributeError deep in the geometry (analyze takes a name)."""
    from gearmod.problems.problems import make_problem

    pr = make_problem("tractor28x43", "ppte", samples=15, slices=1)
    assert pr.pair.name == "tractor28x43" and pr.n_var == 8
    with pytest.raises(GearmodInputError, match=r"pair: must be a GearPair.*got int"):
        make_problem(28, "ppte")


def test_gearmod_algorithms_refuse_unknown_keywords():
    """pymoo's Algorithm ignores a keyword it does not know: MethodGA(n_bits=8) ran with the defaults."""
    from gearmod.problems.ga import MethodGA

    with pytest.raises(TypeError, match=r"MethodGA\(\) got an unexpected keyword argument 'n_bits'"):
        MethodGA(pop_size=10, n_bits=8)
    with pytest.raises(TypeError, match=r"HeuristicSweep\(\) got an unexpected keyword argument 'stepz'"):
        HeuristicSweep(stepz=())
    ga = MethodGA(pop_size=10, seed=3, verbose=False, save_history=False)  # pymoo's own options pass
    assert ga.pop_size == 10 and ga.seed == 3
    assert HeuristicSweep(verbose=False).steps
