"""The body of a gear with a web (docs/theory.md#web-and-hub): a 2-D whole-gear model whose thickness
depends on the radius, and the web-aware pieces the FE models share (issue 17 item 1).

Model. Plane linear elasticity of the whole gear (every tooth on its generated outline, as
:mod:`gearmod.compliance.fe`), with a thickness field t(r): the face width b in the rim (r ≥ r_i, the
rim's inner radius ``bore_diameter_mm``/2) and the web's t_w below it, down to the hub radius r_hub
(``hub_diameter_mm``/2), which is clamped (the hub is taken as rigid: an assumption, the spec gives no
hub size). Per unit face width of the rim, the stiffness is ∫ (t(r)/b) σ(u):ε(v) dA and a line load
F/b along the tooth gives the same compliances [m²/N] as the solid disc's tables; for t_w = b the
model is the solid disc with its bore at r_hub, element for element (tests/validation/test_web.py).
The mesh has the circle r_i as an interior line (:func:`gearmod.compliance.fe_mesh.build_mesh` with
``web=True``), so each triangle is in the rim or the web and t is constant on it.

Used as the whole-gear table of ``--stiffness fe`` (:func:`gearmod.compliance.fe.fe_tables`) and of
the fe3d body term, through :func:`whole_gear_table` (a solid disc: the solid tables, unchanged).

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

import hashlib
import json

import numpy as np

from ..errors import GearmodInputError
from ..geometry import GearGeometry

WEB_VERSION = 1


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


def solve_point_loads_web(g: GearGeometry, p, t, clamped, load_xy, load_dir, probe_xy, probe_dir, *,
                          plane: str = "strain"):
    """:func:`gearmod.compliance.fe.solve_point_loads` of gear ``g`` (its material) with the thickness
    field of :func:`thickness_factor`: per unit face width of the rim [m per N/m]. A solid disc calls
    ``solve_point_loads`` itself (the same numbers bit for bit)."""
    from .fe import _inside, lame_plane, solve_point_loads

    mat = g.gear.material
    if not g.gear.has_web:
        return solve_point_loads(p, t, mat.youngs_modulus_Pa, mat.poisson_ratio, clamped, load_xy, load_dir,
                                 probe_xy, probe_dir, plane=plane)
    from scipy.sparse.linalg import splu
    from skfem import Basis, BilinearForm, ElementTriP2, ElementVector, MeshTri, asm
    from skfem.helpers import ddot, sym_grad, trace

    mesh = MeshTri(np.ascontiguousarray(p, dtype=float), np.ascontiguousarray(t, dtype=np.int64))
    basis = Basis(mesh, ElementVector(ElementTriP2()))
    load_dir, probe_dir = np.asarray(load_dir, dtype=float), np.asarray(probe_dir, dtype=float)
    load_xy = _inside(mesh, np.asarray(load_xy, dtype=float), load_dir)
    probe_xy = _inside(mesh, np.asarray(probe_xy, dtype=float), probe_dir)
    lam, mu = lame_plane(mat.youngs_modulus_Pa, mat.poisson_ratio, plane)
    h = np.repeat(thickness_factor(g, mesh.p, mesh.t)[:, None], basis.X.shape[1], axis=1)  # (n_tri, n_qp)

    @BilinearForm
    def elasticity(u, v, w):
        eu, ev = sym_grad(u), sym_grad(v)
        return w["h"] * (lam * trace(eu) * trace(ev) + 2.0 * mu * ddot(eu, ev))

    K = asm(elasticity, basis, h=h)
    D = basis.get_dofs(facets=mesh.facets_satisfying(clamped, boundaries_only=True)).all()
    I = basis.complement_dofs(D)
    nl, npr = len(load_xy), len(probe_xy)
    PL = basis.probes(load_xy.T).tocsr()
    B = (PL[:nl].T.multiply(load_dir[:, 0]) + PL[nl:].T.multiply(load_dir[:, 1])).tocsc()
    U = np.zeros((basis.N, nl))
    U[I] = splu(K[I][:, I].tocsc(), permc_spec="COLAMD").solve(np.asarray(B[I].todense()))
    PP = basis.probes(probe_xy.T).tocsr()
    out = (PP[:npr] @ U) * probe_dir[:, 0:1] + (PP[npr:] @ U) * probe_dir[:, 1:2]
    X = basis.doflocs[0]
    if max(np.abs(PL[:nl] @ X - load_xy[:, 0]).max(), np.abs(PP[:npr] @ X - probe_xy[:, 0]).max()) > 1e-9:
        raise RuntimeError("FE point outside the mesh")
    return out, {"n_nodes": int(mesh.p.shape[1]), "n_triangles": int(mesh.t.shape[1]), "n_dofs": int(basis.N)}


def build_web_gear_table(g: GearGeometry, st=None, *, n_roll: int | None = None, plane: str = "strain"):
    """The whole gear's 2-D influence table (:class:`gearmod.compliance.fe.GearFETable`, per unit face
    width [m²/N]) of a gear with a web: the loads, depths and measurements of
    :func:`gearmod.compliance.fe.build_gear_table`, on the mesh with the web (``build_mesh(web=True)``),
    the thickness field of :func:`thickness_factor` and the hub circle clamped (module docstring)."""
    import time

    from .analytical import tooth_compliance
    from .fe import FE_VERSION, N_ROLL, GearFETable, _rot, flank_points, roll_grid
    from .fe_mesh import FEMeshSettings, build_mesh

    if not g.gear.has_web:
        raise GearmodInputError("web_thickness_mm", "the web table is for a gear with a web")
    st = st or FEMeshSettings()
    t0 = time.perf_counter()
    p, t, minfo = build_mesh(g, st, web=True)
    eps = roll_grid(g, n_roll or N_ROLL)
    inset = 0.02 * minfo["h_load_m"]
    P, n = flank_points(g, eps, inset)
    tc = tooth_compliance(g, plane=plane)
    depth = np.interp(eps, tc.roll_rad, tc.half_thickness_m)
    Q = P + (depth - inset)[:, None] * n
    T = st.n_measured
    probes, dirs = [Q], [n]
    for k in range(-T, T + 1):
        if k:
            probes.append(_rot(P, k, g.z))
            dirs.append(_rot(n, k, g.z))
    rh = g.r_hub
    U, sinfo = solve_point_loads_web(g, p, t, lambda x: np.hypot(x[0], x[1]) < rh * (1.0 + 1e-3), P, n,
                                     np.vstack(probes), np.vstack(dirs), plane=plane)
    na = len(eps)
    cross = np.full((2 * T + 1, na, na), np.nan)
    row = na
    for k in range(-T, T + 1):
        if k:
            cross[T + k] = U[row: row + na].T
            row += na
    for k in range(1, T + 1):  # Betti, as fe.build_gear_table
        s = 0.5 * (cross[T + k] + cross[T - k].T)
        cross[T + k], cross[T - k] = s, s.T
    meta = {**minfo, **sinfo, "t_total_s": time.perf_counter() - t0, "mesh": st.key(), "plane": plane,
            "version": FE_VERSION, "web_version": WEB_VERSION, "web": web_key(g), "gear": g.name}
    return GearFETable(eps, np.diag(U[:na]).copy(), cross, depth, meta)


def whole_gear_table(g: GearGeometry, st=None, *, plane: str = "strain", build: bool = True):
    """The 2-D whole gear's table of any gear: :func:`gearmod.compliance.fe.gear_table` (shipped, cached,
    built: unchanged) for a solid disc; :func:`build_web_gear_table`, disk-cached in ``$GEARMOD_CACHE``
    (``fe_web_<key>.npz``, keyed by the solid table's key, the web's inputs and WEB_VERSION), with a web."""
    from .fe import N_ROLL, cache_dir, gear_table, load_table, save_table, table_key
    from .fe_mesh import FEMeshSettings

    if not g.gear.has_web:
        return gear_table(g, st, plane=plane, build=build)
    st = st or FEMeshSettings()
    blob = json.dumps({"solid": table_key(g, st, N_ROLL, plane), "web": web_key(g), "version": WEB_VERSION},
                      sort_keys=True)
    path = cache_dir() / f"fe_web_{hashlib.sha256(blob.encode()).hexdigest()[:20]}.npz"
    if path.exists():
        return load_table(path)
    if not build:
        raise FileNotFoundError(path.name)
    tab = build_web_gear_table(g, st, plane=plane)
    try:
        save_table(tab, path)
    except OSError:  # read-only cache: keep it in memory only
        pass
    return tab


def web_model_warnings(geo, stiffness: str) -> list[str]:
    """The ``model_warnings`` of a pair with a web (docs/cases.md#web-and-hub), one per webbed gear:
    ``analytical`` (and its oracle) ignores the web — its body is the solid disc down to
    ``bore_diameter_mm`` (the rim's inner diameter), clamped there, stiffer than the rim on its web; the
    2-D ``fe`` model has the web in its plane only (the thickness field of :func:`whole_gear_table`: no rim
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


__all__ = ["WEB_VERSION", "build_web_gear_table", "solve_point_loads_web", "thickness_factor", "web_key",
           "web_model_warnings", "whole_gear_table"]
