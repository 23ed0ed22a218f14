"""3-D linear-elastic FE reference of a spur-gear segment: influence coefficients over a flank grid
(docs/theory.md#3-d-finite-element-reference-groundwork; issue 17, groundwork — not yet coupled to the kernel).

Model. The segment of :mod:`gearmod.compliance.fe3d_mesh` (2T+1 measured teeth + one buffer
tooth at each cut, rim clamped, cut faces and ends free), isotropic linear elasticity
(Lamé λ = Eν/((1+ν)(1−2ν)), μ = E/(2(1+ν)), E [Pa] and ν from the spec), quadratic tetrahedra
``ElementVector(ElementTetP2())`` assembled by scikit-fem with ``intorder=2`` (exact for the
straight-sided P2 stiffness: the integrand ∇φ·∇φ is of degree 2).

Flank grid. Profile positions: the roll angles ε_a of :func:`gearmod.compliance.fe.roll_grid`
(same range as the 2-D tables); face cells: n_face equal intervals [z_j, z_j + Δz] of the face
width b. Cell (a, j) is the segment {P(ε_a)} × [z_j, z_j+Δz] of the contact line (spur: parallel
to the axis) on the loaded flank of tooth 0.

Load. A uniform line pressure 1/Δz [N/m] along the cell, total 1 N, along the inward normal
n(ε_a) (the line of action on the involute), applied as a Gauss–Legendre sum of point loads
(``n_quad`` per cell). A line load in 3-D is the 2-D point load of :mod:`gearmod.compliance.fe`
spread over Δz, so per unit length the kernel's Weber/Hertz term (analytical.py, per length
L = Δz) stays the near field: the FE never resolves the contact singularity.

Measurement. Tooth 0 (``self_q[a, j, b, l]``, load at (a, j)): the cell-averaged normal
displacement (the same Gauss–Legendre average along the cell) at the reference depth d(ε_b) (the
tooth half-thickness, as the 2-D tables and the kernel's Weber term) below cell (b, l), as issue 17
prescribes: the approach at cell l is the kernel's Weber term of its own load (surface relative
to the depth point, per length Δz) plus the depth displacement under all loads, so the near
field is counted once. Neighbour teeth k = −T..T, k ≠ 0 (``cross_q[T+k, a, j, b, l]``, the grid
rotated by 2πk/z): the cell-averaged normal displacement *on the flank surface*, the same
functional as the load, as the 2-D tables (:mod:`gearmod.compliance.fe`) do — a remote tooth
has no near field to exclude, and a work-conjugate pair obeys Betti.

The depth d is finite. For Δz ≥ d the average over a cell of length Δz of the field at depth d
of a line load of the same length differs from the per-length plane-strain value by the end
effect of the cell, which the face-coupling terms of the neighbouring cells supply. Shorter
cells (Δz < d) are accepted: the tables are the same functional, and the pair model
(:mod:`gearmod.compliance.fe3d_pair`) adds the half-space near field along the contact line
(:mod:`gearmod.compliance.near_field`) that the depth measurement and the per-length Weber term
then leave out (issue 17 item 2, "Δz ≥ d or a near-field correction"); the tables themselves
carry no correction.

Reciprocity. Only tooth 0 is loaded (n_profile × n_face right-hand sides, not teeth × grid):
loads on tooth k follow by rotational invariance, g_k(a→b) meaning load on tooth 0 at a,
measured on tooth k at b, and Betti with invariance gives g_k(a→b) = g_{−k}(b→a). Betti
itself holds to solver tolerance for work-conjugate functionals: the surface tooth-0 block
and the direct pair load 0 → measure 1 / load 1 → measure 0 (``betti_check``) are symmetric to
1e-14 (``meta["reciprocity_rel"][0]``, ``meta["betti_direct_rel"]``). What is left in
``reciprocity_rel[k]`` (k ≥ 1, relative to the largest cross term) is the segment's
non-invariance: the mesh is finer on tooth 0 (k = 1: 1.9 % on the coarse test mesh, 0.6 % with
equal flank sizes) and the cuts (k = 2: 1.1 %, 0.16 % with two buffer teeth); the tables are
symmetrised over it. Version 1 measured the neighbours at depth too — surface load against
depth response, not work-conjugate — which was the 20 % "reciprocity asymmetry". The tooth-0
block stays at depth (the issue's definition) and is therefore not symmetric by Betti: its
relative asymmetry (``meta["depth_block_asymmetry_rel"]``; 2.8 % coarse, of it 1.3 % within
the face blocks, ``depth_face_asymmetry_rel``) is removed by taking the symmetric part, which
moves the line-load sums by ≤ 0.7 % against a depth-only solve
(:func:`depth_line_load_compliance`).

Units: coefficients are displacements [m] per newton of cell load [m/N]; multiply by Δz for
the per-length compliance [m²/N] of the 2-D tables.

Cache: keyed by a hash of the gear's shape inputs, the face width, the mesh settings, the grid
and FE3D_VERSION; an npz (no pickle) in ``$GEARMOD_CACHE`` (same directory as the 2-D tables),
written atomically with :func:`gearmod.io.atomic_write_bytes`.

Solver (:func:`solve_spd`): CHOLMOD (scikit-sparse) when importable, else AMG-preconditioned CG
(pyamg, rigid-body near-null space) above ``AMG_MIN_DOFS``, else SuperLU; measured in
studies/benchmarks/bench_fe3d.py (docs/REPRODUCTION.md#3-d-fe-groundwork).
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import time
from dataclasses import dataclass

import numpy as np

from ..errors import GearmodInputError
from ..geometry import GearGeometry
from ..io import atomic_write_bytes
from .analytical import tooth_compliance
from .fe import _inside, cache_dir, flank_points, roll_grid
from .fe3d_mesh import (
    SegmentMeshSettings,
    build_segment,
    clamp_2d,
    n_measured_for,
    require_fe,
    twist_rate,
    web_mesh_key,
)
from .web_body import web_key

FE3D_VERSION = 2  # 2: surface (work-conjugate) cross terms, near-field-corrected diagonal
AMG_MIN_DOFS = 60_000  # below it SuperLU is faster than AMG-CG for ~30 right-hand sides (bench_fe3d.py)
SOLVERS = ("auto", "cholmod", "amg", "superlu")


# --------------------------------------------------------------------------- elasticity
def lame(E: float, nu: float) -> tuple[float, float]:
    """3-D Lamé constants (λ, μ) [Pa] of an isotropic material."""
    if not (math.isfinite(E) and E > 0):
        raise GearmodInputError("youngs_modulus_MPa", f"must be > 0, got {E!r}")
    if not (math.isfinite(nu) and -1.0 < nu < 0.5):
        raise GearmodInputError("poisson_ratio", f"must lie in (-1, 0.5), got {nu!r}")
    return E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))


def assemble(p, t, E: float, nu: float, *, order: int = 2):
    """(basis, K) of linear elasticity on a tetrahedral mesh, P2 (order 2) or P1 vector elements."""
    _, skfem = require_fe()
    from skfem import Basis, ElementTetP1, ElementTetP2, ElementVector, MeshTet, asm
    from skfem.models.elasticity import linear_elasticity

    mesh = MeshTet(np.ascontiguousarray(p, dtype=float), np.ascontiguousarray(t, dtype=np.int64))
    elem = ElementTetP2() if order == 2 else ElementTetP1()
    basis = Basis(mesh, ElementVector(elem), intorder=2 if order == 2 else 1)
    lam, mu = lame(E, nu)
    return basis, asm(linear_elasticity(lam, mu), basis)


def _rigid_modes(X: np.ndarray, comp: np.ndarray) -> np.ndarray:
    """Six rigid-body modes at DOFs with coordinates X (3, n) and components comp (n,) ∈ {0,1,2}."""
    B = np.zeros((X.shape[1], 6))
    for c in range(3):
        B[comp == c, c] = 1.0
    x, y, z = X
    B[comp == 0, 3], B[comp == 1, 3] = -y[comp == 0], x[comp == 1]
    B[comp == 1, 4], B[comp == 2, 4] = -z[comp == 1], y[comp == 2]
    B[comp == 0, 5], B[comp == 2, 5] = z[comp == 0], -x[comp == 2]
    return B


def solve_spd(A, B, method: str = "auto", *, near_null=None, rtol: float = 1e-10):
    """Solve A X = B for a sparse SPD A and dense B (n, k); returns (X, info).

    method: ``cholmod`` (scikit-sparse), ``amg`` (pyamg smoothed aggregation as the CG
    preconditioner, ``near_null`` the rigid-body modes, relative residual ``rtol``), ``superlu``
    (scipy), ``auto`` (cholmod if importable, else amg if importable and n ≥ AMG_MIN_DOFS, else
    superlu). info: method used, factor/setup and solve times [s], CG iterations.
    """
    if method not in SOLVERS:
        raise GearmodInputError("solver", f"unknown solver {method!r}; choose one of {', '.join(SOLVERS)}")
    import scipy.sparse as sp

    A = sp.csc_matrix(A)
    B = np.asarray(B, dtype=float)
    if method == "auto":
        method = _auto_method(A.shape[0])
    t0 = time.perf_counter()
    its: list[int] = []
    if method == "cholmod":
        try:
            from sksparse.cholmod import cholesky
        except ImportError as exc:
            raise GearmodInputError("solver", "cholmod needs scikit-sparse (the fe-direct extra; it builds "
                                               "against the system SuiteSparse, e.g. apt-get install "
                                               "libsuitesparse-dev)") from exc
        F = cholesky(A)
        t1 = time.perf_counter()
        X = F(B)
    elif method == "amg":
        try:
            import pyamg
        except ImportError as exc:
            raise GearmodInputError("solver", "amg needs pyamg (pip install pyamg)") from exc
        from scipy.sparse.linalg import cg

        ml = pyamg.smoothed_aggregation_solver(A.tocsr(), B=near_null, symmetry="symmetric", max_coarse=500)
        M = ml.aspreconditioner(cycle="V")
        t1 = time.perf_counter()
        X = np.zeros_like(B)
        for i in range(B.shape[1]):
            n_it = [0]

            def count(_x, n_it=n_it):
                n_it[0] += 1

            X[:, i], flag = cg(A, B[:, i], M=M, rtol=rtol, maxiter=2000, callback=count)
            if flag != 0:
                raise RuntimeError(f"AMG-CG did not converge (flag {flag}) on right-hand side {i}")
            its.append(n_it[0])
    else:
        from scipy.sparse.linalg import splu

        lu = splu(A, permc_spec="MMD_AT_PLUS_A")
        t1 = time.perf_counter()
        X = lu.solve(B)
    t2 = time.perf_counter()
    info = {"solver": method, "t_factor_s": t1 - t0, "t_solve_s": t2 - t1}
    if its:
        info["cg_iterations_max"] = max(its)
    return X, info


def _auto_method(n: int) -> str:
    try:
        import sksparse.cholmod  # noqa: F401
        return "cholmod"
    except ImportError:
        pass
    if n >= AMG_MIN_DOFS:
        try:
            import pyamg  # noqa: F401
            return "amg"
        except ImportError:
            pass
    return "superlu"


# --------------------------------------------------------------------------- point functionals
def functionals(basis, pts: np.ndarray, dirs: np.ndarray, weights: np.ndarray):
    """Sparse (n_f, N) rows f_i(u) = Σ_q w_q dirs_iq·u(pts[i, q]) (pts (n_f, n_q, 3), dirs (n_f, 3) or,
    one per point, (n_f, n_q, 3))."""
    import scipy.sparse as sp

    nf, nq, _ = pts.shape
    flat = pts.reshape(-1, 3)
    dflat = dirs.reshape(-1, 3) if dirs.ndim == 3 else np.repeat(dirs, nq, axis=0)
    flat = _inside(basis.mesh, flat, dflat)
    P = basis.probes(flat.T).tocsr()  # rows: x components of all points, then y, then z
    npt = flat.shape[0]
    X = basis.doflocs
    err = max(float(np.abs(P[c * npt:(c + 1) * npt] @ X[c] - flat[:, c]).max()) for c in range(3))
    if err > 1e-9:
        raise RuntimeError(f"FE point outside the mesh (coordinate error {err:.2e} m)")
    rows = np.repeat(np.arange(nf), nq)
    cols = np.arange(npt)
    w = np.tile(weights, nf)
    F = None
    for c in range(3):
        Ac = sp.csr_matrix((w * dflat[:, c], (rows, cols)), shape=(nf, npt))
        Fc = Ac @ P[c * npt:(c + 1) * npt]
        F = Fc if F is None else F + Fc
    return F.tocsr()


def _rotz(xyz: np.ndarray, k: int, z: int) -> np.ndarray:
    a = -2.0 * math.pi * k / z
    c, s = math.cos(a), math.sin(a)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return xyz @ R.T


def _cell_grid(g: GearGeometry, eps: np.ndarray, z_edges: np.ndarray, n_quad: int, inset_m: float,
               twist: float):
    """Quadrature points of the flank-grid cells (a, j) of tooth 0 (module docstring, Flank grid).

    Returns (surf, deep, dirs, w): surface and reference-depth points (n_a·n_f, n_q, 3) in cell
    order (a, j), the unit contact normals at them (n_a·n_f, n_q, 3) and the weights of the
    cell average (n_q,), Gauss–Legendre. With twist θ' (:func:`fe3d_mesh.twist_rate`) the cell is
    the piece of the contact line through (ε_a, z_j centre): ε(z) = ε_a − θ'(z − z_c) keeps the
    point on one tangent plane of the base cylinder (the plane of action), the straight
    generator of the involute helicoid inclined at β_b to the axis (derived: the right flank's
    base tangent point sits at polar angle ψ + ε, which the section's rotation θ'z moves by
    θ'z, so the plane is held by dε/dz = −θ'; tests/validation/test_fe3d_helical.py checks the
    straightness). The normal of the swept surface S(ε, z) = R(θ'z)P(ε) + z e_z is
    (R n₂ + c e_z)/√(1 + c²), c = −θ'(P × n₂)_z (n₂ the transverse inward normal; |c| = tan β_b
    on the involute). The depth point is taken in the transverse plane of the surface point,
    R(θ'z)(P + (d − inset) n₂) (assumption: the thin-slice view of the kernel's Weber term,
    whose depth d is the transverse half-thickness). With θ' = 0 every value is the spur one
    bit for bit."""
    n_a, n_f = len(eps), len(z_edges) - 1
    dz = z_edges[1] - z_edges[0]
    xg, wg = np.polynomial.legendre.leggauss(n_quad)
    zq = (z_edges[:-1, None] + 0.5 * dz * (xg[None, :] + 1.0))  # (n_f, n_q)
    eps_q = eps[:, None] - twist * (0.5 * dz * xg)[None, :]  # (n_a, n_q): roll along the contact line
    P, n2 = flank_points(g, eps_q.reshape(-1), inset_m)
    tc = tooth_compliance(g, plane="strain")
    depth = np.interp(eps_q.reshape(-1), tc.roll_rad, tc.half_thickness_m)
    Q = P + (depth - inset_m)[:, None] * n2
    c = -twist * (P[:, 0] * n2[:, 1] - P[:, 1] * n2[:, 0])
    P, n2, Q = (x.reshape(n_a, 1, n_quad, 2) for x in (P, n2, Q))
    c = c.reshape(n_a, 1, n_quad)
    th = twist * zq[None]  # (1, n_f, n_q)
    co, si = np.cos(th), np.sin(th)

    def rot(V):  # (n_a, n_f, n_q, 2) rotated by θ'z
        return np.stack([co * V[..., 0] - si * V[..., 1], si * V[..., 0] + co * V[..., 1]], axis=-1)

    shape = (n_a, n_f, n_quad)
    surf, deep, dirs = (np.empty(shape + (3,)) for _ in range(3))
    surf[..., :2], deep[..., :2] = rot(P), rot(Q)
    surf[..., 2] = deep[..., 2] = np.broadcast_to(zq[None], shape)
    scale = np.sqrt(1.0 + c * c)
    dirs[..., :2] = rot(n2) / scale[..., None]
    dirs[..., 2] = np.broadcast_to(c / scale, shape)
    return (surf.reshape(-1, n_quad, 3), deep.reshape(-1, n_quad, 3), dirs.reshape(-1, n_quad, 3), 0.5 * wg)


# --------------------------------------------------------------------------- influence coefficients
@dataclass(frozen=True)
class SegmentInfluence:
    """Influence coefficients of one gear's segment over the flank grid [m/N] (module docstring).

    roll_rad (n_a,), z_edges_m (n_f + 1,), depth_m (n_a,), self_q (n_a, n_f, n_a, n_f),
    cross_q (2T+1, n_a, n_f, n_a, n_f) (row T, the centre tooth, NaN), meta (dict).
    """

    roll_rad: np.ndarray
    z_edges_m: np.ndarray
    depth_m: np.ndarray
    self_q: np.ndarray
    cross_q: np.ndarray
    meta: dict

    @property
    def T(self) -> int:
        return (self.cross_q.shape[0] - 1) // 2

    @property
    def dz_m(self) -> float:
        return float(self.z_edges_m[1] - self.z_edges_m[0])

    def line_load_compliance(self, a: int) -> np.ndarray:
        """Per-length compliance [m²/N] of each face cell l at profile position a under a uniform line
        load q over the whole face at ε_a: 1 N on every cell is q = 1/Δz [N/m], so the cell-averaged
        depth displacement Σ_j self_q[a, j, a, l] divided by q."""
        S = self.self_q[a, :, a, :]  # [load j, measure l]
        return S.sum(axis=0) * self.dz_m  # q = 1 N per cell over Δz: u per (N/m) = u · Δz


def _shape_key(g: GearGeometry) -> dict:
    gr = g.gear
    shape = {"teeth": gr.teeth, "module_m": gr.module_m, "alpha_rad": gr.pressure_angle_rad,
             "thickness_m": gr.thickness_m, "da_m": gr.tip_diameter_m, "df_m": gr.root_diameter_m,
             "bore_m": gr.bore_diameter_m, "hob_tip_m": gr.hob_tip_radius_m, "tip_round_m": g.tip_round["radius"],
             "E_Pa": gr.material.youngs_modulus_Pa, "nu": gr.material.poisson_ratio}
    if g.helix_angle_rad != 0.0:  # a helical tooth is not the prism of a spur one (spur keys unchanged)
        shape["helix_angle_rad"] = g.helix_angle_rad
    shape.update(web_key(g))  # a web's inputs (docs/cases.md#web-and-hub); a solid disc's keys unchanged
    return {k: (round(float(v), 12) if isinstance(v, float) else v) for k, v in shape.items()}


def influence_key(g: GearGeometry, face_width_m: float, st: SegmentMeshSettings, T: int, n_profile: int,
                  n_face: int, n_quad: int, order: int, betti_check: bool = False, hand: int | None = None,
                  web_shift_m: float = 0.0) -> str:
    """Hash of everything the coefficients depend on (geometry, face width, mesh, grid, version;
    ``betti_check`` adds diagnostics to the meta; a helical gear adds its hand, spur keys unchanged)."""
    d = {"gear": _shape_key(g), "b": round(float(face_width_m), 12), "mesh": st.key(), "T": T,
         "grid": [n_profile, n_face, n_quad], "order": order, "version": FE3D_VERSION,
         "betti_check": bool(betti_check)}
    if g.helix_angle_rad != 0.0:
        twist_rate(g, hand)  # refuses a missing hand
        d["hand"] = int(hand)
    if g.gear.has_web and web_shift_m != 0.0:  # the web's place on the face meshed (fe3d_mesh.web_z_table)
        d["web_shift_m"] = round(float(web_shift_m), 12)
    if g.gear.has_web and any(web_mesh_key().values()):  # the web's own mesh sizes (fe3d_mesh.WEB_MESH)
        d["web_mesh"] = web_mesh_key()
    blob = json.dumps(d, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def build_influence(g: GearGeometry, face_width_m: float, st: SegmentMeshSettings | None = None, *,
                    T: int = 2, n_profile: int = 6, n_face: int = 4, n_quad: int = 6, order: int = 2,
                    solver: str = "auto", betti_check: bool = False, hand: int | None = None,
                    web_shift_m: float = 0.0) -> SegmentInfluence:
    """Mesh the segment, assemble, solve the n_profile × n_face right-hand sides, measure (module docstring).

    ``betti_check``: also load the cells of tooth +1 (doubling the right-hand sides) and record
    in ``meta`` the direct Betti residual ``betti_direct_rel`` (load tooth 0 → measure tooth 1
    against load tooth 1 → measure tooth 0, same functionals: solver tolerance) and the
    rotational-invariance residual ``invariance_rel`` (load tooth 1 → tooth 0 against the
    invariance image load tooth 0 → tooth −1: the segment's cuts and the mesh).

    ``hand``: the gear's hand sign for a helical gear (:func:`fe3d_mesh.twist_rate`; required
    when ``g.helix_angle_rad`` ≠ 0, 0 = the untwisted prism of the transverse section)."""
    st = st or SegmentMeshSettings()
    twist = twist_rate(g, hand)
    for name, v, lo in (("n_profile", n_profile, 2), ("n_face", n_face, 1), ("n_quad", n_quad, 1)):
        if not (isinstance(v, int) and v >= lo):
            raise GearmodInputError(name, f"must be an integer >= {lo}, got {v!r}")
    if order not in (1, 2):
        raise GearmodInputError("order", f"element order must be 1 or 2, got {order!r}")
    t0 = time.perf_counter()
    p, t, minfo = build_segment(g, face_width_m, st, T, twist_rad_per_m=twist, web_shift_m=web_shift_m)
    t_mesh = time.perf_counter() - t0
    eps = roll_grid(g, n_profile)
    inset = 0.02 * minfo["h_load_m"]
    tc = tooth_compliance(g, plane="strain")
    depth = np.interp(eps, tc.roll_rad, tc.half_thickness_m)
    z_edges = np.linspace(0.0, face_width_m, n_face + 1)
    surf, deep, dirs, w = _cell_grid(g, eps, z_edges, n_quad, inset, twist)
    ncell = len(eps) * n_face
    E, nu = g.gear.material.youngs_modulus_Pa, g.gear.material.poisson_ratio
    t1 = time.perf_counter()
    basis, K = assemble(p, t, E, nu, order=order)
    t_asm = time.perf_counter() - t1
    F_surf = functionals(basis, surf, dirs, w)  # load = surface measurement (work-conjugate pair)
    F_deep = functionals(basis, deep, dirs, w)
    F_nb = {}
    for k in range(-T, T + 1):
        if k:
            F_nb[k] = functionals(basis, _rotz(surf.reshape(-1, 3), k, g.z).reshape(surf.shape),
                                  _rotz(dirs, k, g.z), w)
    D = clamped_dofs(basis, minfo, st)
    I = basis.complement_dofs(D)
    KII = K[I][:, I]
    comp = np.zeros(basis.N, dtype=np.int64)
    for c in range(3):
        comp[basis.nodal_dofs[c]] = c
        if basis.edge_dofs.size:
            comp[basis.edge_dofs[c]] = c
    rhs = np.asarray(F_surf[:, I].T.todense())
    if betti_check:  # also load tooth +1: Betti without rotational invariance (diagnostic)
        rhs = np.hstack([rhs, np.asarray(F_nb[1][:, I].T.todense())])
    U = np.zeros((basis.N, rhs.shape[1]))
    Ui, sinfo = solve_spd(KII, rhs, solver, near_null=_rigid_modes(basis.doflocs[:, I], comp[I]))
    U[I] = Ui
    U0 = U[:, :ncell]
    S = np.asarray(F_surf @ U0).T.copy()  # [load, measure], surface: symmetric up to solver tolerance
    Dp = np.asarray(F_deep @ U0).T.copy()  # [load, measure], depth
    asym = [_rel_asym(S, S)]
    depth_asym = _rel_asym(Dp, Dp)
    self_flat, face_asym = _self_block(Dp, len(eps), n_face)
    shp = (len(eps), n_face, len(eps), n_face)
    cross = np.full((2 * T + 1,) + shp, np.nan)
    raw = {k: np.asarray(F @ U0).T for k, F in F_nb.items()}  # [load, measure]
    scale = max(float(np.abs(r).max()) for r in raw.values())
    for k in range(1, T + 1):
        asym.append(float(np.abs(raw[k] - raw[-k].T).max() / scale))
        s = 0.5 * (raw[k] + raw[-k].T)
        cross[T + k], cross[T - k] = s.reshape(shp), s.T.reshape(shp)
    meta = {**{k: v for k, v in minfo.items() if k != "groups"}, **sinfo, "n_dofs": int(basis.N),
            "n_free_dofs": int(len(I)), "n_nodes": int(basis.mesh.p.shape[1]), "n_tets": int(basis.mesh.t.shape[1]),
            "t_mesh_s": t_mesh, "t_assemble_s": t_asm, "t_total_s": time.perf_counter() - t0,
            "mesh": st.key(), "order": order, "n_quad": n_quad, "reciprocity_rel": asym,
            "depth_block_asymmetry_rel": depth_asym,
            "depth_face_asymmetry_rel": face_asym, "version": FE3D_VERSION, "gear": g.name}
    if g.helix_angle_rad != 0.0:
        meta.update(helix_angle_rad=g.helix_angle_rad, base_helix_angle_rad=g.base_helix_angle_rad, hand=int(hand))
    if betti_check:
        G10 = np.asarray(F_surf @ U[:, ncell:]).T  # load tooth +1 at a, measure tooth 0 at b
        meta["betti_direct_rel"] = float(np.abs(G10 - raw[1].T).max() / np.abs(raw[1]).max())
        meta["invariance_rel"] = float(np.abs(G10 - raw[-1]).max() / np.abs(raw[-1]).max())
    return SegmentInfluence(eps, z_edges, depth, self_flat.reshape(shp), cross, meta)


def _rel_asym(A: np.ndarray, B: np.ndarray) -> float:
    """max |A − Bᵀ| / max |A| (relative asymmetry of a [load, measure] block)."""
    return float(np.abs(A - B.T).max() / np.abs(A).max())


def _self_block(Dp: np.ndarray, n_a: int, n_f: int) -> tuple[np.ndarray, float]:
    """Tooth-0 block [load, measure] from the depth response Dp (surface load, depth measurement:
    not a work-conjugate pair, so Betti does not make it symmetric); returns its symmetric part
    and the relative asymmetry of its face blocks (same profile position, the spur face coupling)."""
    B = Dp.reshape(n_a, n_f, n_a, n_f)
    face = max(_rel_asym(B[a, :, a, :], B[a, :, a, :]) for a in range(n_a))
    return 0.5 * (Dp + Dp.T), face


def clamped_dofs(basis, minfo: dict, st: SegmentMeshSettings) -> np.ndarray:
    """DOFs fixed by the segment's boundary conditions: the rim face r = r_in, and with
    ``st.cut == "clamped"`` the two cut faces too (the cut-condition check)."""
    r_in = minfo["r_in_m"]
    mesh = basis.mesh
    facets = [mesh.facets_satisfying(lambda x: np.hypot(x[0], x[1]) < r_in * (1.0 + 1e-6), boundaries_only=True)]
    web = minfo.get("web_z_m") is not None  # a web: its part of the cuts (r < r_i) clamped too (fe3d_mesh)
    if st.cut == "clamped" or web:
        # boundary facets whose vertices all lie on a cut: the radial plane at the cut's angle a (z = 0),
        # turned by θ'z along a helical face (vertices, not facet midpoints: a twisted cut is curved)
        tw = minfo.get("twist_rad_per_m", 0.0)
        bf = mesh.boundary_facets()
        x, y, z = mesh.p
        below = np.hypot(x, y) < minfo["r_rim_m"] * (1.0 + 1e-9) if st.cut != "clamped" else True
        for a in minfo["cut_angles_rad"]:
            ang = a + tw * z
            on = (np.abs(x * np.sin(ang) - y * np.cos(ang)) < 1e-9) & (x * np.cos(ang) + y * np.sin(ang) > 0) & below
            facets.append(bf[on[mesh.facets[:, bf]].all(axis=0)])
    return basis.get_dofs(facets=np.unique(np.concatenate(facets))).all()



def arrays_digest(*arrays) -> str:
    """sha256 of the arrays' float64 bytes in C order (the tables' ``meta["arrays_sha256"]``: a cached table whose
    numbers were changed after it was written is refused, :func:`load_influence`)."""
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()


def save_influence(tab: SegmentInfluence, path) -> None:
    """Write the coefficients as an npz (no pickle; meta as a JSON string with the arrays' digest), atomically."""
    buf = io.BytesIO()
    meta = {**tab.meta, "arrays_sha256": arrays_digest(tab.roll_rad, tab.z_edges_m, tab.depth_m, tab.self_q,
                                                       tab.cross_q)}
    np.savez_compressed(buf, roll_rad=tab.roll_rad, z_edges_m=tab.z_edges_m, depth_m=tab.depth_m,
                        self_q=tab.self_q, cross_q=tab.cross_q, meta=json.dumps(meta))
    atomic_write_bytes(path, buf.getvalue())


def load_influence(path) -> SegmentInfluence:
    """Read a segment's coefficients; :class:`gearmod.compliance.fe.DamagedTable` when the file is truncated,
    foreign, inconsistent in shape, not finite where it must be, or its numbers differ from the digest it was
    written with (files of an earlier gearmod carry no digest: their shapes and values are checked only)."""
    import zipfile

    from .fe import DamagedTable

    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as d:  # our handle: closed on a bad zip too
            tab = SegmentInfluence(d["roll_rad"], d["z_edges_m"], d["depth_m"], d["self_q"], d["cross_q"],
                                   json.loads(str(d["meta"])))
    except (zipfile.BadZipFile, OSError, EOFError, KeyError, ValueError, TypeError) as e:
        raise DamagedTable(f"{path}: {type(e).__name__}: {e}") from None
    na = tab.roll_rad.shape[0] if tab.roll_rad.ndim == 1 else -1
    nf = tab.z_edges_m.shape[0] - 1 if tab.z_edges_m.ndim == 1 else -1
    c = tab.cross_q
    ok = (na >= 1 and nf >= 1 and isinstance(tab.meta, dict) and tab.depth_m.shape == (na,)
          and tab.self_q.shape == (na, nf, na, nf) and c.ndim == 5 and c.shape[0] % 2 == 1
          and c.shape[1:] == (na, nf, na, nf) and np.isfinite(tab.roll_rad).all() and np.isfinite(tab.z_edges_m).all()
          and bool(np.all(np.diff(tab.z_edges_m) > 0)) and np.isfinite(tab.depth_m).all()
          and np.isfinite(tab.self_q).all() and bool(np.all(np.einsum("ajaj->aj", tab.self_q) > 0)))
    if ok:
        T = (c.shape[0] - 1) // 2
        ok = bool(np.isfinite(np.delete(c, T, axis=0)).all())
    if not ok:
        raise DamagedTable(f"{path}: inconsistent shapes or values")
    want = tab.meta.pop("arrays_sha256", None)  # the file's, not the table's: the meta read is the meta written
    if want is not None and want != arrays_digest(tab.roll_rad, tab.z_edges_m, tab.depth_m, tab.self_q, c):
        raise DamagedTable(f"{path}: its numbers differ from the digest they were written with")
    return tab


def _cached_or_none(path, what: str):
    """``load(path)`` of a cache file, or None (after a message on stderr and removing it) when it is damaged."""
    import sys

    from .fe import DamagedTable

    try:
        return what(path)
    except DamagedTable as e:
        sys.stderr.write(f"gearmod: the 3-D FE cache file {path} is damaged ({e}); rebuilding it\n")
        try:
            path.unlink()
        except OSError:
            pass
        return None


def influence(g: GearGeometry, face_width_m: float | None = None, st: SegmentMeshSettings | None = None, *,
              contact_ratio: float | None = None, n_profile: int = 6, n_face: int = 4, n_quad: int = 6,
              order: int = 2, solver: str = "auto", build: bool = True,
              betti_check: bool = False, hand: int | None = None, web_shift_m: float = 0.0) -> SegmentInfluence:
    """The segment's coefficients from the disk cache, else built and cached (``$GEARMOD_CACHE``).

    face_width_m: default the gear's face width; T: ``st.n_measured``, else ⌈contact_ratio⌉ (≥ 2)
    (for a helical pair pass the total contact ratio ε_γ); ``hand``: :func:`build_influence`.
    """
    st = st or SegmentMeshSettings()
    b = float(g.gear.face_width_m if face_width_m is None else face_width_m)
    if st.n_measured is not None:
        T = int(st.n_measured)
    elif contact_ratio is not None:
        T = n_measured_for(contact_ratio)
    else:
        T = 2
    key = influence_key(g, b, st, T, n_profile, n_face, n_quad, order, betti_check, hand, web_shift_m)
    path = cache_dir() / f"fe3d_{key}.npz"
    if path.exists():
        tab = _cached_or_none(path, load_influence)
        if tab is not None:
            return tab
    if not build:
        raise FileNotFoundError(path.name)
    tab = build_influence(g, b, st, T=T, n_profile=n_profile, n_face=n_face, n_quad=n_quad, order=order,
                          solver=solver, betti_check=betti_check, hand=hand, web_shift_m=web_shift_m)
    try:
        save_influence(tab, path)
    except OSError as e:  # read-only cache: keep the result in memory only
        from .fe import unwritable_cache

        unwritable_cache(path, e)
    return tab


__all__ = ["FE3D_VERSION", "SegmentInfluence", "SegmentMeshSettings", "assemble", "body_term_2d",
           "build_influence", "clamped_dofs", "depth_line_load_compliance", "functionals", "influence",
           "influence_key", "lame", "load_influence", "save_influence", "segment_compliance_2d", "solve_spd"]


# --------------------------------------------------------------------------- body term (2-D whole − 2-D segment)
def body_term_2d(g: GearGeometry, eps, *, rim: float | None = 3.0, T: int = 2, plane: str = "strain"):
    """The body/rim term the rim-clamped segment leaves out, per unit face width [m²/N]:
    B(ε) = g₀ of the 2-D whole gear (bore clamped, :func:`gearmod.compliance.fe.gear_table`, shipped
    or cached tables, interpolated) − the same self term of the 2-D segment (rim clamped at
    r_f − rim·m, cuts free, :func:`segment_compliance_2d`), both with the whole gear's 2-D element
    sizes (``FEMeshSettings``: 0.1 m at the load, 0.25 m on the measured flanks, 2 m in the body)
    and the same load/measurement (load at P(ε), normal displacement at the reference depth).
    The 3-D segment's compliance plus B is then the whole gear's: each part counted once (the
    local terms cancel in the difference because both 2-D models mesh the loaded tooth alike).
    Returns (B, whole, segment) arrays over ``eps``."""
    from .fe import gear_table
    from .fe_mesh import FEMeshSettings

    fs = FEMeshSettings()
    whole_tab = gear_table(g, plane=plane)  # a web: its thickness field, hub clamped (web_body)
    eps = np.asarray(eps, dtype=float)
    whole = np.interp(eps, whole_tab.roll_rad, whole_tab.self_q)
    st = SegmentMeshSettings(h_load=fs.h_load, h_flank=fs.h_flank, h_body=fs.h_body, rim=rim)
    seg, _ = segment_compliance_2d(g, st, T, eps, plane=plane)
    return whole - seg, whole, seg


# --------------------------------------------------------------------------- depth-only line loads (check)
def depth_line_load_compliance(g: GearGeometry, face_width_m: float, st: SegmentMeshSettings, T: int, eps, *,
                               n_face: int, n_quad: int = 6, solver: str = "auto", return_info: bool = False,
                               hand: int | None = None):
    """Per-length compliance [m²/N] (n_a, n_face) under a uniform line load over the whole face at
    each P(ε_a) along n, measured as the cell-averaged normal displacement at the reference depth
    d(ε_a): one right-hand side per profile position, independent of the cell decomposition and of
    the symmetrisation of :func:`build_influence` (its check; mesh convergence). ``return_info``:
    also a dict with the DOF count and the solver's info. Helical (``hand``): the same cells as
    :func:`build_influence` (contact-line pieces, :func:`_cell_grid`), all loaded at once."""
    twist = twist_rate(g, hand)
    p, t, minfo = build_segment(g, face_width_m, st, T, twist_rad_per_m=twist)
    eps = np.asarray(eps, dtype=float)
    inset = 0.02 * minfo["h_load_m"]
    z_edges = np.linspace(0.0, face_width_m, n_face + 1)
    n_a = len(eps)
    surf, deep, dirs, w = _cell_grid(g, eps, z_edges, n_quad, inset, twist)

    basis, K = assemble(p, t, g.gear.material.youngs_modulus_Pa, g.gear.material.poisson_ratio)
    F_line = functionals(basis, surf.reshape(n_a, n_face * n_quad, 3), dirs.reshape(n_a, n_face * n_quad, 3),
                         np.tile(w, n_face) / n_face)  # 1 N over the face
    F_deep = functionals(basis, deep, dirs, w)
    I = basis.complement_dofs(clamped_dofs(basis, minfo, st))
    U = np.zeros((basis.N, n_a))
    comp = np.zeros(basis.N, dtype=np.int64)
    for c in range(3):
        comp[basis.nodal_dofs[c]] = c
        comp[basis.edge_dofs[c]] = c
    U[I], sinfo = solve_spd(K[I][:, I], np.asarray(F_line[:, I].T.todense()), solver,
                            near_null=_rigid_modes(basis.doflocs[:, I], comp[I]))
    u = np.asarray(F_deep @ U).reshape(n_a, n_face, n_a)  # [a_measure, cell, a_load]
    c = np.array([u[a, :, a] for a in range(n_a)]) * face_width_m  # q = 1/b [N/m]
    if return_info:
        return c, {**sinfo, "n_dofs": int(basis.N), "n_free_dofs": int(len(I))}
    return c


# --------------------------------------------------------------------------- 2-D segment (comparisons)
def segment_compliance_2d(g: GearGeometry, st: SegmentMeshSettings, T: int, eps, *, plane: str = "strain"):
    """Per-length compliance [m²/N] of the 2-D segment (same section, rim clamped, cuts free) under a
    unit line load at P(ε) along n, measured at the reference depth d(ε): the 2-D counterpart of
    :meth:`SegmentInfluence.line_load_compliance` (P2 triangles, :func:`gearmod.compliance.fe.solve_point_loads`)."""
    from .fe import solve_point_loads
    from .web_body import thickness_factor

    p, t, minfo = build_segment(g, 1.0, st, T, dim=2)
    eps = np.asarray(eps, dtype=float)
    inset = 0.02 * minfo["h_load_m"]
    P, n = flank_points(g, eps, inset)
    tc = tooth_compliance(g, plane="strain")
    depth = np.interp(eps, tc.roll_rad, tc.half_thickness_m)
    Q = P + (depth - inset)[:, None] * n
    r_in = minfo["r_in_m"]
    clamped = clamp_2d(minfo) if g.gear.has_web else (lambda x: np.hypot(x[0], x[1]) < r_in * (1.0 + 1e-6))
    mat = g.gear.material
    U, info = solve_point_loads(p, t, mat.youngs_modulus_Pa, mat.poisson_ratio, clamped, P, n, Q, n, plane=plane,
                                thickness=thickness_factor(g, p, t) if g.gear.has_web else None)
    return np.diag(U).copy(), info
