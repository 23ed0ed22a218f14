"""Loaded tooth contact: closed-form oracles, invariants, extended contact (docs/theory.md#closed-form-checks)."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gearmod import _lsa_twin as twin
from gearmod.compliance.iso6336 import iso6336_stiffness
from gearmod.contact import ContactModel, ContactSettings
from gearmod.design_batch import DesignBatch
from gearmod.errors import GearmodInputError
from gearmod.modifications import design_row
from gearmod.spec import GearModifications, Modifications, Relief, load_case

K_ORACLE = 3.0e8  # N/m, constant pair stiffness of the oracle mode


def _long_relief_row(model, depth_m):
    """Linear tip relief on both gears from each gear's HPSTC, depth E (docs/theory.md#closed-form-checks)."""
    ra = model.geo.roll_angles()
    row, kinds = design_row(None, model.geo)
    batch = DesignBatch.of(row.copy(), kinds)
    batch.pinion.tip_start_roll_rad, batch.pinion.tip_mag_m = ra["pinion"]["hpstc"], depth_m
    batch.gear.tip_start_roll_rad, batch.gear.tip_mag_m = ra["gear"]["hpstc"], depth_m
    return batch.rows, batch.kinds


@pytest.mark.parametrize("case", ["kahraman1997", "tractor28x43"])
@pytest.mark.parametrize("samples", [15, 200, None])
def test_oracle_ppte_is_half_single_pair_deflection(case, samples):
    # constant pair stiffness k, 1 < ε_α < 2, no modification: PPTE = W/(2k) exactly
    m = ContactModel(case, ContactSettings(samples=samples, oracle_stiffness_N_per_m=K_ORACLE))
    res = m.evaluate_rows(*m.rows_of(None))
    assert res.ppte_m[0] == pytest.approx(res.W / (2 * K_ORACLE), rel=1e-12)


@pytest.mark.parametrize("backend", ["cython", "numpy"])
def test_oracle_long_relief_v_shape(backend):
    # Harris 1958; Velex & Maatar 1996: long relief of depth E = W_d/k gives PPTE = |W − W_d|/(2k)
    m = ContactModel("kahraman1997", ContactSettings(samples=60, oracle_stiffness_N_per_m=K_ORACLE))
    W_d = m.geo.normal_load_N
    rows, kinds = _long_relief_row(m, W_d / K_ORACLE)
    rb = m.geo.pinion.rb
    for ratio in (0.3, 0.6, 0.9, 1.0, 1.2, 1.7):
        res = m.evaluate_rows(rows, kinds, torque_Nm=ratio * W_d * rb, backend=backend)
        expected = abs(ratio * W_d - W_d) / (2 * K_ORACLE)
        assert res.ppte_m[0] == pytest.approx(expected, abs=1e-16, rel=1e-11)


def test_oracle_ste_proportional_to_load():
    m = ContactModel("tractor28x43", ContactSettings(samples=30, oracle_stiffness_N_per_m=K_ORACLE))
    a = m.analyze(None, torque_Nm=100.0).ste_m
    b = m.analyze(None, torque_Nm=350.0).ste_m
    assert np.allclose(b, 3.5 * a, rtol=1e-13)


def test_full_model_ste_not_proportional_to_load():
    # Hertz (Weber) stiffens with load and extended contact grows: STE/W decreases with W
    m = ContactModel("kahraman1997", ContactSettings(samples=20, slices=1))
    lo = m.analyze(Modifications(), torque_Nm=100.0).ste_m / 100.0
    hi = m.analyze(Modifications(), torque_Nm=400.0).ste_m / 400.0
    assert np.all(hi < lo)


@pytest.mark.parametrize("case", ["kahraman1997", "tractor28x43"])
def test_ste_periodic_over_mesh_cycle(case):
    # positions wrap at one base pitch: the jump across the wrap is no larger than
    # neighbouring steps of a dense grid (a missing or duplicated pair would jump by microns)
    m = ContactModel(case, ContactSettings(samples=1024, slices=4))
    ste = m.analyze(load_case(case).baseline).ste_m
    steps = np.abs(np.diff(ste))
    assert abs(ste[0] - ste[-1]) <= 3 * steps.max() + 1e-12


def test_zero_relief_equals_unmodified():
    pair = load_case("tractor28x43")
    m = ContactModel(pair, ContactSettings(samples=20, slices=3))
    ra = m.geo.roll_angles()
    zero = Modifications(
        GearModifications(Relief(1, ra["pinion"]["pitch"], 0.0), Relief(2, ra["pinion"]["sap"], 0.0,
                                                                          m.geo.pinion.roll_form_rad)),
        GearModifications(Relief(2, m.geo.gear_.roll_tip_rad, 12e-6), Relief(1, ra["gear"]["pitch"], 0.0,
                                                                            ra["gear"]["pitch"])),
    )  # zero magnitudes, or zero length (gear tip relief starting at the tip, root ending at its start)
    a = m.evaluate_rows(*m.rows_of(zero))
    b = m.evaluate_rows(*m.rows_of(Modifications()))
    assert a.ppte_m[0] == b.ppte_m[0]
    assert np.array_equal(a.ste_harmonics_m, b.ste_harmonics_m)


def test_extended_contact_switches_on_with_load():
    m = ContactModel("kahraman1997", ContactSettings(samples=40, slices=1))
    fr = [m.evaluate_rows(*m.rows_of(Modifications()), torque_Nm=t).extended_load_fraction[0]
          for t in (1.0, 50.0, 340.0, 1000.0)]
    assert fr[0] < 1e-3  # almost no corner contact at 1 N m
    assert fr[0] < fr[1] < fr[2] < fr[3]
    assert fr[2] > 0.02  # the nominal load reaches beyond the path ends (docs/theory.md#tooth-compliance)
    off = ContactModel("kahraman1997", ContactSettings(samples=40, slices=1, extended_contact=False))
    assert off.evaluate_rows(*off.rows_of(Modifications())).extended_load_fraction[0] == 0.0


def test_complementarity_of_the_coupled_solution():
    # loads ≥ 0, gaps ≥ 0, load·gap = 0 and ΣF = W at every position (NumPy twin exposes F)
    pair = load_case("tractor28x43")
    m = ContactModel(pair, ContactSettings(samples=25, slices=6))
    mesh = m.mesh_data(25)
    rows, kinds = m.rows_of(pair.baseline)
    W = m.geo.normal_load_N
    kargs = m.kernel_args
    for k in range(25):
        idx = np.array([k])
        r = twin.solve_springs(mesh, idx, rows, kinds, kargs, W)
        e, valid = twin._separations(mesh, idx, rows, kinds, kargs)
        F = r["F"]
        d = r["ste"][0] - mesh.windup_m_per_N * W
        floor = twin.FLOOR * W / e.shape[2]
        lam = mesh.lam0[k][None, :, None] - mesh.kappa * np.log(np.maximum(F, floor))
        gap = e - d + lam * F  # separation left after elastic approach
        assert F.min() >= 0.0
        assert F.sum() == pytest.approx(W, rel=1e-12)
        act = F > 0
        # spring law satisfied to the Newton tolerance (1e-13 W on loads → ~1e-20 m)
        assert np.abs(gap[act]).max() < 1e-12
        assert (gap[~act & valid] >= -1e-15).all()


def test_sampled_vs_converged_labelled():
    s = ContactModel("tractor28x43", ContactSettings(samples=15))
    c = ContactModel("tractor28x43", ContactSettings())
    assert s.evaluate_rows(*s.rows_of(None)).evaluation == "sampled"
    assert c.evaluate_rows(*c.rows_of(None)).evaluation == "converged"


def test_harmonics_refused_below_15_samples():
    from gearmod.objectives import harmonic_amplitudes

    with pytest.raises(GearmodInputError, match="samples"):
        harmonic_amplitudes(np.zeros(14), 7)


@pytest.mark.parametrize("case", ["kahraman1997", "tractor28x43"])
def test_single_pair_stiffness_in_iso_band(case):
    # ISO 6336-1 method B c′ is the single-pair stiffness per face width of *solid* disc gears.
    # Both cases have 40 mm bores: docs/theory.md#tooth-compliance (finite-element study) puts the body wind-up at
    # 1/4–1/3 of the mesh compliance, which c′ omits, and method B itself scatters by about
    # ±10 % (ISO 6336-1 §9). Band: [(2/3)·0.9, 1.05] = [0.6, 1.05] × c′. Unmodified pair at the
    # operating pitch point (single contact for both cases), nominal load.
    m = ContactModel(case, ContactSettings(samples=400))
    geo = m.geo
    an = m.analyze(Modifications())
    s_pitch = geo.rw1 * math.sin(geo.alpha_w) - geo.rho_sap1
    k = int(round(s_pitch / geo.base_pitch_m * 400)) % 400
    assert np.count_nonzero(an.loads_N[k]) == 1  # single contact there
    c_ours = an.W / an.ste_m[k] / geo.contact_width_m / 1e9  # N/(mm µm)
    c_iso = iso6336_stiffness(geo)["c_prime_N_per_mm_um"]
    assert 0.6 <= c_ours / c_iso <= 1.05


def test_bad_settings_and_rows():
    with pytest.raises(GearmodInputError, match="--samples"):
        ContactSettings(samples=1)
    with pytest.raises(GearmodInputError, match="slices"):
        ContactSettings(slices=0)
    m = ContactModel("kahraman1997", ContactSettings(samples=15, slices=1))
    with pytest.raises(GearmodInputError, match="rows must have shape"):
        m.evaluate_rows(np.zeros((2, 5)), np.array([1, 1, 1, 1]))
    with pytest.raises(GearmodInputError, match="kinds"):
        m.evaluate_rows(m.rows_of(None)[0], np.array([1, 3, 1, 1]))
    with pytest.raises(GearmodInputError, match="--torque"):
        m.evaluate_rows(*m.rows_of(None), torque_Nm=-1.0)


def test_swapping_pinion_and_gear_gives_the_same_transmission_error():
    """tractor28x43 (28/43 teeth, different shifts, tips and reliefs) driven from the other gear.

    Swapped pair: pinion ↔ gear, their modifications swapped, torque ×r_b2/r_b1 (the same normal
    load). Static, frictionless: the same tooth pairs carry the same loads, met in the reverse
    order along the line of action, so the PPTE and the STE harmonic amplitudes are the same.
    The residual is the sampling grid of the mesh cycle (anchored at each driver's SAP: the two
    grids are offset unless ε_α·M is an integer): measured 9e-6 and 1.4e-7 relative on the converged
    PPTE, 1.5e-5 and 7.9e-6 of the largest harmonic at M = 600; the tolerance 1e-4 is ~7× these.
    """
    from dataclasses import replace

    pair = load_case("tractor28x43")
    assert pair.pinion != pair.gear and pair.baseline.pinion != pair.baseline.gear
    a = ContactModel(pair, ContactSettings(samples=None, slices=1))
    rb1, rb2 = a.geo.pinion.rb, a.geo.gear_.rb
    swapped = replace(pair, pinion=pair.gear, gear=pair.pinion, torque_Nm=pair.torque_Nm * rb2 / rb1,
                      baseline=Modifications(pair.baseline.gear, pair.baseline.pinion))
    for samples, key, tol in ((None, "ppte_m", 1e-4), (600, "ste_harmonics_m", 1e-4)):
        a = ContactModel(pair, ContactSettings(samples=samples, slices=1))
        b = ContactModel(swapped, ContactSettings(samples=samples, slices=1))
        for mods in (Modifications(), pair.baseline):
            ra = a.evaluate_rows(*a.rows_of(mods))
            rb = b.evaluate_rows(*b.rows_of(Modifications(mods.gear, mods.pinion)))
            assert ra.status[0] == 0 and rb.status[0] == 0
            va, vb = getattr(ra, key)[0], getattr(rb, key)[0]
            assert np.max(np.abs(va - vb)) <= tol * np.max(np.abs(va)), (samples, key, va, vb)


def test_double_triple_contact_pair_is_evaluated():
    # ε_α ≈ 2.35 (z = 80/120, α = 16°): two or three pairs share the load; loads sum to W
    from gearmod.spec import Gear, GearPair, Material

    m, alpha = 2e-3, math.radians(16.0)

    def g(z):
        r = z * m / 2
        return Gear(teeth=z, module_m=m, pressure_angle_rad=alpha, face_width_m=0.02, thickness_m=m * math.pi / 2,
                    tip_diameter_m=2 * (r + 1.1 * m), root_diameter_m=2 * (r - 1.35 * m), bore_diameter_m=0.05,
                    hob_tip_radius_m=0.2 * m, material=Material(206e9, 0.3, 7850.0))

    pair = GearPair("tall", g(80), g(120), 0.2 + 2e-5, 300.0)
    model = ContactModel(pair, ContactSettings(samples=40, slices=2))
    assert 2.0 < model.geo.contact_ratio < 2.5
    an = model.analyze(Modifications())
    n_loaded = np.count_nonzero(an.loads_N > 0, axis=1)
    assert n_loaded.min() >= 2 and n_loaded.max() >= 3
    assert np.allclose(an.loads_N.sum(axis=1), an.W, rtol=1e-12)
    assert np.all(np.isfinite(an.ste_m)) and np.all(an.ste_m > 0)


_TRACTOR = ContactModel("tractor28x43", ContactSettings(samples=15, slices=3))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(u=st.lists(st.floats(0.0, 1.0), min_size=8, max_size=8), kinds=st.lists(st.sampled_from([1, 2]), min_size=4,
                                                                                 max_size=4),
       torque=st.floats(20.0, 1200.0))
def test_random_designs_give_positive_finite_stiffness(u, kinds, torque):
    # property (docs/architecture.md#conventions): any in-bound design, any load: STE > 0, k > 0, finite, status ok
    m = _TRACTOR
    geo = m.geo
    ra = geo.roll_angles()
    row, _ = design_row(load_case("tractor28x43").baseline, geo)
    batch = DesignBatch.of(row.copy(), kinds)
    for g, w in ((0, "pinion"), (1, "gear")):
        v = getattr(batch, w)
        v.tip_start_roll_rad = ra[w]["pitch"] + u[4 * g] * (ra[w]["tip"] - ra[w]["pitch"])
        v.tip_mag_m = 40e-6 * u[4 * g + 1]
        v.root_start_roll_rad = v.root_end_roll_rad + u[4 * g + 2] * (ra[w]["pitch"] - v.root_end_roll_rad)
        v.root_mag_m = 40e-6 * u[4 * g + 3]
    res = m.evaluate_rows(batch, torque_Nm=torque)
    assert res.status[0] == 0
    assert np.isfinite(res.ppte_m[0]) and res.ppte_m[0] >= 0
    assert res.ste_min_m[0] > 0 and res.k_mean_N_per_m[0] > 0
    assert np.all(np.isfinite(res.ste_harmonics_m)) and np.all(np.isfinite(res.k_harmonics_N_per_m))
