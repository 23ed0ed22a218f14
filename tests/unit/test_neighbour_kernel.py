"""The elastic coupling's coupling between slots along the face (face_coupling.slot_coupling_blocks, the block
``neighbour_kernel``; docs/theory.md, *The neighbour teeth along the face*): the series wind-up's rim part spread
along the face by the spur neighbour teeth's kernel, the torsion face-blind."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearmod.compliance import analytical
from gearmod.compliance import face_coupling as fc
from gearmod.contact import ContactModel, ContactSettings

M = 24  # positions: enough for k0 and PPTE to compare two equal models


def _model(case: str, S: int = 6, **kw) -> ContactModel:
    return ContactModel(case, ContactSettings(samples=M, slices=S, face_coupling="elastic", **kw))


def test_image_kernel_is_a_cell_mean_gaussian_with_end_images():
    """face_coupling.neighbour_image_kernel: symmetric (j ↔ l and the face's mirror), mean row sum 1; the cell mean
    of the Gaussian checked against a midpoint quadrature of the two cells; for w = 0 an end row loses about half its
    kernel beyond the end, images of weight 1 fold it back at a free end, and for σ ≫ b the kernel is uniform."""
    ze = np.linspace(0.0, 20.0, 21)  # 20 cells of 1 (units of m_n)
    G = fc.neighbour_image_kernel(ze, 2.5, 1.0)
    np.testing.assert_allclose(G, G.T, rtol=0.0, atol=1e-12)  # round-off of the erf differences
    np.testing.assert_allclose(G, G[::-1, ::-1], rtol=0.0, atol=1e-12)
    assert G.sum(axis=1).mean() == pytest.approx(1.0, rel=1e-12)
    u = (np.arange(400) + 0.5) / 400.0  # midpoint rule in each cell
    g = np.exp(-0.5 * ((10.0 + u[None, :] - 8.0 - u[:, None]) / 2.5) ** 2) / (2.5 * np.sqrt(2.0 * np.pi))
    assert fc._cell_mean_gauss(2.0, 1.0, 2.5) == pytest.approx(g.mean(), rel=1e-5)
    G0 = fc.neighbour_image_kernel(ze, 2.5, 0.0)
    assert G0[0].sum() / G0[10].sum() == pytest.approx(0.5, abs=0.1)  # the end row: half its kernel lost
    assert G[0].sum() / G[10].sum() == pytest.approx(1.0, abs=0.05)  # folded back by the image
    wide = fc.neighbour_image_kernel(np.linspace(0.0, 3.0, 11), 50.0, 1.0)
    np.testing.assert_allclose(wide, 0.1, rtol=2e-3)


@pytest.mark.parametrize("case", ["tractor28x43", "helical28x45"])
def test_torsion_plus_rim_is_the_wind_up_and_the_normal_section_rim_of_a_spur_gear_its_own(case):
    """analytical.windup_compliance = torsion_compliance + the rim part; on a spur gear normal_section_rim_compliance
    is that rim part (its normal section is itself), on a helical gear the spur twin's, which differs."""
    geo = _model(case).geo
    b = geo.contact_width_m
    for g in (geo.pinion, geo.gear_):
        w = analytical.windup_compliance(g, b)
        rim_t = w - analytical.torsion_compliance(g, b)
        rim_n = analytical.normal_section_rim_compliance(g, b)
        assert rim_t > 0.0
        if g.helix_angle_rad == 0.0:
            assert rim_n == pytest.approx(rim_t, rel=1e-12)
        else:
            assert abs(rim_n / rim_t - 1.0) > 1e-3


def test_slot_blocks_of_a_spur_pair_average_to_the_series_wind_up():
    """Spur: between two slots c_t + R[k] has the mean of the series wind-up (each gear's kernel has mean row sum 1
    over the S slices, so R[k]'s mean is the rim part), is symmetric and positive; the tooth after next couples more
    widely along the face (class 2's σ is larger) so its peak is lower."""
    model = _model("tractor28x43", S=8)
    geo = model.geo
    ct, R = fc.slot_coupling_blocks(geo, 8)
    w = sum(analytical.windup_compliance(g, geo.contact_width_m) for g in (geo.pinion, geo.gear_))
    assert not np.any(R[0])
    for k in (1, 2):
        assert np.mean(ct + R[k]) == pytest.approx(w, rel=1e-10)
        np.testing.assert_allclose(R[k], R[k].T, rtol=0.0, atol=1e-12 * R[k].max())
        assert R[k].min() > 0.0
    assert R[2].max() < R[1].max()


def test_helical_rim_part_is_the_normal_sections_projected():
    """Helical: R[k]'s mean is Σ_g the normal section's rim part ÷ cos²β_b (the transverse projection)."""
    geo = _model("helical28x45").geo
    b = geo.contact_width_m
    cb2 = math.cos(geo.base_helix_angle_rad) ** 2
    ct, R = fc.slot_coupling_blocks(geo, 6)
    rim = sum(analytical.normal_section_rim_compliance(g, b) for g in (geo.pinion, geo.gear_)) / cb2
    assert np.mean(R[1]) == pytest.approx(rim, rel=1e-10)
    assert ct == pytest.approx(sum(analytical.torsion_compliance(g, b) for g in (geo.pinion, geo.gear_)), rel=1e-12)


def test_enabled_only_for_the_elastic_coupling(monkeypatch):
    monkeypatch.setattr(fc, "NEIGHBOUR_KERNEL_OVERRIDE", True)
    assert fc.neighbour_kernel_enabled("elastic") and not fc.neighbour_kernel_enabled("independent")
    monkeypatch.setattr(fc, "NEIGHBOUR_KERNEL_OVERRIDE", False)
    assert not fc.neighbour_kernel_enabled("elastic")


@pytest.mark.parametrize("case", ["tractor28x43", "helical28x45"])
def test_spring_matrix_holds_the_wind_up_and_a_uniform_kernel_gives_the_series_model(case, monkeypatch):
    """With the coupling between slots on, the mesh data carry no series wind-up (windup_m_per_N 0): it is in the
    matrix, each slot's own block the series model's plus the wind-up, the blocks between slots c_t + R. With
    every kernel face-uniform (G = 1/S) and the rim part the series one, the model is the series model: the same
    k0 and PPTE (the matrix form of a series term; rounding only)."""
    S = 6
    monkeypatch.setattr(fc, "NEIGHBOUR_KERNEL_OVERRIDE", False)
    off = _model(case, S)
    d_off = off.mesh_data(M)
    fields_off, fill_off = fc._elastic_parts(off, M, None, full=True)
    C_off = fill_off(np.arange(4))
    monkeypatch.setattr(fc, "NEIGHBOUR_KERNEL_OVERRIDE", True)
    on = _model(case, S)
    fields_on, fill_on = fc._elastic_parts(on, M, None, full=True)
    assert fields_on["windup_m_per_N"] == 0.0 and fields_off["windup_m_per_N"] == d_off.windup_m_per_N > 0.0
    C_on = fill_on(np.arange(4))
    ct, R = fc.slot_coupling_blocks(on.geo, S)
    J = C_on.shape[-1] // S
    w = float(fields_off["windup_m_per_N"])
    for a in range(J):
        own = slice(a * S, (a + 1) * S)
        np.testing.assert_allclose(C_on[:, own, own], C_off[:, own, own] + w, rtol=1e-12)
        for c in range(J):
            if c != a:
                other = slice(c * S, (c + 1) * S)
                np.testing.assert_allclose(C_on[:, own, other], np.broadcast_to(ct + R[min(abs(a - c), 2)],
                                                                                (4, S, S)), rtol=1e-12)
    # face-uniform kernels and the series rim part: the series model again
    geo = on.geo
    b = geo.contact_width_m
    rim_t = {id(g): analytical.windup_compliance(g, b) - analytical.torsion_compliance(g, b)
             for g in (geo.pinion, geo.gear_)}
    monkeypatch.setattr(fc, "gear_neighbour_kernels", lambda g, ze, classes=None: {k: np.full((S, S), 1.0 / S)
                                                                                   for k in (1, 2)})
    monkeypatch.setattr(analytical, "normal_section_rim_compliance",
                        lambda g, width_m, calibration="fe", plane="strain": rim_t[id(g)]
                        * math.cos(geo.base_helix_angle_rad) ** 2)
    uni = _model(case, S)
    r_uni = uni.evaluate_rows(*uni.rows_of(None), uni.geo.pair.torque_Nm)
    monkeypatch.setattr(fc, "NEIGHBOUR_KERNEL_OVERRIDE", False)
    ref = _model(case, S)
    r_ref = ref.evaluate_rows(*ref.rows_of(None), ref.geo.pair.torque_Nm)
    assert r_uni.k_mean_N_per_m[0] == pytest.approx(r_ref.k_mean_N_per_m[0], rel=1e-9)
    assert r_uni.ppte_m[0] == pytest.approx(r_ref.ppte_m[0], rel=1e-7, abs=1e-13)
