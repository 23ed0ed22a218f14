"""Designs the kernel cannot evaluate, inside an optimisation (issue 8, item 2).

A design the kernel flags (status != 0: e.g. a relief so large that the deflection leaves the
modelled corner zone, or contact lost) gets the pymoo constraint violation G[0] = 1 > 0, the finite
penalty objective, and its reason counted in ``problem.status_counts`` and in the run record's
``status_counts``; never NaN, never an exception. Checked over designs at the bounds, random
designs, huge reliefs, designs beyond the bounds, and a real run at a load (3000 N m) where ~10 %
of the random designs are flagged.
"""

from __future__ import annotations

import numpy as np
import pytest

HUGE_UM = (40.0, 100.0, 300.0, 999.0)  # the bounds are 0..40 um; the kernel's domain ends at 1 mm


@pytest.fixture(scope="module")
def problem(tractor):
    from gearmod.problems.problems import make_problem

    return make_problem(tractor, "both", samples=15, max_pressure_MPa=6000.0)


def _check_out(prob, X):
    from gearmod.problems.problems import PENALTY

    before = sum(prob.status_counts.values())
    F, G = prob.evaluate(X, return_values_of=["F", "G"])
    assert F.shape == (len(X), prob.n_obj) and G.shape == (len(X), prob.n_ieq_constr)
    assert np.all(np.isfinite(F)) and np.all(np.isfinite(G)), "NaN/inf reached pymoo"
    flagged = G[:, 0] > 0
    assert np.all(F[flagged] == PENALTY)
    assert np.all(G[~flagged, 0] == 0.0)
    assert sum(prob.status_counts.values()) - before == int(flagged.sum())
    m = prob.metrics(X)
    assert all(bool(r) == bool(f) for r, f in zip(m["reasons"], flagged, strict=True)), "a flag without a reason"
    return F, G, flagged


def test_designs_at_the_bounds(problem):
    rng = np.random.default_rng(8)
    n = problem.n_var
    corners = np.array([[problem.xl[i] if (k >> i) & 1 else problem.xu[i] for i in range(n)] for k in range(64)])
    X = np.vstack([problem.xl, problem.xu, corners,
                   problem.xl + rng.random((64, n)) * (problem.xu - problem.xl)])
    _check_out(problem, X)


@pytest.mark.parametrize("mag", HUGE_UM)
def test_huge_reliefs_are_violations_not_nan(problem, mag):
    X = np.repeat(problem.space.baseline_x()[None, :], 8, axis=0)
    mags = [i for i, nme in enumerate(problem.space.names) if "mag" in nme]
    for r, i in enumerate(mags):  # one huge relief per design, then all four
        X[r, i] = mag
    X[4, mags] = mag
    X[5, mags[:2]] = mag
    _, _, flagged = _check_out(problem, X)
    if mag >= 300.0:
        assert flagged[4], "300 um on all four reliefs: contact is lost at some position"


def test_flag_reason_is_the_kernels(problem):
    """Reliefs of 999 µm lie outside the design space (0..40 µm): the reason names the parameter in
    its units (issue 12, class 7). The same rows sent to the kernel directly are flagged by the kernel,
    and the problems' reason for that code is the kernel's own message."""
    from gearmod.problems.problems import _reason

    from gearmod.contact import STATUS_MESSAGES

    X = problem.space.baseline_x()[None, :].copy()
    X[0, [i for i, nme in enumerate(problem.space.names) if "mag" in nme]] = 999.0
    m = problem.metrics(X)
    assert m["status"][0] != 0 and "outside the design space" in m["reasons"][0] and " um" in m["reasons"][0]
    rows, kinds = problem.space.decode(X)
    res = problem.model.evaluate_rows(rows, kinds)
    code = int(res.status[0])
    assert code != 0 or not np.isfinite(res.ppte_m[0]) or res.ppte_m[0] > 1e-4
    if code != 0:
        assert any(msg in _reason(code, res.messages) for msg in STATUS_MESSAGES.values())


@pytest.mark.parametrize("case", ["below_xl", "above_xu_5mm", "negative_magnitude"])
def test_designs_beyond_the_bounds_are_violations(problem, case):
    """Found by these tests: ONE row outside the kernel's domain (a magnitude < 0 or > 1 mm) made
    evaluate_rows raise for the whole population; fixed in f62d6ff (problems owner)."""
    X = np.repeat(problem.space.baseline_x()[None, :], 3, axis=0)
    mags = [i for i, nme in enumerate(problem.space.names) if "mag" in nme]
    if case == "below_xl":
        X[1] = problem.xl - 1.0
    elif case == "above_xu_5mm":
        X[1, mags] = 5000.0
    else:
        X[1, mags[0]] = -3.0
    _, _, flagged = _check_out(problem, X)
    assert flagged[1] and not flagged[0]


def test_run_record_counts_the_flagged_designs(tractor, tmp_path):
    """A GA at 3000 N m: the record's status_counts equal the flagged evaluations the kernel saw."""
    from gearmod.problems.problems import contact_model
    from gearmod.problems.runner import RunSpec, run_optimisation

    real = contact_model(tractor, 15, "analytical")

    class Counting:
        """The real model, counting the rows it flags (status != 0)."""

        def __init__(self):
            self.flagged = 0
            self.settings, self.geo, self.pair = real.settings, real.geo, real.pair

        def evaluate_rows(self, rows, kinds, torque_Nm=None, **kw):
            res = real.evaluate_rows(rows, kinds, torque_Nm, **kw)
            self.flagged += int(np.count_nonzero(np.asarray(res.status) != 0))
            return res

    model = Counting()
    spec = RunSpec(case="tractor28x43", algorithm="ga", samples=15, generations=6, pop=30, seed=2,
                   torques_Nm=(3000.0,))
    rec = run_optimisation(spec, out_dir=tmp_path, model=model)
    counted = sum(rec["status_counts"].values())
    # the runner re-evaluates the baseline and the best after the run (not counted in the record)
    extra = int(rec["baseline"]["status"] != 0) + int(rec["best"] is not None and rec["best"]["status"] != 0)
    assert counted == model.flagged - extra
    assert counted > 0, "no design was flagged: the test load no longer reaches the corner-zone limit"
    assert all(isinstance(k, str) and k for k in rec["status_counts"])
    assert rec["best"] is not None and rec["best"]["status"] == 0 and rec["best"]["ppte_um"] is not None
    import json

    assert json.loads((tmp_path / "record.json").read_text())["status_counts"] == rec["status_counts"]


# --------------------------------------------------------------------------- the dynamic objective
def test_dynamic_problem_designs_beyond_the_bounds_are_violations():
    """DynamicDesignProblem: a design beyond the bounds gets G = 1, the finite penalty and its reason, and is not
    evaluated (since 2026-12-18; before, the contact model was asked and a design it took could be feasible) — no
    exception, no NaN."""
    from gearmod.problems.dynamic import make_dynamic_problem

    prob = make_dynamic_problem("kahraman1997", omega_range=(0.9, 1.05), n_points=2, samples=20)
    mags = [i for i, nme in enumerate(prob.space.names) if "mag" in nme]
    X = np.vstack([prob.xl - 1.0, prob.xu + 1.0, prob.xu])
    X[1, mags] = 5000.0  # 5 mm reliefs
    F, G, R = prob.evaluate(X, return_values_of=["F", "G", "reason"])
    assert np.all(np.isfinite(F)) and np.all(np.isfinite(G))
    assert G[0, 0] > 0 and G[1, 0] > 0 and F[0, 0] == prob.penalty and F[1, 0] == prob.penalty
    assert "outside the design space's bounds" in str(R[0]) and "outside the design space's bounds" in str(R[1])
    assert G[2, 0] == 0.0 and F[2, 0] < prob.penalty  # the upper bound itself is inside


def test_dynamic_run_record_counts_failures(capsys, tmp_path):
    """Found by these tests: the dynamic run record had no status_counts and could hold inf
    (non-strict 'Infinity' in record.json); fixed in f62d6ff (problems owner)."""
    from .conftest import assert_finite_json, run_cli

    code, out, err = run_cli(capsys, ["optimize", "kahraman1997", "--objective", "dynamic", "--algorithm", "de",
                                      "--evals", "4", "--pop", "4", "--omega", "0.9:1.05", "--points", "2",
                                      "--samples", "20", "--out", str(tmp_path), "--json"])
    assert code == 0, err[-2000:]
    import json

    rec = assert_finite_json(out)
    assert isinstance(rec["status_counts"], dict)
    assert_finite_json((tmp_path / "record.json").read_text())
    json.dumps(rec, allow_nan=False)
