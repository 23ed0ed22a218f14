"""Coupled contact over the 3-D FE flank grid of a spur or helical pair (``--stiffness fe3d``, issue 17
item 3; docs/theory.md#helical-pairs-with-fe3d).

Springs i = (slot j, face cell s): the contact line of each slot is cut into the n_face cells of the
3-D tables (:mod:`gearmod.compliance.fe3d`), so the slices of the contact model are the tables'
face cells (``ContactSettings.n_slices`` = n_face, Δz = b/n_face). The compliance between springs
(measure j, s; load l, t) [m/N per N of cell load] is the series sum of the pinion's and the gear's
coefficients along the line of action, as :func:`gearmod.compliance.fe.pair_matrix` does for the
2-D tables: the pinion's at tooth offset j − l, the gear's at l − j, each interpolated linearly in
the profile direction at the roll angles of the contact points of both slots (clipped to the
table's range) — the tooth-0 block (``self_q``, depth-measured) for j = l and the neighbour blocks
(``cross_q``) for j ≠ l, |j − l| clipped to T (the far-field value, as fe.py). The matrix is
symmetrised (its antisymmetric part is the tables' documented non-invariance).

Hertz: the kernel's per-length Weber/Hertz term of each slot at slice width L = Δz (the constant part
of the analytical λ₀ minus the analytical tooth term, as fe.py's ``hertz_A``, and the logarithmic
part κ through the same Hertz linearisation) is added on the diagonal; fe3d measures the tooth-0
block at the reference depth d, so with Δz ≥ d the near field is counted once (fe3d docstring). For
Δz < d the half-space near field along each slot's contact line is added (:func:`near_field_part`,
:mod:`gearmod.compliance.near_field`; when, :data:`NEAR_FIELD`): nothing changes at Δz ≥ d.

Body/rim term (:func:`body_table`): the 2-D whole gear's influence table (bore clamped,
:func:`gearmod.compliance.fe.gear_table`) minus the same table of the 2-D segment (the 3-D segment's
section, rim clamped, cuts free, the whole gear's 2-D element sizes), self (depth) and neighbour
(surface) terms alike — :func:`gearmod.compliance.fe3d.body_term_2d` extended to the neighbour teeth.
It is a per-unit-width compliance [m²/N]; assumption (no source): the rim/body deforms as a plane
section along the face, so 1 N on any cell moves every cell of the measured tooth by B/b (b the face
width). The 2-D segment solve needs the fe extra (gmsh, 0.7 s per gear); it is disk-cached
(:func:`body_table`).

Assumption (stated): the gear's face coordinate runs in the same direction as the pinion's (a spur
tooth's table is mirror-symmetric in z up to mesh noise).

Face widths: both tables are built over the common face width b_c (the contact width), cut into the
model's S slices. Assumption (no source): the overhang of a wider gear (helical28x45's pinion: 1 mm
at each end) is left out, so its stiffening of the end cells is not counted; for equal face widths
(and every spur pair accepted before) nothing changes.

Helical pairs (derived; docs/theory.md#helical-pairs-with-fe3d). The mesh data are the fast model's phased
ones: spring (j, s) is at the roll angles ``roll1[k, j, s]``, ``roll2[k, j, s]`` of slice s's own
phase (offset h z_s tan β_b along the transverse path). The tables' cell (a, c) is the piece of the
contact line through roll angle ε_a at the cell centre (:func:`gearmod.compliance.fe3d._cell_grid`:
ε(z) = ε_a − θ'(z − z_c), θ' = h_g tan β / r the gear's twist, h_g its hand sign, the gear's the
pinion's opposite), so every entry is interpolated at the springs' own roll angles in the profile
direction. Face coordinate: in the contact model the pinion's roll grows along the slices as
dε₁/dz_s = h tan β_b / r_b1 = +θ'₁ and the gear's as dε₂/dz_s = −h tan β_b / r_b2 = +θ'₂, while
along a table's contact line dε/dz = −θ'; the table's z therefore runs opposite to the slice
coordinate for both gears, z_table = b_c/2 − z_s, cell c(s) = S − 1 − s (checked in
tests/unit/test_fe3d_helical_pair.py). Reversing it instead (a zig-zag contact line) moves k0 by
+1.0 % and the PPTE by −6 % on helical28x45 (measured), so the direction matters: the acute and
obtuse face ends of a helical tooth differ.
Projection: the tables are normal compliances (unit load along the flank's 3-D normal, which lies in
the plane of action at β_b to the transverse line of action; the normal displacement measured); the
contact model works in the transverse line of action (F_n = F_t / cos β_b, δ_t = δ_n / cos β_b,
docs/theory.md#helical-contact), so the tooth entries are divided by cos²β_b, as the fast model's
λ₀ is; the Hertz part is the fast model's transverse one, λ₀ − (q₁ + q₂)/(L_s cos²β_b) per spring
(as :func:`gearmod.compliance.face_coupling.elastic_mesh_data`). The 2-D body/rim term is of the
transverse section under a transverse load, so it enters unprojected (assumption: the rim deforms as a
plane transverse section; the axial load component F_n sin β_b is not applied to the body). Within
one tooth the body table holds only B(ε → ε); two cells at different roll angles take √(B(ε_s) B(ε_t))
(:func:`_body_part`, an assumption). β → 0 approaches the spur pair of the same transverse section
(studies/fe3d_helical_pair.py: k0 within 0.02 % at β = 0.5°); β = 0 is the spur code, unchanged.

The equilibrium at one position is the coupled LCP of :func:`gearmod._lsa_twin.lcp_solve` with the
(j, s) springs flattened into one slice (Su = 1, weight 1) and the full matrix: the face coupling
and the neighbour-tooth coupling enter the same complementarity problem.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import limits
from ..errors import GearmodInputError
from .fe import FEMeshData, FEPointOutside, hertz_constant_part, refused_point


def _profile_weights(roll: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """(n, n_a) linear-interpolation weights of roll angles ``roll`` (n,) on ``grid`` (n_a,), clipped."""
    x = np.clip(np.asarray(roll, dtype=float), grid[0], grid[-1])
    i = np.clip(np.searchsorted(grid, x) - 1, 0, len(grid) - 2)
    t = (x - grid[i]) / (grid[i + 1] - grid[i])
    w = np.zeros((x.shape[0], grid.shape[0]))
    w[np.arange(x.shape[0]), i] = 1.0 - t
    w[np.arange(x.shape[0]), i + 1] = t
    return w


def _gear_part(tab, roll: np.ndarray, sign: int) -> np.ndarray:
    """(nv, S, nv, S) [measure j, s, load l, t] of one gear for slot roll angles ``roll`` (nv,) (spur)
    or (nv, S) (helical: one roll angle per face cell, :func:`_gear_part_phased`)."""
    if np.ndim(roll) == 2:
        return _gear_part_phased(tab, roll, sign)
    nv = roll.shape[0]
    S = tab.self_q.shape[1]
    T = tab.T
    wp = _profile_weights(roll, tab.roll_rad)
    out = np.zeros((nv, S, nv, S))
    for j in range(nv):  # measure
        for l_ in range(nv):  # load
            if j == l_:
                # self_q[a (load), t, b (measure), s]
                blk = np.einsum("a,atbs,b->st", wp[l_], tab.self_q, wp[j])
            else:
                k = int(np.clip(sign * (j - l_), -T, T))
                blk = np.einsum("a,atbs,b->st", wp[l_], tab.cross_q[T + k], wp[j])
            out[j, :, l_, :] = blk
    return out


def _gear_part_phased(tab, roll: np.ndarray, sign: int) -> np.ndarray:
    """(nv, S, nv, S) [measure j, s, load l, t] of one gear of a helical pair, ``roll`` (nv, S) the roll
    angle of each spring's contact point (slot j, slice s: the slice's own phase, module docstring).

    Entry (j, s; l, t) = Σ_a Σ_b w_a(ε_lt) g[a, c(t), b, c(s)] w_b(ε_js): the table's cell (a, c) is
    the piece of the contact line through roll angle ε_a at the cell centre, so each spring's cell is
    interpolated at its own roll angle (linear in the profile direction, clipped). c(s) = S − 1 − s:
    the table's face coordinate runs opposite to the pair's slice coordinate (module docstring,
    Helical pairs), for the pinion's and the gear's tables alike."""
    nv, S = roll.shape
    wp = _profile_weights(roll.reshape(-1), tab.roll_rad).reshape(nv, S, -1)
    # out[j, s, l, t] = Σ_a Σ_b wp[l, t, a] g_(j−l)[a, t, b, s] wp[j, s, b]
    return np.einsum("lta,jlatbs,jsb->jslt", wp, _slot_blocks(tab, sign, nv), wp, optimize=True)


def _slot_blocks(tab, sign: int, nv: int) -> np.ndarray:
    """(nv, nv, A, S, A, S) [measure j, load l, a, t, b, s] the table's block of tooth offset
    sign·(j − l) (clipped to ±T; j = l the loaded tooth's own block ``self_q``), face cells reversed
    (c(s) = S − 1 − s, module docstring, Helical pairs)."""
    T = tab.T
    rev = slice(None, None, -1)
    stack = np.concatenate([tab.cross_q[:T], tab.self_q[None], tab.cross_q[T + 1:]])[:, :, rev, :, rev]
    jj = np.arange(nv)
    off = np.where(jj[:, None] == jj[None, :], 0, np.clip(sign * (jj[:, None] - jj[None, :]), -T, T)) + T
    return stack[off]


BODY_VERSION = 1


def _load_body_table(path, key: str):
    """A cached body table (:func:`body_table`); :class:`gearmod.compliance.fe.DamagedTable` when truncated, foreign,
    inconsistent or not what its digest says (files of an earlier gearmod carry none: shapes and values only)."""
    import json
    import zipfile

    from .fe import DamagedTable, GearFETable
    from .fe3d import arrays_digest

    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
            tab = GearFETable(z["roll_rad"], z["self_q"], z["cross_q"], z["depth_m"], {"key": key})
            meta = json.loads(str(z["meta"])) if "meta" in z.files else {}
    except (zipfile.BadZipFile, OSError, EOFError, KeyError, ValueError, TypeError) as e:
        raise DamagedTable(f"{path}: {type(e).__name__}: {e}") from None
    n = tab.roll_rad.shape[0] if tab.roll_rad.ndim == 1 else -1
    ok = (n >= 2 and tab.self_q.shape == (n,) and tab.depth_m.shape == (n,) and tab.cross_q.ndim == 3
          and tab.cross_q.shape[1:] == (n, n) and isinstance(meta, dict) and np.isfinite(tab.roll_rad).all()
          and np.isfinite(tab.self_q).all() and np.isfinite(tab.depth_m).all())
    if not ok:
        raise DamagedTable(f"{path}: inconsistent shapes or values")
    want = meta.get("arrays_sha256")
    if want is not None and want != arrays_digest(tab.roll_rad, tab.self_q, tab.cross_q, tab.depth_m):
        raise DamagedTable(f"{path}: its numbers differ from the digest they were written with")
    return tab


def body_table(g, tab3d, *, plane: str = "strain", build: bool = True):
    """:func:`build_body_table` from the disk cache (``$GEARMOD_CACHE``, ``fe3dbody_<key>.npz``: the gear's
    shape, the segment's rim radius and T, the 2-D whole-gear table's mesh, BODY_VERSION), else built
    (needs the fe extra: gmsh, about a second) and cached; ``build`` False refuses a missing one."""
    import hashlib
    import io as _io
    import json

    from ..io import atomic_write_bytes
    from .fe import cache_dir, gear_table
    from .fe3d import _cached_or_none, _shape_key, arrays_digest

    whole = gear_table(g, plane=plane)  # a web: the 2-D model with its thickness field (web_body)
    d = {"gear": _shape_key(g), "r_in": round(float(tab3d.meta["r_in_m"]), 12), "T": int(tab3d.meta["T"]),
         "whole_mesh": whole.meta.get("mesh"), "plane": plane, "version": BODY_VERSION}
    key = hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:20]
    path = cache_dir() / f"fe3dbody_{key}.npz"
    if path.exists():
        tab = _cached_or_none(path, lambda p: _load_body_table(p, key))
        if tab is not None:
            return tab
    if not build:
        raise FileNotFoundError(path.name)
    tab = build_body_table(g, tab3d, plane=plane)
    buf = _io.BytesIO()
    np.savez(buf, roll_rad=tab.roll_rad, self_q=tab.self_q, cross_q=tab.cross_q, depth_m=tab.depth_m,
             meta=json.dumps({"arrays_sha256": arrays_digest(tab.roll_rad, tab.self_q, tab.cross_q, tab.depth_m)}))
    try:
        atomic_write_bytes(path, buf.getvalue())
    except OSError as e:  # read-only cache: keep it in memory only
        from .fe import unwritable_cache

        unwritable_cache(path, e)
    return tab


def build_body_table(g, tab3d, *, plane: str = "strain"):
    """Body/rim table (a :class:`gearmod.compliance.fe.GearFETable`, per unit width [m²/N]) of gear
    ``g`` for the 3-D segment table ``tab3d``: 2-D whole gear − 2-D segment, on the whole gear's roll
    grid and tooth offsets |t| ≤ T of the 3-D table (module docstring)."""
    from .fe import GearFETable, _rot, flank_points, gear_table, solve_point_loads
    from .fe3d_mesh import SegmentMeshSettings, build_segment, clamp_2d
    from .fe_mesh import FEMeshSettings
    from .web_body import thickness_factor

    whole = gear_table(g, plane=plane)
    T = min(tab3d.T, whole.T)
    fs = FEMeshSettings()
    m3 = tab3d.meta
    st = SegmentMeshSettings(h_load=fs.h_load, h_flank=fs.h_flank, h_body=fs.h_body)
    r_in = float(m3["r_in_m"])
    p, t, minfo = build_segment(g, 1.0, st, int(m3["T"]), dim=2)
    if abs(float(minfo["r_in_m"]) - r_in) > 1e-9:
        raise GearmodInputError("--stiffness", "fe3d: the 2-D segment's rim radius differs from the 3-D table's "
                                               f"({minfo['r_in_m']} vs {r_in} m): regenerate the 3-D table")
    eps = whole.roll_rad
    inset = 0.02 * minfo["h_load_m"]
    P, n = flank_points(g, eps, inset)
    Q = P + (whole.depth_m - inset)[:, None] * n
    probes, dirs = [Q], [n]
    for k in range(-T, T + 1):
        if k:
            probes.append(_rot(P, k, g.z))
            dirs.append(_rot(n, k, g.z))
    clamped = clamp_2d(minfo) if g.gear.has_web else (lambda x: np.hypot(x[0], x[1]) < r_in * (1.0 + 1e-6))
    mat = g.gear.material
    h = thickness_factor(g, p, t) if g.gear.has_web else None
    U, _ = solve_point_loads(p, t, mat.youngs_modulus_Pa, mat.poisson_ratio, clamped, P, n, np.vstack(probes),
                             np.vstack(dirs), plane=plane, thickness=h)
    na = len(eps)
    seg_self = np.diag(U[:na]).copy()
    cross = np.full((2 * T + 1, na, na), np.nan)
    row = na
    for k in range(-T, T + 1):
        if k:
            cross[T + k] = whole.cross_q[whole.T + k] - U[row: row + na].T
            row += na
    for k in range(1, T + 1):  # Betti, as fe.build_gear_table
        s_ = 0.5 * (cross[T + k] + cross[T - k].T)
        cross[T + k], cross[T - k] = s_, s_.T
    return GearFETable(eps, whole.self_q - seg_self, cross, whole.depth_m,
                       {"whole": whole.meta.get("gear"), "segment_r_in_m": r_in, "segment_self_q": seg_self})


def _body_part(btab, roll: np.ndarray, sign: int, S: int, b: float) -> np.ndarray:
    """(nv, S, nv, S) body contribution [m/N]: B_t(ε_l → ε_j)/b on every cell pair (module docstring).
    Helical (``roll`` (nv, S)): each spring at its own roll angle; within one tooth (j = l) the 2-D table
    holds only B(ε → ε), so cells s ≠ t at different roll angles take √(B(ε_s) B(ε_t)) (an assumption,
    no source: symmetric, positive semi-definite, B itself at equal roll angles)."""
    r = np.asarray(roll, dtype=float)
    nv = r.shape[0]
    jj = np.arange(nv)
    if r.ndim == 2:
        rf = r.reshape(-1)  # flat j·S + s
        n = rf.shape[0]
        sl = np.repeat(jj, S)
        dj = sl[:, None] - sl[None, :]
        Bm = btab.cross_at(sign * dj, np.broadcast_to(rf[None, :], (n, n)), np.broadcast_to(rf[:, None], (n, n)))
        sb = np.sqrt(np.maximum(btab.self_at(rf), 0.0))
        same = dj == 0
        Bm[same] = np.outer(sb, sb)[same]
        return (Bm / b).reshape(nv, S, nv, S)
    dj = jj[:, None] - jj[None, :]  # measure j − load l
    Bm = btab.cross_at(sign * dj, np.broadcast_to(r[None, :], (nv, nv)), np.broadcast_to(r[:, None], (nv, nv)))
    Bm[jj, jj] = btab.self_at(r)
    return np.broadcast_to((Bm / b)[:, None, :, None], (nv, S, nv, S))


def pair_matrix_3d(tab1, tab2, roll1: np.ndarray, roll2: np.ndarray, *, face_coupling: bool = True,
                   body=None, cos2_beta_b: float = 1.0) -> np.ndarray:
    """Compliance matrix (nv·S, nv·S) [m/N] of the springs (slot j, face cell s), flat index j·S + s,
    for the pinion/gear tables ``tab1``/``tab2`` (:class:`~gearmod.compliance.fe3d.SegmentInfluence`)
    at the slots' roll angles ``roll1``/``roll2`` (nv,), or, helical, the springs' own roll angles
    (nv, S). ``face_coupling`` False keeps only the entries of equal face cells (s = t): independent
    slices. ``cos2_beta_b`` cos²β_b: the tables' normal compliances (normal load, normal displacement)
    are divided by it, the transverse projection of the contact model (module docstring); the 2-D
    body term is transverse already. 1 (spur) leaves every value as it was."""
    if tab1.self_q.shape[1] != tab2.self_q.shape[1] or not np.allclose(tab1.z_edges_m, tab2.z_edges_m):
        raise GearmodInputError("--stiffness", "fe3d: the pinion and gear tables have different face grids")
    C = _gear_part(tab1, np.asarray(roll1, float), +1) + _gear_part(tab2, np.asarray(roll2, float), -1)
    if cos2_beta_b != 1.0:
        C = C / cos2_beta_b
    nv, S = C.shape[:2]
    if body is not None:
        b = float(tab1.z_edges_m[-1] - tab1.z_edges_m[0])
        C = C + _body_part(body[0], roll1, +1, S, b) + _body_part(body[1], roll2, -1, S, b)
    if not face_coupling:
        C = C * np.eye(S)[None, :, None, :]
    C = C.reshape(nv * S, nv * S)
    return 0.5 * (C + C.T)


def _bilinear(btab, off: np.ndarray, r: np.ndarray) -> np.ndarray:
    """(K, n, n) [measure, load] = ``btab.cross_at(off, r[load], r[measure])`` for the springs' roll angles
    r (K, n) and tooth-offset rows ``off`` (n, n) (+T), the interpolation indices found once per spring."""
    x = btab.roll_rad
    rc = np.clip(r, x[0], x[-1])
    i = np.clip(np.searchsorted(x, rc) - 1, 0, len(x) - 2)
    w = (rc - x[i]) / (x[i + 1] - x[i])
    G = btab.cross_q
    ia, wa = i[:, None, :], w[:, None, :]  # load: columns
    ib, wb = i[:, :, None], w[:, :, None]  # measure: rows
    o = off[None]
    return ((1 - wa) * (1 - wb) * G[o, ia, ib] + wa * (1 - wb) * G[o, ia + 1, ib]
            + (1 - wa) * wb * G[o, ia, ib + 1] + wa * wb * G[o, ia + 1, ib + 1])


def pair_matrices_phased(tab1, tab2, roll1: np.ndarray, roll2: np.ndarray, *, body=None, cos2_beta_b: float = 1.0,
                         chunk: int = 256) -> np.ndarray:
    """:func:`pair_matrix_3d` of a helical pair at K positions at once: roll angles (K, J, S) of every
    spring of every slot, returns (K, J·S, J·S) [m/N] (the same entries, summed in another order:
    equal to rounding, tests/unit/test_fe3d_helical_pair.py). ``chunk`` positions per einsum."""
    if tab1.self_q.shape[1] != tab2.self_q.shape[1] or not np.allclose(tab1.z_edges_m, tab2.z_edges_m):
        raise GearmodInputError("--stiffness", "fe3d: the pinion and gear tables have different face grids")
    r1, r2 = np.asarray(roll1, float), np.asarray(roll2, float)
    K, J, S = r1.shape
    n = J * S
    b = float(tab1.z_edges_m[-1] - tab1.z_edges_m[0])
    jj = np.arange(J)
    parts = [(tab, _slot_blocks(tab, sign, J)) for tab, sign in ((tab1, +1), (tab2, -1))]
    same = np.repeat(jj, S)[:, None] == np.repeat(jj, S)[None, :]
    bparts = []
    sl = np.repeat(jj, S)
    for btab, sign in zip(body or (), (+1, -1), strict=False):
        Tb = btab.T
        offb = np.clip(sign * (sl[:, None] - sl[None, :]), -Tb, Tb) + Tb  # (n, n) [measure, load]
        bparts.append((btab, offb))
    out = np.empty((K, n, n))
    for k0 in range(0, K, chunk):
        ks = slice(k0, min(K, k0 + chunk))
        kk = ks.stop - ks.start
        C = np.zeros((kk, J, S, J, S))
        for (tab, G), r in zip(parts, (r1[ks], r2[ks]), strict=True):
            wp = _profile_weights(r.reshape(-1), tab.roll_rad).reshape(kk, J, S, -1)
            C += np.einsum("klta,jlatbs,kjsb->kjslt", wp, G, wp, optimize=True)
        if cos2_beta_b != 1.0:
            C /= cos2_beta_b
        C = C.reshape(kk, n, n)
        for (btab, offb), r in zip(bparts, (r1[ks], r2[ks]), strict=False):
            Bm = _bilinear(btab, offb, r.reshape(kk, n))
            sb = np.sqrt(np.maximum(btab.self_at(r.reshape(kk, n)), 0.0))
            Bm = np.where(same[None], sb[:, :, None] * sb[:, None, :], Bm)
            C += Bm / b
        out[ks] = 0.5 * (C + C.transpose(0, 2, 1))
    return out


def solve_position(C: np.ndarray, e: np.ndarray, hertz_A: np.ndarray, kappa: float, W: float,
                   *, floor: float = 1e-9, hertz_maxit: int = 60):
    """Equilibrium at one position of springs (nv, S): separations ``e`` (nv, S) [m], full compliance
    ``C`` (nv·S, nv·S) [m/N], Hertz constant part ``hertz_A`` (nv,) [m/N] and log coefficient
    ``kappa`` [m/N] (the kernel's λ = λ₀ − κ(ln F + 1) linearisation), normal load W [N]; helical:
    ``hertz_A`` (nv, S), one per spring, and the transverse quantities of the contact model.

    Returns (F (nv, S) [N], δ [m], converged). Solved with :func:`gearmod._lsa_twin.lcp_solve`
    on one flattened slice."""
    from .._lsa_twin import _hertz_done, lcp_solve

    nv, S = e.shape
    n = nv * S
    hA = np.asarray(hertz_A, float)
    diag0 = np.diag(C).copy() + (hA.reshape(-1) if hA.ndim == 2 else np.repeat(hA, S))
    Cs = C.copy()
    np.fill_diagonal(Cs, 0.0)
    ef = e.reshape(n, 1)
    w = np.ones(1)
    floor_ = floor * W / S
    f0 = np.full((n, 1), W / S / max(nv, 1))
    lam = diag0[:, None] - (kappa * (np.log(f0) + 1.0) if kappa else 0.0)
    es = ef + kappa * f0
    F0 = None
    Fold = None
    dprev = math.inf
    ok_all = True
    for it in range(hertz_maxit):
        F, d, _, ok = lcp_solve(es, lam, Cs, w, W, F0)
        ok_all &= ok
        F0 = F
        diff = float(np.abs(F - Fold).max()) if it > 0 else 0.0
        if kappa == 0.0 or _hertz_done(it, diff, dprev, W):
            return F.reshape(nv, S), d, ok_all
        dprev = diff
        Fold = F.copy()
        fl = np.maximum(F, floor_)
        lam = diag0[:, None] - kappa * (np.log(fl) + 1.0)
        es = ef + kappa * fl
    return F.reshape(nv, S), d, False


def fe3d_model_inputs(model, M: int):
    """(mesh data with every slice solved, hertz_A (M, J) [m/N], or (M, J, S) for a helical pair) of a
    ContactModel whose n_slices equals the tables' n_face: the analytical path's gaps and roll angles,
    the Hertz constant part per slot (helical: per spring, transverse, as
    :func:`gearmod.compliance.face_coupling.elastic_mesh_data`: λ₀ minus the tooth term q/(L_s cos²β_b))."""
    mesh = model.unmirrored(model.mesh_data(M))
    if not mesh.phased:
        return mesh, hertz_constant_part(model, mesh)[0]
    beta_b = model.helix[0]
    Ls = model.geo.contact_width_m / model.settings.n_slices
    ta1, ta2 = model.tooth_tables
    r1c = np.clip(mesh.roll1, ta1.roll_rad[0], ta1.roll_rad[-1])
    r2c = np.clip(mesh.roll2, ta2.roll_rad[0], ta2.roll_rad[-1])
    # the fast model's tooth term with its narrow-face axial factors (ContactModel.axial_factors): the 3-D tables
    # hold the tooth's 3-D response, so the factored term is what they replace
    f1, f2 = model.axial_factors
    q = f1 * ta1.at(r1c) + f2 * ta2.at(r2c)
    return mesh, mesh.lam0 - q / (Ls * math.cos(beta_b) ** 2)


def check_tables(model, tab1, tab2) -> None:
    """Refuse (``--stiffness``) 3-D tables of another helix angle or hand than the pair's gears (a spur
    segment's tables on a helical pair, or a helical gear's tables of the wrong hand)."""
    from .fe3d_mesh import gear_hand_sign

    geo = model.geo
    for which, g, tab in (("pinion", geo.pinion, tab1), ("gear", geo.gear_, tab2)):
        beta = float(tab.meta.get("helix_angle_rad", 0.0))
        want = gear_hand_sign(geo, which) if g.helix_angle_rad else None
        hand = tab.meta.get("hand") if beta else None
        if abs(beta - g.helix_angle_rad) > 1e-12 or hand != want:
            raise GearmodInputError("--stiffness", f"fe3d: the {which}'s 3-D table is of a segment with helix angle "
                                                   f"{math.degrees(beta):g} deg (hand {hand}), the pair's {which} has "
                                                   f"{math.degrees(g.helix_angle_rad):g} deg (hand {want})")


def cos2_beta_b(model) -> float:
    """cos²β_b of the transverse projection (1.0 for spur: the spur values unchanged)."""
    beta_b, _, phased = model.helix
    return math.cos(beta_b) ** 2 if phased else 1.0


def ste_fe3d(model, tab1, tab2, mods=None, M: int = 16, *, face_coupling: bool = True, torque_Nm=None,
             body=None):
    """STE δ(k) [m] (transverse, along the line of action) and loads F (M, J, S) [N] over M positions of
    one design with the fe3d coupled solve; spur and helical pairs (module docstring)."""
    from .._lsa_twin import BIG_HALF, _separations

    S = tab1.self_q.shape[1]
    if model.settings.n_slices != S:
        raise GearmodInputError("--stiffness", f"fe3d: n_slices must equal the tables' face cells ({S}), "
                                               f"got {model.settings.n_slices}")
    check_tables(model, tab1, tab2)
    W = model.load_N(torque_Nm)
    mesh, hertz_A = fe3d_model_inputs(model, M)
    rows, kinds = model.rows_of(mods)
    J = mesh.gap0.shape[1]
    cb2 = cos2_beta_b(model)
    nf = near_field_applies(model.geo, S)
    ste = np.empty(M)
    Fall = np.zeros((M, J, S))
    ok = True
    for k in range(M):
        inw = mesh.gap0[k] < BIG_HALF
        vs = np.flatnonzero(inw.any(axis=1) if mesh.phased else inw)
        e3, _ = _separations(mesh, np.array([k]), rows, kinds, model.kernel_args)
        e = e3[0][vs]
        C = pair_matrix_3d(tab1, tab2, mesh.roll1[k, vs], mesh.roll2[k, vs], face_coupling=face_coupling, body=body,
                           cos2_beta_b=cb2)
        if nf:  # Δz < d (NEAR_FIELD), as fe3d_mesh_data
            Nk = near_field_part(model.geo, tab1, tab2, mesh.roll1[k, vs], mesh.roll2[k, vs], phased=bool(mesh.phased))
            C = C + (Nk if face_coupling else Nk * np.eye(len(vs) * S)) / cb2
        F, d, okk = solve_position(C, e, hertz_A[k, vs], float(mesh.kappa), W)
        ok &= okk
        ste[k] = d
        Fall[k, vs] = F
    return ste, Fall, W, ok


__all__ = ["body_table", "build_body_table", "pair_matrix_3d", "pair_matrices_phased", "solve_position", "ste_fe3d",
           "fe3d_model_inputs", "table_layers", "table_mesh_settings"]


# --------------------------------------------------------------------------- ContactModel path (--stiffness fe3d)
# The 3-D tables --stiffness fe3d uses: the coarse mesh of the shipped fixture (studies/fe3d_fixture.py,
# tests/validation/test_fe3d.py COARSE), 9 profile positions, the contact model's slices as face cells.
# Convergence (docs/REPRODUCTION.md, Study 14, measured on population gears): the mesh within 1.1 % in k0 and
# 0.14 µm in PPTE of 1.5x finer sections or 3x more layers; 9 profile positions within 0.3 % in k0 and
# 0.05 µm in PPTE of 13 and 17 (3 positions, the grid before 2026-12-16: up to 3.8 % and 0.39 µm). The layers
# are a floor: a wide helical face takes more (table_layers; within 0.4 % in k0 and 0.02 µm of twice as many).
# A gear on a web adds the web's own sizes (gearmod.compliance.fe3d_mesh.WEB_MESH, applied by build_segment;
# converged within 1.4 % of 1.5x finer on the segment, docs/REPRODUCTION.md "3-D FE: web and hub").
TABLE_MESH = dict(h_load=0.6, h_flank=1.0, h_body=2.0, n_layers=4)
TABLE_GRID = dict(n_profile=9, n_quad=6, order=2, betti_check=True)
#: The layers of a helical table (:func:`table_layers`): the helix advance per layer at the reference circle,
#: ℓ tan β, at most this many loaded-flank element sizes h_load·m/refine. A measured rule, not derived: the
#: layered mesh is a prism mesh twisted node by node (gearmod.compliance.fe3d_mesh.build_segment), so a layer whose
#: top section is turned by more than about one flank element against its bottom is a row of sheared tetrahedra,
#: and too stiff. Measured (docs/REPRODUCTION.md, Study 14, *Layers of the wide helical tables*): g41 (β 30°, b 60 mm,
#: advance 2.9 m_t per layer with 4 layers) k0 −4.4 % from 4 to 10 layers and −0.85 % from 10 to 20; helical28x45
#: (β 15°, 30 mm, advance 0.65 m_t with 4 layers) −0.30 % from 4 to 12; spur faces are not twisted (≤ 0.17 % at b/m
#: 20). 1.25 × 0.6 m = 0.75 m: 4 layers (TABLE_MESH) on every built-in case and on every face up to b/m 10 at β 15°
#: and b/m 6 at β 30°, so their tables and cache keys are unchanged.
MAX_LAYER_SHIFT = 1.25


def table_layers(g, face_width_m: float, mesh: dict | None = None) -> int:
    """Layers along the face of gear ``g``'s 3-D table over ``face_width_m`` [m]: ``mesh`` (default
    :data:`TABLE_MESH`) n_layers, raised on a helical gear until the helix advance per layer at the reference
    circle, (b / n) tan β, is at most :data:`MAX_LAYER_SHIFT` loaded-flank element sizes h_load·m / refine (m the
    transverse module, the section mesh's unit). Spur: n_layers."""
    mesh = TABLE_MESH if mesh is None else mesh
    n = int(mesh["n_layers"])
    beta = float(g.helix_angle_rad)
    if beta == 0.0:
        return n
    h = MAX_LAYER_SHIFT * float(mesh["h_load"]) * float(g.m) / float(mesh.get("refine", 1.0))
    return max(n, math.ceil(float(face_width_m) * math.tan(abs(beta)) / h - 1e-9))


def table_mesh_settings(g, face_width_m: float):
    """The :class:`gearmod.compliance.fe3d_mesh.SegmentMeshSettings` of gear ``g``'s ``--stiffness fe3d`` table
    over ``face_width_m`` [m]: :data:`TABLE_MESH` with the layers of :func:`table_layers`."""
    from .fe3d_mesh import SegmentMeshSettings

    return SegmentMeshSettings(**dict(TABLE_MESH, n_layers=table_layers(g, face_width_m)))


def fe3d_tables(model, *, build: bool = True):
    """(pinion, gear) 3-D tables of ``model`` (cached on it): n_face = the model's slices, the common
    face width b_c as the table's face width for both gears (module docstring, Face widths), helical
    gears with their own hand (the gear's the pinion's opposite). From ``$GEARMOD_CACHE`` when present
    (keyed by the gear's shape incl. β, the face width, the mesh, the grid and the hand), else built
    (needs the fe extra; 2–16 s per table with TABLE_MESH and TABLE_GRID, docs/REPRODUCTION.md Study 14; a wide
    helical face takes more layers, :func:`table_layers`; a webbed gear's table with fe3d_mesh.WEB_MESH about
    1.5–4 min, docs/REPRODUCTION.md 3-D FE: web and hub)."""
    from .fe3d import influence
    from .fe3d_mesh import gear_hand_sign

    def make():
        geo = model.geo
        S = model.settings.n_slices
        phased = model.helix[2]
        b = geo.contact_width_m
        # helical: T = ⌈ε_γ⌉ (fe3d_mesh: 2⌈ε_γ⌉ + 1 measured teeth); spur: ε_α, as before
        eps = geo.total_contact_ratio if phased else geo.contact_ratio
        out = []
        for k, (which, g) in enumerate((("pinion", geo.pinion), ("gear", geo.gear_))):
            hand = gear_hand_sign(geo, which) if phased else None
            shift = geo.face_centre_offsets_m[k] if g.gear.has_web else 0.0  # the web's place on the common face
            try:
                out.append(influence(g, b, table_mesh_settings(g, b), contact_ratio=eps, n_face=S, build=build,
                                     hand=hand, web_shift_m=shift, **TABLE_GRID))
            except FileNotFoundError as exc:
                raise GearmodInputError("--stiffness", f"fe3d: no cached 3-D table ({exc}) and building it is off"
                                        ) from exc
            except FEPointOutside as exc:
                raise refused_point(exc, "--stiffness", "fe3d", which, g) from exc
        check_tables(model, *out)
        return tuple(out)

    return model.cache.get(("fe3d_tables", model.settings.n_slices), make)


#: the shortest face cell, in Hertz half-widths along the contact line, that the near-field correction serves
#: (docs/REPRODUCTION.md, Study 14, *The near-field correction of short face cells*, reading 6: sound at L/a = 2.2,
#: broken at 2.0 on g37; the margin to 2.5 is an assumption)
MIN_CELL_OVER_HERTZ = 2.5


def max_face_cells(geo, hertz_half_width_m: float | None = None) -> int:
    """The most face cells (= contact-model slices) of --stiffness fe3d: cells of at least
    :data:`MIN_CELL_OVER_HERTZ` Hertz half-widths along the contact line, Δz / cos β_b ≥ 2.5 a, a the half-width
    ``hertz_half_width_m`` [m] of the whole nominal load on one pair (ContactModel._hertz_half_width: the widest
    contact of the nominal load); at least 1. Cells shorter than the reference depth d take the near-field
    correction (:data:`NEAR_FIELD`). Without ``hertz_half_width_m`` (or with ``NEAR_FIELD["slice_cap"]`` set to
    "depth") the rule before the correction, Δz ≥ d: ⌊b / d_max⌋, d_max the largest reference depth of either
    gear. A ContactModel with stiffness 'fe3d' caps its slices at it (the slices reported are the ones used). With
    ``NEAR_FIELD["slice_cap"]`` False (:func:`near_field_options`, an internal switch for measurements) there is
    no cap."""
    cap = NEAR_FIELD["slice_cap"]
    if cap is False:
        return 10**6
    if hertz_half_width_m is None or cap == "depth":
        return max(1, int(geo.contact_width_m // _max_depth(geo)))
    cell = MIN_CELL_OVER_HERTZ * float(hertz_half_width_m) * math.cos(float(geo.base_helix_angle_rad))
    return max(1, int(geo.contact_width_m // cell))


#: The near-field correction of short face cells (:mod:`gearmod.compliance.near_field`;
#: docs/theory.md#near-field-of-short-face-cells). ``mode``: "below_depth" (default) adds it to a slot's cells when the
#: face cell Δz = b/S is below the largest reference depth of either gear (the rule the tables enforced before, so
#: every result at Δz ≥ d is unchanged bit for bit), "always" at every Δz (measurement), "off" never. ``ends``: the
#: face-end assumption of :func:`gearmod.compliance.near_field.near_field_matrix`. ``slice_cap``: ContactModel's cap on
#: fe3d's slices (:func:`max_face_cells`): True (default) cells of MIN_CELL_OVER_HERTZ Hertz half-widths, "depth"
#: the rule before the correction (Δz ≥ d), False none. Internal switches (no CLI flag): set them with
#: :func:`near_field_options`; they hold in this process only (worker processes, a Pool's or Dask's, use the
#: defaults).
NEAR_FIELD = {"mode": "below_depth", "ends": "mirror", "slice_cap": True}
NEAR_FIELD_MODES = ("below_depth", "always", "off")


class near_field_options:
    """Context manager setting :data:`NEAR_FIELD` (``mode``, ``ends``, ``slice_cap``) for its body, restoring
    the previous values on exit (studies/s14_fe3d_population.py ``--near-field``; tests)."""

    def __init__(self, **kw):
        from .near_field import ENDS

        bad = set(kw) - set(NEAR_FIELD)
        if bad:
            raise GearmodInputError("near_field", f"unknown option(s) {', '.join(sorted(bad))}")
        if kw.get("mode", "below_depth") not in NEAR_FIELD_MODES:
            raise GearmodInputError("near_field", f"mode must be one of {', '.join(NEAR_FIELD_MODES)}")
        if kw.get("ends", "mirror") not in ENDS:
            raise GearmodInputError("near_field", f"ends must be one of {', '.join(ENDS)}")
        if kw.get("slice_cap", True) not in (True, False, "depth"):
            raise GearmodInputError("near_field", "slice_cap must be True, False or 'depth'")
        self.kw, self.old = kw, None

    def __enter__(self):
        self.old = dict(NEAR_FIELD)
        NEAR_FIELD.update(self.kw)
        return NEAR_FIELD

    def __exit__(self, *exc):
        NEAR_FIELD.clear()
        NEAR_FIELD.update(self.old)
        return False


def near_field_applies(geo, S: int, mode: str | None = None) -> bool:
    """Whether the near-field correction is added at S face cells (:data:`NEAR_FIELD` ``mode``)."""
    mode = NEAR_FIELD["mode"] if mode is None else mode
    if mode == "off":
        return False
    if mode == "always":
        return True
    return geo.contact_width_m / S < _max_depth(geo)


def near_field_part(geo, tab1, tab2, roll1, roll2, *, phased: bool, ends: str | None = None) -> np.ndarray:
    """Near-field correction (…, J·S, J·S) [m/N] of the springs (slot j, face cell s) (flat j·S + s) for the
    slots' roll angles ``roll1``/``roll2`` (…, J) (spur) or, ``phased``, the springs' own (…, J, S) (helical):
    within each slot the pinion's plus the gear's :func:`gearmod.compliance.near_field.near_field_matrix` (their E, ν;
    the reference depth of each table interpolated at the spring's roll angle, clipped to the table's range),
    zero between slots (another contact line, another tooth pair). A normal compliance (normal load, normal
    approach), to be divided by cos²β_b with the tables' entries. The cells' length along the contact line
    is L = Δz / cos β_b (helical: the contact-line piece of one slice, the length the kernel's Weber term of a
    slice takes, ``Lh`` of ContactModel.mesh_data; spur L = Δz)."""
    from .near_field import near_field_matrix

    ends = NEAR_FIELD["ends"] if ends is None else ends
    S = tab1.self_q.shape[1]
    b = float(tab1.z_edges_m[-1] - tab1.z_edges_m[0])
    L = b / S / math.cos(geo.base_helix_angle_rad)
    r1, r2 = np.asarray(roll1, float), np.asarray(roll2, float)
    if not phased:  # spur: one roll angle per slot, the same for its cells
        r1 = np.repeat(r1[..., None], S, axis=-1)
        r2 = np.repeat(r2[..., None], S, axis=-1)
    N = 0.0
    for tab, g, r in ((tab1, geo.pinion, r1), (tab2, geo.gear_, r2)):
        d = np.interp(np.clip(r, tab.roll_rad[0], tab.roll_rad[-1]), tab.roll_rad, tab.depth_m)
        mat = g.gear.material
        N = N + near_field_matrix(L, d, mat.youngs_modulus_Pa, mat.poisson_ratio, ends=ends)  # (…, J, S, S)
    J = N.shape[-3]
    out = np.zeros(N.shape[:-3] + (J, S, J, S))
    for j in range(J):
        out[..., j, :, j, :] = N[..., j, :, :]
    return out.reshape(N.shape[:-3] + (J * S, J * S))


def _max_depth(geo) -> float:
    """The largest reference depth d [m] of either gear of the pair (:func:`tooth_depth`)."""
    return max(float(np.max(tooth_depth(g))) for g in (geo.pinion, geo.gear_))


def tooth_depth(g) -> np.ndarray:
    """The reference depths d(ε) [m] (the tooth half-thickness, as the 2-D tables; fe3d docstring)."""
    from .analytical import tooth_compliance

    return np.asarray(tooth_compliance(g, plane="strain").half_thickness_m)


def _body_tables(model, t1, t2):
    """(pinion, gear) :func:`body_table`, a point outside a 2-D body refused naming --stiffness."""
    out = []
    for which, g, t in (("pinion", model.geo.pinion, t1), ("gear", model.geo.gear_, t2)):
        try:
            out.append(body_table(g, t))
        except FEPointOutside as exc:
            raise refused_point(exc, "--stiffness", "fe3d", which, g) from exc
    return tuple(out)


def fe3d_mesh_data(model, M: int):
    """MeshData with the full spring matrix ``C_full`` (M, J·S, J·S) [m/N] for the kernel's full coupled
    solve (cached on the model): gaps, roll angles, pressure factors from the analytical path (every
    slice solved), tooth + neighbour + face coupling from the 3-D tables, the 2-D body term, the Hertz
    constant part on the diagonal; no separate wind-up (the body term replaces it)."""
    _fe3d_guard(model, M, full=True)

    def make():
        fields, fill = _fe3d_parts(model, M)
        return FE3DMeshData(**fields, C_full=np.ascontiguousarray(fill(np.arange(M))))

    return model.cache.get(("fe3d_mesh", M, NEAR_FIELD["mode"], NEAR_FIELD["ends"]), make)


def fe3d_partial_mesh_data(model, M: int):
    """:func:`fe3d_mesh_data` as a :class:`gearmod.engine.PartialFullMatrix` (cached on the model): ``C_full``
    built only at the positions its ``ensure`` is given (converged mode's golden brackets), the same entries
    there."""
    from ..engine import PartialFullMatrix

    _fe3d_guard(model, M, full=False)

    def make():
        fields, fill = _fe3d_parts(model, M)
        n = fields["gap0"].shape[1] * fields["crown_z_m"].shape[0]  # the springs fill() returns: slots × slices
        return PartialFullMatrix(FE3DMeshData(**fields, C_full=_zeros_c_full(M, n, "--stiffness")), fill,
                                 "--stiffness")

    return model.cache.get(("fe3d_mesh_partial", M, NEAR_FIELD["mode"], NEAR_FIELD["ends"]), make)


def _zeros_c_full(M: int, n: int, field: str) -> np.ndarray:
    """np.zeros((M, n, n)): pages not written cost no memory; a refusal naming ``field`` if even the address
    space cannot be had (MemoryError)."""
    try:
        return np.zeros((M, n, n))
    except MemoryError as exc:
        raise GearmodInputError(field, f"no address space for a {8.0 * M * n * n / 1024**3:.1f} GiB spring matrix "
                                       f"({M} positions, {n} springs): use fewer --slices or --samples") from exc


def _fe3d_guard(model, M: int, *, full: bool) -> None:
    """Refuses the oracle mode and, ``full``, a C_full of ``model`` at M positions above MAX_ESTIMATE_BYTES."""
    if model.settings.oracle:
        raise GearmodInputError("--stiffness", "the oracle mode (constant pair stiffness) has no FE compliances")
    J, S = model.n_slots, model.settings.n_slices
    need = 8.0 * M * (J * S) ** 2  # bytes of C_full, dense (M, J·S, J·S) float64
    if full and need > limits.MAX_ESTIMATE_BYTES:
        raise GearmodInputError("--stiffness", f"fe3d at {S} slices and {M} positions needs a "
                                               f"{need / 1024**3:.1f} GiB spring matrix (positions × "
                                               f"(slots·slices)², {J} slots; limit "
                                               f"{limits.MAX_ESTIMATE_BYTES / 1024**3:.1f} GiB): use fewer "
                                               "--slices or --samples")


def _fe3d_parts(model, M: int):
    """(the FE3DMeshData fields but ``C_full``, fill) of :func:`fe3d_mesh_data`: ``fill(idx)`` the spring matrices
    (len(idx), J·S, J·S) [m/N] at positions ``idx`` — the same computation position by position (helical: in
    chunks of positions, so equal to rounding)."""
    t1, t2 = fe3d_tables(model)
    body = model.cache.get(("fe3d_body", model.settings.n_slices), lambda: _body_tables(model, t1, t2))
    mesh, hertz_A = fe3d_model_inputs(model, M)
    phased = bool(mesh.phased)
    cb2 = cos2_beta_b(model)
    J = mesh.gap0.shape[1]
    S = mesh.crown_z_m.shape[0]
    nf = near_field_applies(model.geo, S)  # Δz < d (NEAR_FIELD): the half-space near field of short cells

    def fill(idx):
        K = len(idx)
        r1, r2, hA = mesh.roll1[idx], mesh.roll2[idx], hertz_A[idx]
        if phased:  # all positions at once (the spur loop below is kept as it was: bit-identical)
            Cf = pair_matrices_phased(t1, t2, r1, r2, body=body, cos2_beta_b=cb2)
            Cf[:, np.arange(J * S), np.arange(J * S)] += hA.reshape(K, J * S)
        else:
            Cf = np.empty((K, J * S, J * S))
            for k in range(K):
                C = pair_matrix_3d(t1, t2, r1[k], r2[k], body=body)
                C[np.arange(J * S), np.arange(J * S)] += np.repeat(hA[k], S)
                Cf[k] = C
        if nf:
            Cf += near_field_part(model.geo, t1, t2, r1, r2, phased=phased) / cb2
        return Cf

    fields = {f: getattr(mesh, f) for f in mesh.__dataclass_fields__}
    fields.update(windup_m_per_N=0.0, C=np.zeros((M, J, J)), slice_width_m=float(model.geo.contact_width_m / S))
    return fields, fill


@dataclass(frozen=True)
class FE3DMeshData(FEMeshData):
    """:class:`~gearmod.compliance.fe.FEMeshData` with the full spring matrix ``C_full`` (M, J·S, J·S)
    [m/N], flat index j·S + s, Hertz constant part on the diagonal (the ``C`` field is zero and
    unused). Solved by the compiled kernel's full-matrix solver (SOLVER_FULL, cython_ext/_full_solver.pxi;
    twin gearmod._lsa_twin._solve_full_one, the test oracle)."""

    C_full: np.ndarray = None

__all__ += ["FE3DMeshData", "check_tables", "cos2_beta_b", "fe3d_mesh_data", "fe3d_partial_mesh_data", "fe3d_tables",
            "NEAR_FIELD", "near_field_applies", "near_field_options", "near_field_part"]
