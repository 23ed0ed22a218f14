"""The same problem solved by the method's GA, NSGA-II, the sweep, DE, CMA-ES and PSO."""

import pytest
from gearmod.problems.runner import RunSpec, run_optimisation


@pytest.mark.parametrize(
    "algorithm, encoding, budget",
    [
        ("ga", "binary", {"generations": 6}),
        ("ga", "real", {"generations": 6}),
        ("nsga2", "binary", {"generations": 6}),
        ("nsga2", "real", {"generations": 6}),
        ("de", None, {"evals": 300}),
        ("cmaes", None, {"evals": 300}),
        ("pso", None, {"evals": 300}),
    ],
)
def test_every_optimiser_improves_on_random_designs(real_model, algorithm, encoding, budget):
    rec = run_optimisation(RunSpec(algorithm=algorithm, encoding=encoding, samples=15, seed=1, **budget))
    assert rec["n_evals"] >= 250
    assert rec["best"]["status"] == 0
    # a short run lands far below the worst designs of the space (PPTE of random designs: 4..30 µm)
    assert rec["best"]["ppte_um"] < 0.8 * rec["baseline"]["ppte_um"] + 1.0


def test_sweep_on_the_same_problem(real_model):
    rec = run_optimisation(RunSpec(algorithm="sweep", samples=15))
    assert rec["n_evals"] == 8362 and len(rec["maps"]) == 4
    assert rec["best"]["ppte_um"] < rec["baseline"]["ppte_um"]
