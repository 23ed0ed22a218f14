"""Problems: conformance of every class, objectives, load lists, constraints, status handling."""

import pickle

import numpy as np
import pytest
from gearmod.problems.conformance import ConformanceError, check_problem
from gearmod.problems.gray import GrayBinaryProblem
from gearmod.problems.problems import PENALTY, PROBLEM_CLASSES, PPTEProblem, make_problem
from gearmod.problems.registry import get_problem, list_problems

from gearmod.errors import GearmodInputError


@pytest.mark.parametrize("variables", ["8", "10", "reparam"])
@pytest.mark.parametrize("objective", sorted(PROBLEM_CLASSES))
def test_conformance_of_every_problem_class(tractor, any_model, objective, variables):
    problem = PROBLEM_CLASSES[objective](tractor, variables=variables, model=any_model, samples=15)
    rep = check_problem(problem, n_samples=6, run=variables == "8")
    assert rep["n_var"] == {"8": 8, "10": 10, "reparam": 6}[variables]
    check_problem(GrayBinaryProblem(problem), n_samples=4, run=variables == "8")


def test_conformance_with_pressure_constraint_and_load_list(tractor, any_model):
    p = PPTEProblem(
        tractor,
        model=any_model,
        samples=15,
        max_pressure_MPa=1500.0,
        torques_Nm=(300.0, 470.72),
        robust="max",
    )
    check_problem(p, n_samples=4, run=False)
    assert p.n_ieq_constr == 2


def test_conformance_catches_a_broken_problem(tractor, fake_model):
    p = PPTEProblem(tractor, model=fake_model, samples=15)
    p.xl = p.xl[:3]
    with pytest.raises(ConformanceError, match="bounds shapes"):
        check_problem(p, run=False)


def test_objectives_in_um(tractor, fake_model):
    x = PPTEProblem(tractor, model=fake_model, samples=15).space.baseline_x()[None]
    res = fake_model.evaluate_rows(*PPTEProblem(tractor, model=fake_model).space.decode(x))
    both = make_problem(tractor, "both", model=fake_model, samples=15).evaluate(x, return_values_of=["F"])
    np.testing.assert_allclose(both, [[res.ppte_m[0] * 1e6, res.harmonic_objective_m[0] * 1e6]], rtol=1e-12)
    k = make_problem(tractor, "harmonics-k", model=fake_model, samples=15).evaluate(x, return_values_of=["F"])
    np.testing.assert_allclose(k, [[res.k_harmonic_objective_N_per_m[0] / 1e6]], rtol=1e-12)


def test_load_list_mean_and_max(tractor, fake_model):
    x = PPTEProblem(tractor, model=fake_model).space.baseline_x()[None]
    one = [
        PPTEProblem(tractor, model=fake_model, torques_Nm=(t,)).evaluate(x, return_values_of=["F"])[0, 0]
        for t in (200.0, 600.0)
    ]
    mean = PPTEProblem(tractor, model=fake_model, torques_Nm=(200.0, 600.0)).evaluate(
        x, return_values_of=["F"]
    )[0, 0]
    worst = PPTEProblem(tractor, model=fake_model, torques_Nm=(200.0, 600.0), robust="max").evaluate(
        x, return_values_of=["F"]
    )[0, 0]
    assert mean == pytest.approx(np.mean(one), rel=1e-12) and worst == pytest.approx(max(one), rel=1e-12)


def test_flagged_designs_are_constraint_violations_never_nan(tractor, make_fake):
    model = make_fake(15, flag_tip_mag_pinion_m=20e-6)
    p = PPTEProblem(tractor, model=model, samples=15)
    X = np.repeat(p.space.baseline_x()[None], 4, axis=0)
    X[:, 1] = [10.0, 25.0, 30.0, 15.0]  # two designs beyond the fake's 20 um flag
    out = p.evaluate(X, return_as_dictionary=True)
    assert np.all(np.isfinite(out["F"])) and np.all(np.isfinite(out["G"]))
    np.testing.assert_array_equal(out["G"][:, 0] > 0, [False, True, True, False])
    assert np.all(out["F"][[1, 2], 0] == PENALTY)
    assert p.status_counts == {"fake: pinion tip relief too large": 2}


def test_pressure_constraint(tractor, fake_model):
    p = PPTEProblem(tractor, model=fake_model, samples=15, max_pressure_MPa=1.0)  # impossible limit
    out = p.evaluate(p.space.baseline_x()[None], return_as_dictionary=True)
    assert out["G"].shape == (1, 2) and out["G"][0, 0] == 0 and out["G"][0, 1] > 0


@pytest.mark.parametrize(
    "kw, field",
    [
        ({"objective": "speed"}, "--objective"),
        ({"robust": "median"}, "--robust"),
        ({"stiffness": "magic"}, "--stiffness"),
        ({"samples": 1}, "--samples"),
        ({"objective": "harmonics", "samples": 10}, "--samples"),
        ({"max_pressure_MPa": -3.0}, "--max-pressure"),
        ({"torques_Nm": (100.0, -1.0)}, "--torques"),
        ({"variables": "7"}, "--variables"),
    ],
)
def test_bad_options(tractor, fake_model, kw, field):
    kw = {"objective": "ppte", **kw}
    with pytest.raises(GearmodInputError, match=field):
        make_problem(tractor, kw.pop("objective"), model=fake_model, **kw)


def test_problem_pickles_without_its_cached_model(tractor, fake_model):
    p = PPTEProblem(tractor, samples=15)
    p._model = fake_model  # as if built from the cache
    q = pickle.loads(pickle.dumps(p))
    assert q._model is None and q.space.names == p.space.names


def test_design_round_trip_through_the_problem(tractor, fake_model, tmp_path):
    p = PPTEProblem(tractor, model=fake_model, samples=15)
    x = p.space.baseline_x() + 0.5
    path = p.write_design(x, tmp_path / "best.toml")
    np.testing.assert_allclose(p.x_from_design(path), x, rtol=1e-11)


def test_registry(fake_model):
    assert "tractor28x43-ppte-8" in list_problems()
    p = get_problem("tractor28x43-both-reparam-m15", model=fake_model)
    assert p.n_obj == 2 and p.n_var == 6 and p.samples == 15
    with pytest.raises(GearmodInputError, match="unknown benchmark"):
        get_problem("nope")


def test_real_kernel_flags_become_constraint_violations(tractor, real_model):
    # 6000 N m: the deflection exceeds the kernel's extended-contact window (its status flag)
    p = PPTEProblem(tractor, samples=15, torques_Nm=(470.72, 6000.0))
    X = np.vstack([p.space.baseline_x(), p.xl])
    out = p.evaluate(X, return_as_dictionary=True)
    assert np.all(np.isfinite(out["F"])) and np.all(out["G"][:, 0] > 0)
    assert sum(p.status_counts.values()) == 2
    assert all("window" in r for r in p.status_counts)
