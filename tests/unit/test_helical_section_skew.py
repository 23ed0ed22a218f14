"""The elastic coupling of a helical tooth along its normal sections (gearmod.compliance.face_coupling.skew_offsets_m,
skew_correction; docs/theory.md#elastic-coupling-along-the-face, *Helical teeth: the normal sections*)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from gearmod.compliance import face_coupling as fc
from gearmod.contact import ContactModel, ContactSettings
from gearmod.geometry import pair_geometry

ROOT = Path(__file__).resolve().parents[2]
M = 12


def _helical_geo():
    return ContactModel("helical28x45", ContactSettings(samples=M, slices=6, face_coupling="elastic")).geo


def test_offsets_are_the_documented_formula_and_signs(monkeypatch):
    """c(ε) = s_g r sin β cos β ψ(r_b √(1 + ε²)), s_g = −h (pinion), +h (gear): the pinion's and the gear's offsets
    of one roll angle have opposite signs, a left-hand pair reverses both, a spur gear has none, and switched off
    (SKEW_OVERRIDE False) every offset is 0."""
    monkeypatch.setattr(fc, "SKEW_OVERRIDE", True)
    geo = _helical_geo()
    g = geo.pinion
    eps = np.linspace(0.3, 0.7, 5)
    b = g.helix_angle_rad
    want = -g.r * math.sin(b) * math.cos(b) * g.half_angle(g.rb * np.sqrt(1 + eps ** 2))
    np.testing.assert_allclose(fc.skew_offsets_m(g, eps, 1, 0), want, rtol=1e-14)
    np.testing.assert_allclose(fc.skew_offsets_m(g, eps, 1, 1), -want, rtol=1e-14)
    np.testing.assert_allclose(fc.skew_offsets_m(g, eps, -1, 0), -want, rtol=1e-14)
    assert np.all(np.diff(want) > 0)  # the flank's half-angle falls towards the tip: the offsets differ along it
    spur = ContactModel("kahraman1997", ContactSettings(samples=M)).geo.pinion
    assert not np.any(fc.skew_offsets_m(spur, eps, 1, 0))
    monkeypatch.setattr(fc, "SKEW_OVERRIDE", False)
    assert not np.any(fc.skew_offsets_m(g, eps, 1, 0))


def _direct(z_lo, z_hi, delta, beta, l1, l2, m, n=400):
    """∫_s ∫_t k(z − z' − δ) dz' dz / (L_s L_t) by the midpoint rule on n × n points (the documented kernel,
    face_coupling.kernel; independent of the closed form)."""
    u = (np.arange(n) + 0.5) / n
    zs = z_lo[0] + (z_hi[0] - z_lo[0]) * u
    zt = z_lo[1] + (z_hi[1] - z_lo[1]) * u
    s = (zs[:, None] - zt[None, :] - delta) / m
    return float(fc.kernel(s, beta, l1, l2).mean()) / m


def test_correction_is_the_displaced_direct_term():
    """skew_correction against the documented formula by quadrature: entry (s, t) of the blended direct term at the
    distance z_s − z_t − (c_s − c_t) less that at z_s − z_t, for cells of 0.8 module (adjacent, one and two apart)
    at blended profile fractions; asserted to 1e-5 of the entry: the midpoint rule on 400 × 400 points has the
    kernel's cusp inside the cells (an O(h²) error away from it, O(h) at it, h = 1/400 of a cell) and measured
    2.4e-7 here. A cell with itself is 0 (c_s = c_t), as is every entry of a constant offset."""
    m = 3e-3
    fit = fc.data()["fit"]
    x_lo = np.array([0.0, 0.8, 1.6, 2.4]) * m
    x_hi = x_lo + 0.8 * m
    f = np.array([0.2, 0.35, 0.5, 0.65])
    c = np.array([0.0, -0.1, -0.2, -0.3]) * m
    got = fc.skew_correction(f, c, x_lo, x_hi, m)
    np.testing.assert_allclose(got, got.T, rtol=1e-12)
    P = np.asarray(fit["profile_fraction"])
    for s, t in ((0, 1), (1, 3), (2, 0), (3, 0)):
        fst = 0.5 * (f[s] + f[t])
        want = 0.0
        for p in range(P.size):
            w = float(np.interp(fst, P, np.eye(P.size)[p]))
            if w == 0.0:
                continue
            args = (fit["beta"][p], fit["l1_over_m"][p], fit["l2_over_m"][p], m)
            cells = ((x_lo[s], x_lo[t]), (x_hi[s], x_hi[t]))
            want += w * (_direct(*cells, c[s] - c[t], *args) - _direct(*cells, 0.0, *args))
        assert got[s, t] == pytest.approx(want, rel=1e-5)
    np.testing.assert_array_equal(np.diag(got), np.zeros(4))
    np.testing.assert_array_equal(fc.skew_correction(f, np.full(4, 0.7e-3), x_lo, x_hi, m), np.zeros((4, 4)))


def test_elastic_matrix_adds_the_correction_and_stays_spd(monkeypatch):
    """helical28x45, the whole-face kernel (r = 0): the elastic spring matrix with the normal sections less the one
    without is Σ_g √(q_s q_t) skew_correction_g / cos²β_b on each slot (the wiring); it stays symmetric positive
    definite, and a spur pair's matrix is the same bit for bit with the sections on or off."""
    monkeypatch.setattr(fc, "LINE_ENDS_OVERRIDE", 0.0)
    S = 6
    st = ContactSettings(samples=M, slices=S, face_coupling="elastic")
    mats = {}
    for on in (False, True):
        monkeypatch.setattr(fc, "SKEW_OVERRIDE", on)
        model = ContactModel("helical28x45", st)
        mats[on] = model.elastic_mesh_data(M).C_full
    mesh = model.unmirrored(model.mesh_data(M))
    t = model.tooth_tables
    f = model.axial_factors
    cb2 = math.cos(model.helix[0]) ** 2
    J = mesh.gap0.shape[1]
    want = np.zeros((M, J, S, S))
    for g, (gg, roll) in enumerate(((model.geo.pinion, mesh.roll1), (model.geo.gear_, mesh.roll2))):
        r = np.clip(roll, t[g].roll_rad[0], t[g].roll_rad[-1])
        q = f[g] * t[g].at(r)
        c = fc.skew_offsets_m(gg, r, int(mesh.hand_sign), g)
        xl, xh = fc._face_cells(mesh.face_pos_m[g], model.geo.contact_width_m / S, gg.gear.face_width_m)
        want += np.sqrt(q[..., :, None] * q[..., None, :]) * fc.skew_correction(fc.profile_fraction(gg, r), c, xl, xh,
                                                                               fc.kernel_module_m(gg))
    diff = (mats[True] - mats[False]).reshape(M, J, S, J, S)
    for j in range(J):
        np.testing.assert_allclose(diff[:, j, :, j, :], want[:, j] / cb2, rtol=0,
                                   atol=1e-12 * np.abs(mats[True]).max())
    C = mats[True]
    np.testing.assert_allclose(C, np.swapaxes(C, 1, 2), rtol=0, atol=1e-14 * np.abs(C).max())
    assert min(np.linalg.eigvalsh(c).min() for c in C) > 0.0
    assert np.any(diff)
    spur = {}
    for on in (False, True):
        monkeypatch.setattr(fc, "SKEW_OVERRIDE", on)
        spur[on] = ContactModel("kahraman1997", st).elastic_mesh_data(M).C_full
    np.testing.assert_array_equal(spur[True], spur[False])


def test_normal_sections_soften_the_helical_mesh(monkeypatch):
    """The direction of the effect: with the normal sections the helical28x45 elastic k0 falls (the 3-D reference
    of Study 14 with its cross-profile shift removed is 0.6–2.1 % stiffer, docs/REPRODUCTION.md Study 14, *What the
    helical PPTE misses and the tooth's normal sections*), by less than 3 %; with the offsets' sign reversed it would
    rise."""
    k = {}
    for on in (False, True):
        monkeypatch.setattr(fc, "SKEW_OVERRIDE", on)
        m = ContactModel("helical28x45", ContactSettings(samples=M, slices=8, face_coupling="elastic"))
        k[on] = float(m.evaluate_rows(*m.rows_of(None), 500.0).k_mean_N_per_m[0])
    assert 0.97 * k[False] < k[True] < k[False]
    orig = fc.skew_offsets_m
    monkeypatch.setattr(fc, "SKEW_OVERRIDE", True)
    monkeypatch.setattr(fc, "skew_offsets_m", lambda g, r, h, w: -orig(g, r, h, w))
    m = ContactModel("helical28x45", ContactSettings(samples=M, slices=8, face_coupling="elastic"))
    assert float(m.evaluate_rows(*m.rows_of(None), 500.0).k_mean_N_per_m[0]) > k[True]


def test_offsets_against_the_3d_tables():
    """The shipped extract of Study 14's 3-D tables (studies/data/s14_section_skew.json, ``--section-skew helical``)
    on the b/m = 20 gears, a face wide against the kernel so that the centroid of a response is its shift (on
    narrower faces the face's ends truncate and bias it): the formula's shift from a quarter to three quarters up the
    roll grid is the tables' to within 0.7–1.45 × (measured 0.76–1.38 on g40–g43 and g50, both gears), and every
    pair of positions two or more grid steps apart has the tables' sign. The formula recorded there is the code's
    (every gear recomputed from its roll grid), so the extract cannot drift from the model."""
    import sys

    sys.path.insert(0, str(ROOT / "studies"))
    import s14_fe3d_population as s14

    data = json.loads((ROOT / "studies" / "data" / "s14_section_skew.json").read_text())
    pop = s14.population()
    checked = 0
    for row in data["rows"]:
        if row["b_over_m"] != 20.0:
            continue
        for which, ge in enumerate(row["gears"]):
            cen, frm = np.array(ge["centroid_m"]), np.array(ge["formula_m"])
            n = len(ge["positions"])
            q1, q3 = n // 4, n - 1 - n // 4
            ratio = frm[q1, q3] / cen[q1, q3]
            assert 0.7 < ratio < 1.45, (row["id"], which, ratio)
            far = np.abs(np.subtract.outer(np.arange(n), np.arange(n))) >= 2
            assert np.all(np.sign(cen[far]) == np.sign(frm[far])), (row["id"], which)
            checked += 1
    assert checked == 10  # five b/m = 20 gears, two each
    # the recorded formula is the code's (the extract cannot drift from the model): every gear recomputed
    keep = fc.SKEW_OVERRIDE
    fc.SKEW_OVERRIDE = True
    try:
        for row in data["rows"]:
            geo = pair_geometry(s14.spur_pair(pop[int(row["id"][1:3])]))
            for which, (g, ge) in enumerate(zip((geo.pinion, geo.gear_), row["gears"], strict=True)):
                c = -fc.skew_offsets_m(g, np.array(ge["roll_rad"]), int(geo.hand_sign), which)[ge["positions"]]
                np.testing.assert_allclose(np.array(ge["formula_m"]), c[None, :] - c[:, None], rtol=0, atol=1e-8)
    finally:
        fc.SKEW_OVERRIDE = keep
