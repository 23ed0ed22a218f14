"""Shooting, Floquet multipliers and continuation (gearmod.dynamics.orbits).

Case: kahraman-like synthetic inputs (T̄ ≈ 0.2, k̄_1 = 0.1, k̄_2 = 0.03, σ̄ = 6800) with ζ = 0.03, whose
hysteresis loop (folds near Ω ≈ 0.91 and 0.96) lies inside 0.6 ≤ Ω ≤ 1.2.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearmod.dynamics.inputs import DynamicInputs
from gearmod.dynamics.model import DynamicModel, IntegratorOptions
from gearmod.dynamics.orbits import ContinuationSettings, continuation, shoot
from gearmod.dynamics.sweep import SweepSettings, omega_grid, steady_state, sweep
from gearmod.errors import GearmodInputError
from gearmod.objectives import FourierSeries

ZETA = 0.03
OMEGA_RANGE = (0.6, 1.2)


def _model(zeta=ZETA) -> DynamicModel:
    k0, b = 3.5e8, 0.068e-3
    inp = DynamicInputs(FourierSeries(k0, np.array([0.1, 0.03]) * k0, np.array([0.3, 1.1])), 0.745, b,
                        0.2027 * b * k0, 50, label="orbit-test")
    return DynamicModel(inp, zeta=zeta)


@pytest.fixture(scope="module")
def model():
    return _model()


@pytest.fixture(scope="module")
def branches(model):
    return continuation(model, *OMEGA_RANGE)


@pytest.fixture(scope="module")
def sweeps(model):
    om = omega_grid(*OMEGA_RANGE, 61)
    return sweep(model, om, "up"), sweep(model, om, "down")


def test_liouville_determinant(branches):
    """det M = exp(−2ζT), T = 2π/Ω (docs/theory.md#closed-form-checks).

    Sensitivities at CVODES rtol 1e-10: measured ≲ 1e-8.
    """
    orbits = [o for b in branches.branches for o in b.orbits]
    assert len(orbits) > 10
    for o in orbits:
        assert o.success
        assert np.linalg.det(o.monodromy) == pytest.approx(math.exp(-2 * ZETA * o.period_tau), abs=1e-6)
        assert np.prod(o.multipliers).real == pytest.approx(math.exp(-2 * ZETA * o.period_tau), abs=1e-6)


@pytest.mark.parametrize("omega", [0.75, 1.0, 1.15])
def test_shooting_equals_long_time_steady_state(model, omega):
    """Newton from the static state vs the simulated steady state (settle tolerance 1e-7 above the CVODES
    noise at rtol 1e-10: the remaining transient ≲ 1e-7/(1 − e^{−2πζ/Ω}) < 1e-6). Ω values outside the
    hysteresis loop: one attractor."""
    orbit = shoot(model, omega, (model.static_deflection, 0.0))
    assert orbit.success and orbit.stable
    s = SweepSettings(settle_tol=1e-7, integrator=IntegratorOptions(rtol=1e-10, atol=1e-12))
    pt = steady_state(model, omega, settings=s)
    assert pt.period == 1
    np.testing.assert_allclose(orbit.state0, pt.end_state, atol=1e-5)
    # semi-amplitudes from 128 vs 64 samples per period: sampling of the extrema differs by
    # ≈ A(1 − cos(π/64)) ≈ 1e-3·A
    assert orbit.semi_amplitude == pytest.approx(pt.semi_amplitude, rel=2e-3)


def _jumps(result):
    """Intervals (Ω_a, Ω_b) where the amplitude change is > 3× both neighbouring changes and > 0.05."""
    a, w = result.semi_amplitude, result.omega
    d = np.abs(np.diff(a))
    out = []
    for i in range(1, len(d) - 1):
        if d[i] > 0.05 and d[i] > 3 * d[i - 1] and d[i] > 3 * d[i + 1]:
            out.append((min(w[i], w[i + 1]), max(w[i], w[i + 1])))
    return out


def test_folds_coincide_with_sweep_jumps(branches, sweeps):
    up, down = sweeps
    spacing = (OMEGA_RANGE[1] - OMEGA_RANGE[0]) / 60
    jumps = _jumps(up) + _jumps(down)
    folds = [f.omega for f in branches.folds]
    assert len(jumps) == 2 and len(folds) == 2  # one upward and one downward jump: a hysteresis loop
    for lo, hi in jumps:
        assert any(lo - spacing <= f <= hi + spacing for f in folds), (lo, hi, folds)
    # softening: the up-sweep jump lies above the down-sweep jump
    assert _jumps(up)[0][0] > _jumps(down)[0][0]


def test_branch_stability_between_folds(branches):
    """Between the two folds of the loop the middle branch is unstable (a real multiplier > 1)."""
    b = branches.branches[0]
    f1, f2 = b.folds[0].index, b.folds[1].index
    middle = b.orbits[f1 + 1 : f2 + 1]
    assert middle and not any(o.stable for o in middle)
    assert all(max(abs(m) for m in o.multipliers) > 1 for o in middle)
    assert all(any(abs(m.imag) < 1e-12 and m.real > 1 for m in o.multipliers) for o in middle)
    assert b.orbits[0].stable and b.orbits[-1].stable
    d = branches.to_dicts(_model())
    assert d[0]["direction"] == "continuation" and d[0]["period"] == 1 and d[0]["stable"] is True


def test_continuation_input_errors(model):
    with pytest.raises(GearmodInputError, match="--omega"):
        continuation(model, 1.2, 0.6)
    with pytest.raises(GearmodInputError, match="h_initial"):
        ContinuationSettings(h_initial=1.0, h_max=0.1)


def test_exact_dead_zone_has_the_same_folds(model, branches):
    """The exact piecewise model (reference) gives the same fold points as σ̄ = 6800: the smoothing width
    1/σ̄ ≈ 1.5e-4 shifts the grazing geometry by ~1e-4 of b; measured agreement < 1e-5 in Ω."""
    exact = continuation(DynamicModel(model.inputs, zeta=model.zeta, smoothing="exact"), *OMEGA_RANGE)
    f_exact = sorted(f.omega for f in exact.folds)
    f_tanh = sorted(f.omega for f in branches.folds)
    np.testing.assert_allclose(f_exact, f_tanh, atol=1e-4)
