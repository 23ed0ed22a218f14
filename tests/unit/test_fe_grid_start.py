"""The FE tables' grid start on thin rims (gearmod.compliance.fe.grid_start; issue 17 population).

Population gear g49 of docs/REPRODUCTION.md Study 14 (β = 30°, z = 35, x = 0.5, h_f = 1.25 m, rim
s_R = 1.2 m): at the default grid start the reference point Q = P + d n (d the half-thickness) lies in
the bore, and ``--stiffness fe3d`` refused the gear (FEPointOutside). The rule raises the start until
Q lies in the rim by 10 % of d, below the start of active profile, and leaves every other gear as it was.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest


def _thin_rim_helical():
    """g49 of studies/s14_fe3d_population.py (its spur_pair rule, written out)."""
    from gearmod.spec import load_case

    pair = load_case("kahraman1997")
    g0 = pair.pinion
    m, z, x, hf, sR, beta, alpha = g0.module_m, 35, 0.5, 1.25, 1.2, math.radians(30.0), math.radians(20.0)
    mt = m / math.cos(beta)
    df, da = mt * z + 2 * m * (x - hf), mt * z + 2 * m * (1 + x)
    g = dataclasses.replace(g0, teeth=z, tip_diameter_m=da, root_diameter_m=df,
                            thickness_m=m * (math.pi / 2 + 2 * x * math.tan(alpha)) - 10e-6,
                            bore_diameter_m=df - 2 * sR * m, face_width_m=6 * m, addendum_modification_m=None)
    at = math.atan(math.tan(alpha) / math.cos(beta))
    target = math.tan(at) - at + 2 * math.tan(alpha) * x / z
    lo, hi = 0.1, 1.2
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if math.tan(mid) - mid < target else (lo, mid)
    a_w = mt * z * math.cos(at) / math.cos(0.5 * (lo + hi))
    return dataclasses.replace(pair, pinion=g, gear=g, centre_distance_m=a_w, helix_angle_rad=beta,
                               pinion_hand="right")


def test_thin_rim_grid_start_is_raised_until_the_reference_point_lies_in_the_rim():
    from gearmod.compliance import fe
    from gearmod.geometry import pair_geometry

    geo = pair_geometry(_thin_rim_helical())
    g = geo.pinion
    e_rf = float(g.roll(g.rf))
    default = max(0.7 * g.roll_form_rad, e_rf + 0.1 * (g.roll_form_rad - e_rf))
    r0, _ = fe._reference_radius(g, np.array([default]))
    assert r0[0] < g.ri  # the reason: at the default start the reference point is in the bore
    lo, raised = fe.grid_start(g)
    assert raised and default < lo < geo.rho_sap1 / g.rb  # raised, still below the active profile
    r, d = fe._reference_radius(g, np.array([lo]))
    assert r[0] >= g.ri + fe.RIM_MARGIN_OF_DEPTH * d[0] - 1e-7  # in the rim by the margin
    r_below, d_below = fe._reference_radius(g, np.array([lo - 2e-3]))
    assert r_below[0] < g.ri + fe.RIM_MARGIN_OF_DEPTH * d_below[0]  # the lowest such start (to the sample step)
    assert fe.roll_grid(g, 3)[0] == lo
    # below the raised start the flank points are held at it (a helical cell's quadrature points)
    P, n = fe.flank_points(g, np.array([lo - 0.01, lo]), 0.0)
    assert np.allclose(P[0], P[1]) and np.allclose(n[0], n[1])


@pytest.mark.parametrize("case", ["kahraman1997", "helical28x45", "tractor28x43"])
def test_gears_meeting_the_rule_are_unchanged(case):
    from gearmod.compliance import fe
    from gearmod.geometry import pair_geometry
    from gearmod.spec import load_case

    geo = pair_geometry(load_case(case))
    for g in (geo.pinion, geo.gear_):
        lo, raised = fe.grid_start(g)
        assert not raised
        eps = np.linspace(lo - 0.05, g.tip_round["tangency_roll"], 17)
        for a, b in zip(fe.flank_points(g, eps, 1e-5), fe._flank_points_raw(g, eps, 1e-5), strict=True):
            assert np.array_equal(a, b)


def test_thin_rim_helical_fe3d_table_builds_coarse(tmp_path, monkeypatch):
    """The coarse 3-D table of the gear (one gear, 2 face cells) builds: every point in the body."""
    pytest.importorskip("skfem")
    pytest.importorskip("gmsh")
    from gearmod.compliance import fe3d
    from gearmod.compliance.fe3d_mesh import SegmentMeshSettings, gear_hand_sign
    from gearmod.geometry import pair_geometry

    monkeypatch.setenv("GEARMOD_CACHE", str(tmp_path))
    geo = pair_geometry(_thin_rim_helical())
    st = SegmentMeshSettings(h_load=0.6, h_flank=1.0, h_body=2.0, n_layers=2)
    tab = fe3d.influence(geo.pinion, geo.contact_width_m, st, contact_ratio=geo.total_contact_ratio, n_face=2,
                         n_profile=3, n_quad=6, order=2, hand=gear_hand_sign(geo, "pinion"))
    assert tab.roll_rad[0] == fe3d.roll_grid(geo.pinion, 3)[0]
    assert np.all(np.isfinite(tab.self_q)) and np.all(np.einsum("ajaj->aj", tab.self_q) > 0)
