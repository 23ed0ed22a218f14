"""problems/rating.py (issue 15): the nominal-path sigma_H constraint at T*K_A against sigma_HP."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from gearmod.problems.rating import RatedProblem, RatedRobustProblem, make_rated_problem
from gearmod.problems.runspec import RunSpec, build_problem

from gearmod.errors import GearmodInputError
from gearmod.pressures import pressure_split
from gearmod.spec import load_case
from gearmod.spec_types import Rating

PAIR = load_case("tractor28x43")
RATED = dataclasses.replace(PAIR, rating=Rating(sigma_Hlim_Pa=3000e6, K_A=1.25, Z_NT=1.1, S_Hmin=1.05))


def test_constraint_is_the_nominal_path_pressure_at_T_KA():
    prob = make_rated_problem(RATED, "ppte", samples=15)
    assert isinstance(prob, RatedProblem) and prob.n_ieq_constr == 2
    rng = np.random.default_rng(0)
    X = prob.xl + rng.random((6, prob.n_var)) * (prob.xu - prob.xl)
    G = prob.evaluate(X, return_values_of=["G"])
    rows, kinds = prob.space.decode(X)
    s = pressure_split(prob.model, np.ascontiguousarray(rows), kinds, PAIR.torque_Nm * 1.25)
    allow = 3000.0 * 1.1 / 1.05
    np.testing.assert_allclose(G[:, 1], s["nominal_max_pressure_Pa"] / 1e6 / allow - 1.0, rtol=1e-12)
    assert np.all(G[:, 0] == 0)  # every design evaluated: the status constraint is satisfied
    # the constraint is not the kernel's overall maximum (edge included) wherever the edge dominates
    full = prob.model.evaluate_rows(np.ascontiguousarray(rows), kinds, PAIR.torque_Nm * 1.25).max_pressure_Pa
    edge_dominates = s["edge_max_pressure_Pa"] > s["nominal_max_pressure_Pa"]
    assert edge_dominates.any()
    assert np.all(G[edge_dominates, 1] < full[edge_dominates] / 1e6 / allow - 1.0)


def test_needs_a_rating_and_works_with_robust():
    with pytest.raises(GearmodInputError, match="rating") as e:
        make_rated_problem(PAIR, "ppte", samples=15)
    assert e.value.field == "--sigma-h"
    rp = make_rated_problem(RATED, "ppte", under_scatter=True, scatter="magnitude=1um", draws=4, samples=15)
    assert isinstance(rp, RatedRobustProblem) and rp.n_ieq_constr == 2
    F, G = rp.evaluate(np.atleast_2d(rp.space.baseline_x()), return_values_of=["F", "G"])
    assert np.isfinite(F).all() and G.shape == (1, 2)


def test_runspec_builds_the_rated_problem():
    spec = RunSpec(case=RATED, algorithm="de", samples=15, sigma_h=True)
    prob, _ = build_problem(spec)
    assert isinstance(prob, RatedProblem)
    assert prob.settings()["sigma_HP_MPa"] == pytest.approx(3000.0 * 1.1 / 1.05)
    assert RunSpec.from_json(spec.to_json(), case=RATED).sigma_h is True
