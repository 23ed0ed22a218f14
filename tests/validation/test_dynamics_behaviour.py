"""Behaviour of the dynamic model on kahraman1997 between Ω = 0.7 and 1.3 (issue 6, docs/theory.md#dynamics).

NOT a validation: no published number is compared. Kahraman & Blankenship (J. Appl. Mech. 64 (1997)
217) measured this pair, and the method paper (Barbieri et al., IFToMM 2007, Sec. III) compares its
model with their curves only as a figure ("In Fig. 5 the comparison between the present model and
Ref. [1] shows that the present theory is accurate"); the only numbers it quotes for the pair are its
own model's (ω_n = 1.983·10^4 rad/s, a 20-position stiffness peak-to-peak of 6.121·10^7 N/m), compared
with gearmod's in studies/s11_case_readings.py and docs/REPRODUCTION.md. These tests check the
qualitative behaviour such an oscillator with clearance shows (the phenomena the paper and the
experiments describe): loss of contact near Ω ≈ 1, a softening jump and hysteresis between the upward
and downward sweeps, no back-side contact at the nominal torque, a continuation fold at the jump.
The equivalent-mass value is a regression value (from the stated inertias, docs/cases.md).

Inputs: the real contact analysis of the built-in case (analytical stiffness, 20 samples per mesh cycle,
5 harmonics as the method; equivalent mass from the stated inertias, backlash from the geometry).
"""

from __future__ import annotations

import numpy as np
import pytest

from gearmod.dynamics.inputs import DynamicInputs, dynamic_inputs
from gearmod.dynamics.model import DynamicModel
from gearmod.dynamics.orbits import continuation
from gearmod.dynamics.sweep import omega_grid, run_sweeps


def kahraman_inputs() -> DynamicInputs:
    """DynamicInputs of kahraman1997 from the contact analysis (k(t) from 20 samples, 5 harmonics)."""
    return dynamic_inputs("kahraman1997", n_harmonics=5, samples=20)


ZETA = 0.01
OMEGA = (0.7, 1.3)
N_POINTS = 61  # spacing 0.01


@pytest.fixture(scope="module")
def model():
    return DynamicModel(kahraman_inputs(), zeta=ZETA)


@pytest.fixture(scope="module")
def sweeps(model):
    up, down = run_sweeps([model], omega_grid(*OMEGA, N_POINTS), ("up", "down"), parallel=True,
                          progress=False)
    return up, down


def test_inputs_are_kahraman_like(model):
    assert model.inputs.equivalent_mass_kg == pytest.approx(0.745, rel=1e-3)
    assert 0.1 < model.static_load_ratio < 0.3


def test_all_points_succeed_and_are_periodic(sweeps):
    for s in sweeps:
        assert all(p.success for p in s.points)
        assert sum(p.period is None for p in s.points) == 0


def test_contact_loss_near_resonance_and_no_backside(sweeps):
    up, down = sweeps
    for s in (up, down):
        w = s.omega
        loss = np.array([p.contact_loss_fraction for p in s.points])
        assert np.all(loss[(w < 0.9) & (s.direction == "up")] == 0.0)
        assert np.any(loss[np.abs(w - 1.0) < 0.05] > 0.1)  # contact lost near Ω ≈ 1
        assert np.all(loss[w > 1.15] == 0.0)
        assert all(p.backside_fraction == 0.0 for p in s.points)  # no back-side contact


def test_softening_jump_and_hysteresis(sweeps):
    """Upward sweep: a jump up to the contact-loss branch below Ω = 1 (softening); the downward sweep stays
    on that branch to lower speeds, so the two sweeps differ there (hysteresis)."""
    up, down = sweeps
    a_up = up.semi_amplitude
    d = np.diff(a_up)
    i = int(np.argmax(d))
    assert up.omega[i] < 1.0 and d[i] > 0.05  # the jump up happens below Ω = 1
    om_dn = down.omega[::-1]
    a_dn = down.semi_amplitude[::-1]
    np.testing.assert_allclose(om_dn, up.omega)
    hyst = (a_dn - a_up) > 0.05
    assert np.any(hyst) and np.all(up.omega[hyst] < 1.0)
    # away from the loop the sweeps agree (same attractor; settle tolerance 1e-5 → ~1e-4)
    np.testing.assert_allclose(a_dn[up.omega > 1.1], a_up[up.omega > 1.1], atol=1e-3)


def test_continuation_fold_at_the_upward_jump(model, sweeps):
    up, _ = sweeps
    res = continuation(model, *OMEGA)
    d = np.diff(up.semi_amplitude)
    i = int(np.argmax(d))
    spacing = (OMEGA[1] - OMEGA[0]) / (N_POINTS - 1)
    assert any(up.omega[i] - spacing <= f.omega <= up.omega[i + 1] + spacing for f in res.folds)
