"""Tip-edge geometry and contact of a chamfered tip edge (docs/theory.md#tip-edge).

A gear's tip edge is a *round* (radius r_t, tangent to the flank and the tip circle: the
geometry in :attr:`gearmod.geometry.GearGeometry.tip_round` and the exact corner-gap formula in
:func:`gearmod.contact._corner_gaps`) or a *chamfer*: a straight cut of length ℓ
(``chamfer_leg_mm``, measured along the cut between its two sharp corners) leaving the involute at
the point F at the angle θ (``chamfer_angle_deg``) to the involute's tangent there and ending on
the tip circle at T; each of its two corners is rounded with the radius r_c
(``chamfer_corner_radius_mm``; default 0.05·m, an assumption: a sharp corner has no Hertz
solution). The edge is thus, from the flank: corner arc 1 (tangent to the involute and the cut),
the flat, corner arc 2 (tangent to the cut and the tip circle), then the tip land.

Tooth frame (right flank): y along the tooth centreline, a point at radius R and polar half-angle
ψ; the involute flank has ψ_f(R) = ψ_b − inv α(R), tangent t = (sin ψ − tan α cos ψ,
cos ψ + tan α sin ψ)/|·| (from dψ_f/dR = −tan α / R), inward normal n = rot₉₀(t).

Contact. Every point P of a tooth lies on one involute of the *mating* gear's base circle,
γ(P) = χ_P − inv α(P) (χ the polar angle about the mating centre); involutes of one base circle
are r_b Δγ apart along their common normal, so the kinematic gap of the edge to the mating flank
γ_f is r_b (γ_f − max_P γ(P)), the maximum over the edge's points — exactly the round's formula
when the edge is a circle (max over the circle of γ = γ(centre) + r_t / r_b). Here the maximum is
taken over the edge sampled at :data:`N_EDGE` points per piece and refined by a parabola through
the best sample and its neighbours (sampling error below 1e-10 m for the built-in sizes: the
error of a sampled maximum is ~ r Δφ²/8 on an arc of radius r at spacing Δφ).

Curvature for Hertz: the edge's curvature jumps (involute → r_c → flat (0) → r_c → tip circle);
a Hertz contact straddles a jump over its width, so the curvature used is the mean over the arc
length s* ± a_ref around the contact point, κ̄ = (φ(s*+a) − φ(s*−a)) / 2a with φ the tangent
angle along the profile (the involute before the edge linearised, φ = s/(r_b ε_t)); a_ref is
the contact model's reference Hertz half-width. A round keeps its own (smoothstep) blend.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from .errors import GearmodInputError

N_EDGE = 200  # samples per piece of a chamfered edge (arc 1, flat, arc 2)
DEFAULT_CORNER_MODULES = 0.05  # assumption: corner radius of a chamfer's two corners, 0.05 module


def _inv(a):
    return np.tan(a) - a


def _flank(g, eps):
    """Point (x, y), outward tangent and inward normal of the right involute flank at roll ε."""
    R = g.rb * math.sqrt(1.0 + eps * eps)
    psi = float(g.half_angle(R))
    ta = eps  # tan α(R) = ε
    p = np.array([R * math.sin(psi), R * math.cos(psi)])
    t = np.array([math.sin(psi) - ta * math.cos(psi), math.cos(psi) + ta * math.sin(psi)])
    t /= np.hypot(*t)
    return p, t, np.array([-t[1], t[0]])


def _rot(v, a):
    c, s = math.cos(a), math.sin(a)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def chamfer_geometry(g) -> dict:
    """Geometry of a chamfered tip edge of ``g`` (a :class:`~gearmod.geometry.GearGeometry`).

    Returns the keys of :attr:`GearGeometry.tip_round` for corner 1 (``radius`` r_c,
    ``centre_radius``, ``centre_angle``, ``tangency_roll`` ε_t of the involute's end,
    ``tangency_radius``), and ``kind`` "chamfer", ``F``/``T`` the sharp corners (x, y) [m],
    ``flat_length`` [m], ``edge`` {points (K, 2), s (K,) arc length from the involute's end,
    phi (K,) tangent angle turned since it, kappa (K,)}.
    """
    gear, name = g.gear, g.name
    leg, th, rc = gear.chamfer_leg_m, gear.chamfer_angle_rad, gear.chamfer_corner_m
    e_tip, e_form = g.roll_tip_rad, g.roll_form_rad

    def excess(eF):
        p, t, _ = _flank(g, eF)
        return float(np.hypot(*(p + leg * _rot(t, th)))) - g.ra

    if excess(e_form) >= 0.0:
        raise GearmodInputError(f"{name}.chamfer_leg_mm", "the chamfer reaches below the form circle")
    eF = brentq(excess, e_form, e_tip, xtol=1e-15, rtol=1e-15)
    F, tF, _ = _flank(g, eF)
    d = _rot(tF, th)
    m = np.array([-d[1], d[0]])  # inward normal of the cut
    T = F + leg * d
    if math.atan2(T[0], T[1]) <= 0.0:
        raise GearmodInputError(f"{name}.chamfer_leg_mm", "the chamfer does not fit on the tip land")

    # corner 1: centre rc inside the flank (on the parallel involute) and rc inside the cut
    def c1_excess(e):
        p, _, n = _flank(g, e)
        return float((p + rc * n - F) @ m) - rc

    lo = eF
    step = max(rc / (g.rb * max(eF, 1e-3)), 1e-9)
    while c1_excess(lo) < 0.0:
        lo -= step
        step *= 1.6
        if lo <= e_form:
            raise GearmodInputError(f"{name}.chamfer_corner_radius_mm", "corner 1 reaches below the form circle")
    et = brentq(c1_excess, lo, eF, xtol=1e-15, rtol=1e-15)
    P1, _, n1 = _flank(g, et)
    C1 = P1 + rc * n1
    Q1 = C1 - rc * m  # corner 1 meets the cut
    # corner 2: centre rc inside the cut, at radius ra - rc
    base = F + rc * m
    b, c = float(base @ d), float(base @ base) - (g.ra - rc) ** 2
    disc = b * b - c
    if disc <= 0:
        raise GearmodInputError(f"{name}.chamfer_corner_radius_mm", "corner 2 does not fit")
    lam2 = -b + math.sqrt(disc)
    C2 = base + lam2 * d
    Q2 = C2 - rc * m  # corner 2 meets the cut
    Q3 = C2 * g.ra / float(np.hypot(*C2))  # corner 2 meets the tip circle
    lam1 = float((Q1 - F) @ d)
    lam2c = float((Q2 - F) @ d)
    if lam2c <= lam1:
        raise GearmodInputError(f"{name}.chamfer_corner_radius_mm",
                                f"{rc * 1e3:g} mm leaves no flat on a {leg * 1e3:g} mm chamfer")
    if math.atan2(Q3[0], Q3[1]) <= 0.0:
        raise GearmodInputError(f"{name}.chamfer_leg_mm", "the rounded chamfer does not fit on the tip land")

    def arc(C, A, B):
        a0 = math.atan2(*(A - C)[::-1])
        a1 = math.atan2(*(B - C)[::-1])
        da = (a1 - a0 + math.pi) % (2 * math.pi) - math.pi  # the short way (convex edge: CCW)
        ang = a0 + da * np.linspace(0.0, 1.0, N_EDGE)
        return C + rc * np.column_stack([np.cos(ang), np.sin(ang)]), abs(da)

    pts1, turn1 = arc(C1, P1, Q1)
    flat = Q1 + np.linspace(0.0, 1.0, N_EDGE)[:, None] * (Q2 - Q1)
    pts2, turn2 = arc(C2, Q2, Q3)
    u = np.linspace(0.0, 1.0, N_EDGE)
    fl = float(np.hypot(*(Q2 - Q1)))
    s = np.concatenate([u * rc * turn1, rc * turn1 + u * fl, rc * turn1 + fl + u * rc * turn2])
    phi = np.concatenate([u * turn1, np.full(N_EDGE, turn1), turn1 + u * turn2])
    kappa = np.concatenate([np.full(N_EDGE, 1 / rc), np.zeros(N_EDGE), np.full(N_EDGE, 1 / rc)])
    points = np.vstack([pts1, flat, pts2])
    Rc = float(np.hypot(*C1))
    return {
        "kind": "chamfer",
        "radius": rc,
        "centre_radius": Rc,
        "centre_angle": math.atan2(C1[0], C1[1]),
        "tangency_roll": et,
        "tangency_radius": float(np.hypot(*P1)),
        "F": F, "T": T, "flat_length": fl, "corner_turns": (turn1, turn2),
        "edge": {"points": points, "s": s, "phi": phi, "kappa": kappa},
    }


def _edge_polar(g, edge):
    """(R, δ) of the edge points: radius and angular depth inside the flank, δ = ψ_f(R) − ψ."""
    pts = edge["points"]
    R = np.hypot(pts[:, 0], pts[:, 1])
    return R, np.asarray(g.half_angle(R)) - np.arctan2(pts[:, 0], pts[:, 1])


def _refine(vals, k):
    """Parabolic refinement of the minimum of sampled ``vals`` (rows) at sample k: (value, offset in samples)."""
    n = vals.shape[1]
    kk = np.clip(k, 1, n - 2)
    r = np.arange(len(k))
    y0, y1, y2 = vals[r, kk - 1], vals[r, kk], vals[r, kk + 1]
    den = y0 - 2 * y1 + y2
    with np.errstate(divide="ignore", invalid="ignore"):
        off = np.where(den > 0, 0.5 * (y0 - y2) / den, 0.0)
    off = np.clip(off, -0.5, 0.5)
    interior = (k >= 1) & (k <= n - 2)
    off = np.where(interior, off, 0.0)
    val = np.where(interior, y1 - 0.25 * (y0 - y2) * off, vals[r, k])
    return val, kk + off * interior + (k - kk) * ~interior


def edge_contact(geo, rho1, side: str, chunk: int = 4096):
    """Kinematic gap of a chamfered edge to the mating flank for slots at pinion roll distances ρ1.

    ``side`` "approach" (the gear's edge against the pinion flank) or "recess" (the pinion's edge
    against the gear flank). Returns (gap [m], mating flank roll at the touch point [rad],
    arc-length position s* of the touch point on the edge [m]), each shaped like ρ1.
    """
    p, g = geo.pinion, geo.gear_
    aw, L, a = geo.alpha_w, geo.loa_length_m, geo.a
    rho1 = np.asarray(rho1, dtype=float)
    flat = rho1.ravel()
    own, mate = (g, p) if side == "approach" else (p, g)
    tr = own.tip_round
    R, dl = _edge_polar(own, tr["edge"])
    invR = _inv(np.arccos(own.rb / R))
    s_edge = tr["edge"]["s"]
    gap = np.empty_like(flat)
    roll = np.empty_like(flat)
    sstar = np.empty_like(flat)
    for i0 in range(0, len(flat), chunk):
        r1 = flat[i0:i0 + chunk, None]
        g1 = aw - r1 / p.rb
        g2 = math.pi + aw - (L - r1) / g.rb
        if side == "approach":
            chi = g2 + invR[None, :] + dl[None, :]
            x, y = a + R * np.cos(chi), R * np.sin(chi)
            Rm = np.hypot(x, y)
            v = np.sqrt(np.maximum((Rm / mate.rb) ** 2 - 1.0, 0.0))
            gam = np.arctan2(y, x) - (v - np.arctan(v))
            vals = mate.rb * (g1 - gam)
        else:
            chi = g1 + invR[None, :] + dl[None, :]
            x, y = R * np.cos(chi) - a, R * np.sin(chi)
            Rm = np.hypot(x, y)
            v = np.sqrt(np.maximum((Rm / mate.rb) ** 2 - 1.0, 0.0))
            gam = math.pi + np.arctan2(-y, -x) - (v - np.arctan(v))
            vals = mate.rb * (g2 - gam)
        k = np.argmin(vals, axis=1)
        val, pos = _refine(vals, k)
        rr = np.arange(len(k))
        gap[i0:i0 + chunk] = val
        roll[i0:i0 + chunk] = v[rr, k] - val / mate.rb
        sstar[i0:i0 + chunk] = np.interp(pos, np.arange(len(s_edge)), s_edge)
    return gap.reshape(rho1.shape), roll.reshape(rho1.shape), sstar.reshape(rho1.shape)


def tangent_angle(gg, s):
    """Tangent angle φ(s) [rad] turned along the profile of ``gg`` since the involute's end (s = 0)."""
    tr = gg.tip_round
    e = tr["edge"]
    s = np.asarray(s, dtype=float)
    s_end = e["s"][-1]
    inside = np.interp(s, e["s"], e["phi"])
    before = s / (gg.rb * tr["tangency_roll"])
    after = e["phi"][-1] + (s - s_end) / gg.ra
    return np.where(s < 0.0, before, np.where(s > s_end, after, inside))


def mean_curvature(gg, s, a_ref: float):
    """Mean curvature [1/m] of the profile of ``gg`` over the arc length s ± a_ref (module docstring)."""
    return (tangent_angle(gg, np.asarray(s) + a_ref) - tangent_angle(gg, np.asarray(s) - a_ref)) / (2.0 * a_ref)


def involute_arc_position(gg, roll):
    """Arc-length position s ≤ 0 [m] of the involute point at roll ε relative to its end ε_t: −r_b (ε_t² − ε²)/2."""
    et = gg.tip_round["tangency_roll"]
    return -0.5 * gg.rb * (et * et - np.asarray(roll) ** 2)


def edge_outline(gg) -> np.ndarray:
    """The chamfered edge's points (x, y) in the tooth frame, from the involute's end to the tip circle."""
    return gg.tip_round["edge"]["points"]


def chamfer_radii(geo, rho1, roll1, roll2, appr, rec, a_ref, R1, R2):
    """Curvature radii [m] of the contact model with a chamfered edge: 1/κ̄ (module docstring) of each
    chamfered gear wherever its contact lies within a_ref of the involute's end or beyond it."""
    out = []
    for gg, roll, corner, side, R in ((geo.pinion, roll1, rec, "recess", R1), (geo.gear_, roll2, appr, "approach", R2)):
        if gg.tip_round.get("kind") != "chamfer":
            out.append(R)
            continue
        s = involute_arc_position(gg, np.minimum(roll, gg.tip_round["tangency_roll"]))
        if corner.any():
            s = np.where(corner, edge_contact(geo, rho1, side)[2], s)
        kap = mean_curvature(gg, s, a_ref)
        out.append(np.where(s > -a_ref, 1.0 / np.maximum(kap, 1e-9), R))
    return out[0], out[1]
