"""Finite-element reference compliances of a spur pair (docs/theory.md#finite-element-reference; issue 4).

Model
-----
Each gear is a plane-strain (default; plane stress optional) linear-elastic body on its
real generated shape — the *whole* gear, all teeth, bore circle clamped
(:mod:`gearmod.compliance.fe_mesh`), meshed by gmsh, assembled and solved by scikit-fem
with quadratic vector elements (``ElementVector(ElementTriP2())``), unit thickness, so
every compliance is per unit face width [m²/N].

Influence coefficients (per gear). A unit normal load (along the inward flank normal,
which on the involute is the line of action) is applied at the point P(ε_a) of the
loaded flank of tooth 0, for ε_a on a roll-angle grid covering the flank from 70 % of
the form roll angle (the mate's tip-corner contacts reach below the form point; there
the point lies on the fillet at the radius r_b sqrt(1 + ε²)) to the tip-round
tangency; on thin rims the grid starts no lower than where the reference point below lies in the rim
(:func:`grid_start`). Measured:

- self term g₀(ε) = n(ε)·u(Q(ε)) at the *reference point* Q = P + d n, a depth d inside
  the flank along the inward normal, with d = h(ε) the tooth half-thickness at the
  contact point — the same depth h_i that the kernel's Weber term uses (analytical.py:
  δ_H = Σ 2F(1−ν²)/(πEL)[ln(2h_i/a) − ν/(2(1−ν))] is the approach of the surface to
  the point at depth h_i under a Hertzian strip). The total contact compliance of a slot
  is therefore g₀(ε₁) + g₀(ε₂) (FE, per gear) + the kernel's load-dependent Weber term:
  Hertz is counted once, and the FE never has to resolve the contact singularity (the
  point load and a Hertzian strip of half-width a ≪ d give the same field at Q to
  O((a/d)²), < 1 % here). This is the approach of Vedmar (1981) and Andersson &
  Vedmar (2003) [verify]: FE far field at a reference depth + analytical near field.
- cross terms g_t(ε_a → ε_b) = n_b·u(P_b) at the surface point of roll angle ε_b on
  tooth t ≠ 0 (no singularity there). Loads and measurements use the same point
  functionals, so the discrete Betti reciprocity g_t(a→b) = g_{−t}(b→a) holds up to the
  mesh asymmetry, and the tables are symmetrised by it.

Rotational symmetry makes one gear's coefficients a function of the tooth offset t and
the two roll angles only: one factorisation and ``n_roll`` right-hand sides per gear.

Pair matrix. Slot j (pinion roll distance ρ_SAP1 + s + j p_b) meets pinion tooth j and
gear tooth −j in the frames above (tooth +1 lies on the loaded-flank side; the pinion
turns so that its tooth +1 is ahead on the path, the driven gear the other way), so for a
load at slot l measured at slot j:

    C[k, j, l] = g¹_{j−l}(ε₁ₗ → ε₁ⱼ) + g²_{l−j}(ε₂ₗ → ε₂ⱼ),  C[k, j, j] = g¹₀(ε₁ⱼ) + g²₀(ε₂ⱼ)

(bilinear interpolation in the roll-angle tables). The body wind-up, shared by all
loaded teeth (docs/theory.md#tooth-compliance), is inside C; the kernel's separate series term c_w is 0.

Slices. The 2-D model is one plane-strain slab per face slice of width L_s: slice
compliance matrix C/L_s, slices not coupled to each other (they share only the approach
δ). Compared with the fast model, which shares the wind-up across all slices, this lets
crowned loads concentrate a little more (documented choice).

Engine. This module never imports :mod:`gearmod.contact`: the model is passed in and used
through its public kernel-input API (``model.geo``, ``model.settings``, ``model.mesh_data``,
``model.tooth_tables``, ``model.load_N``, ``model.kernel_args``, ``model.kernel_inputs``,
``model.cache``); the shared pieces (MeshData, the kernel call) live in :mod:`gearmod.engine`.
The FE tables and mesh data are memoised in ``model.cache`` (keys ``("fe_tables", fe_settings)``,
``("fe_mesh", M, fe_settings)``). The coupled solve is the kernel's ``coupled`` solver.

Cache. Tables are keyed by a hash of the gear's input data, the mesh settings, the roll
grid, the plane option and FE_VERSION; looked up in the shipped fixtures
(``gearmod/compliance/data/``), then in ``$GEARMOD_CACHE`` (default
``$XDG_CACHE_HOME/gearmod`` or ``~/.cache/gearmod``), else built and written there.
gmsh and scikit-fem are imported lazily (the ``fe`` extra); a cached or shipped table
needs neither.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..engine import BIG_GAP_M, MeshData, as_batch, kernel, run_batch, run_positions
from ..errors import GearmodInputError
from ..geometry import GearGeometry
from ..status import STATUS_LCP  # noqa: F401 - re-exported: coupled solver's pivoting hit its cap
from .analytical import tooth_compliance, torsion_compliance
from .fe_mesh import FEMeshSettings, build_mesh, require_fe
from .web_body import thickness_factor, web_key

FE_VERSION = 2  # bump when the tables' definition changes (invalidates caches)
N_ROLL = 36
DATA_DIR = Path(__file__).with_name("data")


# --------------------------------------------------------------------------- solver
def lame_plane(E: float, nu: float, plane: str) -> tuple[float, float]:
    """Lamé (λ, μ) of the 2-D problem: 3-D values in plane strain, λ* = 2λμ/(λ+2μ) in plane stress."""
    lam = E * nu / ((1 + nu) * (1 - 2 * nu))
    mu = E / (2 * (1 + nu))
    if plane == "stress":
        lam = 2 * lam * mu / (lam + 2 * mu)
    return lam, mu


def solve_point_loads(p, t, E, nu, clamped, load_xy, load_dir, probe_xy, probe_dir, *, plane="strain",
                      thickness=None):
    """Linear elasticity on a triangle mesh with P2 vector elements, unit thickness (``thickness`` None), or
    the relative thickness per triangle ``thickness`` (n,) of a gear with a web
    (:func:`gearmod.compliance.web_body.thickness_factor`, docs/theory.md#web-and-hub).

    Parameters
    ----------
    p, t : mesh nodes (2, N) [m] and triangles (3, n) (straight-sided)
    E, nu : Young's modulus [Pa], Poisson's ratio
    clamped : callable x (2, n) -> bool, boundary facets whose DOFs are fixed
    load_xy, load_dir : (n_l, 2) unit point loads [N per m of thickness] and directions
    probe_xy, probe_dir : (n_p, 2) points and directions of the measured displacement
    Returns (n_p, n_l) displacements [m per N/m] and an info dict.
    """
    _, skfem = require_fe()
    from scipy.sparse.linalg import splu
    from skfem import Basis, ElementTriP2, ElementVector, MeshTri, asm
    from skfem.models.elasticity import linear_elasticity

    mesh = MeshTri(np.ascontiguousarray(p, dtype=float), np.ascontiguousarray(t, dtype=np.int64))
    basis = Basis(mesh, ElementVector(ElementTriP2()))
    load_xy = _inside(mesh, np.asarray(load_xy, dtype=float), np.asarray(load_dir, dtype=float))
    probe_xy = _inside(mesh, np.asarray(probe_xy, dtype=float), np.asarray(probe_dir, dtype=float))
    lam, mu = lame_plane(E, nu, plane)
    if thickness is None:
        K = asm(linear_elasticity(lam, mu), basis)
    else:
        from .web_body import weighted_elasticity

        K = weighted_elasticity(basis, lam, mu, thickness)
    facets = mesh.facets_satisfying(clamped, boundaries_only=True)
    D = basis.get_dofs(facets=facets).all()
    I = basis.complement_dofs(D)
    nl, npr = len(load_xy), len(probe_xy)
    PL = basis.probes(np.asarray(load_xy, dtype=float).T).tocsr()  # rows: x comps, then y comps
    B = (PL[:nl].T.multiply(load_dir[:, 0]) + PL[nl:].T.multiply(load_dir[:, 1])).tocsc()
    KII = K[I][:, I].tocsc()
    lu = splu(KII, permc_spec="COLAMD")
    U = np.zeros((basis.N, nl))
    U[I] = lu.solve(np.asarray(B[I].todense()))
    PP = basis.probes(np.asarray(probe_xy, dtype=float).T).tocsr()
    ux, uy = PP[:npr] @ U, PP[npr:] @ U
    out = ux * probe_dir[:, 0:1] + uy * probe_dir[:, 1:2]
    # sanity: every point found inside the mesh (probes reproduce the coordinates)
    X = basis.doflocs[0]
    bad_l = np.abs(PL[:nl] @ X - load_xy[:, 0]).max()
    bad_p = np.abs(PP[:npr] @ X - probe_xy[:, 0]).max()
    if max(bad_l, bad_p) > 1e-9:
        raise RuntimeError(f"FE point outside the mesh (coordinate error {max(bad_l, bad_p):.2e} m)")
    return out, {"n_nodes": int(mesh.p.shape[1]), "n_triangles": int(mesh.t.shape[1]), "n_dofs": int(basis.N)}


class FEPointOutside(RuntimeError):
    """A load or measurement point of an FE table that no element contains, even after :func:`_inside`
    moved it inwards (``point`` [m], 2-D or 3-D): the body the point was meant for is not meshed
    there (e.g. a reference depth below a thin rim). Callers that know the user's flag turn it into
    a GearmodInputError (:func:`refused_point`)."""

    def __init__(self, point):
        self.point = np.asarray(point, dtype=float)
        super().__init__(f"FE point {self.point} could not be moved inside the mesh")


def refused_point(exc: FEPointOutside, flag: str, model_name: str, which: str, g: GearGeometry) -> GearmodInputError:
    """The input error of an FE table whose point lies outside the meshed body, naming ``flag``, the gear
    and the point's radius against the bore and root radii (the thin-rim case, issue 17 population)."""
    r = float(np.hypot(exc.point[0], exc.point[1]))
    return GearmodInputError(flag, f"{model_name}: a load or reference point of the {which}'s FE model lies "
                                   f"outside its meshed body ({r * 1e3:.2f} mm from the axis; bore radius "
                                   f"{g.ri * 1e3:.2f} mm, root radius {g.rf * 1e3:.2f} mm): the contact "
                                   "points' reference depth reaches below the rim. Use --stiffness analytical, "
                                   f"or a thicker rim ({which}.bore_diameter_mm)")


def _inside(mesh, xy: np.ndarray, inward: np.ndarray, step_m: float = 5e-6, max_steps: int = 60):
    """Move points that fall outside the straight-sided mesh inwards along ``inward`` (2-D or 3-D points).

    A point on the curved flank can lie outside the chord of a coarse boundary element
    (sagitta h²/(8ρ)); it is moved in steps of ``step_m`` doubling each time (at most
    ``max_steps``) until an element contains it. The displacement fields measured there
    are smooth, so the shift (≤ the sagitta) is immaterial. A 3-D point that this walk does not bring
    inside is walked again from where it was along the transverse part of ``inward`` (its z component
    dropped): on a helical flank the normal's axial component carries a point within a few µm of an end
    face out of the face (short face cells, the near field of fe3d_pair); points the first walk places
    are unchanged.
    """
    finder = mesh.element_finder()
    out = xy.copy()
    try:
        finder(*out.T)
        return out
    except ValueError:
        pass
    for i in range(len(out)):
        dirs = [inward[i]]
        if out.shape[1] == 3 and np.any(inward[i][2:] != 0.0) and np.hypot(*inward[i][:2]) > 0.0:
            t = np.array([inward[i][0], inward[i][1], 0.0])
            dirs.append(t / np.linalg.norm(t))
        for d in dirs:
            out[i] = xy[i]
            step = step_m
            for _ in range(max_steps):
                try:
                    finder(*out[i: i + 1].T)
                    break
                except ValueError:
                    out[i] += step * d
                    step *= 1.5
            else:
                continue
            break
        else:
            raise FEPointOutside(xy[i])
    return out


# --------------------------------------------------------------------------- flank points
def flank_points(g: GearGeometry, eps: np.ndarray, inset_m: float):
    """Points on the loaded (right) flank of tooth 0 at roll angles eps and inward normals.

    ε above the form roll angle: the involute point; below: the fillet point at the same
    radius r_b sqrt(1 + ε²) (clipped to the root circle). Where the grid start was raised for the
    rim (:func:`grid_start`, a thin rim), ε below that start is held at it: a contact-line piece of a
    helical cell reaching below the grid's first point is represented by that point, as the tables
    are held constant below their grid (tables that build without the raise are unchanged). The
    point is moved ``inset_m`` inside along the normal so that it lies in the straight-sided mesh
    (chord sagitta of the curved boundary). Returns (P (n, 2), n_in (n, 2)).
    """
    eps = np.asarray(eps, dtype=float)
    lo, raised = grid_start(g)
    if raised:
        eps = np.maximum(eps, lo)
    return _flank_points_raw(g, eps, inset_m)


def _flank_points_raw(g: GearGeometry, eps: np.ndarray, inset_m: float):
    """:func:`flank_points` without the grid-start hold (the geometry itself)."""
    prof = g.right_flank(n_fillet=600, n_involute=1200, n_round=4)
    nfi = 600 + 1200 - 1
    xy = prof[:nfi]
    R = np.hypot(xy[:, 0], xy[:, 1])
    keep = np.concatenate([[True], np.diff(R) > 0])
    xy, R = xy[keep], R[keep]
    tan = np.gradient(xy, axis=0)
    tan /= np.linalg.norm(tan, axis=1)[:, None]
    nrm = np.column_stack([-tan[:, 1], tan[:, 0]])  # tangent rotated +90°: points into the tooth
    Rq = np.clip(g.radius_at_roll(eps), R[0], R[-1])
    P = np.column_stack([np.interp(Rq, R, xy[:, 0]), np.interp(Rq, R, xy[:, 1])])
    n = np.column_stack([np.interp(Rq, R, nrm[:, 0]), np.interp(Rq, R, nrm[:, 1])])
    n /= np.linalg.norm(n, axis=1)[:, None]
    return P + inset_m * n, n


def _rot(pts: np.ndarray, k: int, z: int) -> np.ndarray:
    a = -2.0 * math.pi * k / z
    c, s = math.cos(a), math.sin(a)
    return pts @ np.array([[c, -s], [s, c]]).T


# --------------------------------------------------------------------------- tables
@dataclass(frozen=True)
class GearFETable:
    """FE influence coefficients of one gear per unit face width [m²/N].

    ``self_q[a]`` g₀(ε_a) at the reference depth ``depth_m[a]``; ``cross_q[T + t, a, b]``
    g_t(ε_a → ε_b) for tooth offsets t = −T..T (t = 0 row unused: NaN).
    """

    roll_rad: np.ndarray
    self_q: np.ndarray
    cross_q: np.ndarray
    depth_m: np.ndarray
    meta: dict

    @property
    def T(self) -> int:
        return (self.cross_q.shape[0] - 1) // 2

    def self_at(self, eps):
        return np.interp(eps, self.roll_rad, self.self_q)

    def cross_at(self, t, ea, eb):
        """Bilinear interpolation of g_t(ε_a → ε_b); |t| clipped to T (beyond: the far-field value)."""
        T = self.T
        tt = np.clip(np.asarray(t), -T, T) + T
        x = self.roll_rad
        ea = np.clip(ea, x[0], x[-1])
        eb = np.clip(eb, x[0], x[-1])
        ia = np.clip(np.searchsorted(x, ea) - 1, 0, len(x) - 2)
        ib = np.clip(np.searchsorted(x, eb) - 1, 0, len(x) - 2)
        wa = (ea - x[ia]) / (x[ia + 1] - x[ia])
        wb = (eb - x[ib]) / (x[ib + 1] - x[ib])
        G = self.cross_q
        return ((1 - wa) * (1 - wb) * G[tt, ia, ib] + wa * (1 - wb) * G[tt, ia + 1, ib]
                + (1 - wa) * wb * G[tt, ia, ib + 1] + wa * wb * G[tt, ia + 1, ib + 1])


def roll_grid(g: GearGeometry, n_roll: int = N_ROLL) -> np.ndarray:
    """Roll-angle grid of the tables: the analytical table's range (0.7 ε_form .. tip-round tangency),
    starting no lower than just above the root circle when r_b < r_f (no flank exists below
    it; the tables are held constant there), and no lower than where the reference point lies in the
    rim (:func:`grid_start`)."""
    return np.linspace(grid_start(g)[0], g.tip_round["tangency_roll"], n_roll)


#: the reference point Q(ε) = P + d n of the grid's first point must lie at least this fraction of its
#: depth d above the bore (:func:`grid_start`); 10 % covers the ≤ 4 % larger depths d(ε) of the helical
#: quadrature points held at the grid start (population of docs/REPRODUCTION.md, Study 14)
RIM_MARGIN_OF_DEPTH = 0.1


def _reference_radius(g: GearGeometry, eps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Radius |Q(ε)| of the reference points Q = P + d(ε) n (d the half-thickness, module docstring) and d."""
    P, n = _flank_points_raw(g, eps, 0.0)
    tc = tooth_compliance(g, plane="strain")
    d = np.interp(eps, tc.roll_rad, tc.half_thickness_m)
    Q = P + d[:, None] * n
    return np.hypot(Q[:, 0], Q[:, 1]), d


@functools.lru_cache(maxsize=64)  # a GearGeometry is hashable (frozen); ~15 ms per gear otherwise
def grid_start(g: GearGeometry) -> tuple[float, bool]:
    """(ε_0, raised): the first roll angle of the tables' grid [rad], and whether it was raised for the rim.

    The default start is 0.7 ε_form, or just above the root circle when r_b < r_f (:func:`roll_grid`).
    Rule (thin rims, issue 17 population): the reference point Q(ε_0) = P(ε_0) + d n at the depth d = h(ε_0)
    must lie in the rim with a margin, |Q| ≥ r_i + RIM_MARGIN_OF_DEPTH · d; near the root the inward
    normal of the fillet points almost radially, so with d = the half-thickness it reaches through a rim
    thinner than d (β = 30° at s_R = 1.2 m: Q up to 0.45 mm inside the bore). Where the default start
    violates it, ε_0 is raised to the lowest roll angle that meets it (|Q| rises with ε towards the form
    point: ≈ 0.5 mm per 0.005 rad on those gears). The depth stays d = h(ε) at every table point, so the
    FE measures where the kernel's Weber term ln(2h/a) puts its reference depth (the near field counted
    once, module docstring); what changes is only that the tables are held constant from ε_0 down
    (as below the root circle already), which the contact path does not reach when ε_0 stays below the
    start of active profile. Gears meeting the rule at the default start are unchanged (their cached
    tables stay valid). Where no roll angle up to the form point meets it, the default start is kept and
    the table build ends in the clean :class:`FEPointOutside` error."""
    lo = 0.7 * g.roll_form_rad
    if g.rb < g.rf:
        e_rf = float(g.roll(g.rf))
        lo = max(lo, e_rf + 0.1 * (g.roll_form_rad - e_rf))
    r0, d0 = _reference_radius(g, np.array([lo]))
    if r0[0] >= g.ri + RIM_MARGIN_OF_DEPTH * d0[0]:
        return float(lo), False
    e = np.linspace(lo, g.roll_form_rad, 201)
    r, d = _reference_radius(g, e)
    ok = np.flatnonzero(r >= g.ri + RIM_MARGIN_OF_DEPTH * d)
    if len(ok) == 0:
        return float(lo), False
    k = int(ok[0])  # linear interpolation of the crossing between samples k - 1 and k
    f0 = r[k - 1] - g.ri - RIM_MARGIN_OF_DEPTH * d[k - 1]
    f1 = r[k] - g.ri - RIM_MARGIN_OF_DEPTH * d[k]
    return float(e[k - 1] + (e[k] - e[k - 1]) * (-f0) / (f1 - f0)) + 1e-9, True


def table_key(g: GearGeometry, st: FEMeshSettings, n_roll: int, plane: str) -> str:
    """Hash of everything the table depends on (gear data, mesh settings, grid, plane, version)."""
    gr = g.gear
    # the inputs that set the 2-D shape and the material (rounded: immune to float noise); the module,
    # pressure angle, thickness and hob tip of the section meshed: transverse for a helical gear
    # (gearmod.geometry; the spec's values for a spur gear, so spur keys are unchanged)
    shape = {
        "teeth": gr.teeth, "module_m": g.m, "alpha_rad": g.alpha,
        "thickness_m": g.thickness_m, "da_m": gr.tip_diameter_m, "df_m": gr.root_diameter_m,
        "bore_m": gr.bore_diameter_m, "hob_tip_m": g.hob_tip_radius_m, "tip_round_m": g.tip_round["radius"],
        "E_Pa": gr.material.youngs_modulus_Pa, "nu": gr.material.poisson_ratio,
    }
    shape = {k: (round(float(v), 12) if isinstance(v, float) else v) for k, v in shape.items()}
    shape.update(web_key(g))  # a web's inputs (docs/cases.md#web-and-hub); a solid disc's keys unchanged
    blob = json.dumps({"gear": shape, "mesh": st.key(), "n_roll": n_roll, "plane": plane,
                       "version": FE_VERSION}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def cache_dir() -> Path:
    env = os.environ.get("GEARMOD_CACHE")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "gearmod"


def build_gear_table(g: GearGeometry, st: FEMeshSettings | None = None, *, n_roll: int = N_ROLL,
                     plane: str = "strain") -> GearFETable:
    """Mesh the whole gear and compute its influence tables (module docstring). Slow: seconds."""
    st = st or FEMeshSettings()
    t0 = time.perf_counter()
    web = g.gear.has_web  # a rim on a web: the web's thickness field, the hub clamped (web_body)
    p, t, minfo = build_mesh(g, st, web=True) if web else build_mesh(g, st)
    t_mesh = time.perf_counter() - t0
    eps = roll_grid(g, n_roll)
    inset = 0.02 * minfo["h_load_m"]
    P, n = flank_points(g, eps, inset)
    tc = tooth_compliance(g, plane=plane)
    depth = np.interp(eps, tc.roll_rad, tc.half_thickness_m)
    Q = P + (depth - inset)[:, None] * n
    T = st.n_measured
    probes = [Q]
    dirs = [n]
    for k in range(-T, T + 1):
        if k == 0:
            continue
        probes.append(_rot(P, k, g.z))
        dirs.append(_rot(n, k, g.z))
    mat = g.gear.material
    ri = g.r_hub  # the bore radius r_i of a solid disc

    def clamped(x):
        return np.hypot(x[0], x[1]) < ri * (1.0 + 1e-3)

    U, sinfo = solve_point_loads(p, t, mat.youngs_modulus_Pa, mat.poisson_ratio, clamped, P, n,
                                 np.vstack(probes), np.vstack(dirs), plane=plane,
                                 thickness=thickness_factor(g, p, t) if web else None)
    na = len(eps)
    self_q = np.diag(U[:na])
    cross = np.full((2 * T + 1, na, na), np.nan)
    row = na
    for k in range(-T, T + 1):
        if k == 0:
            continue
        cross[T + k] = U[row: row + na].T  # [a (load), b (measure)]
        row += na
    for k in range(1, T + 1):  # Betti: g_t(a→b) = g_{−t}(b→a)
        s = 0.5 * (cross[T + k] + cross[T - k].T)
        cross[T + k], cross[T - k] = s, s.T
    meta = {**minfo, **sinfo, "t_mesh_s": t_mesh, "t_total_s": time.perf_counter() - t0,
            "mesh": st.key(), "plane": plane, "version": FE_VERSION, "gear": g.name}
    return GearFETable(eps, self_q, cross, depth, meta)


def save_table(tab: GearFETable, path: Path) -> None:
    """Write an FE table atomically (a temporary file of its own in the same folder, then a rename: two processes
    building the same table do not write into one temporary file)."""
    import io

    from ..io import atomic_write_bytes

    buf = io.BytesIO()
    np.savez_compressed(buf, roll_rad=tab.roll_rad, self_q=tab.self_q, cross_q=tab.cross_q,
                        depth_m=tab.depth_m, meta=json.dumps(tab.meta))
    atomic_write_bytes(path, buf.getvalue())


def unwritable_cache(path, exc: OSError) -> None:
    """The one line on stderr when a table cannot be cached (kept in memory for this run only; the next builds it
    again): a read-only, full or missing cache folder was dropped silently, every run paying the build."""
    import sys

    sys.stderr.write(f"gearmod: cannot write the cache file {path} ({exc.strerror or exc}): the table is kept for "
                     "this run only; set GEARMOD_CACHE to a writable folder to keep it\n")


class DamagedTable(ValueError):
    """An FE table file that cannot be read or fails its checks (issue 12)."""


def load_table(path: Path) -> GearFETable:
    """Read an FE table; :class:`DamagedTable` when the file is truncated, foreign or inconsistent."""
    import zipfile

    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as d:  # our handle: closed on a bad zip too
            tab = GearFETable(d["roll_rad"], d["self_q"], d["cross_q"], d["depth_m"], json.loads(str(d["meta"])))
    except (zipfile.BadZipFile, OSError, EOFError, KeyError, ValueError, TypeError) as e:
        raise DamagedTable(f"{path}: {type(e).__name__}: {e}") from None
    n = tab.roll_rad.shape[0] if tab.roll_rad.ndim == 1 else -1
    ok = (n >= 2 and tab.self_q.shape == (n,) and tab.depth_m.shape == (n,) and tab.cross_q.ndim == 3
          and tab.cross_q.shape[1:] == (n, n) and isinstance(tab.meta, dict)
          and tab.meta.get("version") == FE_VERSION and np.all(np.isfinite(tab.roll_rad))
          and np.all(np.isfinite(tab.self_q)) and np.all(tab.self_q > 0) and np.all(np.isfinite(tab.depth_m)))
    if not ok:
        raise DamagedTable(f"{path}: inconsistent shapes, values or version")
    return tab


def gear_table(g: GearGeometry, st: FEMeshSettings | None = None, *, n_roll: int = N_ROLL,
               plane: str = "strain", build: bool = True) -> GearFETable:
    """The gear's FE table: shipped fixture, else disk cache, else built (and cached)."""
    st = st or FEMeshSettings()
    name = f"fe_{table_key(g, st, n_roll, plane)}.npz"
    for d in (DATA_DIR, cache_dir()):
        f = d / name
        if f.exists():
            try:
                return load_table(f)
            except DamagedTable as e:
                if d == DATA_DIR:  # a shipped table: the installation is damaged
                    from ..exit_status import OS, GearmodExit

                    raise GearmodExit(OS, f"the FE table shipped with gearmod is damaged ({e}): reinstall "
                                          "gearmod") from None
                import sys

                sys.stderr.write(f"gearmod: the FE cache file {f} is damaged; rebuilding it\n")
                try:
                    f.unlink()
                except OSError:
                    pass
    if not build:
        raise FileNotFoundError(name)
    require_fe()
    tab = build_gear_table(g, st, n_roll=n_roll, plane=plane)
    try:
        save_table(tab, cache_dir() / name)
    except OSError as e:  # read-only cache: keep the result in memory only
        unwritable_cache(cache_dir() / name, e)
    return tab


# --------------------------------------------------------------------------- pair data
@dataclass(frozen=True)
class FEMeshData(MeshData):
    """MeshData with the coupled FE compliance ``C`` (M, J, J) per unit face width [m²/N].

    ``lam0`` holds the diagonal per slice, C[k, j, j]/L_s + Hertz constant part, as the
    uncoupled kernel's; the coupled kernel takes the off-diagonals C[k, j, l]/L_s
    (``slice_width_m`` L_s). ``windup_m_per_N`` is the bodies' annulus torsion, taken out of C (the same in every
    entry; docs/theory.md#coupled-solve-for-finite-element-compliances).
    """

    C: np.ndarray = None
    slice_width_m: float = 1.0


def pair_matrix(geo, t1: GearFETable, t2: GearFETable, roll1, roll2) -> np.ndarray:
    """C[k, j, l] (module docstring) for roll angles (M, J) of the slots [m²/N]."""
    M, J = roll1.shape
    jj = np.arange(J)
    dj = jj[:, None] - jj[None, :]  # j − l (measure j, load l)
    ea1 = roll1[:, None, :]  # load at l
    eb1 = roll1[:, :, None]  # measure at j
    ea2, eb2 = roll2[:, None, :], roll2[:, :, None]
    C = t1.cross_at(dj[None], np.broadcast_to(ea1, (M, J, J)), np.broadcast_to(eb1, (M, J, J))) \
        + t2.cross_at(-dj[None], np.broadcast_to(ea2, (M, J, J)), np.broadcast_to(eb2, (M, J, J)))
    diag = t1.self_at(roll1) + t2.self_at(roll2)
    C[:, jj, jj] = diag
    C = 0.5 * (C + np.transpose(C, (0, 2, 1)))
    return np.ascontiguousarray(C)


def fe_tables(model, fe_settings: FEMeshSettings | None = None, *, build: bool = True):
    """(pinion table, gear table) for a ContactModel (cached: ``model.cache[("fe_tables", fe_settings)]``)."""
    plane = model.settings.plane
    def make():
        out = []
        for which, g in (("pinion", model.geo.pinion), ("gear", model.geo.gear_)):
            try:
                out.append(gear_table(g, fe_settings, plane=plane, build=build))
            except FEPointOutside as exc:
                raise refused_point(exc, "--stiffness", "fe", which, g) from exc
        return tuple(out)

    return model.cache.get(("fe_tables", fe_settings), make)


def fe_mesh_data(model, M: int, fe_settings: FEMeshSettings | None = None) -> FEMeshData:
    """MeshData of ``model`` at M positions with the FE coupled compliance (cached on the model).

    Gaps, roll angles, kinds, pressure factors and the Hertz constant part come from
    ``model.mesh_data(M)`` (the analytical path, unchanged); lam0's tooth part and the
    wind-up are replaced by the FE matrix.
    """
    if model.settings.oracle:
        raise GearmodInputError("--stiffness", "the oracle mode (constant pair stiffness) has no FE compliances")
    return model.cache.get(("fe_mesh", M, fe_settings), lambda: _build_fe_mesh_data(model, M, fe_settings))


def hertz_constant_part(model, mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(hertz_A, r1c, r2c): the Hertz constant part of the analytical λ0 of ``mesh`` [m/N] — λ0 minus
    the analytical tooth term per slice, q_local/L_s — and the roll angles clipped to the tooth tables
    [rad], where the FE compliances replace that tooth term (2-D ``fe`` and 3-D ``fe3d`` alike)."""
    Ls = model.geo.contact_width_m / model.settings.n_slices
    ta1, ta2 = model.tooth_tables
    r1c = np.clip(mesh.roll1, ta1.roll_rad[0], ta1.roll_rad[-1])
    r2c = np.clip(mesh.roll2, ta2.roll_rad[0], ta2.roll_rad[-1])
    return mesh.lam0 - (ta1.at(r1c) + ta2.at(r2c)) / Ls, r1c, r2c


def _build_fe_mesh_data(model, M: int, fe_settings: FEMeshSettings | None) -> FEMeshData:
    base = model.mesh_data(M)
    t1, t2 = fe_tables(model, fe_settings)
    geo = model.geo
    Ls = geo.contact_width_m / model.settings.n_slices
    hertz_A, r1c, r2c = hertz_constant_part(model, base)
    C = pair_matrix(geo, t1, t2, r1c, r2c)
    # the bodies' rigid rotation (annulus torsion) is the same at every contact point of the face: out of the
    # per-slice matrix into the shared series term
    shared = torsion_compliance(geo.pinion, 1.0) + torsion_compliance(geo.gear_, 1.0)  # [m²/N]
    C = np.ascontiguousarray(C - shared)
    J = C.shape[1]
    jj = np.arange(J)
    lam0 = np.ascontiguousarray(C[:, jj, jj] / Ls + hertz_A)
    fields = {f: getattr(base, f) for f in base.__dataclass_fields__}
    fields.update(lam0=lam0, windup_m_per_N=shared / geo.contact_width_m, C=C, slice_width_m=float(Ls))
    return FEMeshData(**fields)


def with_coupling(mesh: MeshData, C: np.ndarray | None = None) -> FEMeshData:
    """A MeshData with an explicit coupling matrix (tests: C = 0 off the diagonal reproduces
    the uncoupled kernel, the shared wind-up then staying in ``windup_m_per_N``)."""
    M, J = mesh.gap0.shape
    S = mesh.crown_z_m.shape[0]
    if C is None:
        C = np.zeros((M, J, J))
    fields = {f: getattr(mesh, f) for f in MeshData.__dataclass_fields__}
    width = float(2 * abs(mesh.crown_z_m[0])) if S == 1 else float(mesh.crown_z_m[1] - mesh.crown_z_m[0])
    return FEMeshData(**fields, C=np.ascontiguousarray(C, dtype=float), slice_width_m=width or 1.0)


# --------------------------------------------------------------------------- evaluation
def evaluate_batch_fe(model, rows, kinds=None, torque_Nm: float | None = None, backend: str = "cython",
                      *, fe_settings: FEMeshSettings | None = None, threads: int = 1, harmonics: bool = True,
                      ste_samples: bool = False) -> dict:
    """Objectives of a batch of designs with the coupled FE compliances (the kernel's coupled solver).

    Same contract and keys as the kernel's ``evaluate_batch`` (ppte_m, ste_mean_m,
    ste_harmonics_m, k_mean_N_per_m, k_harmonics_N_per_m, max_pressure_Pa,
    extended_load_fraction, status, and ste_max_m/ste_min_m); status bit STATUS_LCP flags
    a coupled solve whose pivoting did not converge. W [N] and the number of harmonics follow
    ContactModel's rules (``model.kernel_inputs``). ``rows`` a DesignBatch or rows with ``kinds``.
    """
    batch = as_batch(rows, kinds)
    kernel(backend)  # an unknown backend is refused before any work
    inputs = model.kernel_inputs(torque_Nm, stiffness="fe", fe_settings=fe_settings)
    return run_batch(inputs, batch, backend=backend, threads=threads, harmonics=harmonics, ste_samples=ste_samples)


def evaluate_positions_fe(model, row, kinds=None, torque_Nm: float | None = None, n_positions: int = 256,
                          backend: str = "cython", *, fe_settings: FEMeshSettings | None = None) -> dict:
    """Every position of an ``n_positions`` grid for one design (STE, k, loads, pressure)."""
    batch = as_batch(row, kinds)
    kernel(backend)
    mesh = fe_mesh_data(model, n_positions, fe_settings)
    return run_positions(mesh, batch.rows[0], batch.kinds, model.kernel_args, model.load_N(torque_Nm),
                         backend=backend)


__all__ = ["FEMeshSettings", "GearFETable", "FEMeshData", "build_gear_table", "gear_table", "fe_mesh_data",
           "evaluate_batch_fe", "evaluate_positions_fe", "pair_matrix", "with_coupling", "solve_point_loads",
           "BIG_GAP_M"]
