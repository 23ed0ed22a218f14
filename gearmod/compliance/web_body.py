"""The body of a gear with a web (docs/theory.md#web-and-hub): a 2-D whole-gear model whose thickness
depends on the radius, and the web-aware pieces the FE models share (issue 17 item 1).

Model. Plane linear elasticity of the whole gear (every tooth on its generated outline, as
:mod:`gearmod.compliance.fe`), with a thickness field t(r): the face width b in the rim (r ≥ r_i, the
rim's inner radius ``bore_diameter_mm``/2) and the web's t_w below it, down to the hub radius r_hub
(``hub_diameter_mm``/2), which is clamped (the hub is taken as rigid: an assumption, the spec gives no
hub size). Per unit face width of the rim, the stiffness is ∫ (t(r)/b) σ(u):ε(v) dA and a line load
F/b along the tooth gives the same compliances [m²/N] as the solid disc's tables; for t_w = b the
model is the solid disc with its bore at r_hub (only the mesh differs, by the interior circle;
tests/validation/test_web.py).
The mesh has the circle r_i as an interior line (:func:`gearmod.compliance.fe_mesh.build_mesh` with
``web=True``), so each triangle is in the rim or the web and t is constant on it. The tables are those of
:func:`gearmod.compliance.fe.gear_table` (the same loads, depths and measurements; its cache key adds
the web's inputs, :func:`web_key`), which builds them with :func:`thickness_factor` and
:func:`weighted_elasticity` when the gear has a web.

So ``--stiffness fe`` and the fe3d body term (:func:`gearmod.compliance.fe3d_pair.body_table`) both use
it; a solid disc's tables are unchanged, bit for bit.

What it misses (stated): a 2-D model with a thickness field is a plane model of a plate — it has the
web's in-plane (membrane) stiffness only. An offset web (``web_offset_mm`` ≠ 0) carries a tooth load
that is not in its mid-plane by bending out of its plane too, and any web lets the rim twist about
its circumferential axis (rim overhang bending along the face); neither is in the 2-D model. In
``--stiffness fe3d`` they are in the 3-D segment, which carries the web sector
(:mod:`gearmod.compliance.fe3d_mesh`); the 2-D model supplies only the whole-gear correction
(2-D whole − 2-D segment, :func:`gearmod.compliance.fe3d_pair.body_table`), both 2-D models with
the same thickness field, so the web is counted once. Plane strain or stress: the model's ``plane``
everywhere (assumption: a thin web is closer to plane stress, which would soften its membrane term
by at most 1 − ν² ≈ 9 %; with the same plane everywhere t_w = b is exactly the solid disc).
"""

from __future__ import annotations

import numpy as np

from ..geometry import GearGeometry


def web_key(g: GearGeometry) -> dict:
    """The web's inputs for cache keys: {} for a solid disc (its keys stay as they were)."""
    gr = g.gear
    if not gr.has_web:
        return {}
    return {"web_thickness_m": round(float(gr.web_thickness_m), 12),
            "web_offset_m": round(float(gr.web_offset_m or 0.0), 12),
            "hub_diameter_m": round(float(gr.hub_diameter_m), 12)}


def thickness_factor(g: GearGeometry, p: np.ndarray, t: np.ndarray) -> np.ndarray:
    """t(r)/b per triangle (n_tri,) of a 2-D mesh (p (2, N) [m], t (3, n)): 1 in the rim (centroid at
    r ≥ r_i), t_w/b in the web; all 1 for a solid disc."""
    n = t.shape[1]
    if not g.gear.has_web:
        return np.ones(n)
    c = p[:, t].mean(axis=1)
    return np.where(np.hypot(c[0], c[1]) < g.ri, g.gear.web_thickness_m / g.gear.face_width_m, 1.0)


def weighted_elasticity(basis, lam: float, mu: float, thickness: np.ndarray):
    """Stiffness matrix ∫ h (λ tr ε(u) tr ε(v) + 2μ ε(u):ε(v)) dA of a 2-D vector basis (scikit-fem) with the
    relative thickness ``thickness`` (n_tri,) constant on each triangle (module docstring); with h = 1 it is
    scikit-fem's ``linear_elasticity(λ, μ)``. λ, μ [Pa]: the plane Lamé constants
    (:func:`gearmod.compliance.fe.lame_plane`)."""
    from skfem import BilinearForm, asm
    from skfem.helpers import ddot, sym_grad, trace

    h = np.repeat(np.asarray(thickness, dtype=float)[:, None], basis.X.shape[1], axis=1)  # (n_tri, n_qp)

    @BilinearForm
    def elasticity(u, v, w):
        eu, ev = sym_grad(u), sym_grad(v)
        return w["h"] * (lam * trace(eu) * trace(ev) + 2.0 * mu * ddot(eu, ev))

    return asm(elasticity, basis, h=h)


def web_model_warnings(geo, stiffness: str) -> list[str]:
    """The ``model_warnings`` of a pair with a web (docs/cases.md#web-and-hub), one per webbed gear:
    ``analytical`` (and its oracle) ignores the web — its body is the solid disc down to
    ``bore_diameter_mm`` (the rim's inner diameter), clamped there, stiffer than the rim on its web; the
    2-D ``fe`` model has the web in its plane only (the thickness field of :func:`thickness_factor`: no rim
    overhang beside the web, no out-of-plane bending of an offset web); ``fe3d`` models both (none)."""
    if stiffness == "fe3d":
        return []
    out = []
    for which in ("pinion", "gear"):
        g = geo.gear(which).gear
        if not g.has_web:
            continue
        if stiffness == "fe":
            out.append(f"{which}: --stiffness fe has the web ({which}.web_thickness_mm) in its plane only (a 2-D "
                       "thickness field): no rim overhang beside the web and no out-of-plane bending of an offset "
                       "web, so k0 is high; --stiffness fe3d models both")
        else:
            out.append(f"{which}: the web ({which}.web_thickness_mm, hub_diameter_mm) is ignored by --stiffness "
                       f"{stiffness}: its body is the solid disc down to bore_diameter_mm "
                       f"({g.bore_diameter_m * 1e3:g} mm, the rim's inner diameter), clamped there, so k0 is high "
                       "and the PPTE may be off; --stiffness fe3d models the web")
    return out


__all__ = ["thickness_factor", "web_key", "web_model_warnings", "weighted_elasticity"]
