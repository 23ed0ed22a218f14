"""The method's GA on tractor28x43 (docs/theory.md#optimisers; issues 5 and 20): better than random search.

The method's GA (binary Gray coding, 50 generations of 50 = 2 500 evaluations), the real kernel
at the method's M = 15 samples per mesh cycle, seeds 1..10, against random search with the same
2 500 evaluations and seeds (uniform in the same box; ``random_search`` fixture). Statistic and
margin as in test_efficacy.py: the GA's median best PPTE must be strictly below the best of the
ten random searches (false-pass probability for an algorithm no better than random search
C(15,5)/C(20,10) = 1.6 %). Measured: GA median 1.353 µm [1.353..1.443], random search median
1.560 µm [1.443..1.648] (the baseline design is at 8.10 µm). The former criterion (optimum at
least 2× below the baseline, 4.05 µm) is also met by a random population of 50 for 90 % of
seeds, so it is kept only as the issue-5 statement, not as the test of the GA.
"""

import numpy as np
from gearmod.problems.runner import RunSpec, build_problem, run_optimisation


def test_method_ga_beats_random_search(real_model, random_search):
    problem, _ = build_problem(RunSpec(samples=15))
    ga, rnd = [], []
    for seed in range(1, 11):
        rec = run_optimisation(RunSpec(case="tractor28x43", algorithm="ga", objective="ppte", samples=15, seed=seed))
        assert rec["n_evals"] == 2500 and rec["encoding"] == "binary"
        ga.append(rec["best"]["ppte_um"])
        rnd.append(random_search.best(problem, rec["n_evals"], seed))
    ga, rnd = np.array(ga), np.array(rnd)
    msg = (f"GA median {np.median(ga):.4g} [{ga.min():.4g}..{ga.max():.4g}] µm; random search median "
           f"{np.median(rnd):.4g} [{rnd.min():.4g}..{rnd.max():.4g}] µm")
    print(msg)
    assert np.median(ga) < rnd.min(), msg
    # issue 5's statement (weak on its own, see the module docstring)
    assert np.median(ga) * 2.0 <= rec["baseline"]["ppte_um"]
