"""Unit tests of the normalised gear model (gearmod.dynamics.model / .sweep), docs/theory.md#dynamics.

Synthetic inputs only (the contact analysis is not needed): k0 = 1e8 N/m, m_e = 1 kg, b = 0.1 mm, so
σ̄ = σ·b = 1e4 at the default σ = 1e8 1/m and T̄ = T_g/(b k0).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gearmod.dynamics.inputs import DynamicInputs
from gearmod.dynamics.model import DynamicModel, IntegratorOptions, integrate
from gearmod.dynamics.sweep import SweepSettings, detect_period, steady_state, sweep
from gearmod.errors import GearmodInputError
from gearmod.objectives import FourierSeries

K0 = 1e8  # N/m
B = 1e-4  # m


def synthetic_inputs(tbar=1.0, kbar=(0.01,), phases=(0.4,), k0=K0, b=B, mass=1.0, label="synthetic"):
    """DynamicInputs with the given normalised load T̄ and stiffness ripple k̄_i (k0 [N/m], b [m])."""
    return DynamicInputs(
        stiffness=FourierSeries(k0, np.asarray(kbar, dtype=float) * k0, np.asarray(phases, dtype=float)),
        equivalent_mass_kg=mass, backlash_half_m=b, force_N=tbar * b * k0, pinion_teeth=20, label=label,
    )


def contact_loss_inputs():
    """A contact-loss case like kahraman1997 (T̄ ≈ 0.2, k̄_1 = 0.1, k̄_2 = 0.03), σ̄ = 6800 at σ = 1e8."""
    return synthetic_inputs(tbar=0.2027, kbar=(0.1, 0.03), phases=(0.3, 1.1), b=0.068e-3, k0=3.5e8,
                            mass=0.745)


# --- validation of inputs -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"zeta": -0.01}, "zeta"),
        ({"zeta": float("nan")}, "zeta"),
        ({"zeta": 1.5}, "zeta"),  # above critical: ζ = 1e9 exhausted the machine's memory (ZETA_MAX)
        ({"sigma_per_m": 0.0}, "sigma_per_m"),
        ({"smoothing": "cubic"}, "smoothing"),
        ({"n_harmonics": 3}, "n_harmonics"),
        ({"n_harmonics": -1}, "n_harmonics"),
    ],
)
def test_model_rejects_bad_settings(kwargs, field):
    with pytest.raises(GearmodInputError, match=field):
        DynamicModel(synthetic_inputs(), **kwargs)


@pytest.mark.parametrize(
    ("inputs_kwargs", "field"),
    [
        ({"b": 0.0}, "backlash_half_m"),
        ({"b": -1e-4}, "backlash_half_m"),
        ({"k0": 0.0}, "k0"),
        ({"k0": float("inf")}, "k0"),
        ({"mass": 0.0}, "equivalent_mass_kg"),
        ({"tbar": 0.0}, "force_N"),
        ({"kbar": (0.7, 0.5), "phases": (0.0, 0.0)}, "stiffness"),
        ({"kbar": (float("nan"),)}, "stiffness"),
    ],
)
def test_model_rejects_bad_inputs(inputs_kwargs, field):
    with pytest.raises(GearmodInputError, match=field):
        DynamicModel(synthetic_inputs(**inputs_kwargs))


def test_rejects_bad_omega_and_settings():
    m = DynamicModel(synthetic_inputs())
    with pytest.raises(GearmodInputError, match="Omega"):
        m.parameters(-1.0)
    with pytest.raises(GearmodInputError, match="settle_tol"):
        SweepSettings(settle_tol=0.0)
    with pytest.raises(GearmodInputError, match="max_detect_period"):
        SweepSettings(record_periods=4, max_detect_period=3)
    with pytest.raises(GearmodInputError, match="--sweep"):
        sweep(m, [0.5, 0.6], direction="sideways")
    with pytest.raises(GearmodInputError, match="rtol"):
        IntegratorOptions(rtol=-1.0)


def test_normalisation_and_rpm_conversion():
    inp = contact_loss_inputs()
    m = DynamicModel(inp)
    assert m.sigma_bar == pytest.approx(1e8 * 0.068e-3)
    assert m.static_load_ratio == pytest.approx(inp.force_N / (inp.backlash_half_m * inp.stiffness.mean))
    # Ω = z1 Ω1 / ω_n with Ω1 = 2π rpm / 60
    rpm = 3000.0
    assert m.omega_from_rpm(rpm) == pytest.approx(20 * 2 * math.pi * rpm / 60 / m.omega_n_rad_per_s)
    assert m.rpm_from_omega(m.omega_from_rpm(rpm)) == pytest.approx(rpm)
    assert DynamicModel(inp, n_harmonics=1).n_harmonics == 1


def test_backlash_function_limits():
    m = DynamicModel(synthetic_inputs())
    x = np.array([-3.0, -1.5, 0.0, 0.5, 1.5, 3.0])
    exact = np.where(x > 1, x - 1, np.where(x < -1, x + 1, 0.0))
    # σ̄ = 1e4: tanh saturates to double precision 0.5 away from the corners
    np.testing.assert_allclose(m.backlash_function(x), exact, atol=1e-12)


# --- linear limit ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("omega", [0.5, 0.8, 1.0, 1.3])
def test_linear_limit_first_order_amplitude(omega):
    """Small ripple, no contact loss: harmonic-1 amplitude of x̄ against first-order perturbation.

    Derivation (docs/theory.md#dynamics): with x̄ > 1 throughout, f̄(x̄) = x̄ − 1 (tanh saturated, σ̄ = 1e4). Put
    x̄ = 1 + T̄ + y: (1 + k̄ cos(Ωτ − φ))(T̄ + y) = T̄ gives y'' + 2ζy' + y = −k̄ T̄ cos(Ωτ − φ) − k̄ cos(·) y.
    Dropping the last (second-order) term, |y_1| = T̄ k̄ / sqrt((1 − Ω²)² + (2ζΩ)²).
    Tolerance: the neglected term feeds back to harmonic 1 only at relative order (k̄A)(k̄A'), A, A' the
    amplifications at Ω and at 0, 2Ω: ≤ (0.01·25)(0.01·1.4) ≈ 4e-3 at Ω = 1 (ζ = 0.02), ≲ 1e-4 elsewhere;
    measured deviations are ≤ 1e-4. Settling tolerance 1e-7 with CVODES rtol 1e-10 adds < 1e-5.
    """
    zeta, kbar, tbar = 0.02, 0.01, 1.0
    m = DynamicModel(synthetic_inputs(tbar=tbar, kbar=(kbar,)), zeta=zeta)
    s = SweepSettings(settle_tol=1e-7, integrator=IntegratorOptions(rtol=1e-10, atol=1e-12))
    pt = steady_state(m, omega, settings=s)
    assert pt.success and pt.period == 1
    assert pt.contact_loss_fraction == 0.0 and pt.backside_fraction == 0.0
    expected = tbar * kbar / math.sqrt((1 - omega**2) ** 2 + (2 * zeta * omega) ** 2)
    rel_tol = 5e-3 if omega == 1.0 else 1e-3
    assert pt.harmonics[0] == pytest.approx(expected, rel=rel_tol)
    assert pt.mean == pytest.approx(1.0 + tbar, abs=1e-3)  # static x̄_s = 1 + T̄ (+ O(k̄²A) drift)


# --- CasADi against scipy -------------------------------------------------------------------------------
def test_casadi_matches_scipy_solve_ivp():
    """Same ODE (``rhs_phase``: the CasADi expression evaluated numerically), same start, 30 periods at a
    contact-loss point Ω = 1: checks the CVODES integration against an independent integrator.

    CVODES at rtol 1e-10 and scipy LSODA at rtol 1e-10 both resolve the state to ~1e-8; the trajectory
    is attracting, so errors do not grow: 1e-6 on the normalised state is a safe bound.
    """
    m = DynamicModel(contact_loss_inputs())
    z0 = [m.static_deflection, 0.0]
    tr = integrate(m, 1.0, z0, 30, 4, IntegratorOptions(rtol=1e-10, atol=1e-12))
    assert tr.success
    ref = solve_ivp(lambda th, z: m.rhs_phase(th, z, 1.0), (0.0, tr.theta_rad[-1]), z0, method="LSODA",
                    rtol=1e-10, atol=1e-12, t_eval=tr.theta_rad)
    assert ref.status == 0
    assert np.min(tr.state[0]) < 1.0  # the comparison covers contact loss
    np.testing.assert_allclose(tr.state, ref.y, atol=1e-6)


# --- backlash smoothing convergence ---------------------------------------------------------------------
def test_sigma_convergence_and_exact_limit():
    """σ̄ convergence at a contact-loss point (Ω = 1, kahraman-like, ~30 % of the time out of contact).

    Independence beyond the default: the semi-amplitude changes by < 1 % (issue 6) from σ = 1e8 to 1e9 1/m
    (σ̄ = 6800 → 68 000). Approach to the exact dead zone: the deviation decreases as σ̄ grows and is < 1 %
    at the default. (Measured: 2e-3 relative at σ̄ = 68, < 1e-6 at σ̄ = 6800.)
    """
    inp = contact_loss_inputs()
    amp = {}
    for sigma in (1e6, 1e7, 1e8, 1e9):
        pt = steady_state(DynamicModel(inp, sigma_per_m=sigma), 1.0)
        assert pt.success and pt.contact_loss_fraction > 0.1
        amp[sigma] = pt.semi_amplitude
    exact = steady_state(DynamicModel(inp, smoothing="exact"), 1.0)
    assert exact.success
    assert abs(amp[1e9] - amp[1e8]) < 0.01 * amp[1e8]
    dev = [abs(amp[s] - exact.semi_amplitude) for s in (1e6, 1e7, 1e8)]
    assert dev[0] > dev[1] > dev[2] or dev[2] < 1e-9
    assert dev[2] < 0.01 * exact.semi_amplitude


# --- sweep mechanics ------------------------------------------------------------------------------------
def test_detect_period():
    k = np.arange(9)
    p1 = np.vstack([np.ones(9), np.zeros(9)])
    p2 = np.vstack([1 + 0.3 * (-1.0) ** k, np.zeros(9)])
    drift = np.vstack([1 + 0.01 * 0.5**k, np.zeros(9)])
    assert detect_period(p1, 1e-6, 4) == 1
    assert detect_period(p2, 1e-6, 4) == 2
    assert detect_period(drift, 1e-6, 4) is None


def test_sweep_points_and_json_keys():
    m = DynamicModel(contact_loss_inputs())
    res = sweep(m, [0.9, 1.0], "down")
    assert [round(p.omega, 6) for p in res.points] == [1.0, 0.9]
    d = res.to_dicts()[0]
    assert set(d) == {"design", "direction", "rpm", "Omega", "semi_amplitude", "rms", "contact_loss_fraction",
                      "backside_fraction", "dynamic_factor", "period", "stable", "success", "message"}
    assert d["direction"] == "down" and d["stable"] is None and d["success"] is True
    assert d["rpm"] == pytest.approx(float(m.rpm_from_omega(1.0)))


def test_failed_integration_is_a_result():
    """A CVODES failure (here: too few steps allowed) gives success=False and a message, no exception."""
    m = DynamicModel(contact_loss_inputs())
    s = SweepSettings(integrator=IntegratorOptions(max_num_steps=2))
    res = sweep(m, [0.9, 1.0], "up", settings=s)
    assert [p.success for p in res.points] == [False, False]
    assert "integration failed" in res.points[0].message
    assert res.to_dicts()[0]["semi_amplitude"] is None


# --- the dynamic design problem (pymoo) -----------------------------------------------------------------
def _toy_problem(**kwargs):
    from gearmod.problems.dynamic_problem import DynamicDesignProblem, SyntheticDesignFamily

    return DynamicDesignProblem(SyntheticDesignFamily(), [0.0], [1.0], omega_range=(0.9, 1.05), n_points=4,
                                zeta=0.03, **kwargs)


def _minimize(problem):
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.optimize import minimize

    return minimize(problem, GA(pop_size=4), ("n_gen", 2), seed=3)


def test_dynamic_problem_serial_and_starmap_identical():
    """pymoo minimize on a 1-variable toy; a spawn Pool via StarmapParallelization gives identical F
    (the same deterministic integrations in other processes)."""
    import multiprocessing as mp
    import pickle

    from pymoo.parallelization.starmap import StarmapParallelization

    serial = _minimize(_toy_problem())
    assert np.all(np.isfinite(serial.pop.get("F"))) and np.all(serial.pop.get("G") <= 0)
    with mp.get_context("spawn").Pool(2) as pool:
        problem = _toy_problem(elementwise_runner=StarmapParallelization(pool.starmap))
        pickle.dumps(problem)  # picklable: no CasADi object inside
        parallel = _minimize(problem)
    np.testing.assert_array_equal(serial.pop.get("X"), parallel.pop.get("X"))
    np.testing.assert_array_equal(serial.pop.get("F"), parallel.pop.get("F"))
    # the toy's response grows with the ripple x: the optimum is at the low end
    assert serial.X[0] < 0.5


def test_dynamic_problem_failure_is_a_constraint_violation():
    s = SweepSettings(integrator=IntegratorOptions(max_num_steps=2))
    problem = _toy_problem(settings=s, metric="dynamic_factor")
    F, G, reason = problem.evaluate(np.array([[0.2]]), return_values_of=["F", "G", "reason"])
    assert np.isfinite(F).all() and G[0, 0] > 0 and "integration failed" in reason[0]


def test_dynamic_problem_input_errors():
    from gearmod.problems.dynamic_problem import DynamicDesignProblem

    with pytest.raises(GearmodInputError, match="metric"):
        _toy_problem(metric="loudness")
    with pytest.raises(GearmodInputError, match="omega_range"):
        DynamicDesignProblem(lambda x: None, [0.0], [1.0], omega_range=None)
    with pytest.raises(GearmodInputError, match="xl/xu"):
        DynamicDesignProblem(lambda x: None, [1.0], [0.0])


@pytest.mark.slow
def test_dynamic_problem_dask():
    """DaskParallelization on a local process cluster gives the serial values."""
    import distributed  # the distributed extra is in the README test install: missing is a failure
    from pymoo.parallelization.dask import DaskParallelization

    X = np.array([[0.1], [0.6]])
    ref = _toy_problem().evaluate(X, return_values_of=["F"])
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster, distributed.Client(cluster) as client:
        F = _toy_problem(elementwise_runner=DaskParallelization(client)).evaluate(X, return_values_of=["F"])
    np.testing.assert_array_equal(F, ref)


# --- CLI part and plot ----------------------------------------------------------------------------------
def _cli_args(*argv):
    import argparse

    from gearmod.dynamics.cli import add_arguments

    p = argparse.ArgumentParser()
    add_arguments(p)
    p.add_argument("--plot")
    return p.parse_args(list(argv))


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (("--rpm", "3000"), "--rpm"),
        (("--rpm", "5000:3000"), "--rpm"),
        (("--omega", "a:b"), "--omega"),
        (("--points", "1"), "--points"),
        (("--zeta", "-1"), "--zeta"),
        (("--zeta", "1e9"), "--zeta"),
        (("--harmonics", "9"), "--harmonics"),
        (("--sigma", "0"), "--sigma"),
    ],
)
def test_cli_errors_name_the_option(argv, option):
    from gearmod.dynamics.cli import run

    with pytest.raises(GearmodInputError, match=option):
        run(_cli_args(*argv), [contact_loss_inputs()])


def test_cli_run_json_and_plot(tmp_path):
    import json

    from gearmod.dynamics.cli import run

    a = contact_loss_inputs()
    b = DynamicInputs(a.stiffness, a.equivalent_mass_kg, a.backlash_half_m, a.force_N, a.pinion_teeth,
                      np.array([1e-6, 3e-7]), label="B")
    plot = tmp_path / "af.png"
    args = _cli_args("--omega", "0.9:1.1", "--points", "3", "--method", "both", "--serial", "--no-progress",
                     "--plot", str(plot))
    doc = run(args, [a, b])
    json.dumps(doc)
    assert set(doc) >= {"case", "omega_n_rad_per_s", "zeta", "points", "seconds"}
    dirs = {(p["design"], p["direction"]) for p in doc["points"]}
    assert dirs >= {("synthetic", "up"), ("synthetic", "down"), ("B", "continuation")}
    assert plot.stat().st_size > 10_000


def test_dynamic_problem_rpm_below_the_speed_bound_is_a_flagged_design_not_a_hang():
    """An rpm_range whose lowest speed is below Ω = OMEGA_MIN for the design (the API path the CLI's baseline
    check does not cover: DynamicDesignProblem built directly) gives F = penalty, G = 1 and a reason naming
    rpm_range, without integrating (Ω = 1e-4 took more than 100 s per speed, gearmod.dynamics.sweep.OMEGA_MIN);
    a range above the bound is swept as before."""
    from gearmod.problems.dynamic_problem import DynamicDesignProblem, SyntheticDesignFamily

    from gearmod.dynamics.model import DynamicModel
    from gearmod.dynamics.sweep import OMEGA_MIN

    fam = SyntheticDesignFamily()
    model = DynamicModel(fam(np.array([0.5])), zeta=0.03)
    rpm_at = float(1.0 / model.omega_from_rpm(np.array([1.0]))[0])  # rpm per unit Ω
    low = DynamicDesignProblem(fam, [0.0], [1.0], omega_range=None, rpm_range=(0.5 * OMEGA_MIN * rpm_at,
                               1.2 * rpm_at), n_points=3, zeta=0.03, penalty=7.0)
    f, g, reason = low.peak([0.5])
    assert (f, g) == (7.0, 1.0)
    assert "rpm_range" in reason and f"{OMEGA_MIN:g}" in reason
    ok = DynamicDesignProblem(fam, [0.0], [1.0], omega_range=None, rpm_range=(0.9 * rpm_at, 1.05 * rpm_at),
                              n_points=3, zeta=0.03, penalty=7.0)
    f, g, reason = ok.peak([0.5])
    assert g == 0.0 and f < 7.0 and reason == ""
