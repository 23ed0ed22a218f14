"""The method's GA on tractor28x43 (MODEL.md §5; issue 5): optimum at least 2× below the baseline PPTE.

Same evaluation mode for both numbers: the real kernel at the method's M = 15 samples per mesh
cycle. Seed 1. Over seeds 1..10 the method's GA (2 500 evaluations) reached ratios 1.49..2.12
(kernel of commit 3a276e3: 5 of 10 >= 2, two more at 1.99; seed 1: 2.81 -> 1.364 um, 2.06); the
best PPTE found by the 8 362-point sweep and by DE with 8 000 evaluations is 1.326 um (ratio
2.12), so 2x sits within 6 % of the best known design at this setting. The criterion checks that
the GA gets close to the optimum, with one pinned seed; a kernel change can move it.
"""

from gearmod.problems.runner import RunSpec, run_optimisation


def test_ga_halves_the_baseline_ppte(real_model):
    rec = run_optimisation(RunSpec(case="tractor28x43", algorithm="ga", objective="ppte", samples=15, seed=1))
    assert rec["n_evals"] == 2500 and rec["encoding"] == "binary"
    base, best = rec["baseline"]["ppte_um"], rec["best"]["ppte_um"]
    assert best * 2.0 <= base, f"GA {best:.3f} µm vs baseline {base:.3f} µm"
