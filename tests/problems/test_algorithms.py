"""The same problem solved by the method's GA, NSGA-II, the sweep, DE, CMA-ES and PSO: the record.

Whether each algorithm is better than random search is tested in test_efficacy.py and
test_tractor_ga.py. Here: the record of a short run reports what the algorithm really found.
The kernel is wrapped by a recorder that sees every design the run evaluates (the algorithm's
and the record's re-evaluations), so the record's best PPTE must be the least PPTE the kernel
returned (to rounding of the ×1e6 unit change): this fails if the monitor tracks the wrong
design (e.g. the last generation's best of the non-elitist GA instead of the best ever seen).
"""

import math

import numpy as np
import pytest
from gearmod.problems.runner import RunSpec, run_optimisation


class RecordingModel:
    """The real kernel, recording the PPTE [µm] of every design it evaluates (flagged: +inf)."""

    def __init__(self, model):
        self.model = model
        self.ppte_um: list[np.ndarray] = []
        self.n_rows = 0

    def __getattr__(self, name):
        return getattr(self.model, name)

    def evaluate_rows(self, rows, kinds, torque_Nm=None):
        res = self.model.evaluate_rows(rows, kinds, torque_Nm=torque_Nm)
        ok = np.asarray(res.status) == 0
        self.ppte_um.append(np.where(ok, np.asarray(res.ppte_m) * 1e6, np.inf))
        self.n_rows += len(rows)
        return res


@pytest.mark.parametrize(
    "algorithm, encoding, budget",
    [
        ("ga", "binary", {"generations": 6}),
        ("ga", "real", {"generations": 6}),
        ("de", None, {"evals": 300}),
        ("cmaes", None, {"evals": 300}),
        ("pso", None, {"evals": 300}),
        ("sweep", None, {}),
    ],
)
def test_record_best_is_the_best_design_evaluated(real_model, algorithm, encoding, budget):
    rec_model = RecordingModel(real_model)
    rec = run_optimisation(
        RunSpec(algorithm=algorithm, encoding=encoding, samples=15, seed=1, **budget), model=rec_model
    )
    seen = np.concatenate(rec_model.ppte_um)
    # the record re-evaluates the best and the baseline outside the algorithm's count
    assert rec_model.n_rows == rec["n_evals"] + 2
    if algorithm == "sweep":
        assert rec["n_evals"] == 8362 and len(rec["maps"]) == 4
    else:
        assert rec["n_evals"] >= 250
    assert rec["best"]["status"] == 0
    assert rec["best"]["ppte_um"] == pytest.approx(float(seen.min()), rel=1e-12)
    # the history ends at the best (best-so-far curve)
    assert rec["history"]["best"][-1] == pytest.approx(rec["best"]["ppte_um"], rel=1e-12)


@pytest.mark.parametrize("encoding", ["binary", "real"])
def test_nsga2_front_is_non_dominated_among_all_designs_evaluated(real_model, encoding):
    """Every design the run evaluated is dominated by (or equal to) a member of the record's front."""
    calls = []

    class Both(RecordingModel):
        def evaluate_rows(self, rows, kinds, torque_Nm=None):
            res = super().evaluate_rows(rows, kinds, torque_Nm=torque_Nm)
            ok = np.asarray(res.status) == 0
            calls.append(np.where(ok, np.asarray(res.harmonic_objective_m) * 1e6, np.inf))
            return res

    m = Both(real_model)
    rec = run_optimisation(
        RunSpec(algorithm="nsga2", encoding=encoding, objective="both", samples=15, seed=1, generations=10), model=m
    )  # at M = 15 the fronts collapse onto the PPTE plateau (1.2785 um), so their size is a matter of the
    #    optimiser's path, which last-bit kernel changes move: measured with the kernel's own logarithm and warm
    #    logarithms, binary 1, 1, 4, 5, 7, 3 and real 4, 2, 1, 1, 2, 1 members at 6, 8, 10, 12, 15, 20
    #    generations. So the test does not ask for several members; the covering check below is the property,
    #    and it is not trivial: the run's 500 designs (at least 400 finite) must each be dominated by a member.
    seen = np.column_stack([np.concatenate(m.ppte_um), np.concatenate(calls)])
    seen = seen[np.all(np.isfinite(seen), axis=1)]
    front = np.array([[e["ppte_um"], e["harmonic_objective_um"]] for e in rec["front"]])
    assert len(front) >= 1 and len(seen) >= 400, (len(front), len(seen))  # 10 generations of 50: 500 designs
    for i, a in enumerate(front):  # the members do not dominate one another
        others = np.delete(front, i, axis=0)
        assert not np.any(np.all(others <= a, axis=1) & np.any(others < a, axis=1)), f"member {a} is dominated"
    tol = 1e-9
    for f in seen:
        assert np.any(np.all(front <= f + tol * np.abs(f), axis=1)), f"design {f} not covered by the front"
    assert all(math.isfinite(v) for v in rec["history"]["hypervolume"])


def test_pso_swarm_of_two_runs_under_warnings_as_errors(real_model):
    """pymoo's adaptive PSO overflows in exp for a swarm of 2 (problems/algorithm_fixes.py).

    The fixed class runs under the project's warnings-as-errors and gives pymoo's numbers exactly
    (pymoo's own class, with the overflow warning ignored, is the reference).
    """
    import warnings

    from gearmod.problems.algorithm_fixes import PSO
    from gearmod.problems.runner import build_problem
    from pymoo.algorithms.soo.nonconvex.pso import PSO as PymooPSO
    from pymoo.optimize import minimize

    problem, _ = build_problem(RunSpec(algorithm="pso", samples=15))
    with pytest.raises(RuntimeWarning, match="overflow encountered in exp"):
        minimize(problem, PymooPSO(pop_size=2), ("n_gen", 4), seed=1)
    fixed = minimize(problem, PSO(pop_size=2), ("n_gen", 4), seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        ref = minimize(problem, PymooPSO(pop_size=2), ("n_gen", 4), seed=1)
    assert fixed.algorithm.w == 0.0  # the limit 1/(1 + inf) the degenerate swarm gives
    np.testing.assert_array_equal(fixed.X, ref.X)
    np.testing.assert_array_equal(fixed.F, ref.F)
    assert type(fixed.algorithm).__name__ == "PSO"  # records keep settings.algorithm_class
