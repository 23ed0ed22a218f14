"""Issue 16's checks of the helical thin-slice model, lead modifications and misalignment.

Pairs: the built-in spur cases and :func:`gearmod.helical_variant.helical_variant` of them (a helical
pair whose transverse section IS the spur pair: same transverse module, pressure angle, ε_α, centre
distance), so the spur comparator of the issue is exact. Face slices are independent springs plus
the shared body term (the only face model there is).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gearmod.analysis import face_load
from gearmod.contact import ContactModel, ContactSettings
from gearmod.geometry import pair_geometry
from gearmod.helical_variant import helical_variant
from gearmod.modifications import random_designs
from gearmod.spec import GearModifications, Modifications, load_case

BETA = math.radians(15.0)
KEYS = ("ppte_m", "ste_max_m", "ste_min_m", "ste_mean_m", "ste_harmonics_m", "k_mean_N_per_m",
        "k_harmonics_N_per_m", "max_pressure_Pa", "extended_load_fraction")


def _same_width(pair, b):
    return dataclasses.replace(pair, pinion=dataclasses.replace(pair.pinion, face_width_m=b),
                               gear=dataclasses.replace(pair.gear, face_width_m=b))


def _rel(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


@pytest.mark.parametrize("case", ["tractor28x43", "kahraman1997"])
def test_beta_zero_through_the_phased_path_is_spur(case):
    # beta = 0 (helical_variant at 0 deg) is the spur pair: bit-identical. And the helical code
    # path itself (phased (M, J, S) mesh data, every slice weight 1) forced at beta_b = 0 gives
    # the spur results to 1e-9 relative (issue 16; only the summation order differs).
    sp = load_case(case)
    st = ContactSettings(slices=10)
    m0 = ContactModel(sp, st)
    b = random_designs(m0.geo, sp.baseline, 40, seed=16)
    ref = m0.evaluate_rows(b)
    same = ContactModel(helical_variant(sp, 0.0), st).evaluate_rows(b)
    for k in KEYS:
        np.testing.assert_array_equal(getattr(same, k), getattr(ref, k))
    forced = ContactModel(sp, st)
    forced.__dict__["helix"] = (0.0, 1.0, True)  # the phased path with a zero phase shift
    assert forced.mesh_data(64).phased and forced.mesh_data(64).gap0.ndim == 3
    res = forced.evaluate_rows(b)
    for k in KEYS:
        assert _rel(getattr(res, k), getattr(ref, k)) <= 1e-9, k
    np.testing.assert_array_equal(res.status, ref.status)


@pytest.mark.parametrize("case", ["tractor28x43", "kahraman1997"])
def test_unit_overlap_ratio_ppte_falls_with_the_slices(case):
    """ε_β = 1, no modifications, independent slices: PPTE ≤ c PPTE_spur / S, about halving as S doubles.

    Derived (no textbook clause is quoted here): the contact lines lie in the plane of action
    inclined at β_b, one per tooth pair, spaced p_bt apart along the transverse path; across the
    face b each line advances b tan β_b = ε_β p_bt along the path (ε_β = b sin β/(π m_n) = b tan
    β_b / p_bt). For integer ε_β the part of the lines inside the zone of action (transverse
    length g_α) has a total length that does not depend on the mesh position: the zone is tiled
    by ε_β whole pitch strips at every instant. In the thin-slice model the S slices' phases are
    spread evenly over one p_bt (slice s at h z_s tan β_b), so the pair stiffness is the sum of S
    copies of the spur slice stiffness shifted by p_bt/S: each jump of the spur stiffness (a tooth
    pair entering or leaving) becomes S jumps of 1/S of its size, and to first order the STE
    ripple is the spur ripple / S. c = 1.1: the S = 1 helical pair already differs from the spur
    one by the transverse projections (cos β_b factors, normal radii; measured 1.05 on both cases),
    and the higher-order terms (profile variation of the compliance, Hertz) only lower it further
    (measured c·S ratios 0.05–0.44 for S = 5..40). "About halving": the log-log slope of PPTE
    against S over S = 5..40 is ≤ −1 (measured −2.1 tractor28x43, −1.4 kahraman1997).
    """
    sp = load_case(case)
    mn = sp.pinion.module_m * math.cos(BETA)
    b = math.pi * mn / math.sin(BETA)
    hp = helical_variant(sp, BETA, face_width_m=b)
    assert pair_geometry(hp).overlap_ratio == pytest.approx(1.0, rel=1e-12)
    spur = _same_width(sp, b)
    assert pair_geometry(hp).contact_ratio == pytest.approx(pair_geometry(spur).contact_ratio, rel=1e-12)
    Ss = (5, 10, 20, 40)
    pp = []
    for S in Ss:
        ms = ContactModel(spur, ContactSettings(slices=S))
        spur_ppte = float(ms.evaluate_rows(*ms.rows_of(None)).ppte_m[0])
        m = ContactModel(hp, ContactSettings(slices=S))
        r = m.evaluate_rows(*m.rows_of(None))
        assert r.status[0] == 0
        pp.append(float(r.ppte_m[0]))
        assert pp[-1] <= 1.1 * spur_ppte / S, (S, pp[-1], spur_ppte)
    slope = np.polyfit(np.log(Ss), np.log(pp), 1)[0]
    assert slope <= -1.0, slope


def _helical(case="tractor28x43", fma=0.0, hand="right", beta=BETA):
    sp = load_case(case)
    b = min(sp.pinion.face_width_m, sp.gear.face_width_m)
    return helical_variant(sp, beta, hand, face_width_m=b, misalignment_m=fma)


def _khb(pair, mods=None, S=10):
    m = ContactModel(pair, ContactSettings(slices=S))
    an = m.analyze(mods, n_positions=64)
    return face_load(an), an


@pytest.mark.parametrize("beta", [0.0, BETA], ids=["spur", "helical"])
@pytest.mark.parametrize("crown_um", [0.0, 10.0])
def test_khbeta_and_ppte_non_decreasing_in_misalignment(crown_um, beta):
    # K_Hβ non-decreasing in |f_ma| (unmodified and symmetrically crowned: C_β on both gears);
    # PPTE non-decreasing in |f_ma| for the unmodified pair; both signs of f_ma. Tolerance 1e-9
    # relative: equal values (a zero-misalignment tie) must not fail on rounding.
    mods = Modifications(GearModifications(crowning_m=crown_um * 1e-6), GearModifications(crowning_m=crown_um * 1e-6))
    for sign in (1.0, -1.0):
        kh, pp = [], []
        for f in (0.0, 5.0, 10.0, 20.0, 40.0):
            fl, an = _khb(_helical(fma=sign * f * 1e-6, beta=beta), mods)
            kh.append(fl["khbeta"])
            pp.append(float(an.batch.ppte_m[0]))
        assert all(b >= a * (1 - 1e-9) for a, b in zip(kh, kh[1:], strict=False)), kh
        if crown_um == 0.0 and beta > 0.0:
            # PPTE: the helical pair. The spur tractor28x43 pair does NOT satisfy it in this model:
            # its PPTE falls from 10.446 to 10.250 µm between f_ma = 0 and 20 µm and is 10.424 µm at
            # 40 µm (measured; the misaligned face takes up load gradually as the teeth enter)
            assert all(b >= a * (1 - 1e-9) for a, b in zip(pp, pp[1:], strict=False)), pp


def test_spur_ppte_dip_under_misalignment_is_the_earlier_entering_contact():
    # The spur tractor28x43 pair's PPTE falls under a moderate f_ma (10.446 -> 10.250 um at 20 um);
    # docs/guide/helical.md explains it by the entering tooth's earlier (extended) contact. Checked
    # here: (1) the dip itself (strict), (2) the single-contact zone shrinks (strict: fewer positions
    # with one loaded slot), (3) where both are in single contact the STE shifts by f_ma/2 within 1 %
    # (the lead gap h f_ma z/b_c averaged over the fully loaded face; the 1 % leaves room for the
    # load-dependent Hertz term and the shared body term, measured 0.45 % off).
    fma = 20e-6
    an0 = _khb(_helical(beta=0.0))[1]
    an1 = _khb(_helical(fma=fma, beta=0.0))[1]
    assert float(an1.batch.ppte_m[0]) < float(an0.batch.ppte_m[0])
    n0 = (an0.detail["loads_N"] > 0).sum(axis=1)
    n1 = (an1.detail["loads_N"] > 0).sum(axis=1)
    assert (n1 == 1).sum() < (n0 == 1).sum()
    both = (n0 == 1) & (n1 == 1)
    assert both.any()
    shift = an1.detail["ste_m"][both] - an0.detail["ste_m"][both]
    np.testing.assert_allclose(shift, 0.5 * fma, rtol=0.01)


def test_crowning_half_the_misalignment_lowers_khbeta():
    # C_β = 0.5 f_ma (on the pinion) at f_ma = 20 µm lowers K_Hβ (issue 16): a strict decrease
    fma = 20e-6
    plain, _ = _khb(_helical(fma=fma))
    crowned, _ = _khb(_helical(fma=fma), Modifications(GearModifications(crowning_m=0.5 * fma), GearModifications()))
    assert crowned["khbeta"] < plain["khbeta"]


@pytest.mark.parametrize("helical", [False, True])
def test_khbeta_about_one_aligned_unmodified(helical):
    # spur: every slice identical, K_Hβ = 1 to rounding (1e-12). Helical: every slice runs through
    # the same cycle at its own phase, coupled only by the common approach δ(t), so the cycle
    # means differ slightly (measured 1.013 on tractor28x43, 10 slices, 64 positions): within 5 %
    # (assumption-free bound of "≈ 1": far below the misalignment effect, K_Hβ 1.47 at 20 µm).
    pair = _helical() if helical else load_case("tractor28x43")
    fl, _ = _khb(pair)
    if helical:
        assert 1.0 <= fl["khbeta"] <= 1.05
    else:
        assert fl["khbeta"] == pytest.approx(1.0, abs=1e-12)


def test_pinion_helix_slope_cancels_the_misalignment():
    # f_Hβ = −f_ma on the pinion (equal face widths: b_1 = b_c) removes the misalignment
    # separation h f_ma z/b_c exactly, and the lead separation is counted from its minimum over the
    # face (the faces' first touch; before 2026-12-18 the two terms' constants |f_Hβ|/2 and |f_ma|/2
    # stayed, a free play of |f_ma| in the STE and k0 about halved): PPTE, K_Hβ and the STE itself
    # equal the aligned pair's (1e-9 relative: rounding only).
    fma = 25e-6
    aligned, an0 = _khb(_helical())
    mods = Modifications(GearModifications(helix_slope_m=-fma), GearModifications())
    fixed, an1 = _khb(_helical(fma=fma), mods)
    mis, an2 = _khb(_helical(fma=fma))
    assert mis["khbeta"] > aligned["khbeta"] + 0.1  # the misalignment matters ...
    assert fixed["khbeta"] == pytest.approx(aligned["khbeta"], rel=1e-9)  # ... and is cancelled
    assert _rel(an1.batch.ppte_m, an0.batch.ppte_m) <= 1e-9
    np.testing.assert_allclose(an1.detail["ste_m"], an0.detail["ste_m"], rtol=1e-9)


def test_left_hand_is_the_mirrored_right_hand():
    # h = −1 is the right-hand pair seen with z → −z: a left-hand pair with an end relief at end I
    # and a misalignment equals the right-hand pair with the relief at end II (same f_ma); the
    # face load comes out mirrored. 1e-9 relative (the slices are summed in another order).
    fma = 15e-6
    relief_I = Modifications(GearModifications(end_I_mag_m=8e-6, end_I_len_m=4e-3), GearModifications())
    relief_II = Modifications(GearModifications(end_II_mag_m=8e-6, end_II_len_m=4e-3), GearModifications())
    lh, a_l = _khb(_helical(fma=fma, hand="left"), relief_I)
    rh, a_r = _khb(_helical(fma=fma, hand="right"), relief_II)
    assert _rel(a_l.batch.ppte_m, a_r.batch.ppte_m) <= 1e-9
    assert lh["khbeta"] == pytest.approx(rh["khbeta"], rel=1e-9)
    np.testing.assert_allclose(lh["wbar_N_per_m"], rh["wbar_N_per_m"][::-1], rtol=1e-9)


def test_kernel_equals_twin_helical_lead_misalignment():
    # the phased mesh data, lead modifications (end reliefs, helix slope, crowning, random) and a
    # misalignment: compiled kernel = NumPy twin to 1e-9 relative (as tests/unit/test_kernel_parity.py)
    rng = np.random.default_rng(1616)
    for samples in (15, None):
        m = ContactModel(_helical(fma=12e-6), ContactSettings(samples=samples, slices=6))
        b = random_designs(m.geo, m.pair.baseline, 60, seed=7)
        for g in (b.pinion, b.gear):
            g.end_I_mag_m = rng.uniform(0, 20e-6, 60)
            g.end_I_len_m = rng.uniform(0, 6e-3, 60)
            g.end_II_mag_m = rng.uniform(0, 20e-6, 60)
            g.end_II_len_m = rng.uniform(0, 6e-3, 60)
            g.helix_slope_m = rng.uniform(-15e-6, 15e-6, 60)
        b.kinds[4], b.kinds[5] = 2, 1
        c = m.evaluate_rows(b)
        t = m.evaluate_rows(b, backend="numpy")
        for k in KEYS:
            assert _rel(getattr(c, k), getattr(t, k)) <= 1e-9, k
        np.testing.assert_array_equal(c.status, t.status)
    from gearmod import _lsa_twin as twin
    from gearmod._ext import lsa_kernel as kernel

    mesh = m.mesh_data(32)
    a = kernel.evaluate_positions(mesh, b.rows[3], b.kinds, m.kernel_args, m.load_N())
    bb = twin.evaluate_positions(mesh, b.rows[3], b.kinds, m.kernel_args, m.load_N())
    for k in a:
        np.testing.assert_allclose(a[k], bb[k], rtol=1e-9, atol=1e-12 * m.load_N())


def test_helical_fe_is_refused():
    from gearmod.errors import GearmodInputError

    with pytest.raises(GearmodInputError, match="helical"):
        ContactModel(_helical(), ContactSettings(samples=15, slices=4, stiffness="fe"))
    m = ContactModel(_helical(), ContactSettings(samples=15, slices=4))
    with pytest.raises(GearmodInputError, match="helical"):
        m.kernel_inputs(stiffness="fe")
    with pytest.raises(GearmodInputError, match="helical"):
        m.fe_mesh_data(15)


def test_face_coupling_setting():
    # the 3-D FE issue's face coupling: "independent" (default) or "elastic" (tests/unit/test_face_coupling_contact.py)
    from gearmod.errors import GearmodInputError

    assert ContactSettings().face_coupling == "independent"
    assert ContactSettings(face_coupling="elastic").face_coupling == "elastic"
    with pytest.raises(GearmodInputError, match="--face-coupling"):
        ContactSettings(face_coupling="plate")


@pytest.mark.parametrize("hand, sign", [("right", 1.0), ("left", -1.0)])
def test_phase_direction_along_the_face(hand, sign):
    """docs/theory.md#helical-contact: Δ_s = h z_s tan β_b, so at one instant the pinion roll distance of a
    pair's contact grows along z for a right-hand pinion and falls for a left-hand one, by exactly
    tan β_b per unit face width (1e-9 relative: the roll distance is ρ = roll r_b, one rounding each)."""
    pair = _helical(hand=hand)
    m = ContactModel(pair, ContactSettings(samples=8))
    md = m.mesh_data(8)
    zc, _, _ = m._slice_layout()
    beta_b = m.helix[0]
    # neighbouring slices whose points both lie on the nominal path (kind 0; corner contact and points
    # outside the window follow other formulas)
    both = (md.kind[..., 1:] == 0) & (md.kind[..., :-1] == 0)
    assert both.sum() > 50, both.sum()  # 82 neighbour pairs on this pair (8 positions): the check has data
    d_rho = np.diff(md.roll1, axis=-1) * m.geo.pinion.rb
    want = sign * np.broadcast_to(np.diff(zc) * math.tan(beta_b), d_rho.shape)
    np.testing.assert_allclose(d_rho[both], want[both], rtol=1e-9)
