"""The elastic face coupling on helical teeth: the kernel along the tooth (face_coupling.kernel_module_m) and the acute
and obtuse face ends (face_coupling.face_end_weights, coupling_matrix's ``ends``; docs/theory.md, Elastic coupling
along the face, *Helical teeth*; studies/fit_helical_ends.py)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from gearmod.compliance import face_coupling as fc
from gearmod.contact import ContactModel, ContactSettings
from gearmod.errors import GearmodInputError

ROOT = Path(__file__).resolve().parents[2]
SHAPES = ROOT / "studies" / "data" / "s14_helical_end_shapes.json"
M = 3e-3


def _edges(b_over_m: float, S: int) -> np.ndarray:
    return np.linspace(-0.5 * b_over_m * M, 0.5 * b_over_m * M, S + 1)


@pytest.mark.parametrize("f", [0.0, 0.5, 1.0])
def test_free_ends_are_the_matrix_before_bit_for_bit(f):
    """ends = (1, 1) adds nothing: the matrix equals the one without the argument as floats."""
    z = _edges(6, 10)
    assert np.array_equal(fc.coupling_matrix(z, M, f), fc.coupling_matrix(z, M, f, ends=(1.0, 1.0)))


@pytest.mark.parametrize("b_over_m,S", [(3, 10), (6, 10), (20, 10), (3, 1), (10, 40)])
@pytest.mark.parametrize("ends", [(1.8, 0.56), (0.56, 1.8), (3.0, 0.0), (0.0, 3.0), (2.5, 2.5)])
def test_end_weights_keep_the_matrix_symmetric_positive_definite(b_over_m, S, ends):
    """Every weight in the accepted range 0 … 3 (the fitted ones at β = 30° are ≈ 1.8 and 0.56), every face from a
    single narrow slice to b/m = 20: A stays symmetric and positive definite (the full-matrix solver needs it)."""
    for f in (0.0, 0.5, 1.0):
        A = fc.coupling_matrix(_edges(b_over_m, S), M, f, ends=ends)
        assert np.allclose(A, A.T, rtol=0.0, atol=1e-12 * np.abs(A).max())
        assert np.linalg.eigvalsh(0.5 * (A + A.T)).min() > 0.0


def test_a_softer_end_deflects_more_under_a_uniform_load_and_the_other_end_is_untouched():
    """Uniform load on a wide face (b/m = 20): with free ends every slice deflects c q (row sums of A L = 1); a weight
    ρ > 1 at the first end raises the end slice's deflection by (ρ − 1) times the kernel's tail averaged over the
    slice, ρ < 1 at the last end lowers it, and the mid-face slices (7.5 modules and more from an end) move by less
    than 1e-3 (the kernel's root-position tail, λ₁ = 1.71 m)."""
    z = _edges(20, 40)
    L = np.diff(z)
    free = fc.coupling_matrix(z, M, 0.5) @ L
    np.testing.assert_allclose(free, 1.0, rtol=1e-9)
    u = fc.coupling_matrix(z, M, 0.5, ends=(1.6, 0.7)) @ L
    assert u[0] > 1.05 and u[-1] < 0.97
    np.testing.assert_allclose(u[15:25], 1.0, atol=1e-3)
    # linear in ρ − 1 at each end: the first image's share (weight 1 extra at one end) times (ρ − 1), summed
    img0 = fc.coupling_matrix(z, M, 0.5, ends=(2.0, 1.0)) @ L - 1.0
    img1 = fc.coupling_matrix(z, M, 0.5, ends=(1.0, 2.0)) @ L - 1.0
    np.testing.assert_allclose(u - 1.0, 0.6 * img0 - 0.3 * img1, rtol=1e-9, atol=1e-12)
    assert img0[0] == pytest.approx(img1[-1], rel=1e-9) and img0[0] > 0.2  # mirror images; a real share at the end


@pytest.mark.parametrize("ends", [(-0.1, 1.0), (1.0, 3.5), (float("nan"), 1.0)])
def test_end_weights_outside_the_range_are_refused(ends):
    with pytest.raises(GearmodInputError, match="end weights"):
        fc.coupling_matrix(_edges(6, 4), M, 0.5, ends=ends)


def _geo(case="helical28x45"):
    return ContactModel(case, ContactSettings()).geo


def test_spur_gears_have_free_ends_and_the_module_as_the_kernel_length():
    geo = _geo("kahraman1997")
    for which, g in enumerate((geo.pinion, geo.gear_)):
        assert fc.face_end_weights(g, 1, which) == (1.0, 1.0)
        assert fc.kernel_module_m(g) == g.normal_module_m


def test_helical_kernel_length_is_the_normal_module_times_cos_beta(monkeypatch):
    g = _geo().pinion
    assert fc.helix_kernel_length_enabled()  # the shipped choice (helical_kernel_length.enabled)
    assert fc.kernel_module_m(g) == pytest.approx(g.normal_module_m * math.cos(g.helix_angle_rad), rel=1e-15)
    monkeypatch.setattr(fc, "KERNEL_LENGTH_OVERRIDE", False)
    assert fc.kernel_module_m(g) == g.normal_module_m


def test_the_shipped_model_has_free_ends_and_the_fit_is_stored_beside_it():
    """helical_face_ends is fitted but not enabled (its why_not_enabled): the shipped coefficients are (0, 0), so a
    helical gear's ends are free; the fitted (a, o) are kept for studies."""
    blk = fc.data()["helical_face_ends"]
    assert blk["enabled"] is False and "fit half" in blk["why_not_enabled"]
    assert fc.face_end_coefficients() == (0.0, 0.0)
    assert fc.face_end_weights(_geo().pinion, 1, 0) == (1.0, 1.0)
    a, o = fc.fitted_face_end_coefficients()
    assert a > 0.5 and o > 0.3


def test_acute_end_follows_the_hand_and_the_gear_is_mirrored(monkeypatch):
    """A right-hand pinion's acute (softer, ρ > 1) end is +b/2, its gear's −b/2; a left-hand pinion swaps both; the
    weights are 1 ± (a, o) tan β with the fitted (a, o); (0, 0) gives free ends."""
    geo = _geo()
    monkeypatch.setattr(fc, "FACE_ENDS_OVERRIDE", fc.fitted_face_end_coefficients())
    a, o = fc.face_end_coefficients()
    assert a > 0 and o > 0
    t = math.tan(geo.pinion.helix_angle_rad)
    acute, obtuse = 1 + a * t, 1 - o * t
    assert fc.face_end_weights(geo.pinion, +1, 0) == pytest.approx((obtuse, acute))
    assert fc.face_end_weights(geo.gear_, +1, 1) == pytest.approx((acute, obtuse))
    assert fc.face_end_weights(geo.pinion, -1, 0) == pytest.approx((acute, obtuse))
    assert fc.face_end_weights(geo.gear_, -1, 1) == pytest.approx((obtuse, acute))
    monkeypatch.setattr(fc, "FACE_ENDS_OVERRIDE", (0.0, 0.0))
    assert fc.face_end_weights(geo.pinion, +1, 0) == (1.0, 1.0)


def test_the_3d_reference_puts_the_softer_end_where_the_rule_does():
    """Against the shipped 3-D shapes (Study 14's 22 helical gears, right-hand pinions, in the model's slice order):
    the pinion's last slice (+b/2) deflects more than its first under a load uniform along the face, at every
    interior profile position, and the gear's the other way: the end face_end_weights makes softer. Spur teeth
    (not in the file) are symmetric, both ends 2–4 % stiffer than mid-face (docs/theory.md)."""
    doc = json.loads(SHAPES.read_text())
    assert len(doc["gears"]) == 22
    for ent in doc["gears"]:
        assert ent["hand_sign"] == 1
        pin, gear = (np.asarray(g["shape"])[1:-1] for g in ent["gears"])
        assert (pin[:, -1] > pin[:, 0]).all(), ent["id"]
        assert (gear[:, 0] > gear[:, -1]).all(), ent["id"]
        ent["asym"] = float(np.mean(pin[:, -1] - pin[:, 0]))
    # the asymmetry grows with the helix angle as the model's tan β does: the smallest at 30° is 2.15× the smallest
    # at 15° in this file (tan 30° / tan 15° = 2.15); 1.5× leaves a margin and still fails if the two were alike
    small = {b: min(e["asym"] for e in doc["gears"] if e["beta_deg"] == b) for b in (15.0, 30.0)}
    assert small[30.0] > 1.5 * small[15.0]


def test_fit_reproduces_the_shipped_block_and_beats_free_ends_on_the_held_out_half(load_study):
    """studies/fit_helical_ends.py on the shipped shapes: the fitted (a, o) are the data's, and on the held-out half
    the shape residual falls below 1/2.5 of the free ends' at each helix angle (measured 1/2.9 at 15°, 1/3.6 at 30°:
    the bound leaves a margin and fails for a fit that does not find the ends)."""
    fit = load_study("fit_helical_ends")
    res = fit.fit(json.loads(SHAPES.read_text()))
    a, o = fc.fitted_face_end_coefficients()
    # 2e-4: the fit rounds a and o to 4 decimals before it stores them
    assert res["a"] == pytest.approx(a, abs=2e-4) and res["o"] == pytest.approx(o, abs=2e-4)
    for beta, s in res["summary"]["held_out_half"]["by_beta"].items():
        assert s["fitted"]["rms"] < s["free_ends"]["rms"] / 2.5, beta


def test_elastic_helical_model_uses_the_ends_and_a_spur_model_does_not(monkeypatch):
    """The helical elastic spring matrices change with the face-end weights (the fitted ones against free ends); a
    spur model's are equal as floats."""
    def c_full(case, ends):
        monkeypatch.setattr(fc, "FACE_ENDS_OVERRIDE", ends)
        return ContactModel(case, ContactSettings(slices=6, face_coupling="elastic")).elastic_mesh_data(8).C_full

    fitted = fc.fitted_face_end_coefficients()
    assert not np.allclose(c_full("helical28x45", fitted), c_full("helical28x45", (0.0, 0.0)), rtol=1e-3, atol=0.0)
    assert np.array_equal(c_full("helical28x45", None), c_full("helical28x45", (0.0, 0.0)))  # shipped: free ends
    assert np.array_equal(c_full("kahraman1997", fitted), c_full("kahraman1997", (0.0, 0.0)))
