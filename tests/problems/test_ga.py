"""The method's GA operators, measured statistically (docs/theory.md#optimisers).

Tolerances: counts are binomial; each check allows 4.5 standard deviations (a false failure
probability below 1e-5 per check); all draws are seeded, so the tests are deterministic.
"""

import numpy as np
from gearmod.problems.ga import MethodGA, RouletteWheelSelection, windowed_fitness
from gearmod.problems.gray import GrayBinaryProblem
from gearmod.problems.problems import PPTEProblem
from pymoo.core.population import Population
from pymoo.core.problem import Problem
from pymoo.optimize import minimize

Z = 4.5


class Bits(Problem):
    def __init__(self, n=68):
        super().__init__(n_var=n, n_obj=1, xl=0, xu=1, vtype=bool)

    def _evaluate(self, X, out, *args, **kwargs):
        out["F"] = X.sum(axis=1, keepdims=True).astype(float)


def test_windowed_fitness():
    F = np.array([1.0, 2.0, 4.0, 5.0])
    fit = windowed_fitness(F, np.zeros(4), floor_fraction=0.05)
    np.testing.assert_allclose(fit, [4.2, 3.2, 1.2, 0.2])  # worst − F + 0.05·(5 − 1)
    fit = windowed_fitness(F, np.array([0, 0, 0, 1.0]))
    assert fit[3] < fit[2] and fit[3] > 0  # infeasible: below every feasible, still a chance


def test_roulette_probabilities_proportional_to_windowed_fitness():
    rng = np.random.default_rng(1)
    F = rng.random(10) * 7
    pop = Population.new("X", np.zeros((10, 1)), "F", F[:, None], "CV", np.zeros((10, 1)))
    sel = RouletteWheelSelection()
    fit = windowed_fitness(F, np.zeros(10))
    p = fit / fit.sum()
    np.testing.assert_allclose(sel.probabilities(pop), p)
    n = 20000
    idx = sel._do(None, pop, n // 2, 2, random_state=np.random.default_rng(2))
    assert idx.shape == (n // 2, 2)
    counts = np.bincount(idx.ravel(), minlength=10)
    assert np.all(np.abs(counts - n * p) <= Z * np.sqrt(n * p * (1 - p)))


def test_crossover_rate_and_single_point():
    alg = MethodGA()
    cx = alg.mating.crossover
    problem = Bits()
    m = 4000
    X = np.vstack([np.zeros((m, 68), bool), np.ones((m, 68), bool)])
    pop = Population.new("X", X)
    parents = np.column_stack([np.arange(m), m + np.arange(m)])
    off = cx.do(problem, pop, parents, random_state=np.random.default_rng(3)).get("X").reshape(2, m, 68)
    child = off[0]
    crossed = child.any(axis=1) & ~child.all(axis=1)
    assert abs(crossed.mean() - 0.6) <= Z * np.sqrt(0.6 * 0.4 / m)
    # single point: each crossed child is one run of parent-1 bits then one run of parent-2 bits
    changes = np.sum(child[crossed, 1:] != child[crossed, :-1], axis=1)
    assert np.all(changes == 1)


def test_mutation_rate_per_bit():
    alg = MethodGA()
    mut = alg.mating.mutation
    problem = Bits()
    pop = Population.new("X", np.zeros((1000, 68), bool))
    Xm = mut.do(problem, pop, random_state=np.random.default_rng(4)).get("X")
    assert Xm.dtype == bool
    n, p = Xm.size, 0.033
    assert abs(Xm.sum() - n * p) <= Z * np.sqrt(n * p * (1 - p))


def test_generational_replacement_and_best_ever(tractor, fake_model):
    problem = GrayBinaryProblem(PPTEProblem(tractor, model=fake_model, samples=15))
    seen = []

    def cb(alg):
        assert len(alg.pop) == 50
        np.testing.assert_array_equal(alg.pop.get("X"), alg.off.get("X"))  # children replace parents
        seen.append((alg.evaluator.n_eval, float(alg.opt.get("F")[0, 0]), float(alg.pop.get("F").min())))

    res = minimize(problem, MethodGA(), ("n_gen", 12), seed=5, callback=cb)
    n_eval, best, pop_best = map(np.array, zip(*seen, strict=True))
    np.testing.assert_array_equal(n_eval, 50 * np.arange(1, 13))
    assert np.all(np.diff(best) <= 0)  # best ever is monotone
    np.testing.assert_allclose(best, np.minimum.accumulate(pop_best))
    assert res.algorithm.evaluator.n_eval == 600


def test_default_budget_is_50_generations_of_50(tractor, fake_model):
    problem = GrayBinaryProblem(PPTEProblem(tractor, model=fake_model, samples=15))
    res = minimize(problem, MethodGA(), seed=1)
    assert res.algorithm.evaluator.n_eval == 2500  # 50 populations of 50 (the initial one is generation 1)
