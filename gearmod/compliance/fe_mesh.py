"""gmsh meshing of a whole gear on its real generated shape (issue 4).

Choice (docs/theory.md#tooth-compliance): the *whole gear* is meshed — every tooth on its generated outline
(trochoidal fillet + involute + tip round, :meth:`GearGeometry.right_flank`), the body
down to the bore circle, which is clamped. A sector would need cut-face conditions that
reproduce the wind-up of the whole body; the whole gear needs none and costs little
because only a few teeth are meshed finely:

- tooth 0 (the loaded tooth, centred on +y, loaded on its right flank x > 0): element
  size ``h_load`` on that flank (Distance + Threshold size field);
- teeth −T..T (the neighbours whose flank displacements are measured): ``h_flank`` on
  their right flanks;
- every other tooth and the rim: ``h_tooth`` down to r_f − m, growing linearly to
  ``h_body`` towards the bore (MathEval field).

Far teeth are drawn with fewer outline points (splines through them, so the shape stays
smooth). Mesh settings scale with the module m and a refinement factor ``refine``
(sizes divided by it). gmsh is imported lazily: it is the optional ``fe`` extra.

Frame: gear centre at the origin, tooth 0 on +y, tooth k rotated clockwise by 2πk/z
(as :meth:`GearGeometry.gear_outline`), so tooth +1 lies on the loaded-flank side.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import GearmodInputError
from ..geometry import GearGeometry


@dataclass(frozen=True)
class FEMeshSettings:
    """Element sizes as fractions of the module, and the refinement factor.

    h_load : on the loaded flank of tooth 0 [× m]
    h_flank : on the right flanks of teeth −n_measured..n_measured [× m]
    h_tooth : on every other tooth and the rim [× m]
    h_body : at the bore [× m]
    refine : all sizes are divided by it (mesh convergence study)
    n_measured : neighbours on each side whose flanks are meshed at h_flank
    """

    h_load: float = 0.1
    h_flank: float = 0.25
    h_tooth: float = 0.5
    h_body: float = 2.0
    refine: float = 1.0
    n_measured: int = 3

    def key(self) -> dict:
        return asdict(self)


def require_fe():
    """Import gmsh and skfem, or raise the input error of the missing ``fe`` extra."""
    try:
        import gmsh  # noqa: F401
        import skfem  # noqa: F401
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise GearmodInputError("--stiffness", "needs the fe extra: pip install gearmod[fe]") from exc
    return gmsh, skfem


@contextmanager
def gmsh_session(model_name: str):
    """A fresh gmsh session (quiet, one thread) holding the model ``model_name``, finalized on exit;
    yields the gmsh module (the 2-D gear mesh here and the 3-D segment and block of fe3d_mesh)."""
    gmsh, _ = require_fe()
    if gmsh.isInitialized():
        gmsh.finalize()
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add(model_name)
        yield gmsh
    finally:
        gmsh.finalize()



def threshold_field(f, in_field: int, size_min: float, size_max: float, dist_min: float) -> int:
    """A gmsh Threshold size field on ``in_field`` (a Distance field): ``size_min`` [m] up to ``dist_min`` [m]
    from its curves, growing linearly to ``size_max`` over 2 (size_max − size_min) beyond (the grading every
    mesh of gearmod uses); returns the field's tag. ``f`` is ``gmsh.model.mesh.field``."""
    th = f.add("Threshold")
    f.setNumber(th, "InField", in_field)
    f.setNumber(th, "SizeMin", size_min)
    f.setNumber(th, "SizeMax", size_max)
    f.setNumber(th, "DistMin", dist_min)
    f.setNumber(th, "DistMax", dist_min + 2.0 * (size_max - size_min))
    return th

def _rot(pts: np.ndarray, k: int, z: int) -> np.ndarray:
    """Rotate points clockwise by 2πk/z (tooth k of gear_outline)."""
    a = -2.0 * math.pi * k / z
    c, s = math.cos(a), math.sin(a)
    return pts @ np.array([[c, -s], [s, c]]).T


def _flank_segments(g: GearGeometry, fine: bool) -> list[np.ndarray]:
    """Right half-outline of one pitch as curve segments, from the tip centreline down.

    Segments: tip land + round, involute, fillet, root arc to the space centre (each an
    (n, 2) array ordered from the centreline outwards, consecutive segments sharing ends).
    """
    nf, ni, nr = (40, 60, 10) if fine else (8, 10, 5)
    fil = g.fillet_points(nf)
    tr = g.tip_round
    inv_pts = g.involute_points(g.r_form, tr["tangency_radius"], ni)
    prof = g.right_flank(n_fillet=nf, n_involute=ni, n_round=nr)
    n_fi = nf + ni - 1  # rows of fillet + involute in prof
    rnd_land = prof[n_fi - 1:]  # from the involute/round tangency to the centreline
    th0, thf = math.pi / g.z, g.root_half_angle
    ang = np.linspace(thf, th0, 6 if fine else 3)
    root = g.rf * np.column_stack([np.sin(ang), np.cos(ang)])
    root[0] = fil[0]
    return [rnd_land[::-1], inv_pts[::-1], fil[::-1], root]


def compact_mesh(xyz: np.ndarray, ntags, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """gmsh nodes and cells as (p (dim, N), t (k, n)): the cells' node tags mapped to 0-based indices,
    nodes no cell uses dropped (shared by the 2-D and 3-D meshers)."""
    order = np.full(int(np.max(ntags)) + 1, -1, dtype=np.int64)
    order[np.asarray(ntags, dtype=np.int64)] = np.arange(len(ntags))
    t = order[cells]
    used = np.unique(t)
    remap = np.full(len(xyz), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return xyz[used].T.copy(), remap[t].T.copy()


def build_mesh(g: GearGeometry, st: FEMeshSettings, *, web: bool = False):
    """Mesh the whole gear with gmsh; returns (p (2, N) [m], t (3, n_tri), info dict).

    ``info["loaded_flank"]``: dense polyline of the loaded flank (tooth 0, right side).
    ``web`` (a gear with a web, docs/cases.md#web-and-hub; :mod:`gearmod.compliance.web_body`): the
    inner circle is the hub's (r_hub) and the rim's inner circle r_i is an interior line of the mesh,
    so that every triangle lies in the rim or in the web; False: the mesh as it always was.
    """
    z, m = g.z, g.m
    hl, hf, ht, hb = (x * m / st.refine for x in (st.h_load, st.h_flank, st.h_tooth, st.h_body))
    T = st.n_measured
    with gmsh_session(f"gear_{g.name}") as gmsh:
        geo = gmsh.model.geo
        segs_all = []  # (tooth index kk, is right flank segment, points)
        for k in range(z):
            kk = k if k <= z // 2 else k - z  # signed tooth index
            segs = _flank_segments(g, abs(kk) <= T)
            mirror = [s[::-1] * np.array([-1.0, 1.0]) for s in segs[::-1]]  # left: space centre -> tip
            for i, s in enumerate(mirror + segs):  # clockwise seen from +y
                segs_all.append((kk, 4 <= i <= 6, _rot(s, k, z)))
        n = len(segs_all)
        starts = [geo.addPoint(s[2][0, 0], s[2][0, 1], 0.0) for s in segs_all]
        curves = []
        flank_curves: dict[int, list[int]] = {}
        for i, (kk, is_flank, pts) in enumerate(segs_all):
            tags = [starts[i]] + [geo.addPoint(q[0], q[1], 0.0) for q in pts[1:-1]] + [starts[(i + 1) % n]]
            c = geo.addSpline(tags) if len(tags) > 2 else geo.addLine(tags[0], tags[1])
            curves.append(c)
            if is_flank:
                flank_curves.setdefault(kk, []).append(c)
        outer = geo.addCurveLoop(curves)
        c0 = geo.addPoint(0.0, 0.0, 0.0)

        def circle(r):
            bp = [geo.addPoint(r * math.cos(a), r * math.sin(a), 0.0) for a in np.arange(4) * math.pi / 2]
            return geo.addCurveLoop([geo.addCircleArc(bp[i], c0, bp[(i + 1) % 4]) for i in range(4)])

        inner = circle(g.ri)
        geo.addPlaneSurface([outer, inner])
        if web:
            geo.addPlaneSurface([inner, circle(g.r_hub)])
        geo.synchronize()
        f = gmsh.model.mesh.field
        d_load = f.add("Distance")
        f.setNumbers(d_load, "CurvesList", flank_curves[0])
        f.setNumber(d_load, "Sampling", 400)
        th_load = threshold_field(f, d_load, hl, hb, 4 * hl)
        d_fl = f.add("Distance")
        f.setNumbers(d_fl, "CurvesList", [c for kk, cs in flank_curves.items() if kk != 0 for c in cs])
        f.setNumber(d_fl, "Sampling", 100)
        th_fl = threshold_field(f, d_fl, hf, hb, 2 * hf)
        body = f.add("MathEval")
        r0 = g.rf - m
        f.setString(body, "F", f"min({hb}, max({ht}, {ht} + ({r0} - sqrt(x*x+y*y)) * 0.6))")
        fmin = f.add("Min")
        f.setNumbers(fmin, "FieldsList", [th_load, th_fl, body])
        f.setAsBackgroundMesh(fmin)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.model.mesh.generate(2)
        ntags, coords, _ = gmsh.model.mesh.getNodes()
        etypes, etags, enodes = gmsh.model.mesh.getElements(2)
        tri = None
        for et, en in zip(etypes, enodes, strict=True):
            if et == 2:
                tri = np.asarray(en, dtype=np.int64).reshape(-1, 3)
        if tri is None:
            raise RuntimeError("gmsh produced no triangles")
    p, t = compact_mesh(np.asarray(coords).reshape(-1, 3)[:, :2], ntags, tri)
    # counter-clockwise triangles
    a = p[:, t[1]] - p[:, t[0]]
    b = p[:, t[2]] - p[:, t[0]]
    neg = a[0] * b[1] - a[1] * b[0] < 0
    t[1, neg], t[2, neg] = t[2, neg].copy(), t[1, neg].copy()
    return p, t, {"h_load_m": hl, "h_flank_m": hf, "h_tooth_m": ht, "h_body_m": hb}

