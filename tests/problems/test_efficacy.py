"""Every optimiser offered against random search with the same budget and seeds (issue 20).

Problem: tractor28x43, PPTE (or PPTE + harmonic objective for NSGA-II), the method's 8 variables,
the real kernel at M = 15 samples per mesh cycle. Random search (``random_search`` fixture):
the run's own number of evaluations (``n_evals`` of its record), drawn uniformly in the same box
(``problem.xl``..``problem.xu``) with ``numpy.random.default_rng(seed)``, seeds 1..10 as the runs.

Statistic (single objective): the median over seeds 1..10 of the best PPTE an algorithm finds
must be strictly below the *best* of the ten random searches. Why this margin is robust: if an
algorithm were no better than random search, its ten results and random search's ten would be
exchangeable, and the median of one sample falls below the minimum of the other only if the
five smallest of the twenty values all come from it: probability C(15,5)/C(20,10) = 3003/184756
= 1.6 %. Ties (PPTE at M = 15 takes a few repeated values near the optimum, e.g. 1.278 µm on the
calibration of 2026-12-16, 1.353 and 1.443 µm before) count against the algorithm (strict ``<``).
Multi-objective (NSGA-II): the same test on the hypervolume (pymoo HV, the run's reference point
1.1·max(F(baseline), F(unmodified))): the median hypervolume must exceed the largest of the ten random
searches'.

Measured 2026-12-16 on the refitted calibration (``python -m pytest tests/problems/test_efficacy.py -s``
prints them), median [range] over seeds 1..10, algorithm vs random search at the same budget:

===========  =======  ======================  ======================
algorithm    evals    algorithm               random search
===========  =======  ======================  ======================
ga (real)    2500     1.278 [1.278..1.712]    1.581 [1.511..1.632] µm
de           1000     1.278 [1.278..1.559]    1.623 [1.511..2.038] µm
cmaes        ≤ 500    1.278 [1.278..1.278]    1.872 [1.511..2.240] µm
pso          500      1.278 [1.278..1.477]    1.713 [1.511..2.240] µm
nsga2 (bin)  1000     HV 13.30 [12.60..13.55]  HV 12.32 [11.76..12.77]
nsga2 (real) 1000     HV 13.24 [12.44..13.61]  HV 12.32 [11.76..12.77]
sweep        8362     1.405 (deterministic)   1.472 [1.278..1.599] µm
===========  =======  ======================  ======================

The method's GA (binary, 2 500 evaluations) is tested the same way in test_tractor_ga.py.
The heuristic sweep (deterministic) must be below 0.95 × the median of the ten random searches
with its 8 362 evaluations. It is below the median but not by that margin (1.405 µm against a median of
1.472 µm, 0.95 × 1.472 = 1.398; on the calibration before the 2026-12-16 refit it was not better at all,
1.475 against 1.449 µm): a strict expected failure records this finding, and turns into a failure if the
sweep improves (or random search gets worse) so that the test is revisited.
"""

from __future__ import annotations

import numpy as np
import pytest
from gearmod.problems.runner import RunSpec, build_problem, run_optimisation

SEEDS = range(1, 11)

SINGLE = [
    pytest.param("ga", "real", {"generations": 50}, id="ga-real-2500"),
    pytest.param("de", None, {"evals": 1000}, id="de-1000"),
    pytest.param("cmaes", None, {"evals": 500}, id="cmaes-500"),
    pytest.param("pso", None, {"evals": 500}, id="pso-500"),
]


def _summary(v) -> str:
    v = np.asarray(v, dtype=float)
    return f"median {np.median(v):.4g} [{v.min():.4g}..{v.max():.4g}]"


def compare_single(algorithm, encoding, budget, random_search):
    """(algorithm bests, random bests) over SEEDS; both at the run's own n_evals."""
    problem, _ = build_problem(RunSpec(samples=15))
    alg, rnd = [], []
    for seed in SEEDS:
        rec = run_optimisation(RunSpec(algorithm=algorithm, encoding=encoding, samples=15, seed=seed, **budget))
        assert rec["best"]["status"] == 0
        alg.append(rec["best"]["ppte_um"])
        rnd.append(random_search.best(problem, rec["n_evals"], seed))
    return np.array(alg), np.array(rnd)


@pytest.mark.parametrize("algorithm, encoding, budget", SINGLE)
def test_optimiser_beats_random_search(real_model, random_search, algorithm, encoding, budget):
    alg, rnd = compare_single(algorithm, encoding, budget, random_search)
    msg = f"{algorithm}: {_summary(alg)} µm; random search: {_summary(rnd)} µm"
    print(msg)
    assert np.median(alg) < rnd.min(), msg


@pytest.mark.parametrize("encoding", ["binary", "real"])
def test_nsga2_hypervolume_beats_random_search(real_model, random_search, encoding):
    problem, _ = build_problem(RunSpec(samples=15, objective="both", algorithm="nsga2"))
    alg, rnd = [], []
    for seed in SEEDS:
        rec = run_optimisation(
            RunSpec(algorithm="nsga2", encoding=encoding, objective="both", samples=15, seed=seed, generations=20)
        )
        ref = rec["history"]["reference_point"]
        alg.append(rec["history"]["hypervolume"][-1])
        rnd.append(random_search.hypervolume(problem, rec["n_evals"], seed, ref))
    alg, rnd = np.array(alg), np.array(rnd)
    msg = f"nsga2 {encoding}: HV {_summary(alg)}; random search: HV {_summary(rnd)}"
    print(msg)
    assert np.median(alg) > rnd.max(), msg


@pytest.mark.xfail(strict=True, reason="measured: the sweep (1.405 µm) is not 5 % better than random search "
                                       "with its 8362 evaluations (median 1.472 µm over seeds 1..10)")
def test_sweep_beats_random_search(real_model, random_search):
    problem, _ = build_problem(RunSpec(samples=15))
    rec = run_optimisation(RunSpec(algorithm="sweep", samples=15))
    rnd = np.array([random_search.best(problem, rec["n_evals"], seed) for seed in SEEDS])
    msg = f"sweep {rec['best']['ppte_um']:.4g} µm; random search ({rec['n_evals']} evals): {_summary(rnd)} µm"
    print(msg)
    # deterministic: it must be clearly below the median random search (5 % margin)
    assert rec["best"]["ppte_um"] < 0.95 * np.median(rnd), msg
