"""gmsh (OpenCASCADE) mesh of a spur- or helical-gear *segment* for the 3-D FE reference (issue 17).

Geometry. The 2-D section is the one the whole-gear 2-D model meshes
(:mod:`gearmod.compliance.fe_mesh`): every tooth on its rack-generated outline (trochoidal
fillet + involute + tip round, :meth:`GearGeometry.right_flank`, the same curve segments
``fe_mesh._flank_segments``), here only for the teeth k = −(T+n_buffer) .. T+n_buffer with

    T = ⌈ε_γ⌉ (≥ 2),  2T + 1 ≥ 5 loaded (measured) teeth + n_buffer (default 1) buffer teeth at each cut,

closed by two radial *cut lines* through the space centres outside the buffer teeth and an
arc at the rim radius r_in = max(r_i, r_f − rim·m) (``rim=None``: the bore r_i). The section
is extruded along z over the face width b (OCC ``extrude``), then meshed with linear
tetrahedra (scikit-fem adds the P2 mid-side nodes, straight-sided). Helical gears: the section is
the gear's transverse one (:class:`GearGeometry` built with the pair's β: m_t, α_t, s_t), swept
along the face with the helix twist θ'z (:func:`twist_rate`, :func:`build_segment`).

Boundary conditions (stated here, applied in :mod:`gearmod.compliance.fe3d`):

- rim face r = r_in ("bore" group): clamped. With the default rim thickness (3 m below the
  root) the segment supplies the *local* tooth terms (bending, shear, foundation, neighbour
  coupling through the rim); the body wind-up is the 2-D whole-gear model's term
  (docs/theory.md#3-d-finite-element-reference-groundwork), so it is not counted twice.
- cut faces ("cut" group): traction-free (``cut="free"``, the default). The segment has
  2T + 1 measured teeth, T = ⌈ε_γ⌉ ≥ 2 (issue 17: 2⌈ε_γ⌉ + 1, at least 5), plus ``n_buffer``
  (default 1) buffer teeth at each cut, so each cut lies 1½ pitches outside the outermost
  measured flank. The condition is checked by changing it: a second buffer tooth, or clamped
  cut faces (``cut="clamped"``), moves no coefficient of any measured tooth by more than 0.22 %
  resp. 0.43 % of the loaded tooth's own-cell compliance (coarse test mesh,
  tests/validation/test_fe3d.py, bound 1 %). Relative to themselves the outermost teeth's
  (k = ±T) coefficients move 12 % resp. 26 %, but they are 2 % of the own-cell term; a user who
  needs them to a few per cent sets ``n_buffer=2``.
- end faces z = 0, b and every flank: traction-free.
- a gear with a web (``web_thickness_mm``, docs/cases.md#web-and-hub): the section carries the whole
  rim down to r_i (``bore_diameter_mm``/2, the rim's inner radius) and below it the web sector down to
  the hub radius; the rim part is extruded over the face, the web part only over z₀ ≤ z ≤ z₁ (its
  thickness about its offset mid-plane; layered meshes only, the web's faces are layer boundaries).
  Clamped: the hub face r = r_hub (the hub rigid, an assumption) *and the web's part of the cut faces*
  (r < r_i); the rim's part of the cuts stays free. Reason (measured, tractor28x43's gear with a
  108 mm rim on a 60 mm hub, 2-D): with free web cuts the sector bends as a fan, a mode the whole web
  does not have — the 2-D segment is 1.4–3.4 times as compliant as the 2-D whole gear, so "segment +
  (whole − segment)" would subtract large numbers; with the web cuts clamped the segment is 52–91 % of
  the whole gear (t_w 4–22.5 mm), and the whole-gear correction is positive, as for a solid disc.

Frame: gear centre at the origin, tooth 0 on +y, tooth k rotated clockwise by 2πk/z (as
:mod:`gearmod.compliance.fe_mesh`), loaded on its right flank (x > 0); z along the axis,
0 ≤ z ≤ b.

Mesh sizes (fractions of m, divided by ``refine``): ``h_load`` within a band of the loaded
flank of tooth 0 (Distance + Threshold on the flank surfaces), ``h_flank`` on the right flanks
of the other measured teeth, ``h_body`` elsewhere. A segment with a web adds :data:`WEB_MESH` (sizes × m
/ ``refine``): ``h_junction`` within a band about the rim's inner arc r_i, where the web meets the rim,
and layers no higher than ``h_z`` in every piece of the face (the rim's overhang beside the web
included); measured (tractor28x43's gear, 8 mm web, the segment's face-averaged line-load compliance
at 3 profile positions): without them the coarse tables were 1.9–4.5 % too stiff against the default
refined 1.5×, with them 0.15–1.1 % (docs/theory.md#web-and-hub). gmsh is imported lazily (``fe`` extra).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..errors import GearmodInputError
from ..geometry import GearGeometry
from .fe_mesh import _flank_segments, _rot, compact_mesh, gmsh_session, require_fe, threshold_field  # noqa: F401 - require_fe re-exported (fe3d)


@dataclass(frozen=True)
class SegmentMeshSettings:
    """Mesh settings of the 3-D segment (sizes × m; see the module docstring).

    h_load, h_flank, h_body : element sizes at the loaded flank, the other measured flanks, elsewhere
    refine : all sizes divided by it (mesh convergence)
    rim : rim thickness below the root circle [× m]; None: down to the bore (a gear with a web: not used,
        the segment carries its whole rim and the web sector, :func:`rim_radius`)
    n_measured : T, measured teeth on each side of tooth 0; None: ⌈ε_γ⌉ of the pair (at least 2)
    n_layers : None: unstructured tetrahedra (3-D size fields); an integer: the 2-D section mesh
        (2-D size fields) extruded in n_layers equal layers, each prism split into 3 tetrahedra —
        coarse along the face, where the fields of a spur segment vary slowly (wide segments)
    n_buffer : buffer teeth outside the measured ones at each cut (default 1, the issue's segment)
    cut : cut-face condition, ``free`` (traction-free, the default) or ``clamped`` (the check that
        the measured coefficients do not depend on it, tests/validation/test_fe3d.py)
    """

    h_load: float = 0.35
    h_flank: float = 0.7
    h_body: float = 1.4
    refine: float = 1.0
    rim: float | None = 3.0
    n_measured: int | None = None
    n_layers: int | None = None
    n_buffer: int = 1
    cut: str = "free"

    def __post_init__(self):
        if not (isinstance(self.n_buffer, int) and self.n_buffer >= 1):
            raise GearmodInputError("n_buffer", f"buffer teeth at each cut: an integer >= 1, got {self.n_buffer!r}")
        if self.cut not in ("free", "clamped"):
            raise GearmodInputError("cut", f"cut-face condition 'free' or 'clamped', got {self.cut!r}")

    def key(self) -> dict:
        return asdict(self)


def n_measured_for(contact_ratio: float) -> int:
    """T = ⌈ε_γ⌉, at least 2 (so 2T + 1 ≥ 5 loaded teeth); ``contact_ratio`` is the total contact
    ratio ε_γ = ε_α + ε_β (spur: ε_α), issue 17."""
    if not math.isfinite(contact_ratio) or contact_ratio <= 0:
        raise GearmodInputError("contact_ratio", f"must be a positive number, got {contact_ratio!r}")
    return max(2, math.ceil(contact_ratio - 1e-9))


def rim_radius(g: GearGeometry, st: SegmentMeshSettings) -> float:
    """The clamped radius r_in [m]: max(r_i, r_f − rim·m); rim None → r_i. A gear with a web
    (docs/cases.md#web-and-hub): the hub radius, whatever ``rim`` says — the segment carries its whole
    rim (down to r_i, the rim's inner radius) and the web sector below it (:func:`build_segment`)."""
    if g.gear.has_web:
        return g.r_hub
    if st.rim is None:
        return g.ri
    if not st.rim > 0:
        raise GearmodInputError("rim", f"rim thickness must be > 0 (× module), got {st.rim!r}")
    return max(g.ri, g.rf - st.rim * g.m)


def _section_curves(g: GearGeometry, T: int, n_buffer: int = 1):
    """Segment outline as point arrays (clockwise, consecutive arrays share end points).

    Returns (segs, kinds): kinds[i] = (tooth index, segment name) with names ``round``,
    ``involute``, ``fillet``, ``root`` of the right half and ``L...`` of the left half.
    """
    names = ["round", "involute", "fillet", "root"]
    segs, kinds = [], []
    for k in range(-(T + n_buffer), T + n_buffer + 1):
        right = _flank_segments(g, True)
        left = [s[::-1] * np.array([-1.0, 1.0]) for s in right[::-1]]
        for nm, s in zip(["Lroot", "Lfillet", "Linvolute", "Lround"] + names, left + right, strict=True):
            segs.append(_rot(s, k, g.z))
            kinds.append((k, nm))
    return segs, kinds


def twist_rate(g: GearGeometry, hand: int | None) -> float:
    """Helix twist θ'(z) = h tan β / r [rad/m] of a helical tooth about the axis (r the transverse
    reference radius, β the reference helix angle, h = +1 right hand, −1 left hand; 0 for spur).

    A helix of angle β at radius r advances r dθ/dz = tan β (the definition of the helix angle),
    so the transverse section at height z is the one at z = 0 rotated by θ'z — a rigid rotation,
    the same at every radius (at r_b it gives tan β_b = tan β · r_b/r, ISO 21771's base helix).
    Sign: in the right-handed frame (x, y, z) a right-hand helix turns counter-clockwise (θ > 0)
    as z grows, whichever way the frame is turned, so the loaded-flank-on-+x frame of either
    gear keeps the gear's hand. ``hand``: the gear's hand sign (:func:`gear_hand_sign`:
    :attr:`PairGeometry.hand_sign` for the pinion, its negative for the gear); ``0`` gives the
    untwisted prism of the same transverse section (a comparison model); ignored for β = 0.
    """
    b = g.helix_angle_rad
    if b == 0.0:
        return 0.0
    if hand not in (-1, 0, 1):
        raise GearmodInputError("hand", f"a helical segment needs the gear's hand sign +1 (right) or -1 (left) "
                                f"(PairGeometry.hand_sign for the pinion, its negative for the gear), got {hand!r}")
    return hand * math.tan(b) / g.r


def gear_hand_sign(geo, which: str) -> int:
    """The hand sign of one gear of a pair (``which`` "pinion" or "gear"): :attr:`PairGeometry.hand_sign`
    for the pinion, its negative for the gear (an external pair; docs/theory.md#helical-geometry)."""
    if which not in ("pinion", "gear"):
        raise GearmodInputError("which", f"'pinion' or 'gear', got {which!r}")
    return geo.hand_sign if which == "pinion" else -geo.hand_sign


def _twist_nodes(xyz: np.ndarray, twist: float) -> np.ndarray:
    """Rotate every node (x, y, z) about the axis by θ'z (the sweep of the transverse section)."""
    a = twist * xyz[:, 2]
    c, s = np.cos(a), np.sin(a)
    out = xyz.copy()
    out[:, 0] = c * xyz[:, 0] - s * xyz[:, 1]
    out[:, 1] = s * xyz[:, 0] + c * xyz[:, 1]
    return out


def build_segment(g: GearGeometry, face_width_m: float, st: SegmentMeshSettings, T: int, *, dim: int = 3,
                  twist_rad_per_m: float = 0.0, web_shift_m: float = 0.0):
    """Mesh the segment; returns (p (dim, N) [m], t (dim+1, n), info).

    ``dim=3``: tetrahedra of the extruded segment, 0 ≤ z ≤ face_width_m. ``dim=2``: triangles of
    the same section (the 2-D segment with the same boundary conditions, for comparisons).
    ``twist_rad_per_m`` (:func:`twist_rate`, 3-D only): the helical segment — gmsh meshes the
    prism of the transverse section (size fields on its flanks as for spur) and every node is
    then rotated about the axis by θ'z, so each transverse layer of nodes lies exactly on the
    section swept along the helix (the flanks on the involute helicoids, the cuts on helicoidal
    surfaces through the space centres, the rim on its cylinder); elements are straight-sided as
    in the spur mesh, and with θ' = 0 the mesh is the spur one bit for bit. The shear this
    imposes on an element of axial size h is h tan β · R/r at radius R (≤ 0.7 h at β = 30°
    at the tip), well within what P2 tetrahedra tolerate.
    ``web_shift_m``: a webbed gear's face centre in the frame of the face meshed (:func:`web_z_table`).
    ``info``: sizes [m], r_in, the angular positions of the cuts (at z = 0), the physical-group
    names, the twist; a webbed gear's rim radius r_i and web z range.
    """
    if not (math.isfinite(face_width_m) and face_width_m > 0):
        raise GearmodInputError("face_width_mm", f"must be > 0, got {face_width_m!r}")
    if not math.isfinite(twist_rad_per_m) or (twist_rad_per_m != 0.0 and dim != 3):
        raise GearmodInputError("twist_rad_per_m", f"a finite twist of a 3-D segment, got {twist_rad_per_m!r}")
    g.validate()  # a gear that cannot be generated is refused with its field, not by the mesher
    if 2 * (T + st.n_buffer) + 1 >= g.z:
        raise GearmodInputError("teeth", f"the segment needs {2 * (T + st.n_buffer) + 1} teeth, the gear has {g.z}")
    m = g.m
    hl, hf, hb = (x * m / st.refine for x in (st.h_load, st.h_flank, st.h_body))
    r_in = rim_radius(g, st)
    web = g.gear.has_web
    z_web = web_z_table(g, face_width_m, web_shift_m) if web and dim == 3 else None
    segs, kinds = _section_curves(g, T, st.n_buffer)
    with gmsh_session(f"segment_{g.name}") as gmsh:
        occ = gmsh.model.occ
        starts = [occ.addPoint(s[0, 0], s[0, 1], 0.0) for s in segs]
        end = occ.addPoint(segs[-1][-1, 0], segs[-1][-1, 1], 0.0)
        curves, ckind = [], []
        for i, s in enumerate(segs):
            nxt = starts[i + 1] if i + 1 < len(segs) else end
            tags = [starts[i]] + [occ.addPoint(q[0], q[1], 0.0) for q in s[1:-1]] + [nxt]
            curves.append(occ.addSpline(tags) if len(tags) > 2 else occ.addLine(tags[0], tags[1]))
            ckind.append(kinds[i])
        a_end = math.atan2(segs[-1][-1, 1], segs[-1][-1, 0])
        a_start = math.atan2(segs[0][0, 1], segs[0][0, 0])
        c0 = occ.addPoint(0.0, 0.0, 0.0)
        a_mid = 0.5 * (a_start + a_end) if a_start > a_end else 0.5 * (a_start + a_end) + math.pi
        r_rim = g.ri if web else r_in  # a web: the rim ends at the bore (its inner diameter), the web below

        def arc_points(r):
            return [occ.addPoint(r * math.cos(a), r * math.sin(a), 0.0) for a in (a_end, a_mid, a_start)]

        pe, pm, ps = arc_points(r_rim)
        cut_r = occ.addLine(end, pe)
        arc1 = occ.addCircleArc(pe, c0, pm)
        arc2 = occ.addCircleArc(pm, c0, ps)
        cut_l = occ.addLine(ps, starts[0])
        loop = occ.addCurveLoop(curves + [cut_r, arc1, arc2, cut_l])
        surf = occ.addPlaneSurface([loop])
        surfs = [surf]
        ckind += [(None, "cut"), (None, "rim" if web else "bore"), (None, "rim" if web else "bore"), (None, "cut")]
        all_curves = curves + [cut_r, arc1, arc2, cut_l]
        if web:  # the web sector r_hub .. r_i between the same cut lines, sharing the rim's inner arc
            he, hm, hs = arc_points(r_in)
            wc = [occ.addLine(pe, he), occ.addCircleArc(he, c0, hm), occ.addCircleArc(hm, c0, hs),
                  occ.addLine(hs, ps)]
            surfs.append(occ.addPlaneSurface([occ.addCurveLoop(wc + [arc2, arc1])]))
            ckind += [(None, "cut"), (None, "bore"), (None, "bore"), (None, "cut")]
            all_curves += wc
        occ.synchronize()
        com_c = np.array([occ.getCenterOfMass(1, c)[:2] for c in all_curves])
        if st.n_layers is not None and not (isinstance(st.n_layers, int) and st.n_layers >= 1):
            raise GearmodInputError("n_layers", f"must be a positive integer or None, got {st.n_layers!r}")
        layered = dim == 3 and st.n_layers is not None
        if web and dim == 3 and not layered:
            raise GearmodInputError("n_layers", "a segment with a web is meshed in layers (give n_layers): its web "
                                                "ends at layer boundaries")
        web_vol: list[int] = []
        if dim == 3:
            if web:
                hz = WEB_MESH["h_z"]
                n_lay, heights = _web_layers(st.n_layers, face_width_m, z_web, hz * m / st.refine if hz else None)
                out = occ.extrude([(2, s_) for s_ in surfs], 0.0, 0.0, face_width_m, numElements=n_lay,
                                  heights=heights)
            elif layered:
                out = occ.extrude([(2, surf)], 0.0, 0.0, face_width_m, numElements=[st.n_layers])
            else:
                out = occ.extrude([(2, surf)], 0.0, 0.0, face_width_m)
            occ.synchronize()
            vol = [t for d, t in out if d == 3]
            if web:  # the second volume is the web's (extruded over the whole face; cut to z_web below)
                web_vol = vol[1:]
            lateral = [t for d, t in out if d == 2]
            groups: dict[str, list[int]] = {"cut": [], "bore": [], "loaded_flank": [], "measured_flanks": []}
            for s in lateral:
                cm = np.array(occ.getCenterOfMass(2, s)[:2])
                i = int(np.argmin(np.linalg.norm(com_c - cm, axis=1)))
                k, nm = ckind[i]
                if nm in ("cut", "bore"):
                    groups[nm].append(s)
                elif nm in ("involute", "fillet") and k == 0:
                    groups["loaded_flank"].append(s)
                elif nm in ("involute", "fillet") and abs(k) <= T:
                    groups["measured_flanks"].append(s)
            for nm, tags in groups.items():
                gmsh.model.addPhysicalGroup(2, sorted(set(tags)), name=nm)
            gmsh.model.addPhysicalGroup(3, vol, name="segment")
        else:
            groups = {}
        f = gmsh.model.mesh.field
        if dim == 3 and not layered:
            d_load = f.add("Distance")
            f.setNumbers(d_load, "SurfacesList", groups["loaded_flank"])
            f.setNumber(d_load, "Sampling", 60)
            d_fl = f.add("Distance")
            f.setNumbers(d_fl, "SurfacesList", groups["measured_flanks"])
            f.setNumber(d_fl, "Sampling", 30)
        else:
            d_load = f.add("Distance")
            f.setNumbers(d_load, "CurvesList", [c for c, (k, nm) in zip(all_curves, ckind, strict=True)
                                                if k == 0 and nm in ("involute", "fillet")])
            f.setNumber(d_load, "Sampling", 200)
            d_fl = f.add("Distance")
            f.setNumbers(d_fl, "CurvesList", [c for c, (k, nm) in zip(all_curves, ckind, strict=True)
                                              if k is not None and k != 0 and abs(k) <= T
                                              and nm in ("involute", "fillet")])
            f.setNumber(d_fl, "Sampling", 100)
        th_load = threshold_field(f, d_load, hl, hb, 2 * hl)
        th_fl = threshold_field(f, d_fl, hf, hb, hf)
        fields = [th_load, th_fl]
        if web and dim == 3:
            fields += _web_fields(f, m / st.refine, hb, [arc1, arc2])
        fmin = f.add("Min")
        f.setNumbers(fmin, "FieldsList", fields)
        f.setAsBackgroundMesh(fmin)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.option.setNumber("Mesh.Algorithm3D", 1)
        gmsh.model.mesh.generate(dim)
        ntags, coords, _ = gmsh.model.mesh.getNodes()
        etypes, etags, enodes = gmsh.model.mesh.getElements(dim)
        want = 4 if dim == 3 else 2  # gmsh element types: 4 tetrahedron, 2 triangle
        cells = None
        for et, tg, en in zip(etypes, etags, enodes, strict=True):
            if et == want:
                cells = np.asarray(en, dtype=np.int64).reshape(-1, dim + 1)
                cell_tags = np.asarray(tg, dtype=np.int64)
        if cells is None:
            raise RuntimeError("gmsh produced no elements")
        if web_vol:  # drop the web's layers outside its thickness (the layers end at z_web exactly)
            web_tags = np.concatenate([np.asarray(tg, dtype=np.int64) for v in web_vol
                                       for et, tg in zip(*gmsh.model.mesh.getElements(3, v)[:2], strict=True)
                                       if et == 4])
            cells = _drop_outside_web(cells, cell_tags, web_tags, ntags, coords, z_web)
    xyz = np.asarray(coords).reshape(-1, 3)[:, :dim]
    if twist_rad_per_m != 0.0:
        xyz = _twist_nodes(xyz, twist_rad_per_m)
    p, t = compact_mesh(xyz, ntags, cells)
    if dim == 2:  # counter-clockwise triangles
        a = p[:, t[1]] - p[:, t[0]]
        b = p[:, t[2]] - p[:, t[0]]
        neg = a[0] * b[1] - a[1] * b[0] < 0
        t[1, neg], t[2, neg] = t[2, neg].copy(), t[1, neg].copy()
    info = {"h_load_m": hl, "h_flank_m": hf, "h_body_m": hb, "r_in_m": r_in, "T": T, "n_layers": st.n_layers,
            "r_rim_m": g.ri if web else r_in, "web_z_m": list(z_web) if z_web else ([] if web else None),
            "cut_angles_rad": [a_start, a_end], "groups": sorted(groups), "face_width_m": face_width_m,
            "twist_rad_per_m": float(twist_rad_per_m)}
    return p, t, info


def _web_fields(f, scale: float, hb: float, junction: list[int]) -> list[int]:
    """gmsh size fields of WEB_MESH (sizes × ``scale`` = m/refine [m]): h_junction within a band about the
    rim's inner arc (``junction`` curves: the section's line where the web meets the rim), growing to ``hb``
    as the flank fields do."""
    out = []
    if WEB_MESH["h_junction"]:
        hj = WEB_MESH["h_junction"] * scale
        d = f.add("Distance")
        f.setNumbers(d, "CurvesList", junction)
        f.setNumber(d, "Sampling", 200)
        th = threshold_field(f, d, hj, hb, 2 * hj)
        out.append(th)
    return out


def clamp_2d(minfo: dict):
    """The clamped boundary of a 2-D segment (``build_segment(dim=2)``'s info): x (2, n) → bool, the arc
    r = r_in, and for a gear with a web also the web's part of the two cut lines (r < r_i), as the 3-D
    segment's :func:`gearmod.compliance.fe3d.clamped_dofs` (the web cut condition, module docstring)."""
    r_in, r_rim, web = minfo["r_in_m"], minfo["r_rim_m"], minfo.get("web_z_m") is not None
    angles = minfo["cut_angles_rad"]

    def clamped(x):
        r = np.hypot(x[0], x[1])
        out = r < r_in * (1.0 + 1e-6)
        if web:
            for a in angles:
                on_cut = np.abs(x[0] * np.sin(a) - x[1] * np.cos(a)) < 1e-9 * r_rim
                out = out | (on_cut & (r < r_rim * (1 + 1e-9)))
        return out

    return clamped


def web_z_table(g: GearGeometry, face_width_m: float, shift_m: float = 0.0) -> tuple[float, float]:
    """(z₀, z₁) [m] of the web in the segment's frame 0 ≤ z ≤ b (b = ``face_width_m``, the face meshed).

    The web's mid-plane lies at e = ``web_offset_m`` from the gear's face centre, which lies at ``shift_m``
    from the centre of the face meshed (fe3d: the common face, ``PairGeometry.face_centre_offsets_m``),
    z growing from end I to end II. A spur segment's z is the pair's (the loaded flank on +x by the tooth's
    mirror symmetry); a helical segment keeps the gear's hand, its frame turned about the tooth's radial
    axis, so z_table = b/2 − z_pair (:mod:`gearmod.compliance.fe3d_pair`, Helical pairs: cell S − 1 − s)
    and the offset enters with its sign reversed. The web is clipped to the face meshed; a web wholly
    outside it is refused (``web_offset_mm``)."""
    b = face_width_m
    e = (g.gear.web_offset_m or 0.0) + shift_m
    if g.helix_angle_rad != 0.0:
        e = -e
    c, h = b / 2.0 + e, g.gear.web_thickness_m / 2.0
    z0, z1 = max(0.0, c - h), min(b, c + h)
    if z1 - z0 <= 1e-6 * b:
        raise GearmodInputError("web_offset_mm", f"{g.name}: the web lies outside the {b * 1e3:g} mm face the 3-D "
                                                 "model meshes (the common face of the pair)")
    return z0, z1


WEB_MIN_LAYERS = 2  # P2 layers across the web's thickness at least (its bending; measured in fe3d_mesh docstring)
# The webbed segment's own mesh sizes (× m, divided by SegmentMeshSettings.refine; used only when the gear has a
# web, so a solid disc's mesh and cache keys are unchanged): h_junction in-plane within a band about the rim's
# inner arc r_i (where the web meets the rim: the stress concentration), h_z the largest layer height of every
# piece of the face (the rim's overhang beside the web included). None: not applied (the mesh before
# 2026-12-16). Chosen by the convergence study in docs/theory.md#web-and-hub (studies/fe3d_web.py --mesh-check).
WEB_MESH = dict(h_junction=0.6, h_z=1.8)


def web_mesh_key() -> dict:
    """WEB_MESH for the cache key of a webbed gear's 3-D table (fe3d.influence_key)."""
    return dict(WEB_MESH)


def _web_layers(n_layers: int, b: float, z_web: tuple[float, float], h_z: float | None = None
                ) -> tuple[list[int], list[float]]:
    """Layer counts and cumulative heights (fractions of b) of a webbed segment's extrusion: the face cut
    at the web's faces z₀, z₁ (empty pieces left out), each piece n_layers·(length/b) layers rounded, at
    least 1 (the web's piece at least WEB_MIN_LAYERS) and at least ⌈length/h_z⌉ (``h_z`` [m], None: no
    bound), so that the web's faces are layer boundaries."""
    edges = [0.0] + [z for z in z_web if 1e-9 * b < z < b * (1 - 1e-9)] + [b]
    n = [max(WEB_MIN_LAYERS if z_web[0] <= 0.5 * (z0 + z1) <= z_web[1] else 1, round(n_layers * (z1 - z0) / b),
             math.ceil((z1 - z0) / h_z - 1e-9) if h_z else 1)
         for z0, z1 in zip(edges[:-1], edges[1:], strict=True)]
    return n, [z / b for z in edges[1:]]


def _drop_outside_web(cells: np.ndarray, cell_tags: np.ndarray, web_tags: np.ndarray, ntags, coords,
                      z_web) -> np.ndarray:
    """``cells`` (gmsh element tags ``cell_tags``) without the tetrahedra of the web volume (tags
    ``web_tags``) whose centroid lies outside z₀ ≤ z ≤ z₁ (the web's layers end there: the cut is exact)."""
    xyz = np.asarray(coords).reshape(-1, 3)
    order = np.full(int(np.max(ntags)) + 1, -1, dtype=np.int64)
    order[np.asarray(ntags, dtype=np.int64)] = np.arange(len(ntags))
    zc = xyz[order[cells], 2].mean(axis=1)
    outside = (zc < z_web[0]) | (zc > z_web[1])
    return cells[~(np.isin(cell_tags, web_tags) & outside)]


def build_block(length_m: float, height_m: float, width_m: float, size_m: float):
    """Tetrahedral mesh of the block [0, L] × [−h/2, h/2] × [−w/2, w/2] by the same gmsh (OCC)
    path as the segment (uniform size ``size_m``); returns (p (3, N) [m], t (4, n)). For the
    analytic cantilever check of the 3-D FE (tests/validation/test_fe3d.py)."""
    for name, v in (("length_m", length_m), ("height_m", height_m), ("width_m", width_m), ("size_m", size_m)):
        if not (math.isfinite(v) and v > 0):
            raise GearmodInputError(name, f"must be > 0, got {v!r}")
    with gmsh_session("block") as gmsh:
        gmsh.model.occ.addBox(0.0, -height_m / 2, -width_m / 2, length_m, height_m, width_m)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMin", size_m)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size_m)
        gmsh.option.setNumber("Mesh.Algorithm3D", 1)
        gmsh.model.mesh.generate(3)
        ntags, coords, _ = gmsh.model.mesh.getNodes()
        etypes, _, enodes = gmsh.model.mesh.getElements(3)
        cells = next(np.asarray(en, dtype=np.int64).reshape(-1, 4) for et, en in zip(etypes, enodes, strict=True)
                     if et == 4)
    return compact_mesh(np.asarray(coords).reshape(-1, 3), ntags, cells)


__all__ = ["SegmentMeshSettings", "build_block", "build_segment", "clamp_2d", "gear_hand_sign", "n_measured_for",
           "rim_radius", "twist_rate", "web_z_table"]
