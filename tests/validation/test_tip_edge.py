"""Tip-edge geometry and contact (issue 15) against closed forms computed independently.

- the kinematic gap of a round (gearmod.contact._corner_gaps) equals the Euclidean distance from
  the round's centre to the mating involute minus its radius, the distance found by scipy
  minimisation over the involute's roll parameter (parallel involutes of one base circle are
  r_b Δγ apart along their common normal, so both are the same number; tolerance 1e-9 m: the
  minimiser's xatol on the roll, times the flank's r_b, is ~1e-12 m);
- the gap of a chamfered edge (gearmod.tip_edge.edge_contact) equals the minimum distance between
  the edge (two exact circle arcs and the exact segment, placed in the world frame by a rigid
  rotation, an independent construction) and the mating involute, by scipy minimisation over
  both curve parameters (tolerance 2e-8 m: the parabolic refinement of a 200-sample edge,
  error ~ r Δφ²/8 ≈ 1e-10 m on an arc, plus the 2-D minimiser's tolerance);
- corner 1 of a chamfer lies on the parallel involute r_c inside the flank (ψ_C = ψ_f(R_C) −
  r_c/r_b), and it turns the tangent by θ + (ε_F − ε_t) (the involute's tangent turns by dε);
- the Hertz pressure factor is the line-contact result p0 = sqrt(F E*/(π L R)) for a cylinder on a
  plane (half-width b = sqrt(4 F R/(π L E*)), p0 = 2F/(π b L): the standard Hertz line contact,
  labelled here, not quoted);
- the nominal/edge pressure split: the maximum of the two parts is the kernel's maximum.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib

import numpy as np
import pytest
from scipy.optimize import minimize, minimize_scalar

from gearmod.compliance.analytical import hertz_pressure_factor
from gearmod.contact import ContactModel, ContactSettings, _corner_gaps
from gearmod.errors import GearmodInputError
from gearmod.spec import case_to_toml, load_case, parse_case
from gearmod.tip_edge import edge_contact

PAIR = load_case("tractor28x43")


def _chamfer(pair, leg_mm=0.5, angle_deg=30.0, corner_mm=None, which=("pinion", "gear")):
    kw = {}
    for w in which:
        g = getattr(pair, w)
        kw[w] = dataclasses.replace(g, tip_edge="chamfer", chamfer_leg_m=leg_mm / 1000.0,
                                    chamfer_angle_rad=math.radians(angle_deg),
                                    chamfer_corner_radius_m=None if corner_mm is None else corner_mm / 1000.0)
    return dataclasses.replace(pair, **kw)


def _involute(gg, gamma, eps):
    """World point of the involute of family γ of gear ``gg`` at roll ε (centre at the origin)."""
    R = gg.rb * math.sqrt(1 + eps * eps)
    chi = gamma + eps - math.atan(eps)
    return np.array([R * math.cos(chi), R * math.sin(chi)])


def _families(geo, rho1):
    g1 = geo.alpha_w - rho1 / geo.pinion.rb
    g2 = math.pi + geo.alpha_w - (geo.loa_length_m - rho1) / geo.gear_.rb
    return g1, g2


def _dist_to_involute(Q, gg, gamma, centre, eps_guess):
    def f(e):
        return float(np.hypot(*(centre + _involute(gg, gamma, e) - Q)))
    r = minimize_scalar(f, bounds=(max(eps_guess - 0.3, 0.0), eps_guess + 0.3), method="bounded",
                        options={"xatol": 1e-13})
    return r.fun, r.x


@pytest.mark.parametrize("past_mm", [0.05, 0.3, 1.0, 2.0])
def test_round_gap_is_the_circle_involute_distance(past_mm):
    geo = ContactModel(PAIR).geo
    p, g = geo.pinion, geo.gear_
    # approach: a slot whose nominal point lies past_mm before the SAP (gear tip round in contact)
    rho1 = np.array([geo.rho_sap1 - past_mm * 1e-3])
    ga, r1t, _, _ = _corner_gaps(geo, rho1)
    g1, g2 = _families(geo, rho1[0])
    tr = g.tip_round
    # the round's centre in the world: rigid rotation of its tooth-frame position (x, y) = Rc (sin ψc, cos ψc)
    beta = g2 + g.psi_base - math.pi / 2
    c = tr["centre_radius"] * np.array([math.sin(tr["centre_angle"]), math.cos(tr["centre_angle"])])
    C = np.array([geo.a, 0.0]) + np.array([[math.cos(beta), -math.sin(beta)], [math.sin(beta), math.cos(beta)]]) @ c
    d, e = _dist_to_involute(C, p, g1, np.zeros(2), float(r1t[0]))
    assert abs((d - tr["radius"]) - ga[0]) < 1e-9
    assert abs(e - r1t[0]) < 1e-5  # the touch roll: where the distance is attained


def _rot(beta):
    return np.array([[math.cos(beta), -math.sin(beta)], [math.sin(beta), math.cos(beta)]])


def _edge_pieces(gg):
    """Exact pieces of a chamfered edge in the tooth frame: [(kind, data)] arcs (C, r, a0, a1), segment (A, B)."""
    tr = gg.tip_round
    pts = tr["edge"]["points"]
    n = len(pts) // 3
    rc = tr["radius"]
    pieces = []
    for k in (0, 2):
        arc = pts[k * n:(k + 1) * n]
        # the centre: rc inside the arc's chord midpoint normal (fit exactly from three points)
        A, B, Cp = arc[0], arc[n // 2], arc[-1]
        ax, ay, bx, by, cx, cy = *A, *B, *Cp
        dd = 2 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by))
        ux = ((ax**2 + ay**2) * (by - cy) + (bx**2 + by**2) * (cy - ay) + (cx**2 + cy**2) * (ay - by)) / dd
        uy = ((ax**2 + ay**2) * (cx - bx) + (bx**2 + by**2) * (ax - cx) + (cx**2 + cy**2) * (bx - ax)) / dd
        centre = np.array([ux, uy])
        assert abs(np.hypot(*(A - centre)) - rc) < 1e-12
        a0, a1 = (math.atan2(*(q - centre)[::-1]) for q in (A, Cp))
        pieces.append(("arc", (centre, rc, a0, a1)))
    pieces.insert(1, ("seg", (pts[n], pts[2 * n - 1])))
    return pieces


@pytest.mark.parametrize("side, past_mm", [("approach", 0.1), ("approach", 0.6), ("approach", 1.5),
                                           ("recess", 0.1), ("recess", 0.8)])
def test_chamfer_gap_is_the_edge_involute_distance(side, past_mm):
    pc = _chamfer(PAIR, leg_mm=0.6, angle_deg=30.0)
    geo = ContactModel(pc).geo
    p, g = geo.pinion, geo.gear_
    rho1 = geo.rho_sap1 - past_mm * 1e-3 if side == "approach" else geo.rho_tip1 + past_mm * 1e-3
    gap, roll, _ = edge_contact(geo, np.array([rho1]), side)
    g1, g2 = _families(geo, rho1)
    own, mate, g_own, g_mate = (g, p, g2, g1) if side == "approach" else (p, g, g1, g2)
    origin_own = np.array([geo.a, 0.0]) if side == "approach" else np.zeros(2)
    origin_mate = np.zeros(2) if side == "approach" else np.array([geo.a, 0.0])
    Rw = _rot(g_own + own.psi_base - math.pi / 2)

    def edge_point(kind, data, t):
        if kind == "arc":
            c, r, a0, a1 = data
            da = (a1 - a0 + math.pi) % (2 * math.pi) - math.pi
            a = a0 + da * t
            q = c + r * np.array([math.cos(a), math.sin(a)])
        else:
            A, B = data
            q = A + t * (B - A)
        return origin_own + Rw @ q

    best = math.inf
    for kind, data in _edge_pieces(own):
        def f(z, kind=kind, data=data):
            t, e = z
            return float(np.hypot(*(edge_point(kind, data, t) - origin_mate - _involute(mate, g_mate, e))))
        for t0 in (0.1, 0.5, 0.9):
            r = minimize(f, x0=[t0, float(roll[0])], bounds=[(0.0, 1.0), (max(roll[0] - 0.3, 0.0), roll[0] + 0.3)],
                         method="L-BFGS-B", options={"ftol": 1e-16, "gtol": 1e-14, "maxiter": 2000})
            best = min(best, r.fun)
    assert gap[0] > 0
    assert abs(best - gap[0]) < 2e-8, (best, gap[0])


def test_chamfer_corner_on_the_parallel_involute_and_its_turn():
    geo = ContactModel(_chamfer(PAIR, leg_mm=0.6, angle_deg=25.0, corner_mm=0.2)).geo
    for gg in (geo.pinion, geo.gear_):
        tr = gg.tip_round
        assert tr["centre_angle"] == pytest.approx(float(gg.half_angle(tr["centre_radius"])) - tr["radius"] / gg.rb,
                                                   abs=1e-12)
        F = tr["F"]
        eF = gg.roll(np.hypot(*F))
        assert tr["corner_turns"][0] == pytest.approx(math.radians(25.0) + (eF - tr["tangency_roll"]), abs=1e-9)
        assert tr["flat_length"] < 0.6e-3


def test_hertz_factor_is_the_line_contact_closed_form():
    E, nu, L, R, F = 206e9, 0.3, 0.01, 0.02, 5000.0
    Es = 1.0 / (2 * (1 - nu**2) / E)
    b = math.sqrt(4 * F * R / (math.pi * L * Es))
    p0 = 2 * F / (math.pi * b * L)
    assert float(hertz_pressure_factor(R, E, nu, E, nu, L)) * math.sqrt(F) == pytest.approx(p0, rel=1e-12)


def test_chamfer_runs_no_nan_and_round_unchanged():
    pc = _chamfer(PAIR)
    st = ContactSettings(samples=30)
    m, m0 = ContactModel(pc, st), ContactModel(PAIR, st)
    rows, kinds = m.rows_of(PAIR.baseline)
    r, r0 = m.evaluate_rows(rows, kinds), m0.evaluate_rows(rows, kinds)
    assert r.status[0] == 0 and np.isfinite(r.ppte_m[0]) and r.extended_load_fraction[0] > 0
    # a chamfer's flat meets the flank with the flank's own curvature: a lower corner pressure than a round
    assert r.max_pressure_Pa[0] < r0.max_pressure_Pa[0]
    # the round's mesh data do not see the chamfer code
    md = m0.mesh_data(30)
    assert "kind" not in m0.geo.gear_.tip_round and md.pfac.shape == m.mesh_data(30).pfac.shape


def test_chamfer_spec_round_trip_and_errors():
    pc = _chamfer(PAIR, corner_mm=0.12)
    back = parse_case(tomllib.loads(case_to_toml(pc)))
    assert back.pinion == pc.pinion and back.gear == pc.gear
    with pytest.raises(GearmodInputError, match="chamfer_angle"):
        dataclasses.replace(PAIR.pinion, tip_edge="chamfer", chamfer_leg_m=5e-4)
    with pytest.raises(GearmodInputError, match="chamfer"):
        dataclasses.replace(PAIR.pinion, chamfer_leg_m=5e-4)
    with pytest.raises(GearmodInputError, match="tip_edge"):
        dataclasses.replace(PAIR.pinion, tip_edge="bevel")
    with pytest.raises(GearmodInputError, match="chamfer_leg"):
        _ = ContactModel(_chamfer(PAIR, leg_mm=8.0)).geo.pinion.tip_round


def test_pressure_split_and_rating():
    from gearmod.pressures import pressure_split, pressure_summary
    from gearmod.spec_types import Rating

    m = ContactModel(PAIR, ContactSettings(samples=30))
    rows, kinds = m.rows_of(PAIR.baseline)
    s = pressure_split(m, rows, kinds)
    full = m.evaluate_rows(rows, kinds).max_pressure_Pa[0]
    assert max(s["nominal_max_pressure_Pa"][0], s["edge_max_pressure_Pa"][0]) == pytest.approx(full, rel=1e-12)
    assert 0 < s["nominal_max_pressure_Pa"][0] < s["edge_max_pressure_Pa"][0]
    rated = dataclasses.replace(PAIR, rating=Rating(sigma_Hlim_Pa=1500e6, K_A=1.25, Z_NT=1.1, S_Hmin=1.0))
    mr = ContactModel(rated, ContactSettings(samples=30))
    d = pressure_summary(mr, PAIR.baseline)
    assert d["sigma_HP_MPa"] == pytest.approx(1650.0)
    # at T·K_A the nominal-path pressure is higher than at T (p0 ~ sqrt(load))
    assert d["sigma_H_max_MPa"] > d["nominal_path_max_MPa"]
    assert d["sigma_H_ok"] == (d["sigma_H_max_MPa"] <= 1650.0)
    back = parse_case(tomllib.loads(case_to_toml(rated)))
    assert back.rating == rated.rating


def test_chamfer_in_scatter_sensitivity_and_summary():
    """The edge quantity of a chamfer is its leg; FE compliance of a chamfer is refused, not wrong."""
    from gearmod.analysis import geometry_summary
    from gearmod.scatter import make_draws, parse_scatter, variant_pair
    from gearmod.sensitivity import sensitivity

    pc = _chamfer(PAIR, leg_mm=0.5)
    d = make_draws(parse_scatter("edge=0.4:0.6mm"), 4, 1)
    legs = [variant_pair(pc, d, v)[0].gear.chamfer_leg_m for v in range(4)]
    assert all(0.4e-3 <= x <= 0.6e-3 for x in legs) and len(set(legs)) == 4
    m = ContactModel(pc, ContactSettings(samples=15, slices=1))
    s = sensitivity(pc, PAIR.baseline, model=m)
    assert s["gear.tip_edge"]["nominal"] == pytest.approx(0.5)
    g = geometry_summary(pc)["gears"]["gear"]
    assert g["tip_edge"] == "chamfer" and g["chamfer_leg_mm"] == pytest.approx(0.5) and g["tip_round_radius_mm"] is None
    with pytest.raises(GearmodInputError) as e:
        ContactModel(pc, ContactSettings(samples=15, stiffness="fe")).kernel_inputs()
    assert e.value.field == "--stiffness"
