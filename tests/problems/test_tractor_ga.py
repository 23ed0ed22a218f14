"""The method's GA on tractor28x43 (docs/theory.md#optimisers; issue 5): optimum at least 2× below the baseline PPTE.

Same evaluation mode for both numbers: the real kernel at the method's M = 15 samples per mesh
cycle. Seed 1. With the FE-calibrated fast model (commit "Fast model calibrated against the
whole-gear FE reference") the baseline PPTE is 8.10 µm and the method's GA (2 500 evaluations)
reaches 1.35–1.44 µm over seeds 1..5 (ratios 5.6–6.0; the 8 362-point sweep reaches 1.48 µm), so
the 2× criterion of the issue has a wide margin; it fails only if the GA or the kernel breaks.
"""

from gearmod.problems.runner import RunSpec, run_optimisation


def test_ga_halves_the_baseline_ppte(real_model):
    rec = run_optimisation(RunSpec(case="tractor28x43", algorithm="ga", objective="ppte", samples=15, seed=1))
    assert rec["n_evals"] == 2500 and rec["encoding"] == "binary"
    base, best = rec["baseline"]["ppte_um"], rec["best"]["ppte_um"]
    assert best * 2.0 <= base, f"GA {best:.3f} µm vs baseline {base:.3f} µm"
