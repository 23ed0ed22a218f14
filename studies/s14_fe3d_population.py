"""Population validation of the fast model against the 3-D FE reference (issue 17, items 6 and 8).

Population (:func:`population`): 32 spur pairs and 22 helical pairs (:data:`HELICAL`), pinion = gear
(spur: one table per gear serves both, so the 3-D build is paid once; unequal pairs are not covered),
variants of the kahraman1997 pinion
(m = 3 mm, α = 20°, steel E = 206 GPa, ν = 0.3, hob tip radius 0.25 m) over the axes
z ∈ {18, 25, 35, 50, 70}, profile shift x ∈ {−0.2, 0, 0.25, 0.5} (raised above the undercut limit
where needed: z = 18), dedendum h_f/m ∈ {1.25, 1.40} (the root circle d_f = m(z + 2x − 2h_f)), rim
thickness s_R/m ∈ {1.2, 2, 3, 5} below the root circle (the bore d_i = d_f − 2 s_R m; 1.2 is a thin
rim), face width b/m ∈ {3, 6, 10, 20}, each gear at two load intensities F_bn/b = 120 and 360 N/mm
(the normal load per face width: on a helical pair the transverse base force is F_bn cos β_b).
Helix angle: the 32 spur gears β = 0; the helical gears β = 15° and 30° (pinion right-hand, gear
left-hand; m, α the normal module and pressure angle, the same levels of z, x, h_f, s_R, b/m, chosen by
hand so that both halves hold both angles). The five helical gears with the thin rim s_R = 1.2 m at
β = 30° were error rows (a point of the reference functional fell up to 0.45 mm inside the bore); the
FE tables' grid start on thin rims (gearmod.compliance.fe.grid_start) now keeps it in the rim, and they
are computed (docs/REPRODUCTION.md, Study 14). Four helical segments (β = 15°, 30°) keep the earlier
c3d/c2d thin-slice check.

Split: gear i = 2j + s, s = i mod 2: s = 0 the fit half, s = 1 the held-out half (16 + 16 spur,
11 + 11 helical, i = 32..53). The lattice puts every level of every axis in both halves, and both halves
hold β = 15° and 30° gears (tests/studies/test_s14.py checks it).

Per gear and load, the converged evaluation of four models at the same slices S = 10 on every gear (the fast
model's default; the 3-D reference adds the near-field correction of face cells shorter than its reference depth d,
Δz = b/S < d, gearmod.compliance.near_field; the cap of a ContactModel with ``stiffness="fe3d"``,
``fe3d_pair.max_face_cells``, cells of >= 2.5 Hertz half-widths, allows S = 10 on every gear here: 11 .. 243; a gear
it capped would get an error row), through the library API (ContactModel.evaluate_rows, as
``gearmod analyze --stiffness ...`` builds its model):
``stiffness="fe3d"`` (the 3-D reference: coupled complementarity solve over the flank grid, the
TABLE_MESH coarse tables), ``stiffness="fe"`` (2-D whole-gear plane strain FE, a diagnostic: fast − fe
is the fast model's 2-D calibration error, fe − fe3d the 3-D effect; spur gears only: it refuses helical
pairs, so a helical row has no fe entries and ``absent_models`` says why), the fast model with independent
slices and with ``face_coupling="elastic"``; each unmodified and with the relieved design of
:func:`relieved` (linear tip relief C_a = δ̄ over the roll length (ε_α − 1) p_b from the tip on both
gears plus crowning C_β = δ̄/2, δ̄ = W/k0 of the unmodified fast model at that load).

Reported (:func:`summary`): per half and fast model, the maximum over gears and loads of |Δk0|/k0
(target ≤ 3 %) and |ΔPPTE| (target ≤ 5 % of the unmodified fe3d PPTE or ≤ 0.1 µm), the gears missing
a target. The fast model carries the calibration's population extension (gearmod/compliance/data/
calibration.json ``population_extension``), fitted on this study's fit half against the 2-D FE by
studies/fit_population_extension.py; the JSON's ``correction`` names it and its values, each row records
``extension_in_range`` and ``extension_terms`` (docs/REPRODUCTION.md, Study 14).

Snapshot: ``studies/data/s14_fe3d_population_rows.jsonl`` is a copy of the default rows (the 3-D reference the
shipped fits and docs/REPRODUCTION.md's current tables come from; tests/studies/test_s14_snapshot.py checks it is
the whole population and of the shipped fast model). On a fresh machine, without the 3-D tables, copy it to
``studies/out/s14_fe3d_population/rows.jsonl``: the default command then resumes all 54 gears in seconds (table,
JSON, figure), ``--refresh-fast`` re-evaluates the fast entries and studies/fit_helical_axial.py refits on it.
After a change of the fast model or of the reference, refresh or rerun the rows and copy them back.

Mesh: ``--mesh REFINE:LAYERS`` rebuilds the tables on a finer mesh for a convergence check of the
pair's k0 and PPTE (row ids then carry ``_mesh<refine>x<layers>``; use another ``--out``). LAYERS is a floor:
a wide helical face takes the layers of gearmod.compliance.fe3d_pair.table_layers if they are more (the
helix advance per layer; ``--mesh 1:4`` is the default mesh). Each row records the layers its tables had
(``mesh.n_layers``); a finished row with fewer than the rule gives now (the 4-layer rows of the wide helical
gears before the rule) is recomputed, not resumed (:func:`row_layers_stale`).

JSON keys (``s14_fe3d_population.json``): ``study``, ``provenance``, ``quick``, ``n_gears``, ``n_ok``,
``axes``, ``targets``, ``correction`` (:func:`correction`), ``width_effect_diagnostic`` (:func:`width_effect`),
``summary`` (per half, the held-out gears without thin rims, the held-out spur gears (all and without
thin rims) and the held-out helical gears: ``n_gears``, ``n_in_calibration_range``
and per model_design (models independent, elastic and the diagnostic fe)
``max_abs_dk0_rel``, ``mean_dk0_rel``, ``max_abs_dppte_um``, ``max_abs_dppte_rel_unmod``, ``fail_k0``,
``fail_ppte``), ``rows`` (per gear: the axes (helical: ``beta_deg``, ``overlap_ratio``, ``total_contact_ratio``,
``absent_models``), ``half``, ``slices``, ``contact_ratio``,
``rim_ratio_rf_over_ri``, ``calibration_in_range`` / ``calibration_warnings`` (the fast model's fit
range, gearmod.compliance.calibration), ``n_dofs``, ``T``, ``mesh``, ``t_s`` and ``loads``: per load
``w_N_per_mm``, ``torque_Nm``, ``W_N``, ``relief_um`` and per model_design ``k0_N_per_m``, ``ppte_um``,
``ste_mean_um``; or ``error``), ``errors`` (per gear and load the relative k0 and PPTE errors),
``segment_rows`` (the helical segments' c3d/c2d rows, the thin-slice check).

Resumable: every finished gear is one line of ``rows.jsonl`` (helical segments: ``segment_rows.jsonl``)
in the output folder; a rerun skips the gears already there (``--fresh`` starts over). Writes
``table.md``, ``s14_fe3d_population.png`` (fast vs fe3d k0 and PPTE, fit half open, held-out filled)
and ``s14_fe3d_population.json``.

Run: ``GEARMOD_CACHE=... PYTHONPATH=. taskset -c 1 nice -n 10 python studies/s14_fe3d_population.py
[--quick] [--out DIR] [--gears 0,5] [--mesh 1.5:6] [--no-segments]`` (``--quick``: gears 0 and 1 at
b/m = 3, one per half, about 20 s).

Fast model only (docs/REPRODUCTION.md Study 14, helical narrow faces): ``--refresh-fast`` re-evaluates the
fast-model entries of the rows in ``--out`` with the current fast model (:func:`refresh_fast`; the fe3d and fe
entries and the relieved designs kept, each row gains ``fast_refreshed``: the helical axial factor's (C, n), its
range warnings, the elastic coupling's contact-line end reflection r and ``normal_section``, whether the helical tooth's
normal section was on) and writes rows.jsonl, table.md and the JSON
to ``<out>_fast`` (``--no-axial``: the fast model without the helical narrow-face axial factor,
gearmod.compliance.face_coupling.axial_factor, to ``<out>_fast_noaxial``; ``--no-line-ends``: the elastic coupling of
helical pairs over the whole face, r = 0, the model before gearmod.compliance.face_coupling.helical_line_blocks, to
``<out>_fast_nolineends``; ``--reflection R``: that reflection r instead of the shipped one, the folder name gaining
``_rR``; ``--normal-section on|off``: the helical tooth with or without its normal-section parts,
gearmod.compliance.face_coupling.section_tooth_compliance, the folder name gaining ``_section<on|off>``;
``--narrow-face on|off``: with or without the narrow-face factor of the plane-strain constraint,
gearmod.compliance.face_coupling.narrow_face_factor, for both couplings (shipped: the elastic coupling's only), the
folder name gaining ``_narrow<on|off>``; ``--fast-face-ends on|off``: with or without the helical tooth's acute and
obtuse face ends, gearmod.compliance.face_coupling.face_end_weights (shipped: off), the folder name gaining
``_ends<on|off>``; it also applies to ``--slot-coupling``, whose output name gains ``--axial``'s and its tail).
Diagnostics (no pair rows written): ``--axial-share IDS`` (:func:`axial_share`, ``axial_share.json``),
``--line-split IDS|helical`` (:func:`line_split`, ``line_split.json``: the tooth-pair blocks along the contact lines,
fast models against fe3d, and :func:`tooth_profile_split`), ``--profile-tilt IDS|helical`` (:func:`profile_tilt`,
``profile_tilt.json``: the single tooth's 3-D tilt along the profile against the normal-section prediction),
``--ppte-split IDS|helical`` (:func:`ppte_split`, ``ppte_split.json``), ``--corner-growth IDS|helical``
(:func:`corner_growth`, ``corner_growth.json``: k0's growth with the load with and without the corner contacts),
``--cross-profile IDS|helical`` (:func:`cross_profile`, ``cross_profile.json``: the 3-D tooth's coupling across
profile positions), ``--tooth-block IDS|helical`` (:func:`tooth_block`, ``tooth_block.json``: the 3-D reference with its
tooth tables transformed, which part of the tooth carries the PPTE), ``--section-skew IDS|helical``
(:func:`section_skew`, ``section_skew.json``: the 3-D tooth's response along the face at other profile positions
against the normal sections' offsets),
``--neighbour-blocks IDS|helical`` (:func:`neighbour_blocks`, ``neighbour_blocks.json``: the 3-D reference's
neighbour-tooth blocks along the face against the normal sections, and the PPTE with them made uniform along the face
or removed), ``--slot-coupling IDS|helical`` (:func:`slot_coupling`, ``slot_coupling.json``: how the fast model and
the 3-D reference split the compliance between a slot's own tooth pair and the next, and the reference with the fast
model's own blocks),
``--ste-trace ID:LOAD:DESIGN``
(:func:`ste_trace`, ``ste_trace.json``),
``--slice-check IDS:S,S`` [``--with-fe3d``] (:func:`slice_check`), ``--face-ends IDS`` (:func:`face_ends`),
``--end-depth`` (:func:`end_depth_check`); the last three write ``diagnostics.json`` (keys ``slice_check``,
``face_ends``, ``end_depth``) in ``--out``.
``--near-field MODE[:ENDS[:CAP]]`` sets gearmod.compliance.fe3d_pair.NEAR_FIELD for the run, inside a ``with``
block (the near-field correction of face cells shorter than the reference depth,
docs/theory.md#near-field-of-short-face-cells); CAP ``uncapped`` lifts the ContactModel's slice cap, ``depth`` the
rule before the correction, S = min(10, ⌊b/d⌋) (the study's rows until 2026-12-17); any choice other than the default
(below_depth, mirror, the library's cap) suffixes the row ids with ``_nf<MODE>_<ENDS>`` and ``_uncapped`` or
``_depthcap``. ``--slice-check`` lifts the cap itself.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from _common import axial_pair, out_dir, parser, write_json  # noqa: E402

NAME = "s14_fe3d_population"

# ----------------------------------------------------------------------------- the spur population
#: levels of the axes (m = 3 mm, α = 20°, the kahraman1997 material and hob tip radius)
Z_LEVELS = (18, 25, 35, 50, 70)
X_LEVELS = (-0.2, 0.0, 0.25, 0.5)
HF_LEVELS = (1.25, 1.40)  # dedendum h_f / m (the generating rack's addendum)
SR_LEVELS = (1.2, 2.0, 3.0, 5.0)  # rim thickness s_R / m below the root circle (bore d_i = d_f − 2 s_R m)
B_LEVELS = (3.0, 6.0, 10.0, 20.0)  # face width b / m
LOADS_N_PER_MM = (120.0, 360.0)  # load intensity F_bn / b [N/mm] (normal load per face width)
N_GEARS = 32
MAX_SLICES = 10  # the fast model's default slices, the study's S on every gear (fe3d: near-field where Δz < d)
QUICK_IDS = (0, 1)  # quick mode: the first gear of each half at b/m = 3 (cheapest table)
#: the helical gears (i = 32..53, the same split rule: even i the fit half, odd the held-out half; each half
#: has β = 15° and 30°), pinion right-hand, gear left-hand, pinion = gear otherwise; m, α the normal ones.
HELICAL = (dict(z=25, x=0.0, hf=1.25, sR=3.0, b_over_m=6.0, beta_deg=15.0),
           dict(z=35, x=0.25, hf=1.25, sR=2.0, b_over_m=6.0, beta_deg=15.0),
           dict(z=50, x=0.0, hf=1.40, sR=1.2, b_over_m=10.0, beta_deg=30.0),
           dict(z=25, x=0.25, hf=1.40, sR=5.0, b_over_m=10.0, beta_deg=30.0),
           dict(z=35, x=0.5, hf=1.25, sR=5.0, b_over_m=3.0, beta_deg=30.0),
           dict(z=50, x=0.0, hf=1.25, sR=1.2, b_over_m=3.0, beta_deg=15.0),
           dict(z=18, x=0.25, hf=1.40, sR=2.0, b_over_m=6.0, beta_deg=15.0),
           dict(z=18, x=0.0, hf=1.40, sR=3.0, b_over_m=10.0, beta_deg=30.0),
           dict(z=70, x=-0.2, hf=1.25, sR=2.0, b_over_m=20.0, beta_deg=15.0),
           dict(z=70, x=0.5, hf=1.40, sR=1.2, b_over_m=20.0, beta_deg=30.0),
           dict(z=25, x=0.5, hf=1.40, sR=1.2, b_over_m=20.0, beta_deg=30.0),
           dict(z=50, x=-0.2, hf=1.25, sR=5.0, b_over_m=20.0, beta_deg=15.0),
           dict(z=70, x=0.25, hf=1.40, sR=3.0, b_over_m=3.0, beta_deg=30.0),
           dict(z=25, x=0.0, hf=1.25, sR=2.0, b_over_m=3.0, beta_deg=30.0),
           dict(z=50, x=-0.2, hf=1.40, sR=5.0, b_over_m=10.0, beta_deg=15.0),
           dict(z=70, x=0.25, hf=1.40, sR=3.0, b_over_m=10.0, beta_deg=15.0),
           dict(z=50, x=0.25, hf=1.25, sR=1.2, b_over_m=6.0, beta_deg=30.0),
           dict(z=35, x=0.5, hf=1.25, sR=1.2, b_over_m=6.0, beta_deg=30.0),
           dict(z=35, x=-0.2, hf=1.25, sR=2.0, b_over_m=20.0, beta_deg=30.0),
           dict(z=50, x=0.5, hf=1.25, sR=3.0, b_over_m=6.0, beta_deg=30.0),
           dict(z=35, x=0.0, hf=1.25, sR=3.0, b_over_m=3.0, beta_deg=15.0),
           dict(z=25, x=0.25, hf=1.40, sR=5.0, b_over_m=3.0, beta_deg=15.0))
SEGMENT_ROWS = [dict(z=28, x=0.0, rim=3.0, b_over_m=5.0, beta_deg=15.0),
                dict(z=28, x=0.0, rim=3.0, b_over_m=5.0, beta_deg=30.0),
                dict(z=50, x=0.2, rim=1.5, b_over_m=10.0, beta_deg=15.0),
                dict(z=50, x=0.2, rim=1.5, b_over_m=10.0, beta_deg=30.0)]


def population() -> list[dict]:
    """The 32 spur gears (pinion = gear), a deterministic lattice over the axes, then the helical gears
    of :data:`HELICAL` (i = 32.., the half by i mod 2 as the spur ones; x_level = x, no shift mapping).

    Gear i = 2j + s (j = 0..15, s = i mod 2; s = 0 the fit half, s = 1 the held-out half):
    z = Z[(j + 2s) mod 5], b/m = B[(j + s) mod 4], x = X[(⌊j/4⌋ + j + 2s) mod 4],
    s_R/m = SR[(3⌊j/4⌋ + j + 1 + s) mod 4], h_f/m = HF[(⌊j/8⌋ + j + s) mod 2]: within each half j runs
    over 0..15, so every level of every axis occurs in both halves (tests/studies/test_s14.py).
    Shift rule: the geometry module refuses undercut teeth. The rack's straight flank ends
    h_f m − ρ_f(1 − sin α) above its datum line (ρ_f = 0.25 m the hob tip radius), so no undercut
    needs x ≥ x_min = h_f/m − ρ_f(1 − sin α)/m − z sin²α/2 (the usual condition for the
    straight flank's end to stay outside the base circle's tangent point, derived here; assumption:
    no source quoted). Where x_min + 0.02 > X[0] (z = 18 here) the levels are mapped linearly onto
    [x_min + 0.02, X[-1]] (order kept); ``x_level`` keeps the lattice level."""
    out = []
    for i in range(N_GEARS):
        j, s = divmod(i, 2)
        z = Z_LEVELS[(j + 2 * s) % 5]
        hf = HF_LEVELS[(j // 8 + j + s) % 2]
        x_level = X_LEVELS[(j // 4 + j + 2 * s) % 4]
        out.append(dict(i=i, half="fit" if s == 0 else "held-out", z=z, x=spur_shift(z, hf, x_level),
                        x_level=x_level, hf=hf,
                        sR=SR_LEVELS[(3 * (j // 4) + j + 1 + s) % 4], b_over_m=B_LEVELS[(j + s) % 4]))
    for k, h in enumerate(HELICAL):  # the helical gears, i = 32.., the same split rule (i mod 2)
        i = N_GEARS + k
        out.append(dict(i=i, half="fit" if i % 2 == 0 else "held-out", x_level=h["x"], **h))
    return out


def spur_shift(z: int, hf: float, x_level: float) -> float:
    """The shift x of a spur gear of the population with z teeth, dedendum h_f/m and lattice level ``x_level``
    (:func:`population`'s shift rule): the level itself where x_min + 0.02 ≤ X[0], else the level mapped linearly onto
    [x_min + 0.02, X[-1]] (rounded to 0.001)."""
    lo = hf - 0.25 * (1 - math.sin(ALPHA)) - z * math.sin(ALPHA) ** 2 / 2 + 0.02  # ρ_f = 0.25 m (kahraman1997)
    if lo > X_LEVELS[0]:  # map the levels onto [x_min + 0.02, X_max] (order and distinctness kept)
        return round(lo + (x_level - X_LEVELS[0]) * (X_LEVELS[-1] - lo) / (X_LEVELS[-1] - X_LEVELS[0]), 3)
    return x_level


ALPHA = math.radians(20.0)
BACKLASH_M = 20e-6  # circumferential backlash allowance (assumption): the zero-backlash pair fails the check


#: the shipped profile grid of the --stiffness fe3d tables (fe3d_pair.TABLE_GRID n_profile; 3 before 2026-12-16,
#: whose rows carry ``_prof3``): row ids mark only a different grid
DEFAULT_PROFILE = 9


def pop_id(p: dict) -> str:
    from gearmod.compliance import fe3d_pair

    base = f"g{p['i']:02d}_z{p['z']}_x{p['x']:+.3f}_hf{p['hf']:.2f}_sR{p['sR']:.1f}_b{p['b_over_m']:.0f}"
    if p.get("beta_deg", 0.0):  # helical gears; the spur ids unchanged (resumable rows)
        base += f"_beta{p['beta_deg']:g}"
    mesh = fe3d_pair.TABLE_MESH
    if mesh.get("refine", 1.0) != 1.0 or mesh["n_layers"] != 4:  # a convergence-check mesh (--mesh)
        base += f"_mesh{mesh.get('refine', 1.0):g}x{mesh['n_layers']}"
    if fe3d_pair.TABLE_GRID["n_profile"] != DEFAULT_PROFILE:  # a profile-grid convergence check (--profile)
        base += f"_prof{fe3d_pair.TABLE_GRID['n_profile']}"
    nf = fe3d_pair.NEAR_FIELD
    if (nf["mode"], nf["ends"], nf["slice_cap"]) != NEAR_FIELD_DEFAULT:  # a non-default --near-field choice
        base += f"_nf{nf['mode']}_{nf['ends']}" + {False: "_uncapped", "depth": "_depthcap"}.get(nf["slice_cap"], "")
    return base


#: the study's default near-field choice (no row-id suffix): gearmod.compliance.fe3d_pair.NEAR_FIELD as shipped
NEAR_FIELD_DEFAULT = ("below_depth", "mirror", True)
#: --near-field's third field CAP: NEAR_FIELD["slice_cap"]
NEAR_FIELD_CAPS = {"": True, "uncapped": False, "depth": "depth"}


def set_table_mesh(spec: str) -> dict:
    """``--mesh REFINE:LAYERS``: replace refine and n_layers of the mesh ``--stiffness fe3d`` builds its
    tables on (the module attribute gearmod.compliance.fe3d_pair.TABLE_MESH, read at each table build;
    the disk cache is keyed by the mesh, so the tables do not mix). For the convergence rows only. LAYERS is a
    floor: gearmod.compliance.fe3d_pair.table_layers raises it on a wide helical face."""
    from gearmod.compliance import fe3d_pair

    try:
        ref, lay = spec.split(":")
        ref, lay = float(ref), int(lay)
    except ValueError as exc:
        raise SystemExit(f"--mesh: expected REFINE:LAYERS (e.g. 1.5:6), got {spec!r}") from exc
    if not (ref >= 1.0 and lay >= 1):
        raise SystemExit(f"--mesh: refine must be >= 1 and layers >= 1, got {spec!r}")
    fe3d_pair.TABLE_MESH = dict(fe3d_pair.TABLE_MESH, refine=ref, n_layers=lay)
    return fe3d_pair.TABLE_MESH


def set_table_profile(n: int) -> dict:
    """``--profile N``: the number of profile positions of the 3-D tables ``--stiffness fe3d`` builds
    (gearmod.compliance.fe3d_pair.TABLE_GRID n_profile, default 9; read at each table build, the disk cache
    keyed by it). For the convergence check of the reference in the profile direction only."""
    from gearmod.compliance import fe3d_pair

    if not (isinstance(n, int) and n >= 2):
        raise SystemExit(f"--profile: an integer >= 2, got {n!r}")
    fe3d_pair.TABLE_GRID = dict(fe3d_pair.TABLE_GRID, n_profile=n)
    return fe3d_pair.TABLE_GRID


def spur_pair(p: dict):
    """The GearPair of population gear ``p`` (pinion = gear): the kahraman1997 pinion (m = 3 mm,
    α = 20°, steel, hob tip radius 0.25 m) with z teeth, shift x, dedendum h_f, rim s_R, face b.

    Standard proportions (assumption, not the case's): tip d_a = m_t z + 2m(1 + x) (addendum 1 m, no tip
    shortening), root d_f = m_t z + 2m(x − h_f), normal reference tooth thickness s = m(π/2 + 2x tan α)
    − j/2 (j = BACKLASH_M), bore d_i = d_f − 2 s_R m, centre distance a_w = m_t z cos α_t / cos α_wt from
    the operating pressure angle inv α_wt = inv α_t + 2 tan α (x₁ + x₂)/(z₁ + z₂) (ISO 21771), with
    m_t = m / cos β, tan α_t = tan α / cos β (spur: m_t = m, α_t = α). Helical (β > 0): pinion right-hand,
    gear left-hand. Torque set per load by the study."""
    from gearmod.spec import load_case

    pair = load_case("kahraman1997")
    g0 = pair.pinion
    m, z, x, hf = g0.module_m, int(p["z"]), float(p["x"]), float(p["hf"])
    beta = math.radians(float(p.get("beta_deg", 0.0)))
    mt = m / math.cos(beta)  # transverse module (β = 0: m)
    at = math.atan(math.tan(ALPHA) / math.cos(beta)) if beta else ALPHA  # transverse pressure angle
    if beta:
        df, da = mt * z + 2 * m * (x - hf), mt * z + 2 * m * (1 + x)
    else:  # spur: the same values, in the same floating-point operations as the spur rows were built with
        df, da = m * (z + 2 * x - 2 * hf), m * (z + 2 + 2 * x)
    g = dataclasses.replace(g0, teeth=z, tip_diameter_m=da, root_diameter_m=df,
                            thickness_m=m * (math.pi / 2 + 2 * x * math.tan(ALPHA)) - BACKLASH_M / 2,
                            bore_diameter_m=df - 2 * p["sR"] * m, face_width_m=p["b_over_m"] * m,
                            addendum_modification_m=None)
    a_w = mt * z * math.cos(at) / math.cos(_alpha_w(at, 2 * x / (2 * z)))
    changes = dict(name=pop_id(p), pinion=g, gear=g, centre_distance_m=a_w)
    if beta:
        changes.update(helix_angle_rad=beta, pinion_hand="right")  # the gear left-hand (external pair)
    return dataclasses.replace(pair, **changes)


def _inv(a):
    return math.tan(a) - a


def _alpha_w(at, xsum_over_zsum):
    """Operating pressure angle: inv α_w = inv α_t + 2 tan α (x₁+x₂)/(z₁+z₂) by bisection [rad]."""
    target = _inv(at) + 2 * math.tan(ALPHA) * xsum_over_zsum
    lo, hi = 0.1, 1.2
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _inv(mid) < target else (lo, mid)
    return 0.5 * (lo + hi)


def relieved(geo, delta_m: float):
    """The relieved design: on both gears a linear tip relief of magnitude C_a = δ̄ (the mean
    deflection W / k0 of the unmodified pair, fast model, independent slices, at that load) over the
    roll length (ε_α − 1) p_b from the tip ("long" relief: it starts where the mating tooth's
    single-contact region begins), and a lead crowning C_β = δ̄ / 2 (so that the face coupling
    matters). Assumption: a typical relieved design, not an optimum."""
    from gearmod.spec import GearModifications, Modifications, Relief

    def one(gg):
        start = gg.roll_tip_rad - (geo.contact_ratio - 1.0) * geo.base_pitch_m / gg.rb
        return GearModifications(tip=Relief(1, start, delta_m), crowning_m=0.5 * delta_m)

    return Modifications(one(geo.pinion), one(geo.gear_), label="relieved")


#: the models compared: the 3-D reference, the 2-D whole-gear FE (plane strain; splits the fast model's
#: error into its 2-D calibration error, fast − fe, and the 3-D effect, fe − fe3d), the fast model
MODELS = (("fe3d", dict(stiffness="fe3d")), ("fe", dict(stiffness="fe")), ("independent", dict()),
          ("elastic", dict(face_coupling="elastic")))


def run_pop_gear(p: dict) -> dict:
    """k0 and PPTE of gear ``p`` under both loads, unmodified and relieved, for the 3-D reference
    (``stiffness="fe3d"``) and the fast model (analytical, independent and elastic face coupling),
    all at the converged evaluation with the same slices S = MAX_SLICES = 10 (the 3-D reference's near-field
    correction where Δz < d). S is the one a ContactModel with stiffness "fe3d" keeps of MAX_SLICES (its cap,
    fe3d_pair.max_face_cells; ``--near-field ...:depth`` the rule before the correction, min(10, ⌊b/d⌋)); a gear
    whose cap is below the default's S = 10 raises (an error row), so the default rows are at S = 10 everywhere."""
    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    t0 = time.perf_counter()
    pair = spur_pair(p)
    probe = ContactModel(pair, ContactSettings(slices=MAX_SLICES, stiffness="fe3d"))
    S = probe.settings.slices  # at most MAX_SLICES: the slices the fe3d model uses
    nf = fe3d_pair.NEAR_FIELD
    if S != MAX_SLICES and (nf["mode"], nf["ends"], nf["slice_cap"]) == NEAR_FIELD_DEFAULT:
        raise RuntimeError(f"the fe3d slice cap (cells of >= {fe3d_pair.MIN_CELL_OVER_HERTZ} Hertz half-widths) "
                           f"allows {S} slices, not the study's {MAX_SLICES}")
    models = {name: ContactModel(pair, ContactSettings(slices=S, **kw)) for name, kw in MODELS
              if not (name == "fe" and pair.helix_angle_rad)}  # fe refuses helical pairs: recorded absent
    geo = probe.geo
    b = geo.contact_width_m
    from gearmod.compliance.calibration import validity_summary

    v = validity_summary(geo, models["independent"].tooth_tables)
    row = {"id": pop_id(p), **p, "m_mm": 3.0, "slices": S, "contact_ratio": geo.contact_ratio,
           "rim_ratio_rf_over_ri": pair.pinion.root_diameter_m / pair.pinion.bore_diameter_m,
           "calibration_in_range": v["validity_status"] == 0, "calibration_warnings": v["model_warnings"],
           "d_f_mm": pair.pinion.root_diameter_m * 1e3, "d_i_mm": pair.pinion.bore_diameter_m * 1e3, "loads": []}
    row.update(extension_range_and_terms(geo.pinion))
    if "fe" not in models:
        row["absent_models"] = {"fe": "--stiffness fe refuses helical pairs (2-D tables of a spur tooth)"}
    if pair.helix_angle_rad:
        row.update(beta_deg=float(p["beta_deg"]), overlap_ratio=geo.overlap_ratio,
                   total_contact_ratio=geo.total_contact_ratio)
    cbb = math.cos(geo.base_helix_angle_rad)  # 1 for spur
    for w in LOADS_N_PER_MM:
        W = w * 1e3 * b * cbb  # transverse base force; the normal one F_bn = W / cos β_b = w b
        T = W * geo.pinion.rb
        res = {"w_N_per_mm": w, "torque_Nm": T, "W_N": W}
        base = models["independent"].evaluate_rows(*models["independent"].rows_of(None), T)
        delta = W / float(base.k_mean_N_per_m[0])
        mods = relieved(geo, delta)
        res["relief_um"] = delta * 1e6
        for name, mdl in models.items():
            for label, mm in (("unmod", None), ("relieved", mods)):
                r = mdl.evaluate_rows(*mdl.rows_of(mm), T)
                if int(r.status[0]) != 0:
                    raise RuntimeError(f"{name} {label} at {w} N/mm: status {int(r.status[0])}")
                res[f"{name}_{label}"] = {"k0_N_per_m": float(r.k_mean_N_per_m[0]), "ppte_um": float(r.ppte_m[0]) * 1e6,
                                          "ste_mean_um": float(r.ste_mean_m[0]) * 1e6}
        row["loads"].append(res)
    t1, _ = fe3d_pair.fe3d_tables(models["fe3d"])
    row.update(n_profile=int(len(t1.roll_rad)), n_dofs=int(t1.meta["n_dofs"]), solver=t1.meta.get("solver"),
               T=int(t1.meta["T"]),
               table_build_s=float(t1.meta.get("t_total_s", float("nan"))),
               mesh=dict(fe3d_pair.TABLE_MESH, n_layers=int(t1.meta["mesh"]["n_layers"])))
    row["t_s"] = time.perf_counter() - t0
    return row


def refresh_fast(row: dict) -> dict:
    """``--refresh-fast``: gear ``row`` (a finished row of rows.jsonl) with only its fast-model entries
    (independent and elastic, unmodified and relieved) evaluated again with the current fast model; the
    fe3d and fe entries, the slices and the relieved design (``relief_um``: δ̄ of the fast model the row
    was run with) are kept, so the references are the same designs. For a change of the fast model
    (the helical narrow-face axial factor, docs/REPRODUCTION.md Study 14) without rebuilding or re-solving the FE."""
    from gearmod.contact import ContactModel, ContactSettings

    if "error" in row:
        return row
    p = {k: row[k] for k in ("i", "half", "z", "x", "x_level", "hf", "sR", "b_over_m") if k in row}
    if row.get("beta_deg"):
        p["beta_deg"] = row["beta_deg"]
    pair = spur_pair(p)
    new = json.loads(json.dumps(row))
    models = {name: ContactModel(pair, ContactSettings(slices=int(row["slices"]), **kw)) for name, kw in MODELS
              if name in FAST}
    for ld in new["loads"]:
        mods = relieved(models["independent"].geo, ld["relief_um"] * 1e-6)
        for name, mdl in models.items():
            for label, mm in (("unmod", None), ("relieved", mods)):
                r = mdl.evaluate_rows(*mdl.rows_of(mm), ld["torque_Nm"])
                if int(r.status[0]) != 0:
                    raise RuntimeError(f"{name} {label} at {ld['w_N_per_mm']} N/mm: status {int(r.status[0])}")
                ld[f"{name}_{label}"] = {"k0_N_per_m": float(r.k_mean_N_per_m[0]), "ppte_um": float(r.ppte_m[0]) * 1e6,
                                         "ste_mean_um": float(r.ste_mean_m[0]) * 1e6}
    from gearmod.compliance import face_coupling
    from gearmod.compliance.face_coupling import axial_coefficients, axial_range_warnings

    new["fast_refreshed"] = {"helical_axial_C_n": list(axial_coefficients()),
                             "helical_axial_C_n_elastic": list(axial_coefficients("elastic")),
                             "axial_range_warnings": axial_range_warnings(models["independent"].geo),
                             "elastic_line_end_reflection": face_coupling.line_end_reflection(),
                             "normal_section": face_coupling.normal_section_enabled(),
                             "normal_section_elastic": face_coupling.normal_section_enabled("elastic"),
                             "helix_kernel_length": face_coupling.helix_kernel_length_enabled(),
                             "narrow_face_C0_n0": list(face_coupling.narrow_coefficients()),
                             "narrow_face_C0_n0_elastic": list(face_coupling.narrow_coefficients("elastic"))}
    return new


def axial_share(p: dict) -> dict:
    """``--axial-share``: the split of the 3-D reference's normal depth displacement of gear ``p``'s pinion into
    its axial part u_z n_z and the rest (diagnostic of the narrow-face axial factor,
    docs/theory.md#helical-narrow-faces-axial-deflection). The pinion's segment of the ``--stiffness fe3d``
    table (TABLE_MESH, 9 profile positions, min(10, ⌊b/d⌋) face cells, Δz ≥ d) is solved for the cells' normal loads (as
    gearmod.compliance.fe3d.build_influence, SuperLU) and measured at the reference depth twice: along the
    contact normal n (the table's functional) and along its axial part (0, 0, n_z). Per profile position (2nd,
    middle, next-to-last of the grid) and face cell under a uniform line load at that position: the per-length
    compliance [m²/N] and the axial share; sin²β_b beside it (the share of a tooth deflecting along n)."""
    import scipy.sparse.linalg as spla

    from gearmod.compliance import fe3d, fe3d_pair
    from gearmod.compliance.fe import roll_grid
    from gearmod.compliance.fe3d_mesh import (
        build_segment,
        gear_hand_sign,
        n_measured_for,
        twist_rate,
    )
    from gearmod.contact import ContactModel, ContactSettings

    geo = ContactModel(spur_pair(p), ContactSettings()).geo
    # the depth rule Δz >= d (not the population's S = 10): the raw FE functional, no near-field correction
    S = min(MAX_SLICES, fe3d_pair.max_face_cells(geo))
    g, b = geo.pinion, geo.contact_width_m
    helical = bool(geo.base_helix_angle_rad)
    tw = twist_rate(g, gear_hand_sign(geo, "pinion")) if helical else 0.0
    st = fe3d_pair.table_mesh_settings(g, b)
    T = n_measured_for(geo.total_contact_ratio if helical else geo.contact_ratio)
    pts, tets, minfo = build_segment(g, b, st, T, twist_rad_per_m=tw)
    eps = roll_grid(g, DEFAULT_PROFILE)
    surf, deep, dirs, w = fe3d._cell_grid(g, eps, np.linspace(0.0, b, S + 1), fe3d_pair.TABLE_GRID["n_quad"],
                                          0.02 * minfo["h_load_m"], tw)
    basis, K = fe3d.assemble(pts, tets, g.gear.material.youngs_modulus_Pa, g.gear.material.poisson_ratio)
    axial = dirs.copy()
    axial[..., :2] = 0.0
    F_load, F_n, F_z = (fe3d.functionals(basis, x, d, w) for x, d in ((surf, dirs), (deep, dirs), (deep, axial)))
    I = basis.complement_dofs(fe3d.clamped_dofs(basis, minfo, st))
    U = np.zeros((basis.N, F_load.shape[0]))
    U[I] = spla.splu(K[I][:, I].tocsc()).solve(np.asarray(F_load[:, I].T.todense()))
    n_a = len(eps)
    Dn, Dz = (np.asarray(F @ U).T.reshape(n_a, S, n_a, S) for F in (F_n, F_z))
    out = []
    for a in (1, n_a // 2, n_a - 2):
        tot, ax = Dn[a, :, a, :].sum(axis=0) * (b / S), Dz[a, :, a, :].sum(axis=0) * (b / S)
        out.append({"roll_rad": float(eps[a]), "compliance_m2_per_N": tot.tolist(), "axial_share": (ax / tot).tolist()})
    return {"id": pop_id(p), "beta_deg": float(p.get("beta_deg", 0.0)), "b_over_m": p["b_over_m"], "sR": p["sR"],
            "z": p["z"], "S": S, "n_dofs": int(basis.N), "sin2_beta_b": math.sin(geo.base_helix_angle_rad) ** 2,
            "profile_rows": out}


#: ``--slice-check``'s bound on one model's estimated spring matrix (gearmod.limits.MAX_ESTIMATE_BYTES, 2 GiB in
#: the CLI): 6 GiB admitted S = 40 at the converged evaluation's 4096 fine positions (4.9 GiB) before the partial
#: fine data (gearmod.engine.PartialFullMatrix: the guard counts the positions built, about a fifth of them for one
#: design, so S = 40 now fits the CLI's 2 GiB too); kept for batches and larger S
SLICE_CHECK_MAX_BYTES = 6 * 1024**3


def row_layers_stale(row: dict, p: dict) -> str | None:
    """Why the finished ``row`` of gear ``p`` is not of the layers its 3-D tables take now
    (gearmod.compliance.fe3d_pair.table_layers: the helical layer rule; a row without a recorded layer count is
    of TABLE_MESH's 4), or None. Error rows are kept as they are (the default command resumes them)."""
    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    if "error" in row:
        return None
    geo = ContactModel(spur_pair(p), ContactSettings()).geo
    want = fe3d_pair.table_layers(geo.pinion, geo.contact_width_m)
    have = int((row.get("mesh") or {}).get("n_layers", 4))
    return None if have == want else f"its tables have {have} layers along the face, the rule gives {want}"


def slice_check_row(done: dict, p: dict) -> dict:
    """The row of gear ``p`` that ``--slice-check`` compares with: its id under the run's settings, or, under a
    ``--mesh`` override (whose ids carry ``_mesh…``), the id with the default TABLE_MESH (the rows' own mesh)."""
    from gearmod.compliance import fe3d_pair

    pid = pop_id(p)
    if pid not in done and "_mesh" in pid:
        saved = fe3d_pair.TABLE_MESH
        fe3d_pair.TABLE_MESH = dict(saved, refine=1.0, n_layers=4)
        try:
            pid = pop_id(p)
        finally:
            fe3d_pair.TABLE_MESH = saved
    if pid not in done:
        raise LookupError(f"gear {p['i']} has no row {pid!r} in --out's rows.jsonl (run the population first, or "
                          "copy its rows.jsonl into --out)")
    return done[pid]


def slice_check(p: dict, slices: list[int], row: dict, *, fe3d: bool = False, all_loads: bool = False) -> list[dict]:
    """``--slice-check``: gear ``p`` at 360 N/mm (``all_loads``: at each of the row's loads, 120 and 360 N/mm; the
    row's torque and relieved design) with S slices: the fast
    model (independent and elastic face coupling; its own convergence, no Δz ≥ d limit) and, with ``fe3d``, the
    3-D reference (tables built when missing). Above the S its tables allow without a correction (⌊b/d⌋,
    fe3d_pair.max_face_cells) the near-field correction of short cells applies (gearmod.compliance.near_field,
    ``--near-field`` chooses when and the face-end assumption; the ContactModel's slice cap is lifted for it).
    Per entry: k0 [N/m], Δk0 against the row's fe3d k0, PPTE unmodified and relieved [µm]; for fe3d also its
    tables' DOFs, solver and times (``meta`` of each table, as built)."""
    import gc

    from gearmod import limits
    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.errors import GearmodInputError

    pair = spur_pair(p)
    loads = row["loads"] if all_loads else row["loads"][-1:]
    out = []
    saved = limits.MAX_ESTIMATE_BYTES
    # the spring matrices of the elastic and fe3d models at S = 40 (4096 fine positions × (10·40)² doubles, 4.9 GiB
    # if all were built; the partial fine data build about a fifth); this diagnostic allows SLICE_CHECK_MAX_BYTES,
    # one model at a time
    limits.MAX_ESTIMATE_BYTES = max(saved, SLICE_CHECK_MAX_BYTES)
    try:
        for S in slices:
            for name in ("independent", "elastic") + (("fe3d",) if fe3d else ()):
                kw = {"fe3d": {"stiffness": "fe3d"}, "elastic": {"face_coupling": "elastic"}}.get(name, {})
                with fe3d_pair.near_field_options(slice_cap=False):  # one model per (S, name), for every load
                    m = ContactModel(pair, ContactSettings(slices=S, **kw))
                for ld in loads:
                    try:
                        out.append(_slice_entry(m, row, ld, S, name))
                    except GearmodInputError as exc:  # a spring matrix above SLICE_CHECK_MAX_BYTES
                        out.append({"id": row["id"], "model": name, "S": S, "w_N_per_mm": ld["w_N_per_mm"],
                                    "refused": f"{exc.field}: {exc.reason}"})
                del m
                gc.collect()  # free the model's spring matrices before the next one's
    finally:
        limits.MAX_ESTIMATE_BYTES = saved
    return _slice_vs_fe3d(out, row)


def _slice_vs_fe3d(out: list[dict], row: dict) -> list[dict]:
    """Each fast entry of :func:`slice_check` against the fe3d entry at its S and load (when run), and against the
    row's fe3d (at the row's S): Δk0 relative, ΔPPTE [µm] unmodified and relieved, the PPTE target limit
    max(5 % of the reference's unmodified PPTE, 0.1 µm) and the misses (k0 beyond 3 %, PPTE beyond the limit)."""
    ref = {(e["S"], e["w_N_per_mm"]): e for e in out if e["model"] == "fe3d" and "refused" not in e}
    rows = {ld["w_N_per_mm"]: ld for ld in row["loads"]}
    for e in out:
        if e["model"] == "fe3d" or "refused" in e:
            continue
        ld = rows[e["w_N_per_mm"]]
        pairs = [("row", {"k0_N_per_m": ld["fe3d_unmod"]["k0_N_per_m"], "ppte_unmod_um": ld["fe3d_unmod"]["ppte_um"],
                          "ppte_relieved_um": ld["fe3d_relieved"]["ppte_um"]})]
        if (e["S"], e["w_N_per_mm"]) in ref:
            pairs.append(("fe3d_same_S", ref[(e["S"], e["w_N_per_mm"])]))
        for tag, r in pairs:
            lim = max(PPTE_TARGET_REL * r["ppte_unmod_um"], PPTE_TARGET_UM)
            dk = e["k0_N_per_m"] / r["k0_N_per_m"] - 1.0
            du, dr = e["ppte_unmod_um"] - r["ppte_unmod_um"], e["ppte_relieved_um"] - r["ppte_relieved_um"]
            e[f"vs_{tag}"] = {"dk0_rel": dk, "dppte_unmod_um": du, "dppte_relieved_um": dr, "ppte_limit_um": lim,
                              "misses": [k for k, bad in (("k0", abs(dk) > K0_TARGET), ("ppte_unmod", abs(du) > lim),
                                                          ("ppte_relieved", abs(dr) > lim)) if bad]}
    return out


def _slice_entry(m, row: dict, ld: dict, S: int, name: str) -> dict:
    """One entry of :func:`slice_check`: model ``m`` (``name``, S slices) at load ``ld`` of ``row``."""
    from gearmod.compliance import fe3d_pair

    with fe3d_pair.near_field_options(slice_cap=False):
        mods = relieved(m.geo, ld["relief_um"] * 1e-6)
        a = m.evaluate_rows(*m.rows_of(None), ld["torque_Nm"])
        b = m.evaluate_rows(*m.rows_of(mods), ld["torque_Nm"])
        nf = name == "fe3d" and fe3d_pair.near_field_applies(m.geo, S)
        tables = fe3d_pair.fe3d_tables(m) if name == "fe3d" else ()
    assert m.settings.slices == S
    # the near field neglects the Hertz strip's width against the cell: L / a, a the Hertz half-width of
    # the load per face width on one contact line (an upper bound of a), L = Δz / cos β_b
    geo = m.geo
    cb = math.cos(geo.base_helix_angle_rad)
    m1, m2 = geo.pinion.gear.material, geo.gear_.gear.material
    Es = 1.0 / sum((1 - mt.poisson_ratio**2) / mt.youngs_modulus_Pa for mt in (m1, m2))
    rp1, rp2 = geo.rw1 * math.sin(geo.alpha_w), geo.rw2 * math.sin(geo.alpha_w)
    a_h = math.sqrt(4.0 * ld["w_N_per_mm"] * 1e3 * cb * (rp1 * rp2 / (rp1 + rp2) / cb) / (math.pi * Es))
    k0 = float(a.k_mean_N_per_m[0])
    return {"id": row["id"], "model": name, "S": S, "w_N_per_mm": ld["w_N_per_mm"], "k0_N_per_m": k0,
            "dk0_rel_vs_row_fe3d": k0 / ld["fe3d_unmod"]["k0_N_per_m"] - 1.0,
            "ppte_unmod_um": float(a.ppte_m[0]) * 1e6, "ppte_relieved_um": float(b.ppte_m[0]) * 1e6,
            "near_field": dict(fe3d_pair.NEAR_FIELD, applied=nf) if name == "fe3d" else None,
            "cell_over_hertz_half_width": geo.contact_width_m / S / cb / a_h,
            "n_layers": tables[0].meta["mesh"]["n_layers"] if tables else None,
            "tables": [{k: t.meta.get(k) for k in ("n_dofs", "solver", "t_factor_s", "t_solve_s", "t_total_s",
                                                    "cg_iterations_max")} for t in tables] or None}


#: ``--ppte-split``: at S ≤ this the reference itself is unconverged in S (fe3d's unmodified PPTE of g51, b/m 6 at
#: β 30°, 8.00 / 3.13 / 1.55 µm at S = 1 / 2 / 3; g36 8.27 / 6.75 µm at S = 1 / 2; docs/REPRODUCTION.md Study 14)
NARROW_SLICES = 3
#: slice counts of ``--ppte-split``'s convergence step per face coupling (elastic: its (slots·slices)² matrices
#: make 40 slow; the step to 20 is a lower bound of its discretisation error)
SPLIT_SLICES = {"independent": 40, "elastic": 20}


def ppte_split(p: dict, row: dict) -> list[dict]:
    """``--ppte-split``: per load, face coupling and design of helical gear ``p`` (the row's torque, relieved design
    and slices S), the fast model's PPTE at S (the current model) and at :data:`SPLIT_SLICES`, its error against
    the row's fe3d PPTE (at S, the most its tables allow up to 10, Δz ≥ d) and the PPTE target limit. A gear-load is
    *unconverged* when the fast model's own PPTE moves by more than the limit from S to the finer slicing (both
    models slice the same contact lines with the same S, so the comparison at S is then one of discretisations;
    the fe3d tables cannot be refined there: Δz ≥ d caps S), or when S ≤ :data:`NARROW_SLICES` (the reference's
    own PPTE measured far from converged there; for the relieved design an extension of that evidence, an
    assumption); else *converged* (not shown unconverged)."""
    from gearmod.contact import ContactModel, ContactSettings

    pair = spur_pair(p)
    S = int(row["slices"])
    out = []
    for ld in row["loads"]:
        ref_u = ld["fe3d_unmod"]["ppte_um"]
        limit = max(PPTE_TARGET_REL * ref_u, PPTE_TARGET_UM)
        for name in FAST:
            kw = {} if name == "independent" else {"face_coupling": "elastic"}
            fine = SPLIT_SLICES[name]
            vals = {}
            for SS in (S, fine):
                m = ContactModel(pair, ContactSettings(slices=SS, **kw))
                mods = relieved(m.geo, ld["relief_um"] * 1e-6)
                for lab, mm in (("unmod", None), ("relieved", mods)):
                    vals[(SS, lab)] = float(m.evaluate_rows(*m.rows_of(mm), ld["torque_Nm"]).ppte_m[0]) * 1e6
            for lab in ("unmod", "relieved"):
                d = vals[(S, lab)] - ld[f"fe3d_{lab}"]["ppte_um"]
                step = vals[(fine, lab)] - vals[(S, lab)]
                out.append({"id": row["id"], "half": row["half"], "b_over_m": row["b_over_m"],
                            "beta_deg": row["beta_deg"], "S": S, "w_N_per_mm": ld["w_N_per_mm"], "model": name,
                            "design": lab, "limit_um": limit, "dppte_um": d, "miss": abs(d) > limit,
                            "S_fine": fine, "ppte_S_um": vals[(S, lab)], "ppte_fine_um": vals[(fine, lab)],
                            "step_um": step, "unconverged": abs(step) > limit or S <= NARROW_SLICES,
                            "reason": ("fast model's step" if abs(step) > limit else
                                       f"S <= {NARROW_SLICES}" if S <= NARROW_SLICES else None)})
    return out


def ste_trace(p: dict, row: dict, load_index: int, design: str, positions: int = 48) -> dict:
    """``--ste-trace``: the STE over one mesh cycle (``positions`` uniform positions) of gear ``p`` at the row's load
    ``load_index``, torque, relieved design and slices S, for fe3d (its cached tables), the fast model with
    independent slices and with elastic coupling, and the independent slices at :data:`SPLIT_SLICES` (the
    shape of a PPTE miss: a step, a plateau, a corner contact or an amplitude); per model the STE minus its
    mean [µm], its peak-to-peak and the number of tooth pairs carrying more than 2 % of the load per position."""
    from gearmod.contact import ContactModel, ContactSettings

    ld = row["loads"][load_index]
    S = int(row["slices"])
    out = {"id": row["id"], "w_N_per_mm": ld["w_N_per_mm"], "design": design, "S": S, "models": {}}
    for name, kw, SS in (("fe3d", {"stiffness": "fe3d"}, S), ("independent", {}, S),
                         ("elastic", {"face_coupling": "elastic"}, S),
                         ("independent_fine", {}, SPLIT_SLICES["independent"])):
        m = ContactModel(spur_pair(p), ContactSettings(slices=SS, samples=positions, **kw))
        mods = None if design == "unmod" else relieved(m.geo, ld["relief_um"] * 1e-6)
        a = m.analyze(mods, ld["torque_Nm"])
        ste = np.asarray(a.ste_m) * 1e6
        loads = np.asarray(a.loads_N).reshape(positions, -1)
        pairs = (loads > 0.02 * loads.sum(axis=1, keepdims=True)).sum(axis=1)
        out["models"][name] = {"slices": SS, "ppte_um": float(ste.max() - ste.min()),
                               "ste_minus_mean_um": (ste - ste.mean()).tolist(), "pairs_in_contact": pairs.tolist()}
    return out


def face_ends(p: dict) -> list[dict]:
    """``--face-ends``: from gear ``p``'s --stiffness fe3d tables (min(10, ⌊b/d⌋) face cells, Δz ≥ d; cached or built),
    per gear (pinion, gear) and interior profile position ε_a: the per-length compliance of each end cell under
    a uniform load along the contact line through (ε_a, that cell's centre) over the compliance of the mid cell
    under the line through (ε_a, the mid cell's centre) — only the cells whose roll angle lies on the table's
    flank are loaded (the tooth-0 block ``self_q``, profile interpolation as fe3d_pair). ``end0`` is the
    table's z = 0 end (the pair's slice S − 1, fe3d_pair's c(s) = S − 1 − s)."""
    from gearmod.compliance import fe3d_pair
    from gearmod.compliance.fe3d_mesh import gear_hand_sign, twist_rate
    from gearmod.contact import ContactModel, ContactSettings

    pair = spur_pair(p)
    # the depth rule Δz >= d (not the population's S = 10): the tables' own cells, no near-field correction
    S = min(MAX_SLICES, fe3d_pair.max_face_cells(ContactModel(pair, ContactSettings()).geo))
    m = ContactModel(pair, ContactSettings(slices=S, stiffness="fe3d"))
    out = []
    for which, tab, g in zip(("pinion", "gear"), fe3d_pair.fe3d_tables(m), (m.geo.pinion, m.geo.gear_), strict=True):
        tw = twist_rate(g, gear_hand_sign(m.geo, which)) if m.helix[2] else 0.0
        ze = tab.z_edges_m
        zc = 0.5 * (ze[1:] + ze[:-1])

        def line(eps0, z0, tab=tab, tw=tw, zc=zc, ze=ze):
            eps = eps0 - tw * (zc - z0)
            on = (eps >= tab.roll_rad[0]) & (eps <= tab.roll_rad[-1])
            wl = fe3d_pair._profile_weights(eps, tab.roll_rad)
            return np.einsum("ta,atbs,sb->s", wl * on[:, None], tab.self_q, wl) * (ze[1] - ze[0])

        mid = S // 2
        for a in range(1, len(tab.roll_rad) - 1):
            e = float(tab.roll_rad[a])
            cm = line(e, zc[mid])[mid]
            out.append({"id": pop_id(p), "gear": which, "S": S, "dz_over_m": float(ze[1] / (p.get("m_mm", 3.0) * 1e-3)),
                        "roll_rad": e, "end0_over_mid": float(line(e, zc[0])[0] / cm),
                        "endB_over_mid": float(line(e, zc[-1])[-1] / cm)})
    return out


def end_depth_check(face_width_m: float = 0.02, n_face: int = 3) -> dict:
    """``--end-depth``: the spur end / mid-face ratio under a uniform line load (the coarse test segment of
    tests/validation/test_fe3d.py: kahraman1997 pinion, b = 20 mm, 3 face cells, 3 profile positions, the
    COARSE mesh) measured at 0, 0.25, 0.5, 1, 1.5 and 2 reference depths d below the flank (the same load; the
    normal displacement averaged over each cell): is end / mid < 1 the depth point's near field?"""
    import scipy.sparse.linalg as spla

    from gearmod.compliance import fe3d
    from gearmod.compliance.analytical import tooth_compliance
    from gearmod.compliance.fe import roll_grid
    from gearmod.compliance.fe3d_mesh import SegmentMeshSettings, build_segment
    from gearmod.geometry import pair_geometry
    from gearmod.spec import load_case

    g = pair_geometry(load_case("kahraman1997")).pinion
    st = SegmentMeshSettings(h_load=0.6, h_flank=1.0, h_body=2.0, n_layers=4)
    pts, tets, minfo = build_segment(g, face_width_m, st, 2)
    eps = roll_grid(g, 3)
    surf, _, dirs, w = fe3d._cell_grid(g, eps, np.linspace(0, face_width_m, n_face + 1), 6,
                                       0.02 * minfo["h_load_m"], 0.0)
    basis, K = fe3d.assemble(pts, tets, g.gear.material.youngs_modulus_Pa, g.gear.material.poisson_ratio)
    F = fe3d.functionals(basis, surf, dirs, w)
    I = basis.complement_dofs(fe3d.clamped_dofs(basis, minfo, st))
    U = np.zeros((basis.N, F.shape[0]))
    U[I] = spla.splu(K[I][:, I].tocsc()).solve(np.asarray(F[:, I].T.todense()))
    tc = tooth_compliance(g, plane="strain")
    d = np.interp(eps, tc.roll_rad, tc.half_thickness_m)
    n_a = len(eps)
    out = {"face_width_m": face_width_m, "n_face": n_face, "n_dofs": int(basis.N), "ratios": {}}
    for fac in (0.0, 0.25, 0.5, 1.0, 1.5, 2.0):
        P = (surf.reshape(n_a, n_face, -1, 3) + fac * d[:, None, None, None] * dirs.reshape(n_a, n_face, -1, 3))
        D = np.asarray(fe3d.functionals(basis, P.reshape(surf.shape), dirs, w) @ U).T.reshape(n_a, n_face, n_a, n_face)
        c = [D[a, :, a, :].sum(axis=0) for a in range(n_a)]
        out["ratios"][f"{fac:g}d"] = [float(0.5 * (x[0] + x[-1]) / x[n_face // 2]) for x in c]
    return out


def extension_range_and_terms(g) -> dict:
    """Whether gear ``g`` lies in the range of the calibration's population extension (fitted on this study's
    fit half: z, h_f and s_R/m of its gears; calibration.json ``population_extension.range``) and which of
    its terms act on it (``thin_rim_foundation``: h_f < h_f0 with c_h ≠ 0 — 0 since the joint refit, so it acts
    on no gear; ``rim_floor``: z < z0)."""
    from gearmod.compliance.calibration_data import current, document

    ext, blk = current().extension, document().get("population_extension")
    if ext is None or blk is None:
        return {"extension_in_range": False, "extension_terms": []}
    q = {"teeth": g.z, "rim_ratio_h_f": g.rf / g.ri, "rim_modules": (g.rf - g.ri) / g.m}
    inside = all(lo - 1e-9 <= q[k] <= hi + 1e-9 for k, (lo, hi) in blk["range"].items())
    terms = [n for n, on in (("thin_rim_foundation", q["rim_ratio_h_f"] < ext.h_f0 and ext.c_h != 0),
                             ("rim_floor", g.z < ext.z0)) if on]
    return {"extension_in_range": inside, "extension_terms": terms}


def correction() -> dict | None:
    """The fitted correction the fast model carries: the calibration's population extension (values, range,
    what it was fitted on), or None when the calibration has none."""
    from gearmod.compliance.calibration_data import document

    blk = document().get("population_extension")
    if blk is None:
        return None
    return {"what": "calibration.json population_extension (studies/fit_population_extension.py)",
            **{k: blk[k] for k in ("form", "values", "fitted_on", "range", "z0_jump_max", "summary")}}


def errors(row: dict) -> list[dict]:
    """Per load: the fast models' relative k0 error and PPTE error against fe3d (unmodified and relieved),
    the PPTE error also relative to the fe3d unmodified PPTE, and whether the target is met."""
    out = []
    for ld in row["loads"]:
        ref_u, ref_r = ld["fe3d_unmod"], ld["fe3d_relieved"]
        e = {"w_N_per_mm": ld["w_N_per_mm"]}
        for name in FAST + ("fe",):
            if f"{name}_unmod" not in ld:  # fe on a helical gear: absent (it refuses helical pairs)
                continue
            for lab, ref in (("unmod", ref_u), ("relieved", ref_r)):
                f = ld[f"{name}_{lab}"]
                dk = f["k0_N_per_m"] / ref["k0_N_per_m"] - 1.0
                dp = f["ppte_um"] - ref["ppte_um"]
                e[f"{name}_{lab}"] = {"dk0_rel": dk, "dppte_um": dp, "dppte_rel_unmod": dp / ref_u["ppte_um"],
                                      "ok_k0": abs(dk) <= K0_TARGET,
                                      "ok_ppte": abs(dp) <= max(PPTE_TARGET_REL * ref_u["ppte_um"], PPTE_TARGET_UM)}
        out.append(e)
    return out


THIN_RIM_RATIO = 1.1  # r_f / r_i below it: a thin rim (the diagnostic subset of summary())
FAST = ("independent", "elastic")  # the fast model's two face couplings (the "fe" rows are diagnostics)
K0_TARGET = 0.03  # issue 17 item 6: k0 within 3 %
PPTE_TARGET_REL, PPTE_TARGET_UM = 0.05, 0.1  # |ΔPPTE| ≤ 5 % of the unmodified PPTE or ≤ 0.1 µm


def summary(rows: list[dict]) -> dict:
    """Per half and fast model: the maxima over gears and loads of |Δk0|/k0 and |ΔPPTE| (µm and
    relative to the unmodified fe3d PPTE), unmodified and relieved; the gears failing a target.
    Also the held-out gears without the thin rims (r_f/r_i ≥ THIN_RIM_RATIO), a stated diagnostic subset:
    the fast model's rim term is calibrated for r_f/r_i ≥ 1.262 (gearmod/compliance/data/calibration.json)
    and fails far outside it (results in docs/REPRODUCTION.md). And the held-out half split into its spur
    gears (all, and without thin rims) and its helical gears (the fe rows: spur gears only, fe refuses
    helical pairs)."""
    subsets = (("fit", lambda r: True), ("held-out", lambda r: True),
               ("held-out, r_f/r_i >= 1.1", lambda r: r["rim_ratio_rf_over_ri"] >= THIN_RIM_RATIO),
               ("held-out, spur", lambda r: not r.get("beta_deg")),
               ("held-out, spur, r_f/r_i >= 1.1",
                lambda r: not r.get("beta_deg") and r["rim_ratio_rf_over_ri"] >= THIN_RIM_RATIO),
               ("held-out, helical", lambda r: r.get("beta_deg")))
    out = {}
    for half, keep in subsets:
        rs = [r for r in rows if r["half"] == half.split(",")[0] and "error" not in r and keep(r)]
        h = {"n_gears": len(rs), "n_in_calibration_range": sum(bool(r["calibration_in_range"]) for r in rs)}
        for name in FAST + ("fe",):
            for lab in ("unmod", "relieved"):
                es = [(r["id"], e["w_N_per_mm"], e[f"{name}_{lab}"]) for r in rs for e in errors(r)
                      if f"{name}_{lab}" in e]
                if not es:
                    continue
                h[f"{name}_{lab}"] = {
                    "max_abs_dk0_rel": max(abs(v["dk0_rel"]) for _, _, v in es),
                    "mean_dk0_rel": float(np.mean([v["dk0_rel"] for _, _, v in es])),
                    "max_abs_dppte_um": max(abs(v["dppte_um"]) for _, _, v in es),
                    "max_abs_dppte_rel_unmod": max(abs(v["dppte_rel_unmod"]) for _, _, v in es),
                    "fail_k0": sorted({f"{i}@{w:g}" for i, w, v in es if not v["ok_k0"]}),
                    "fail_ppte": sorted({f"{i}@{w:g}" for i, w, v in es if not v["ok_ppte"]})}
        out[half] = h
    return out


# ----------------------------------------------------------------------------- helical segment rows (c3d / c2d)
def gear_id(p: dict) -> str:
    base = f"z{p['z']}_x{p['x']:+.2f}_rim{p['rim']:.2f}_b{p['b_over_m']:.1f}"
    beta = float(p.get("beta_deg", 0.0))
    return base if beta == 0.0 else f"{base}_beta{beta:g}"  # spur ids as before (resumable rows)


def variant(p: dict):
    """(GearGeometry, total contact ratio, hand sign) of the kahraman1997 pinion changed to z, x, rim, β
    (pinion = gear; a helical pinion is right-hand).

    Standard rack proportions (assumption, not the case's), m, α the normal ones, m_t = m / cos β:
    tip d_a = m_t z + 2m(1 + x), root d_f = m_t z − 2m(1.25 − x), normal tooth thickness on the
    reference circle s = m(π/2 + 2x tan α) − j/2 (j = BACKLASH_M: the zero-backlash β = 30° pair
    failed the backlash check on rounding), bore d_i = d_f − 2 (rim + 0.5) m (the segment's
    clamped rim face lies ``rim`` modules below the root circle, inside the bore's material),
    centre distance from the transverse operating pressure angle
    inv α_wt = inv α_t + 2 tan α (x₁ + x₂)/(z₁ + z₂) (β = 0: the spur values as before)."""
    from gearmod.geometry import pair_geometry
    from gearmod.spec import load_case

    pair = load_case("kahraman1997")
    g0 = pair.pinion
    m, alpha, z, x = g0.module_m, g0.pressure_angle_rad, int(p["z"]), float(p["x"])
    beta = math.radians(float(p.get("beta_deg", 0.0)))
    mt = m if beta == 0.0 else m / math.cos(beta)
    at = alpha if beta == 0.0 else math.atan(math.tan(alpha) / math.cos(beta))
    df = m * (z - 2.5 + 2 * x) if beta == 0.0 else mt * z - 2 * m * (1.25 - x)
    da = m * (z + 2 + 2 * x) if beta == 0.0 else mt * z + 2 * m * (1 + x)
    g = dataclasses.replace(g0, teeth=z, tip_diameter_m=da, root_diameter_m=df,
                            thickness_m=m * (math.pi / 2 + 2 * x * math.tan(alpha)) - BACKLASH_M / 2,
                            bore_diameter_m=df - 2 * (p["rim"] + 0.5) * m, face_width_m=p["b_over_m"] * m,
                            addendum_modification_m=None)

    def inv(a):
        return math.tan(a) - a

    target = inv(at) + 2 * math.tan(alpha) * (2 * x) / (2 * z)
    lo, hi = 0.1, 1.2
    for _ in range(80):  # bisection for α_w
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if inv(mid) < target else (lo, mid)
    a_w = mt * z * math.cos(at) / math.cos(0.5 * (lo + hi))
    changes = dict(pinion=g, gear=g, centre_distance_m=a_w)
    if beta != 0.0:
        changes.update(helix_angle_rad=beta, pinion_hand="right")
    geo = pair_geometry(dataclasses.replace(pair, **changes))
    return geo.pinion, geo.total_contact_ratio, geo.hand_sign


def run_segment(p: dict, quick: bool) -> dict:
    from gearmod.compliance import fe3d

    t0 = time.perf_counter()
    g, eps_a, hand = variant(p)
    st = fe3d.SegmentMeshSettings(h_load=0.6, h_flank=1.0, h_body=2.0, rim=p["rim"],
                                  n_layers=6 if quick else max(6, round(2 * p["b_over_m"])))
    T = fe3d.n_measured_for(eps_a)
    eps = fe3d.roll_grid(g, 3)
    b = p["b_over_m"] * g.normal_module_m  # b/m with the spec's (normal) module
    c, info = fe3d.depth_line_load_compliance(g, b, st, T, eps, n_face=3, return_info=True, hand=hand)
    c2, _ = fe3d.segment_compliance_2d(g, st, T, eps, plane="strain")
    row = {"id": gear_id(p), **{"beta_deg": 0.0, **p}, "contact_ratio": eps_a, "T": T, "n_dofs": info["n_dofs"],
           "solver": info["solver"],
           "roll_rad": eps.tolist(), "c3d_mid_m2_per_N": c[:, 1].tolist(), "c2d_strain_m2_per_N": c2.tolist(),
           "c3d_over_c2d": (c[:, 1] / c2).tolist(), "end_over_mid": (0.5 * (c[:, 0] + c[:, 2]) / c[:, 1]).tolist()}
    if not quick and g.helix_angle_rad == 0.0:  # the face-coupling fit is spur's (helical: not done)
        import fe3d_face_coupling as fcs

        st_fc = dataclasses.replace(st, n_layers=16)
        bfc = 8.0 * g.m
        z, u_n, u_u, eps_fc, finfo = fcs.measure(g, bfc, st_fc, T, 3, 41)
        w = finfo["load_width_m"]
        row["face_coupling"] = [fcs.fit_one(z, u_n[a] / (bfc * u_u[a, 20]), bfc, g.m, 0.5 * (bfc - w),
                                            0.5 * (bfc + w)) for a in range(3)]
    row["t_s"] = time.perf_counter() - t0
    return row




def width_effect(rows: list[dict]) -> dict | None:
    """The 3-D width effect (spur gears only: fe refuses helical pairs), fitted on the fit half only:
    k0_fe / k0_fe3d − 1 = a + c m/b (least squares
    over the fit half's gears and loads; the face ends of a finite face are softer than plane strain, so
    the effect is expected to fall as m/b — an assumed form, not from a source), and the fast model's
    held-out k0 error if divided by that factor: a DIAGNOSTIC of how much of the fast model's error is the
    3-D width effect (applied to k0 only, not to the PPTE, not wired into the model, not shipped)."""
    def pts(half):
        out = []
        for r in rows:
            if r["half"] != half or "error" in r or "fe_unmod" not in r["loads"][0]:  # spur gears only
                continue
            for ld in r["loads"]:
                out.append((1.0 / r["b_over_m"], ld["fe_unmod"]["k0_N_per_m"] / ld["fe3d_unmod"]["k0_N_per_m"] - 1.0,
                            ld["independent_unmod"]["k0_N_per_m"] / ld["fe3d_unmod"]["k0_N_per_m"] - 1.0,
                            r["rim_ratio_rf_over_ri"] >= THIN_RIM_RATIO, r["id"]))
        return out

    fit, held = pts("fit"), pts("held-out")
    if len({p[0] for p in fit}) < 2 or not held:
        return None
    x = np.array([p[0] for p in fit])
    y = np.array([p[1] for p in fit])
    (a, c), *_ = np.linalg.lstsq(np.c_[np.ones_like(x), x], y, rcond=None)
    corr = [(1.0 + p[2]) / (1.0 + a + c * p[0]) - 1.0 for p in held]
    thick = [e for e, p in zip(corr, held, strict=True) if p[3]]
    return {"form": "k0_fe / k0_fe3d - 1 = a + c m/b", "a": float(a), "c": float(c),
            "b_over_m_range": [float(1.0 / x.max()), float(1.0 / x.min())],
            "fit_residual_max": float(np.abs(a + c * x - y).max()),
            "held_out_max_abs_dk0_rel_raw": max(abs(p[2]) for p in held),
            "held_out_max_abs_dk0_rel_width_corrected": max(abs(e) for e in corr),
            "held_out_no_thin_rim_max_abs_dk0_rel_raw": max((abs(p[2]) for p in held if p[3]), default=None),
            "held_out_no_thin_rim_max_abs_dk0_rel_width_corrected": max((abs(e) for e in thick), default=None)}


def _pct(v) -> str:
    return "—" if v is None else f"{100 * v:.2f} %"


def table(rows: list[dict], seg_rows: list[dict], summ: dict) -> str:
    out = ["# s14 — fast model against the 3-D FE reference (issue 17 item 6)", "",
           "Per gear and load: Δk0 = k0_fast / k0_fe3d − 1 [%] and ΔPPTE = PPTE_fast − PPTE_fe3d [µm], "
           "independent slices (ind) and face_coupling=\"elastic\" (ela), unmodified (u) and relieved (r); "
           "fe: the 2-D whole-gear plane-strain FE (`--stiffness fe`) against fe3d, a diagnostic (the 3-D effect; "
           "— on the helical gears: `fe` refuses helical pairs). "
           "A `*` marks a miss of the target (|Δk0| > 3 %; |ΔPPTE| > max(5 % of the unmodified fe3d PPTE, 0.1 µm)).",
           "", "| gear | half | β [°] | z | x | h_f/m | s_R/m | b/m | S | DOFs | w [N/mm] | k0 fe3d [N/µm] "
           "| Δk0 ind u, r | "
           "Δk0 ela u, r | Δk0 fe u | PPTE fe3d u, r [µm] | ΔPPTE ind u, r | ΔPPTE ela u, r | ΔPPTE fe u, r |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "error" in r:
            out.append(f"| {r['id']} | {r['half']} | {r.get('beta_deg', 0):g} | {r['z']} | {r['x']} | {r['hf']} "
                       f"| {r['sR']} | {r['b_over_m']} | | | | error: {r['error']} | | | | | | | |")
            continue
        for ld, e in zip(r["loads"], errors(r), strict=True):
            def k(n, e=e):
                return ", ".join(f"{100 * e[f'{n}_{lab}']['dk0_rel']:+.2f}{'' if e[f'{n}_{lab}']['ok_k0'] else '*'}"
                                 for lab in ("unmod", "relieved"))

            def pp(n, e=e):
                if f"{n}_unmod" not in e:
                    return "—"
                return ", ".join(f"{e[f'{n}_{lab}']['dppte_um']:+.3f}{'' if e[f'{n}_{lab}']['ok_ppte'] else '*'}"
                                 for lab in ("unmod", "relieved"))
            dfe = f"{100 * e['fe_unmod']['dk0_rel']:+.2f}" if "fe_unmod" in e else "—"
            out.append(f"| {r['id']} | {r['half']} | {r.get('beta_deg', 0):g} | {r['z']} | {r['x']:+.3f} "
                       f"| {r['hf']:.2f} "
                       f"| {r['sR']:.1f} "
                       f"| {r['b_over_m']:g} | {r['slices']} | {r['n_dofs']} | {ld['w_N_per_mm']:g} "
                       f"| {ld['fe3d_unmod']['k0_N_per_m'] / 1e6:.1f} | {k('independent')} | {k('elastic')} "
                       f"| {dfe} "
                       f"| {ld['fe3d_unmod']['ppte_um']:.3f}, {ld['fe3d_relieved']['ppte_um']:.3f} "
                       f"| {pp('independent')} | {pp('elastic')} | {pp('fe')} |")
    out += ["", "## Maxima over gears and loads", "",
            "| half | model | design | max abs Δk0 [%] | mean Δk0 [%] | max abs ΔPPTE [µm] | max abs ΔPPTE / PPTE_u "
            "[%] | gear-loads missing k0 | gear-loads missing PPTE |", "|---|---|---|---|---|---|---|---|---|"]
    for half, h in summ.items():
        for key, v in h.items():
            if key.startswith("n_"):
                continue
            name, lab = key.split("_")
            out.append(f"| {half} ({h['n_gears']}) | {name} | {lab} | {100 * v['max_abs_dk0_rel']:.2f} "
                       f"| {100 * v['mean_dk0_rel']:+.2f} | {v['max_abs_dppte_um']:.3f} "
                       f"| {100 * v['max_abs_dppte_rel_unmod']:.1f} | {len(v['fail_k0'])} | {len(v['fail_ppte'])} |")
    we = width_effect(rows)
    if we:
        out += ["", "## Diagnostic: the 3-D width effect (fitted on the fit half; not a shipped correction)", "",
                f"k0_fe / k0_fe3d − 1 = a + c m/b: a = {100 * we['a']:+.2f} %, c = {100 * we['c']:.2f} % "
                f"(b/m {we['b_over_m_range'][0]:g}–{we['b_over_m_range'][1]:g}, fit residual ≤ "
                f"{100 * we['fit_residual_max']:.2f} %). Spur gears only (fe refuses helical pairs). "
                f"Held-out max |Δk0| "
                f"of the fast model (independent): raw "
                f"{100 * we['held_out_max_abs_dk0_rel_raw']:.2f} %, divided by the width factor "
                f"{100 * we['held_out_max_abs_dk0_rel_width_corrected']:.2f} %; without the thin rims "
                f"(r_f/r_i < {THIN_RIM_RATIO}) {_pct(we['held_out_no_thin_rim_max_abs_dk0_rel_raw'])} → "
                f"{_pct(we['held_out_no_thin_rim_max_abs_dk0_rel_width_corrected'])}."]
    if seg_rows:
        out += ["", "## Helical segments: c3d / c2d (the thin-slice check; no pair solve)", "",
                "| gear | z | x | rim/m | b/m | β [°] | DOFs | c3d/c2d root, mid, tip | end/mid root, mid, tip |",
                "|---|---|---|---|---|---|---|---|---|"]
        for r in seg_rows:
            if "error" in r:
                out.append(f"| {r['id']} | {r['z']} | {r['x']} | {r['rim']} | {r['b_over_m']} | {r['beta_deg']} "
                           f"| — | error: {r['error']} | |")
                continue
            f = ", ".join(f"{v:.3f}" for v in r["c3d_over_c2d"])
            e = ", ".join(f"{v:.3f}" for v in r["end_over_mid"])
            out.append(f"| {r['id']} | {r['z']} | {r['x']:+.2f} | {r['rim']:.2f} | {r['b_over_m']:.1f} "
                       f"| {r['beta_deg']:g} | {r['n_dofs']} | {f} | {e} |")
    return "\n".join(out) + "\n"


def figure(rows: list[dict], path: Path) -> None:
    """Fast vs fe3d: k0 (unmodified), k0_fast / k0_fe3d against b/m (thin rims r_f/r_i < THIN_RIM_RATIO
    marked ×; the 2-D fe as a diagnostic), PPTE (unmodified and relieved); fit half open, held-out filled.
    Unmodified, the elastic and independent couplings coincide (uniform load along the face)."""
    from _common import plt as _plt
    from matplotlib.lines import Line2D

    plt = _plt()
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.8))
    for r in rows:
        if "error" in r:
            continue
        fill = r["half"] == "held-out"
        thin = r["rim_ratio_rf_over_ri"] < THIN_RIM_RATIO
        for ld in r["loads"]:
            kf = ld["fe3d_unmod"]["k0_N_per_m"]
            for name, mk, c in (("independent", "o", "C0"), ("elastic", "s", "C1")):
                ax[0].plot(kf / 1e6, ld[f"{name}_unmod"]["k0_N_per_m"] / 1e6, mk, mfc=c if fill else "none", mec=c,
                           ms=5)
                for lab, c2 in (("unmod", c), ("relieved", "C2" if name == "independent" else "C3")):
                    ax[2].plot(ld[f"fe3d_{lab}"]["ppte_um"], ld[f"{name}_{lab}"]["ppte_um"], mk,
                               mfc=c2 if fill else "none", mec=c2, ms=5)
            x = r["b_over_m"] * (1.0 + 0.03 * (ld["w_N_per_mm"] > LOADS_N_PER_MM[0]))
            c1 = "C5" if r.get("beta_deg") else "C0"  # helical gears: C5
            mk1 = "x" if thin else ("D" if r.get("beta_deg") else "o")
            ax[1].plot(x, ld["independent_unmod"]["k0_N_per_m"] / kf, mk1,
                       mfc=c1 if fill else "none", mec=c1, color=c1, ms=6)
            if "fe_unmod" in ld:  # spur gears only (fe refuses helical pairs)
                ax[1].plot(x, ld["fe_unmod"]["k0_N_per_m"] / kf, "^", mfc="C4" if fill else "none", mec="C4", ms=5)
    for a, lab in ((ax[0], "k0 [N/µm]"), (ax[2], "PPTE [µm]")):
        lo, hi = a.get_xlim()
        xx = np.array([min(lo, a.get_ylim()[0]), max(hi, a.get_ylim()[1])])
        a.plot(xx, xx, "k-", lw=0.8)
        a.set_xlabel(f"3-D FE reference (--stiffness fe3d) {lab}")
        a.set_ylabel(f"fast model {lab}")
    ax[1].set_xscale("log")
    ax[1].minorticks_off()
    ax[1].set_xticks(B_LEVELS, [f"{b:g}" for b in B_LEVELS])
    ax[1].axhspan(1 - K0_TARGET, 1 + K0_TARGET, color="0.85", zorder=0)
    ax[1].axhline(1.0, color="k", lw=0.8)
    ax[1].set_xlabel("face width b/m (two loads side by side)")
    ax[1].set_ylabel("k0 / k0_fe3d (unmodified)")
    ax[1].set_title("k0 ratio; grey: the ±3 % target")
    ax[1].legend(handles=[Line2D([], [], ls="", marker="o", mec="C0", mfc="C0", label="fast model (ind.)"),
                          Line2D([], [], ls="", marker="D", mec="C5", mfc="C5",
                                 label="fast (ind.), helical β = 15°, 30°"),
                          Line2D([], [], ls="", marker="x", color="C0",
                                 label=f"fast, thin rim r_f/r_i < {THIN_RIM_RATIO} (helical: brown)"),
                          Line2D([], [], ls="", marker="^", mec="C4", mfc="C4", label="2-D FE (fe), diagnostic")],
                 fontsize=7, loc="lower left")
    h = [Line2D([], [], ls="", marker="o", mec="C0", mfc="C0", label="independent slices"),
         Line2D([], [], ls="", marker="s", mec="C1", mfc="C1", label="face_coupling=elastic"),
         Line2D([], [], ls="", marker="o", mec="k", mfc="none", label="fit half (open)"),
         Line2D([], [], ls="", marker="o", mec="k", mfc="k", label="held-out half (filled)")]
    ax[0].legend(handles=h, fontsize=7, loc="upper left")
    ax[0].set_title("k0, unmodified, both loads")
    ax[2].legend(handles=[Line2D([], [], ls="", marker="o", mec=c, mfc=c, label=t) for c, t in
                          (("C0", "unmodified, ind."), ("C1", "unmodified, ela."), ("C2", "relieved, ind."),
                           ("C3", "relieved, ela."))], fontsize=7, loc="upper left")
    ax[2].set_title("PPTE, both loads")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _read_rows(path: Path) -> dict:
    """The rows of a rows file (one JSON object with an ``"id"`` per line; the last of a repeated id wins), by id; {}
    when it does not exist. A file that cannot be read or a line that is not such an object (an interrupted write, a
    foreign file) ends the script with a message naming the file and the line (status 1): resuming must not guess."""
    done = {}
    if not path.exists():
        return done
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SystemExit(f"{path}: cannot be read as the study's rows ({exc})") from exc
    for n, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            r = json.loads(line)
        except json.JSONDecodeError as exc:
            raise SystemExit(f"{path}, line {n}: not a row of the study ({exc.msg}); an interrupted write leaves an "
                             "incomplete last line: remove it, and that gear is run again") from exc
        if not isinstance(r, dict) or not isinstance(r.get("id"), str):
            raise SystemExit(f"{path}, line {n}: not a row of the study (a JSON object with an 'id')")
        done[r["id"]] = r
    return done


def _fast_options_tail(args) -> str:
    """The file-name tail of a diagnostic run with another fast model: ``_axial_C_N`` (``--axial``) and
    ``_ends<on|off>`` (``--fast-face-ends``); empty for the shipped one."""
    return ((f"_axial_{args.axial.replace(',', '_')}" if args.axial else "")
            + (f"_ends{args.fast_face_ends}" if args.fast_face_ends else ""))


def _refresh_fast_main(args) -> int:
    """``--refresh-fast``: read the rows of the output folder, re-evaluate their fast-model entries
    (:func:`refresh_fast`), write rows.jsonl, table.md and the JSON to the folder ``<out>_fast`` (or
    ``<out>_fast_noaxial`` with ``--no-axial``) beside it; the FE rows are not touched."""
    src = out_dir(args, NAME)
    done = _read_rows(src / "rows.jsonl")
    if not done:
        raise SystemExit(f"--refresh-fast: no rows in {src / 'rows.jsonl'}")
    tail = ("_fast_noaxial" if args.no_axial
            else f"_fast_axial_{args.axial.replace(',', '_')}" if args.axial else "_fast")
    if args.no_line_ends:
        tail += "_nolineends"
    if args.reflection is not None:
        tail += f"_r{args.reflection:g}"
    if args.normal_section:
        tail += f"_section{args.normal_section}"
    if args.narrow_face:
        tail += f"_narrow{args.narrow_face}"
    if args.fast_face_ends:
        tail += f"_ends{args.fast_face_ends}"
    if args.neighbour_kernel:
        tail += f"_kernel{args.neighbour_kernel}"
    dst = src.parent / (src.name + tail)
    dst.mkdir(parents=True, exist_ok=True)
    want = None if not args.gears else {pop_id(population()[int(i)]) for i in args.gears.split(",")}
    rows = []
    for gid, r in done.items():
        if want is not None and gid not in want:
            continue
        rows.append(refresh_fast(r))
    (dst / "rows.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    summ = summary(rows)
    (dst / "table.md").write_text(table(rows, [], summ))
    write_json(dst / f"{NAME}.json", {"study": NAME, "refreshed_from": str(src), "n_gears": len(rows),
                                      "targets": {"k0_rel": K0_TARGET, "ppte_rel_unmod": PPTE_TARGET_REL,
                                                  "ppte_um": PPTE_TARGET_UM},
                                      "summary": summ, "rows": rows})
    print(json.dumps({k: {m: {q: v[m][q] for q in ("max_abs_dk0_rel", "max_abs_dppte_um")} for m in v
                          if isinstance(v[m], dict)} for k, v in summ.items() if k in ("fit", "held-out, spur",
                                                                                        "held-out, helical")}))
    print(f"{len(rows)} gears; table in {dst / 'table.md'}")
    return 0


def _diagnostic_gears(flag: str, ids: list[str], pop: list, done: dict) -> list[int] | str:
    """The population indices ``ids`` of a diagnostic flag, each a gear with a finished row in --out; else the
    reason (a message naming ``flag``) why not."""
    for t in ids:
        if not t.strip().isdigit() or int(t) >= len(pop):
            return f"{flag}: {t!r} is not a gear of the population (0 .. {len(pop) - 1})"
    out = [int(t) for t in ids]
    for i in out:
        if pop_id(pop[i]) not in done:
            return (f"{flag}: gear {i} ({pop_id(pop[i])}) has no row in --out's rows.jsonl: run the study "
                    "(or --refresh-fast) there first")
    return out


def _helical_diagnostic_gears(flag: str, value: str, ap, pop: list, done: dict) -> list[int]:
    """The gears of a helical diagnostic flag (``helical``: every helical gear with a row in --out; else a
    comma list), through :func:`_diagnostic_gears`; a bad choice ends with ``ap.error`` naming ``flag``."""
    ids = ([str(i) for i, p in enumerate(pop) if p.get("beta_deg") and pop_id(p) in done]
           if value == "helical" else value.split(","))
    ids = _diagnostic_gears(flag, ids, pop, done)
    if isinstance(ids, str):
        ap.error(ids)
    if not ids:
        ap.error(f"{flag}: no helical gear has a row in --out's rows.jsonl: run the study there first")
    return ids


def _finished(ids: list[int], pop: list, done: dict):
    """(population entry, its row) of each gear ``ids`` whose row in ``done`` is not an error row, in order."""
    for i in ids:
        row = done[pop_id(pop[i])]
        if "error" not in row:
            yield pop[i], row


def _diagnostic_run(args, ap, flag: str, value: str):
    """(--out's folder, the population, its finished rows by id, the gears chosen by ``flag``'s ``value``) of a
    helical diagnostic (:func:`_helical_diagnostic_gears`: a bad choice ends with ``ap.error`` naming ``flag``)."""
    out = out_dir(args, NAME)
    done = _read_rows(out / "rows.jsonl")
    pop = population()
    return out, pop, done, _helical_diagnostic_gears(flag, value, ap, pop, done)


#: positions of the --line-split diagnostic (sampled, unmodified: the blocks are design-independent)
LINE_SPLIT_POSITIONS = 24


def line_split(p: dict, row: dict, positions: int = LINE_SPLIT_POSITIONS) -> dict:
    """``--line-split``: where the elastic face coupling's k0 of helical gear ``p`` departs from the 3-D reference
    (docs/REPRODUCTION.md Study 14, "Elastic coupling on helical pairs"). At ``positions`` sampled mesh positions,
    the row's S slices, no FE solve (the cached ``--stiffness fe3d`` tables): for every slot with at least two
    slices on the path of contact (``mesh.kind`` 0, zero kinematic gap) the block of those springs in the spring
    matrix of fe3d (tooth pair + body, Hertz on the diagonal), of the independent slices (diag λ₀) and of the
    elastic coupling over the whole face (reflection r = 0, ``face_coupling.LINE_ENDS_OVERRIDE``), fully reflected at
    the contact line's ends (r = 1) and with the shipped r (``face_coupling.line_end_reflection``). Per model, means
    over the slots of: the slot's stiffness under a uniform approach
    1ᵀC⁻¹1 over fe3d's, and its deflection under a uniform load (row sums of C) over fe3d's; and the linearised
    mesh stiffness (every slot of a position in series with the fast model's shared body term c_w; fe3d has none)
    over fe3d's. The linear stiffness leaves out the Hertz term's logarithm (both models have the same)."""
    from gearmod.compliance import face_coupling, fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    S, M = int(row["slices"]), int(positions)
    pair = spur_pair(p)
    ind = ContactModel(pair, ContactSettings(slices=S))
    fe = ContactModel(pair, ContactSettings(slices=S, stiffness="fe3d"))
    mesh = ind.unmirrored(ind.mesh_data(M))
    mats = {"fe3d": fe3d_pair.fe3d_mesh_data(fe, M).C_full}
    keep = face_coupling.LINE_ENDS_OVERRIDE
    try:
        for name, r in (("elastic_whole_face", 0.0), ("elastic_line_ends", 1.0), ("elastic_shipped", keep)):
            face_coupling.LINE_ENDS_OVERRIDE = r
            mats[name] = face_coupling.elastic_mesh_data(ContactModel(pair, ContactSettings(
                slices=S, face_coupling="elastic")), M).C_full
    finally:
        face_coupling.LINE_ENDS_OVERRIDE = keep
    J = mesh.gap0.shape[1]
    lam0 = np.asarray(mesh.lam0).reshape(M, J * S)
    on = ((np.asarray(mesh.gap0) < 0.5) & (np.asarray(mesh.kind) == 0)).reshape(M, J * S)
    names = ("independent", *mats.keys())
    slot = {n: [] for n in names}
    rows_ = {n: [] for n in names}
    mesh_k = {n: [] for n in names}
    cw = float(mesh.windup_m_per_N)

    def block(n, k, ix):
        return np.diag(lam0[k, ix]) if n == "independent" else mats[n][k][np.ix_(ix, ix)]

    for k in range(M):
        a = np.flatnonzero(on[k])
        one = np.ones(a.size)
        for n in names:
            kk = one @ np.linalg.solve(block(n, k, a), one)
            mesh_k[n].append(1.0 / (1.0 / kk + (0.0 if n == "fe3d" else cw)))
        for j in range(J):
            ix = j * S + np.flatnonzero(on[k, j * S:(j + 1) * S])
            if ix.size < 2:
                continue
            o = np.ones(ix.size)
            ref = block("fe3d", k, ix)
            kf, uf = o @ np.linalg.solve(ref, o), ref.sum(axis=1)
            for n in names:
                C = block(n, k, ix)
                slot[n].append(float(o @ np.linalg.solve(C, o) / kf))
                rows_[n].append(float(np.mean(C.sum(axis=1) / uf)))
    kf = float(np.mean(mesh_k["fe3d"]))
    out = {"tooth_profile": tooth_profile_split(fe), "id": pop_id(p), "half": p["half"],
           "beta_deg": float(p.get("beta_deg", 0.0)), "b_over_m": p["b_over_m"],
           "sR": p["sR"], "z": p["z"], "S": S, "positions": M, "slots": len(slot["fe3d"]),
           "reflection_shipped": face_coupling.line_end_reflection()}
    for n in names:
        out[n] = {"slot_stiffness_over_fe3d": float(np.mean(slot[n])) if slot[n] else None,
                  "slot_uniform_load_deflection_over_fe3d": float(np.mean(rows_[n])) if rows_[n] else None,
                  "linear_mesh_k_over_fe3d": float(np.mean(mesh_k[n]) / kf)}
    return out


def tooth_profile_split(model) -> dict:
    """The pinion's single-tooth compliance along the profile (the 3-D tables' interior roll angles ε_a), each over
    the 2-D whole-gear FE table's self term at ε_a (plane strain, the transverse section, cached; the fe reference's
    own table): ``fe3d`` the 3-D table under a load uniform over the face at ε_a (every face cell at ε_a, the
    mid cell's per-length normal depth compliance) plus its 2-D body term B(ε_a); ``fast_2d`` the fast model's
    q_local + the shared c_w L (its 2-D calibration error); ``fast`` with the helical axial factor, (1 + φ) q_local +
    c_w L. A diagnostic of ``--line-split`` (normal and transverse compliances compared as the thin-slice model
    does: docs/theory.md#helical-contact)."""
    from gearmod.compliance import fe3d_pair
    from gearmod.compliance.fe import gear_table

    t1, t2 = fe3d_pair.fe3d_tables(model)
    b1, _ = fe3d_pair._body_tables(model, t1, t2)
    g = model.geo.pinion
    whole = gear_table(g, build=False)
    ta = model.tooth_tables[0]
    f1 = model.axial_factors[0]
    S = t1.self_q.shape[1]
    out = {"roll_rad": [], "fe3d": [], "fast_2d": [], "fast": []}
    for a in range(1, len(t1.roll_rad) - 1):
        e = float(t1.roll_rad[a])
        G = t1.self_q[a, :, a, :]
        u = 0.5 * (G + G.T).sum(axis=0)[S // 2] * t1.dz_m
        w = float(whole.self_at(e))
        q = float(ta.at(e))
        out["roll_rad"].append(e)
        out["fe3d"].append((u + float(b1.self_at(e))) / w)
        out["fast_2d"].append((q + ta.windup_q) / w)
        out["fast"].append((f1 * q + ta.windup_q) / w)
    return out


def _line_split_main(args, ap) -> int:
    """``--line-split``: :func:`line_split` of the chosen helical gears (``helical``: all with a row in --out), one
    JSON line each, written to ``line_split.json`` in --out."""
    out, pop, done, ids = _diagnostic_run(args, ap, "--line-split", args.line_split)
    res = []
    for i in ids:
        r = done[pop_id(pop[i])]
        if "error" in r or int(r["slices"]) < 2 or not pop[i].get("beta_deg"):
            continue  # one slice (or spur): no coupling along a contact line
        res.append(line_split(pop[i], r))
        print(json.dumps(res[-1]))
    write_json(out / "line_split.json", {"study": NAME, "positions": LINE_SPLIT_POSITIONS, "rows": res})
    return 0


def corner_growth(p: dict, row: dict, models: tuple = ("fe3d",) + FAST) -> dict:
    """``--corner-growth``: where the fast models' k0 grows faster with the load than the 3-D reference's (helical
    pairs; docs/REPRODUCTION.md Study 14, *The elastic coupling with the narrow-face factor*). The unmodified pair of
    gear ``p`` at the row's loads (its torques) and S slices, converged evaluation, per model of ``models`` (names of
    MODELS): k0 [N/m] with the corner contacts past the tips (``ContactSettings.extended_contact``, the rows' model)
    and without them (contact on the path of contact only), and the growth k0(last load) / k0(first load) − 1 of
    each. Where the two growths of a model differ, the corner contacts carry the load dependence."""
    from gearmod.contact import ContactModel, ContactSettings

    pair = spur_pair(p)
    kws = dict(MODELS)
    out = {"id": row["id"], "half": row["half"], "beta_deg": float(row.get("beta_deg", 0.0)), "slices": row["slices"],
           "w_N_per_mm": [ld["w_N_per_mm"] for ld in row["loads"]], "models": {}}
    for name in models:
        rec = {}
        for tag, ext in (("extended", True), ("path_only", False)):
            mdl = ContactModel(pair, ContactSettings(slices=int(row["slices"]), extended_contact=ext, **kws[name]))
            k = [float(mdl.evaluate_rows(*mdl.rows_of(None), ld["torque_Nm"]).k_mean_N_per_m[0]) for ld in row["loads"]]
            rec[tag] = {"k0_N_per_m": k, "growth": k[-1] / k[0] - 1.0}
        out["models"][name] = rec
    return out


def _corner_growth_main(args, ap) -> int:
    """``--corner-growth``: :func:`corner_growth` of the chosen gears (``helical``: every helical gear with a row in
    --out), one line each, written to ``corner_growth.json`` in --out."""
    out, pop, done, ids = _diagnostic_run(args, ap, "--corner-growth", args.corner_growth)
    res = [corner_growth(pop[i], done[pop_id(pop[i])]) for i in ids if "error" not in done[pop_id(pop[i])]]
    for r in res:
        print(json.dumps({"id": r["id"][:3], **{f"{n} growth % (extended, path only)":
                                                [round(100 * m[t]["growth"], 2) for t in ("extended", "path_only")]
                                                for n, m in r["models"].items()}}))
    write_json(out / "corner_growth.json", {"study": NAME, "rows": res})
    return 0


def cross_profile(p: dict, row: dict) -> dict:
    """``--cross-profile``: how the pinion's tooth couples its profile positions, the 3-D reference against the
    elastic coupling's tooth block (docs/REPRODUCTION.md Study 14, *The elastic coupling with the narrow-face
    factor*). From the cached ``--stiffness fe3d`` table of gear ``p`` at the row's S (no FE solve): for a load
    uniform along the face at profile position a (1 N on every face cell) the depth displacement at the mid-face
    cell at position b, U_ab = Σ_j self_q[a, j, b, mid] [m/N], and its correlation R_ab = U_ab / √(U_aa U_bb). The
    elastic coupling's block √(q_a q_b) A (:func:`gearmod.compliance.face_coupling.elastic_mesh_data`) has
    R_ab = 1 for every pair: the geometric mean of the two positions' compliances. Also the ratio of the mid-cell
    self-compliances, fe3d / fast (self_q[a, mid, a, mid] against q_a A_mid,mid at the position's profile
    fraction). Profile positions: the table's roll grid (root → tip)."""
    from gearmod.compliance import face_coupling as fc
    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    pair = spur_pair(p)
    S = int(row["slices"])
    t1, _ = fe3d_pair.fe3d_tables(ContactModel(pair, ContactSettings(slices=S, stiffness="fe3d")))
    fast = ContactModel(pair, ContactSettings(slices=S, face_coupling="elastic"))
    g = fast.geo.pinion
    tooth, _ = fast.tooth_tables
    eps = np.asarray(t1.roll_rad)
    mid = t1.self_q.shape[1] // 2
    U = t1.self_q[:, :, :, mid].sum(axis=1)  # (a, b): load uniform along the face at a, measured at (b, mid)
    R = U / np.sqrt(np.outer(np.diag(U), np.diag(U)))
    zc = 0.5 * (t1.z_edges_m[:-1] + t1.z_edges_m[1:]) - 0.5 * (t1.z_edges_m[0] + t1.z_edges_m[-1])
    # the model's end weights in the table's frame: a helical table's is mirrored (fe3d_pair, Helical pairs: cell
    # S − 1 − s); a spur gear's are (1, 1)
    ends = fc.face_end_weights(g, fast.geo.hand_sign, 0)[::-1]
    mats = fc.gear_face_matrices(zc, t1.dz_m, g.gear.face_width_m, fc.kernel_module_m(g), ends=ends)
    f = fc.profile_fraction(g, eps)
    q = fast.axial_factors[0] * tooth.at(np.clip(eps, tooth.roll_rad[0], tooth.roll_rad[-1]))
    self_ratio = [float(t1.self_q[a, mid, a, mid] / (q[a] * fc.blend(mats, np.full(len(zc), f[a]))[mid, mid]))
                  for a in range(len(eps))]
    return {"id": row["id"], "half": row["half"], "beta_deg": float(row.get("beta_deg", 0.0)), "slices": S,
            "roll_rad": eps.tolist(), "profile_fraction": f.tolist(), "R": R.tolist(),
            "self_ratio_fe3d_over_fast": self_ratio}


def _cross_profile_main(args, ap) -> int:
    """``--cross-profile``: :func:`cross_profile` of the chosen helical gears, one line each (R from the table's
    middle profile position to each, and the self-compliance ratios), written to ``cross_profile.json``."""
    out, pop, done, ids = _diagnostic_run(args, ap, "--cross-profile", args.cross_profile)
    res = [cross_profile(pop[i], done[pop_id(pop[i])]) for i in ids if "error" not in done[pop_id(pop[i])]]
    for r in res:
        mid = len(r["roll_rad"]) // 2
        print(json.dumps({"id": r["id"][:3], "R mid-profile -> each": [round(v, 2) for v in r["R"][mid]],
                          "self fe3d/fast": [round(v, 2) for v in r["self_ratio_fe3d_over_fast"]]}))
    write_json(out / "cross_profile.json", {"study": NAME, "rows": res})
    return 0


def section_skew(p: dict, row: dict) -> dict:
    """``--section-skew``: where a helical tooth's response at another profile position lies along the face, the 3-D
    reference against :func:`gearmod.compliance.face_coupling.skew_offsets_m` (docs/REPRODUCTION.md Study 14, *What
    the helical PPTE misses and the tooth's normal sections*). From the cached ``--stiffness fe3d`` tables of gear
    ``p`` at the row's S (no FE solve), per gear of the pair: for a load on the mid-face cell at profile position a,
    the centroid along the face of the depth displacement at position b, Σ_s z_s Q[a, mid, b, s] / Σ_s Q[a, mid, b, s]
    − z_mid [m] (the tables' face order), for every pair of the roll grid's interior positions; and the formula's
    c(ε_b) − c(ε_a) in the same order (a table's cell is the model's slice S − 1 − s, so the model's offset with its
    sign reversed). On a face wide against the kernel the centroid is the shift of the response (a uniform load on the
    cell keeps the first moment); near a face end the end's image biases it."""
    from gearmod.compliance import face_coupling as fc
    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    pair = spur_pair(p)
    S = int(row["slices"])
    mdl = ContactModel(pair, ContactSettings(slices=S, stiffness="fe3d"))
    tabs = fe3d_pair.fe3d_tables(mdl)
    keep = fc.SKEW_OVERRIDE
    fc.SKEW_OVERRIDE = True
    try:
        out = {"id": row["id"], "half": row["half"], "beta_deg": float(row.get("beta_deg", 0.0)),
               "b_over_m": row.get("b_over_m"), "slices": S, "gears": []}
        for which, (g, t) in enumerate(zip((mdl.geo.pinion, mdl.geo.gear_), tabs, strict=True)):
            Q = np.asarray(t.self_q)
            P, mid = Q.shape[0], Q.shape[1] // 2
            zc = (np.arange(Q.shape[1]) - mid) * t.dz_m
            c = -fc.skew_offsets_m(g, np.asarray(t.roll_rad), int(mdl.geo.hand_sign), which)  # the tables' order
            idx = list(range(1, P - 1))
            cen = [[float((Q[a, mid, b_] * zc).sum() / Q[a, mid, b_].sum()) for b_ in idx] for a in idx]
            pred = [[float(c[b_] - c[a]) for b_ in idx] for a in idx]
            out["gears"].append({"positions": idx, "roll_rad": [float(v) for v in t.roll_rad],
                                 "module_m": float(g.normal_module_m), "centroid_m": cen, "formula_m": pred})
        return out
    finally:
        fc.SKEW_OVERRIDE = keep


def _section_skew_main(args, ap) -> int:
    """``--section-skew``: :func:`section_skew` of the chosen helical gears, one line each (the shift from the roll
    grid's second to its next-to-last position and from a quarter to three quarters up, tables and formula, in
    modules), written to ``section_skew.json`` in --out."""
    out, pop, done, ids = _diagnostic_run(args, ap, "--section-skew", args.section_skew)
    res = []
    for i in ids:
        row = done[pop_id(pop[i])]
        if "error" in row or not pop[i].get("beta_deg"):
            continue
        res.append(section_skew(pop[i], row))
        line = {"id": row["id"][:3], "b/m": row.get("b_over_m")}
        for nm, ge in zip(("pinion", "gear"), res[-1]["gears"], strict=True):
            n, m = len(ge["positions"]), ge["module_m"]
            q1, q3 = n // 4, n - 1 - n // 4
            line[f"{nm} shift/m (tables, formula): outer, quarters"] = [
                round(ge["centroid_m"][0][-1] / m, 3), round(ge["formula_m"][0][-1] / m, 3),
                round(ge["centroid_m"][q1][q3] / m, 3), round(ge["formula_m"][q1][q3] / m, 3)]
        print(json.dumps(line), flush=True)
    write_json(out / "section_skew.json", {"study": NAME, "rows": res})
    return 0


def tooth_block_geometric_mean(self_q: np.ndarray) -> np.ndarray:
    """A 3-D single-tooth table ``self_q`` [a (load profile position), t (load face cell), b (measured position), s
    (measured cell)] with its coupling across profile positions replaced by the geometric mean of the two positions'
    own face blocks, √(Q_aa,ts Q_bb,ts) elementwise (negative entries of the own blocks taken as 0): the structure of
    the elastic coupling's block √(q_a q_b) A (whose own blocks are proportional, so its correlation R_ab of
    :func:`cross_profile` is 1) with the reference's own coupling along the face. The own blocks (a = b) are
    unchanged."""
    Q = np.asarray(self_q, dtype=float)
    D = np.clip(np.einsum("atas->ats", Q), 0.0, None)  # (P, S, S) the own face blocks
    return np.transpose(np.sqrt(D[:, None] * D[None, :]), (0, 2, 1, 3))


def tooth_block_symmetric_ends(self_q: np.ndarray) -> np.ndarray:
    """``self_q`` (as :func:`tooth_block_geometric_mean`) made symmetric between its two face ends: the mean of the
    table and its mirror along the face, ½ (Q_a,t,b,s + Q_a,S−1−t,b,S−1−s). A spur tooth's table is so already
    (both ends alike); a helical tooth's acute end is softer and its obtuse end stiffer (docs/REPRODUCTION.md Study
    14, *Acute and obtuse face ends*), and this keeps their mean and removes the difference. The sum over the face
    of any load's response is unchanged."""
    Q = np.asarray(self_q, dtype=float)
    return 0.5 * (Q + Q[:, ::-1, :, ::-1])


def tooth_block_unskewed(self_q: np.ndarray) -> np.ndarray:
    """``self_q`` (as :func:`tooth_block_geometric_mean`) with every block between two profile positions made
    symmetric along the face, ½ (Q_a,t,b,s + Q_a,s,b,t): a load at face cell t and position a then deflects position b
    alike at t + k and t − k, which removes the shift of the response along the face between profile positions
    (docs/REPRODUCTION.md Study 14, *What the helical PPTE misses and the tooth's normal sections*) and keeps the
    face ends. Reciprocity (Q_a,t,b,s = Q_b,s,a,t) is kept; the own blocks (a = b) are symmetric already."""
    Q = np.asarray(self_q, dtype=float)
    return 0.5 * (Q + np.transpose(Q, (0, 3, 2, 1)))


#: ``--tooth-block`` variants of the 3-D reference: its single-tooth tables as built and transformed
TOOTH_BLOCK_VARIANTS = (("as_built", None), ("geometric_mean", tooth_block_geometric_mean),
                        ("symmetric_ends", tooth_block_symmetric_ends), ("unskewed", tooth_block_unskewed),
                        ("unskewed_symmetric_ends", lambda q: tooth_block_symmetric_ends(tooth_block_unskewed(q))))


def tooth_block(p: dict, row: dict) -> dict:
    """``--tooth-block``: which part of the 3-D tooth the fast model's PPTE misses (docs/REPRODUCTION.md Study 14,
    *What the fast model's helical PPTE lacks*). The 3-D reference of gear ``p`` (its cached tables, the row's S,
    loads, torques and relieved design; no FE solve) evaluated with its single-tooth tables (both gears') as built and
    transformed (:data:`TOOTH_BLOCK_VARIANTS`: the coupling across profile positions replaced by the geometric mean,
    :func:`tooth_block_geometric_mean`, what the elastic coupling assumed before its normal sections; the two face
    ends made alike, :func:`tooth_block_symmetric_ends`, what every fast model assumes; the shift along the face
    between profile positions removed, :func:`tooth_block_unskewed`; both); the neighbour-tooth and body terms as
    built.
    Per variant, load and design: k0 [N/m] and PPTE [µm]. Where a transform moves the PPTE, that part of the tooth
    carries it."""
    import dataclasses

    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    pair = spur_pair(p)
    S = int(row["slices"])
    t1, t2 = fe3d_pair.fe3d_tables(ContactModel(pair, ContactSettings(slices=S, stiffness="fe3d")))
    out = {"id": row["id"], "half": row["half"], "beta_deg": float(row.get("beta_deg", 0.0)),
           "b_over_m": row.get("b_over_m"), "slices": S, "variants": {}}
    for name, fn in TOOTH_BLOCK_VARIANTS:
        out["variants"][name] = _fe3d_with_tables(
            pair, S, row, None if fn is None else tuple(dataclasses.replace(t, self_q=fn(t.self_q)) for t in (t1, t2)))
    return out


def _loads_and_designs(m, row: dict) -> list[dict]:
    """Model ``m`` at each of ``row``'s loads (its torques) unmodified and with its relieved design (:func:`relieved`
    of the row's ``relief_um``): per load ``w_N_per_mm`` and per design k0 [N/m] and PPTE [µm]."""
    recs = []
    for ld in row["loads"]:
        rec = {"w_N_per_mm": ld["w_N_per_mm"]}
        for lab, mods in (("unmod", None), ("relieved", relieved(m.geo, ld["relief_um"] * 1e-6))):
            r = m.evaluate_rows(*m.rows_of(mods), ld["torque_Nm"])
            rec[lab] = {"k0_N_per_m": float(r.k_mean_N_per_m[0]), "ppte_um": float(r.ppte_m[0]) * 1e6}
        recs.append(rec)
    return recs


def _fe3d_with_tables(pair, S: int, row: dict, tables) -> list[dict]:
    """The 3-D reference of ``pair`` at S slices with its tables replaced by ``tables`` ((pinion, gear); None: as
    built), at each of ``row``'s loads (its torques) unmodified and with its relieved design (:func:`relieved` of the
    row's ``relief_um``): per load ``w_N_per_mm`` and per design k0 [N/m] and PPTE [µm]."""
    from gearmod.contact import ContactModel, ContactSettings

    m = ContactModel(pair, ContactSettings(slices=S, stiffness="fe3d"))
    if tables is not None:
        m.cache[("fe3d_tables", m.settings.n_slices)] = tuple(tables)
    return _loads_and_designs(m, row)


def _tooth_block_main(args, ap) -> int:
    """``--tooth-block``: :func:`tooth_block` of the chosen helical gears, one line each (PPTE per variant, load and
    design, with the row's fe3d and elastic PPTE beside), written to ``tooth_block.json`` in --out."""
    out, pop, done, ids = _diagnostic_run(args, ap, "--tooth-block", args.tooth_block)
    res = []
    for p, row in _finished(ids, pop, done):
        res.append(tooth_block(p, row))
        line = {"id": row["id"][:3], "b/m": row.get("b_over_m")}
        for j, ld in enumerate(row["loads"]):
            for lab in ("unmod", "relieved"):
                line[f"{ld['w_N_per_mm']:g} {lab} PPTE um (rows fe3d, elastic | variants)"] = (
                    [round(ld[f"fe3d_{lab}"]["ppte_um"], 3), round(ld[f"elastic_{lab}"]["ppte_um"], 3)]
                    + [round(v[j][lab]["ppte_um"], 3) for v in res[-1]["variants"].values()])
        print(json.dumps(line), flush=True)
    write_json(out / "tooth_block.json", {"study": NAME, "variants": [n for n, _ in TOOTH_BLOCK_VARIANTS],
                                          "rows": res})
    return 0


def neighbour_blocks_face_uniform(cross_q: np.ndarray) -> np.ndarray:
    """The neighbour-tooth blocks ``cross_q`` [k (tooth offset, T + k), a (load profile position), t (load face cell),
    b (measured position), s (measured cell)] of a 3-D table with every block made uniform along the face: for each
    pair of profile positions the mean over the load and the measured cells, so 1 N on any cell of the loaded tooth
    moves every cell of tooth k alike (a coupling between slots that does not see the face, as a 2-D table gives). The
    sum over the cells of every block, and reciprocity between offsets k and −k, are kept. The entry of offset 0 (the
    loaded tooth itself, ``self_q``'s) is left as it is."""
    C = np.array(cross_q, dtype=float, copy=True)
    T = (C.shape[0] - 1) // 2
    for k in range(C.shape[0]):
        if k != T:
            C[k] = np.broadcast_to(C[k].mean(axis=(1, 3), keepdims=True), C[k].shape)
    return C


def neighbour_blocks_removed(cross_q: np.ndarray) -> np.ndarray:
    """``cross_q`` (as :func:`neighbour_blocks_face_uniform`) with every neighbour block set to 0: a load on one tooth
    no longer moves the others (the body term, a separate table, stays)."""
    C = np.array(cross_q, dtype=float, copy=True)
    T = (C.shape[0] - 1) // 2
    C[:T] = 0.0
    C[T + 1:] = 0.0
    return C


#: ``--neighbour-blocks`` variants of the 3-D reference, all with the face ends made alike (what every fast model
#: assumes, :func:`tooth_block_symmetric_ends`): its neighbour-tooth blocks as built, uniform along the face, removed
NEIGHBOUR_BLOCK_VARIANTS = (("symmetric_ends", None), ("face_uniform", neighbour_blocks_face_uniform),
                            ("removed", neighbour_blocks_removed))


def neighbour_offset_m(g, k: int, which: int, hand_sign: int) -> float:
    """Where along the face [m] (the 3-D tables' order) tooth k of gear ``g`` responds most to a load on tooth 0, by
    the normal sections (derived here; docs/REPRODUCTION.md Study 14, *The neighbour teeth*): on the pitch cylinder
    developed flat, the normal section through a point of tooth 0 (the plane at right angles to the tooth line, at β
    to the axis) meets tooth k, k p_t away at the same z, k p_n = k π m_n further along the section and
    k π m_n sin β along the axis (p_t cos β = p_n). A first-order form on the reference cylinder (the root, where the
    teeth meet, has another helix angle), no fit. The sign follows the gear's own hand: + for tooth +1 of a
    right-hand gear (a right-hand pinion, ``hand_sign`` +1 and ``which`` 0, or the gear of a left-hand pinion), − for
    a left-hand one; found so in Study 14's tables for both hands (its pinions are right-hand and its gears, alike
    otherwise, left-hand: a left-hand pinion's table is such a gear's). Spur: 0."""
    beta = float(getattr(g, "helix_angle_rad", 0.0) or 0.0)
    sign = (1 if which == 0 else -1) * (1 if hand_sign >= 0 else -1)
    return float(sign * k * math.pi * float(g.normal_module_m) * math.sin(beta)) + 0.0  # no -0.0 for spur


def neighbour_blocks(p: dict, row: dict) -> dict:
    """``--neighbour-blocks``: what the 3-D reference's neighbour-tooth blocks (``cross_q``: a load on tooth 0
    deflecting the teeth beside it) do along the face (docs/REPRODUCTION.md Study 14, *The neighbour teeth*). From
    the cached tables of gear ``p`` at the row's S (no FE solve):

    * ``gears``: per gear of the pair, for a load on each of the two mid-face cells at the mid profile position, the
      centroid along the face of tooth k's response (k = ±1, summed over its profile positions), relative to the
      load's cell [m] (the tables' order; a face end's image biases it on narrow faces), against
      :func:`neighbour_offset_m`;
    * ``variants``: the 3-D reference with its face ends made alike and the neighbour blocks as built, uniform along
      the face and removed (:data:`NEIGHBOUR_BLOCK_VARIANTS`), per load and design k0 [N/m] and PPTE [µm]. The fast
      model has no neighbour coupling of its own (its calibration carries the 2-D one, uniform along the face), so
      the move from ``symmetric_ends`` to ``face_uniform`` is what a face-blind neighbour coupling costs."""
    import dataclasses

    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    pair = spur_pair(p)
    S = int(row["slices"])
    mdl = ContactModel(pair, ContactSettings(slices=S, stiffness="fe3d"))
    tabs = fe3d_pair.fe3d_tables(mdl)
    out = {"id": row["id"], "half": row["half"], "beta_deg": float(row.get("beta_deg", 0.0)),
           "b_over_m": row.get("b_over_m"), "slices": S, "gears": [], "variants": {}}
    for which, (g, t) in enumerate(zip((mdl.geo.pinion, mdl.geo.gear_), tabs, strict=True)):
        T, A = int(t.T), t.self_q.shape[0]
        zc = (np.arange(S) - (S - 1) / 2.0) * t.dz_m
        rec = {"module_m": float(g.normal_module_m), "profile_position": A // 2}
        for k in (-1, 1):
            cen = []
            for c in (S // 2 - 1, S // 2):
                u = np.asarray(t.cross_q[T + k])[A // 2, c].sum(axis=0)  # (s,): tooth k's response per cell
                cen.append(float((u * zc).sum() / u.sum() - zc[c]))
            rec[f"tooth_{k:+d}"] = {"centroid_m": float(np.mean(cen)),
                                   "formula_m": neighbour_offset_m(g, k, which, int(mdl.geo.hand_sign))}
        out["gears"].append(rec)
    for name, fn in NEIGHBOUR_BLOCK_VARIANTS:
        out["variants"][name] = _fe3d_with_tables(pair, S, row, tuple(
            dataclasses.replace(t, self_q=tooth_block_symmetric_ends(t.self_q),
                                cross_q=t.cross_q if fn is None else fn(t.cross_q)) for t in tabs))
    return out


def _higher_load_ppte(row: dict, variants: dict) -> dict:
    """A diagnostic's progress-line entries: per design the PPTE [µm] at ``row``'s higher load, the row's fe3d and
    elastic values and then each of ``variants``' (name: per-load records)."""
    ld = row["loads"][-1]
    return {f"{ld['w_N_per_mm']:g} {lab} PPTE um (rows fe3d, elastic | variants)":
            [round(ld[f"fe3d_{lab}"]["ppte_um"], 3), round(ld[f"elastic_{lab}"]["ppte_um"], 3)]
            + [round(v[-1][lab]["ppte_um"], 3) for v in variants.values()] for lab in ("unmod", "relieved")}


def _neighbour_blocks_main(args, ap) -> int:
    """``--neighbour-blocks``: :func:`neighbour_blocks` of the chosen gears (``helical``: every helical gear with a row;
    spur gears by id, as controls), one line each (tooth ±1's shift along the face over the normal sections' and the
    PPTE per variant at the higher load), written to ``neighbour_blocks.json`` in --out."""
    out, pop, done, ids = _diagnostic_run(args, ap, "--neighbour-blocks", args.neighbour_blocks)
    res = []
    for p, row in _finished(ids, pop, done):
        res.append(neighbour_blocks(p, row))
        line = {"id": row["id"][:3], "beta": row.get("beta_deg", 0.0), "b/m": row.get("b_over_m")}
        for nm, ge in zip(("pinion", "gear"), res[-1]["gears"], strict=True):
            line[f"{nm} shift/m tooth -1, +1 (tables, formula)"] = [
                round(ge[f"tooth_{k:+d}"][f] / ge["module_m"], 3) for k in (-1, 1) for f in ("centroid_m", "formula_m")]
        print(json.dumps({**line, **_higher_load_ppte(row, res[-1]["variants"])}), flush=True)
    write_json(out / "neighbour_blocks.json", {"study": NAME, "variants": [n for n, _ in NEIGHBOUR_BLOCK_VARIANTS],
                                               "rows": res})
    return 0


#: positions of the --slot-coupling block means (sampled, unmodified: the blocks are design-independent)
SLOT_COUPLING_POSITIONS = 64


def slot_block_means(C: np.ndarray, on: np.ndarray, max_offset: int = 2) -> dict:
    """The mean entry [m/N] of spring matrices ``C`` (K, J·S, J·S) (flat index j·S + s) over the pairs of slices that
    are both on the path of contact (``on`` (K, J, S)), per slot offset |j − k| = 0 … ``max_offset`` (key ``"0"``,
    ``"1"``, …; None where no pair is on the path): 1 N spread evenly over slot k's slices moves slot j's by that mean
    (metres), so offset 0 is a slot's own compliance and offset 1 the coupling to the next tooth."""
    K, J, S = on.shape
    blocks = np.asarray(C, dtype=float).reshape(K, J, S, J, S)
    out = {}
    for d in range(max_offset + 1):
        tot, n = 0.0, 0
        for j in range(J):
            for k in (j - d, j + d) if d else (j,):
                if 0 <= k < J:
                    w = on[:, j, :, None] & on[:, k, None, :]
                    tot += float(blocks[:, j, :, k, :][w].sum())
                    n += int(w.sum())
        out[str(d)] = tot / n if n else None
    return out


def fast_within_slots(C_fast: np.ndarray, C_ref: np.ndarray, S: int, shared_m_per_N: float) -> np.ndarray:
    """The reference's spring matrices ``C_ref`` (K, J·S, J·S) with every slot's own block (its S × S diagonal
    block) replaced by the fast model's ``C_fast`` plus its shared series compliance ``shared_m_per_N`` [m/N] (the
    wind-up, moved into the matrix: a series term adds to every entry); the blocks between slots stay the
    reference's. With ``C_ref`` = ``C_fast`` + shared everywhere it is ``C_ref``."""
    out = np.array(C_ref, dtype=float, copy=True)
    n = out.shape[-1]
    for a in range(0, n, S):
        out[:, a:a + S, a:a + S] = C_fast[:, a:a + S, a:a + S] + shared_m_per_N
    return out


def _same_positions(row: dict, fast: dict, ref: dict) -> None:
    """Refuses (RuntimeError naming the gear) mesh fields of the fast model and the reference at other positions."""
    for f in ("roll1", "roll2"):
        a, b = np.asarray(fast[f]), np.asarray(ref[f])
        if a.shape != b.shape or not np.allclose(a, b, rtol=0.0, atol=1e-12):
            raise RuntimeError(f"{row['id']}: the fast model's and the reference's positions differ ({f})")


def _elastic_parts_in_matrix(el, row: dict, ref_at) -> dict:
    """Per converged grid M (coarse, fine) the elastic coupling ``el``'s mesh fields with the wind-up left out, its
    spring-matrix fill (without the wind-up) and that wind-up [m/N]: what :func:`_slot_coupling_fast` evaluates,
    built once for all variants. ``ref_at(idx, M)`` (the reference's fields and matrices): both models must have the
    same positions (:func:`_same_positions`)."""
    from gearmod.compliance import face_coupling
    from gearmod.engine import CONVERGED_COARSE, CONVERGED_FINE

    parts = {}
    for M in (CONVERGED_COARSE, CONVERGED_FINE):
        fields, fill = face_coupling._elastic_parts(el, M, None, full=M == CONVERGED_COARSE)
        _same_positions(row, fields, ref_at(np.arange(1), M)[0])
        parts[M] = (dict(fields, windup_m_per_N=0.0), fill, float(fields["windup_m_per_N"]))
    return parts


def _slot_coupling_fast(pair, S: int, row: dict, fill_of, parts: dict) -> list[dict]:
    """The elastic coupling of ``pair`` at S slices with its spring matrices replaced: ``fill_of(C_fast, shared, idx,
    M)`` gives the matrices at positions ``idx`` of the M-position grid from the coupling's own (``C_fast`` there,
    without the wind-up) and its wind-up ``shared`` [m/N], which the evaluation then leaves out (it is in the matrix);
    ``parts`` :func:`_elastic_parts_in_matrix`. At each of ``row``'s loads unmodified and relieved
    (:func:`_loads_and_designs`)."""
    from gearmod import engine
    from gearmod.compliance.fe3d_pair import FE3DMeshData, _zeros_c_full
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.engine import CONVERGED_FINE, PartialFullMatrix

    if not engine.PARTIAL_FINE:  # the converged evaluation would build its own fine grid past the cache entry below
        raise RuntimeError("--slot-coupling needs gearmod.engine.PARTIAL_FINE (the fine grid's partial build)")
    m = ContactModel(pair, ContactSettings(slices=S, face_coupling="elastic"))
    for M, (fields, fill, shared) in parts.items():
        def fill2(idx, fill=fill, shared=shared, M=M):
            return fill_of(fill(idx), shared, idx, M)

        if M == CONVERGED_FINE:
            n = fields["gap0"].shape[1] * S
            m.cache[("elastic_mesh_partial", M)] = PartialFullMatrix(
                FE3DMeshData(**fields, C_full=_zeros_c_full(M, n, "--slot-coupling")), fill2, "--slot-coupling")
        else:
            m.cache[("elastic_mesh", M)] = FE3DMeshData(**fields, C_full=np.ascontiguousarray(fill2(np.arange(M))))
    recs = _loads_and_designs(m, row)
    if not m.cache[("elastic_mesh_partial", CONVERGED_FINE)].filled.any():  # the evaluation took its matrices
        raise RuntimeError(f"{row['id']}: --slot-coupling's spring matrices were not used (the model's cache keys)")
    return recs


#: ``--slot-coupling`` variants (:func:`slot_coupling`): the elastic coupling with its wind-up in the matrix (a check),
#: the reference (face ends made alike) under the fast model's own blocks, and the same with the reference's
#: neighbour-tooth blocks uniform along the face first (:func:`neighbour_blocks_face_uniform`)
SLOT_COUPLING_VARIANTS = ("fast_in_matrix", "fast_within", "fast_within_face_uniform")


def target_misses(rows: dict, results: list[dict], variants) -> dict:
    """Per variant of ``variants``: the misses of issue 17's targets (:data:`K0_TARGET`; PPTE within
    max(:data:`PPTE_TARGET_REL` × the unmodified fe3d PPTE, :data:`PPTE_TARGET_UM`)) at every load, unmodified and
    relieved, of a diagnostic's ``results`` (each with ``id``, ``half`` and ``variants``: name → per-load records of
    k0 and PPTE) against ``rows``' fe3d entries (by id): the ``fit`` and ``held-out`` counts, the ``gears`` counted (a
    variant that is None for a gear leaves it out) and the held-out gears whose relieved PPTE misses
    (``relieved_ppte_held_out``, in the results' order)."""
    out = {}
    for name in variants:
        cnt = {"fit": 0, "held-out": 0, "gears": 0, "relieved_ppte_held_out": []}
        for res in results:
            recs = res["variants"].get(name)
            if recs is None:
                continue
            cnt["gears"] += 1
            for ld, rec in zip(rows[res["id"]]["loads"], recs, strict=True):
                lim = max(PPTE_TARGET_REL * ld["fe3d_unmod"]["ppte_um"], PPTE_TARGET_UM)
                for d in ("unmod", "relieved"):
                    dk = rec[d]["k0_N_per_m"] / ld[f"fe3d_{d}"]["k0_N_per_m"] - 1.0
                    dp = rec[d]["ppte_um"] - ld[f"fe3d_{d}"]["ppte_um"]
                    cnt[res["half"]] += int(abs(dk) > K0_TARGET) + int(abs(dp) > lim)
                    if (d == "relieved" and abs(dp) > lim and res["half"] == "held-out"
                            and res["id"][:3] not in cnt["relieved_ppte_held_out"]):
                        cnt["relieved_ppte_held_out"].append(res["id"][:3])
        out[name] = cnt
    return out


def references_at(pair, S: int, tables: dict, default: str):
    """``ref_at(idx, M, which=default)``: the mesh fields and the spring matrices at positions ``idx`` of the
    M-position grid of the 3-D reference of ``pair`` at S slices with ``tables[which]`` (its (pinion, gear) 3-D tables,
    as built or transformed) in place of its own; each (M, which) built once. What the diagnostics that swap the
    reference's tables evaluate (``--slot-coupling``, studies/s14_neighbour_shape.py)."""
    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    refs, fills = {}, {}
    for name, tb in tables.items():
        refs[name] = ContactModel(pair, ContactSettings(slices=S, stiffness="fe3d"))
        refs[name].cache[("fe3d_tables", S)] = tb

    def ref_at(idx, M, which=default):
        if (M, which) not in fills:
            fills[M, which] = fe3d_pair._fe3d_parts(refs[which], M)
        fields, fill = fills[M, which]
        return fields, fill(idx)

    return ref_at


def pair_block_means(el, ref_at, row: dict) -> tuple[dict, float]:
    """(``{"fast": …, "reference": …}``, the fast model's wind-up [m/N]): :func:`slot_block_means` at
    :data:`SLOT_COUPLING_POSITIONS` positions (unmodified) of the elastic coupling ``el`` with its wind-up added (its
    only coupling between slots) and of the reference ``ref_at(idx, M)`` gives (:func:`references_at`), over the slice
    pairs on the path of contact; both at the same positions (:func:`_same_positions`, naming ``row["id"]``)."""
    from gearmod.compliance import face_coupling
    from gearmod.engine import BIG_GAP_M

    M, S = SLOT_COUPLING_POSITIONS, int(el.settings.n_slices)
    fields, fill = face_coupling._elastic_parts(el, M, None, full=True)
    rfields, Cr = ref_at(np.arange(M), M)
    _same_positions(row, fields, rfields)
    shared = float(fields["windup_m_per_N"])
    gap = np.asarray(fields["gap0"])
    on = np.broadcast_to(gap[:, :, None] if gap.ndim == 2 else gap, (M, gap.shape[1], S)) < 0.5 * BIG_GAP_M
    return {"fast": slot_block_means(fill(np.arange(M)) + shared, on), "reference": slot_block_means(Cr, on)}, shared


def slot_coupling(p: dict, row: dict) -> dict:
    """``--slot-coupling``: how the fast model (the elastic coupling) and the 3-D reference split a gear pair's
    compliance between a slot's own tooth pair and the others (docs/REPRODUCTION.md Study 14, *The coupling between
    slots*). The reference has its face ends made alike (:func:`tooth_block_symmetric_ends`, what the fast model
    assumes; its cached tables at the row's S, no FE solve):

    * ``block_means``: :func:`slot_block_means` of both models' spring matrices at
      :data:`SLOT_COUPLING_POSITIONS` positions (unmodified) for slot offsets 0, 1, 2, the fast model's with its
      wind-up added (its only coupling between slots, the same at every offset), and that wind-up
      ``shared_m_per_N`` [m/N];
    * ``variants`` (:data:`SLOT_COUPLING_VARIANTS`): ``fast_in_matrix``, the elastic coupling with its wind-up moved
      into the matrix (a check: the row's elastic values); ``fast_within``, the reference with every slot's own
      block the elastic coupling's (:func:`fast_within_slots`): the fast model's tooth pair with the reference's
      coupling between slots; ``fast_within_face_uniform``, the same with the reference's neighbour-tooth blocks
      made uniform along the face (:func:`neighbour_blocks_face_uniform`): that coupling's size without its place
      along the face. Per load and design k0 [N/m] and PPTE [µm]. Making the reference's ends alike changes only its
      own blocks, which these variants replace: the variants are also those of the reference as built, with the
      fast model's own blocks in place of its own; so with the fast model's face ends on (``--fast-face-ends on``)
      and another axial factor (``--axial``), ``fast_within`` against the rows' fe3d is the reference with everything
      but its coupling between slots the fast model's. The fast model is the process's (``face_coupling``'s
      overrides)."""
    import dataclasses

    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    pair = spur_pair(p)
    S = int(row["slices"])
    tabs = fe3d_pair.fe3d_tables(ContactModel(pair, ContactSettings(slices=S, stiffness="fe3d")))
    ref_at = references_at(pair, S, {name: tuple(
        dataclasses.replace(t, self_q=tooth_block_symmetric_ends(t.self_q),
                            cross_q=t.cross_q if fn is None else fn(t.cross_q)) for t in tabs)
        for name, fn in (("symmetric_ends", None), ("face_uniform", neighbour_blocks_face_uniform))}, "symmetric_ends")
    el = ContactModel(pair, ContactSettings(slices=S, face_coupling="elastic"))
    means, shared = pair_block_means(el, ref_at, row)
    out = {"id": row["id"], "half": row["half"], "beta_deg": float(row.get("beta_deg", 0.0)),
           "b_over_m": row.get("b_over_m"), "slices": S, "shared_m_per_N": shared,
           "block_means": means, "variants": {}}
    fills = {"fast_in_matrix": lambda Cf, sh, idx, M: Cf + sh,
             "fast_within": lambda Cf, sh, idx, M: fast_within_slots(Cf, ref_at(idx, M)[1], S, sh),
             "fast_within_face_uniform": lambda Cf, sh, idx, M: fast_within_slots(
                 Cf, ref_at(idx, M, "face_uniform")[1], S, sh)}
    parts = _elastic_parts_in_matrix(el, row, ref_at)
    for name in SLOT_COUPLING_VARIANTS:
        out["variants"][name] = _slot_coupling_fast(pair, S, row, fills[name], parts)
    return out


def _slot_coupling_main(args, ap) -> int:
    """``--slot-coupling``: :func:`slot_coupling` of the chosen gears (``helical``: every helical gear with a row; spur
    gears by id, as controls), one line each (the fast over the reference block means per slot offset and the PPTE at
    the higher load), written to ``slot_coupling.json`` in --out (``slot_coupling_axial_C_N_ends<on|off>.json`` and
    the like with ``--axial`` or ``--fast-face-ends``: :func:`_fast_options_tail`)."""
    out, pop, done, ids = _diagnostic_run(args, ap, "--slot-coupling", args.slot_coupling)
    res = []
    for p, row in _finished(ids, pop, done):
        res.append(slot_coupling(p, row))
        bm = res[-1]["block_means"]
        line = {"id": row["id"][:3], "beta": row.get("beta_deg", 0.0), "b/m": row.get("b_over_m"),
                "fast/reference per slot offset 0, 1, 2": [
                    None if bm["reference"][d] is None or bm["fast"][d] is None
                    else round(bm["fast"][d] / bm["reference"][d], 3) for d in ("0", "1", "2")]}
        print(json.dumps({**line, **_higher_load_ppte(row, res[-1]["variants"])}), flush=True)
    tail = _fast_options_tail(args)
    write_json(out / f"slot_coupling{tail}.json", {
        "study": NAME, "variants": list(SLOT_COUPLING_VARIANTS), "positions": SLOT_COUPLING_POSITIONS,
        **({"fast_options": {"axial": args.axial, "fast_face_ends": args.fast_face_ends}} if tail else {}),
        "rows": res})
    return 0


def _ppte_split_main(args, ap) -> int:
    """``--ppte-split``: :func:`ppte_split` of the chosen helical gears, written to ``ppte_split.json`` in --out,
    with the held-out half's misses counted per model and design (unconverged / converged)."""
    out, pop, done, ids = _diagnostic_run(args, ap, "--ppte-split", args.ppte_split)
    rows = [x for i in ids if "error" not in done[pop_id(pop[i])] for x in ppte_split(pop[i], done[pop_id(pop[i])])]
    counts = {}
    for half in ("fit", "held-out"):
        for name in FAST:
            for lab in ("unmod", "relieved"):
                rs = [r for r in rows if r["half"] == half and r["model"] == name and r["design"] == lab]
                counts[f"{half} {name} {lab}"] = {
                    "gear_loads": len(rs), "miss": sum(r["miss"] for r in rs),
                    "miss_unconverged": sum(r["miss"] and r["unconverged"] for r in rs),
                    "miss_converged": sorted(f"{r['id'][:3]}@{r['w_N_per_mm']:g}" for r in rs
                                             if r["miss"] and not r["unconverged"]),
                    "unconverged": sum(r["unconverged"] for r in rs),
                    "max_abs_dppte_converged_um": max([abs(r["dppte_um"]) for r in rs if not r["unconverged"]],
                                                      default=None)}
    for k, v in counts.items():
        print(json.dumps({k: v}))
    write_json(out / "ppte_split.json", {"study": NAME, "slices_fine": SPLIT_SLICES, "narrow_slices": NARROW_SLICES,
                                         "counts": counts, "rows": rows})
    return 0


def profile_tilt(p: dict, row: dict) -> dict:
    """``--profile-tilt``: the pinion's single tooth along the profile of helical gear ``p`` (no FE solve, the
    cached tables), as :func:`tooth_profile_split`: ``fe3d`` the 3-D table under a load uniform over the face
    plus its body term, over the 2-D whole-gear FE's self term (the measured ratio), against what the
    normal-section tooth predicts with no fit (docs/theory.md, Helical teeth: the normal section):
    ``predicted`` = (the fast model's 2-D compliance with its beam and local foundation parts those of the
    normal section, gearmod.compliance.face_coupling.section_tooth_compliance, the shared body term kept) / (the
    same with the transverse parts), the part factors ``f_bending`` … ``f_foundation`` (normal section over
    transverse) and the shares of the fast model's 2-D compliance. ``shape_rms`` the rms of the measured over the
    predicted ratio, each normalised to its mean over the profile (``flat``: against a constant, the thin slice
    with any flat factor)."""
    from gearmod.compliance import face_coupling
    from gearmod.compliance.analytical import normal_section_parts, tooth_compliance
    from gearmod.contact import ContactModel, ContactSettings

    S = int(row["slices"])
    keep = face_coupling.SECTION_OVERRIDE
    try:
        face_coupling.SECTION_OVERRIDE = False  # the transverse tables in tooth_profile_split's fast entries
        fe = ContactModel(spur_pair(p), ContactSettings(slices=S, stiffness="fe3d"))
        tp = tooth_profile_split(fe)
    finally:
        face_coupling.SECTION_OVERRIDE = keep
    g = fe.geo.pinion
    eps = np.asarray(tp["roll_rad"])
    tc = tooth_compliance(g)
    ts = face_coupling.section_tooth_compliance(g, tc)
    cw = tc.windup_q
    t2d, s2d = tc.at(eps) + cw, ts.at(eps) + cw
    qn = normal_section_parts(g, eps, math.cos(g.helix_angle_rad))
    qt = normal_section_parts(g, eps, 1.0)
    meas, pred = np.asarray(tp["fe3d"]), s2d / t2d

    def shape(x):
        x = x / x.mean()
        return float(np.sqrt(np.mean((x - 1.0) ** 2)))

    out = {"id": pop_id(p), "half": p["half"], "beta_deg": float(p["beta_deg"]), "b_over_m": p["b_over_m"],
           "sR": p["sR"], "z": p["z"], "S": S, "roll_rad": eps.tolist(), "fe3d_over_2d": meas.tolist(),
           "fast_2d_over_2d": tp["fast_2d"], "predicted": pred.tolist(),
           "shape_rms": {"flat": shape(meas), "normal_section": shape(meas / pred)},
           "share_bending": (tc.at(eps, "q_bending") / t2d).tolist(), "share_body": (cw / t2d).tolist()}
    for k, name in enumerate(("bending", "shear", "axial", "foundation")):
        out[f"f_{name}"] = (qn[k] / np.maximum(qt[k], 1e-300)).tolist()
    return out


def _profile_tilt_main(args, ap) -> int:
    """``--profile-tilt``: :func:`profile_tilt` of the chosen helical gears, one line each and a summary (mean and
    max of the shape rms, flat against normal section, per helix angle), written to ``profile_tilt.json``."""
    out, pop, done, ids = _diagnostic_run(args, ap, "--profile-tilt", args.profile_tilt)
    res = [profile_tilt(pop[i], done[pop_id(pop[i])]) for i in ids if "error" not in done[pop_id(pop[i])]]
    for r in res:
        print(json.dumps({"id": r["id"][:3], "beta": r["beta_deg"], "b/m": r["b_over_m"], "sR": r["sR"],
                          "fe3d/2d": [round(v, 3) for v in r["fe3d_over_2d"]],
                          "predicted": [round(v, 3) for v in r["predicted"]],
                          "shape_rms_%": {k: round(100 * v, 2) for k, v in r["shape_rms"].items()}}))
    summ = {}
    for beta in sorted({r["beta_deg"] for r in res}):
        rs = [r for r in res if r["beta_deg"] == beta]
        summ[f"beta {beta:g}"] = {k: {"mean": float(np.mean([r["shape_rms"][k] for r in rs])),
                                      "max": float(np.max([r["shape_rms"][k] for r in rs]))}
                                  for k in ("flat", "normal_section")}
    print(json.dumps({"summary": summ}))
    write_json(out / "profile_tilt.json", {"study": NAME, "summary": summ, "rows": res})
    return 0


def main(argv=None) -> int:
    import contextlib

    with contextlib.ExitStack() as stack:  # --near-field's options, left on return (module state restored)
        return _main(argv, stack)


def _main(argv, stack) -> int:
    ap = parser(NAME, __doc__.splitlines()[0])
    ap.add_argument("--fresh", action="store_true", help="ignore the rows already written")
    ap.add_argument("--no-segments", action="store_true", help="skip the helical segment rows (c3d/c2d)")
    ap.add_argument("--gears", default=None, help="comma-separated population indices to run (default all)")
    ap.add_argument("--mesh", default=None, metavar="REFINE:LAYERS",
                    help="3-D table mesh override for a convergence check: fe3d_pair.TABLE_MESH with refine and "
                         "n_layers replaced (LAYERS a floor: wide helical faces take fe3d_pair.table_layers' if "
                         "more; default: the --stiffness fe3d mesh)")
    ap.add_argument("--profile", type=int, default=None, metavar="N",
                    help="profile positions of the 3-D tables for a convergence check (default: the --stiffness "
                         "fe3d grid, 9)")
    ap.add_argument("--refresh-fast", action="store_true",
                    help="re-evaluate only the fast-model entries of the rows already in --out (fe3d, fe and the "
                         "relieved designs kept) and write them to <out>/../<name>_fast/; no FE is run")
    ap.add_argument("--slice-check", default=None, metavar="IDS:S,S,..[:all]",
                    help="diagnostic: the fast model (and with --with-fe3d the 3-D reference) of these gears at "
                         "these slice counts, 360 N/mm (':all': both loads); each fast entry also against fe3d "
                         "at its S (reads the rows in --out; writes diagnostics.json)")
    ap.add_argument("--with-fe3d", action="store_true",
                    help="with --slice-check: also fe3d (above its old maximum ⌊b/d⌋ with the near-field correction)")
    ap.add_argument("--near-field", default=None, metavar="MODE[:ENDS[:CAP]]",
                    help="when fe3d adds the near-field correction of short face cells (below_depth, the default; "
                         "always; off), its face-end assumption (mirror, the default; half_space) and its slice cap "
                         "CAP (empty: the library's, which keeps S = 10 on every gear; 'uncapped': none; 'depth': the "
                         "rule before the correction, S = min(10, floor(b/d)), the rows until 2026-12-17); a choice "
                         "other than the default suffixes the row ids ('_nf<MODE>_<ENDS>', then '_uncapped' or "
                         "'_depthcap'); gearmod.compliance.fe3d_pair.NEAR_FIELD")
    ap.add_argument("--face-ends", default=None, metavar="IDS",
                    help="diagnostic: end-cell / mid-face compliance of these gears' fe3d tables (diagnostics.json)")
    ap.add_argument("--end-depth", action="store_true",
                    help="diagnostic: spur end / mid-face ratio of the coarse test segment at several depths")
    ap.add_argument("--axial-share", default=None, metavar="IDS",
                    help="diagnostic: the axial share of the 3-D reference's normal displacement of these gears' "
                         "pinions (writes axial_share.json in --out; no pair solve)")
    ap.add_argument("--ppte-split", default=None, metavar="IDS",
                    help="diagnostic: the PPTE misses of these helical gears ('helical': all) split into those where "
                         "the study's slices are unconverged and the rest (reads the rows in --out; ppte_split.json)")
    ap.add_argument("--ste-trace", default=None, metavar="ID:LOAD:DESIGN",
                    help="diagnostic: the STE over a mesh cycle of gear ID at its load index LOAD (0: 120, "
                         "1: 360 N/mm), DESIGN unmod or relieved, fe3d and the fast models (reads the rows in --out; "
                         "writes ste_trace.json)")
    ap.add_argument("--axial", default=None, metavar="C,N",
                    help="diagnostic: the fast model with these narrow-face axial coefficients in place of the shipped "
                         "ones (with --refresh-fast: written to <out>_fast_axial_C_N)")
    ap.add_argument("--no-line-ends", action="store_true",
                    help="the elastic face coupling of helical pairs over the whole face, as before the contact-line "
                         "ends (face_coupling.LINE_ENDS_OVERRIDE 0; with --refresh-fast: written to "
                         "<out>_fast_nolineends)")
    ap.add_argument("--reflection", type=float, default=None, metavar="R",
                    help="the elastic face coupling's contact-line end reflection R in [0, 1] in place of the shipped "
                         "one (face_coupling.LINE_ENDS_OVERRIDE; with --refresh-fast: written to <out>_fast..._rR)")
    for flag, text in (("--cross-profile", "the correlation of these helical gears' pinion tooth across profile "
                                           "positions in the 3-D table against the elastic coupling's geometric mean "
                                           "(reads the rows in --out; writes cross_profile.json)"),
                       ("--section-skew", "where the 3-D tooth of these helical gears ('helical': all) responds "
                                          "along the face at another profile position, against the normal-section "
                                          "offsets of the elastic coupling (reads the rows in --out; writes "
                                          "section_skew.json)"),
                       ("--tooth-block", "the 3-D reference of these helical gears ('helical': all) with its "
                                         "single-tooth tables as built and transformed: the coupling across profile "
                                         "positions by the geometric mean, the face ends made alike, the shift "
                                         "between profile positions removed, both (reads the rows in --out; writes "
                                         "tooth_block.json)"),
                       ("--neighbour-blocks", "the 3-D reference's neighbour-tooth blocks of these gears "
                                              "('helical': all helical; spur ids as controls): tooth +-1's response "
                                              "along the face against the normal sections, and the PPTE with them "
                                              "as built, uniform along the face, removed, face ends made alike "
                                              "(reads the rows in --out; writes neighbour_blocks.json)"),
                       ("--slot-coupling", "how the fast model and the 3-D reference (face ends made alike) split the "
                                           "compliance between a slot's own tooth pair and the next of these gears "
                                           "('helical': all helical; spur ids as controls): their block means per "
                                           "slot offset, and the reference with the fast model's own blocks (reads "
                                           "the rows in --out; writes slot_coupling.json)"),
                       ("--corner-growth", "k0 of these gears ('helical': all helical) at both loads with and without "
                                           "the corner contacts past the tips, fe3d and the fast models (reads the "
                                           "rows in --out; writes corner_growth.json)")):
        ap.add_argument(flag, default=None, metavar="IDS", help=f"diagnostic: {text}")
    ap.add_argument("--line-split", default=None, metavar="IDS",
                    help="diagnostic: the tooth-pair blocks of these helical gears ('helical': all) along their "
                         "contact lines, fast models against fe3d (reads the rows in --out; writes line_split.json)")
    ap.add_argument("--no-axial", action="store_true",
                    help="the fast model without the helical narrow-face axial factor (face_coupling.json "
                         "helical_axial_deflection; with --refresh-fast: the 'before' rows)")
    ap.add_argument("--normal-section", choices=("on", "off"), default=None,
                    help="the fast model's helical tooth with (on) or without (off) its normal-section parts, in "
                         "both couplings (face_coupling.SECTION_OVERRIDE; default: the shipped choice per coupling, "
                         "on for the elastic coupling, off for the independent slices; with --refresh-fast: "
                         "written to <out>_fast_section<on|off>)")
    ap.add_argument("--narrow-face", choices=("on", "off"), default=None,
                    help="with --refresh-fast: the fast model with (on: the fitted C0, n0 of face_coupling.json "
                         "narrow_face) or without (off) the narrow-face factor of the plane-strain constraint, both "
                         "couplings (face_coupling.NARROW_OVERRIDE; default: the shipped choice, the elastic "
                         "coupling's only; written to <out>_fast_narrow<on|off>)")
    ap.add_argument("--fast-face-ends", choices=("on", "off"), default=None,
                    help="with --refresh-fast or --slot-coupling: the fast model with (on: the fitted a, o of "
                         "face_coupling.json helical_face_ends) or without (off) the acute and obtuse face ends "
                         "(face_coupling.FACE_ENDS_OVERRIDE; default: the shipped choice, off; written to "
                         "<out>_fast_ends<on|off>, slot_coupling_ends<on|off>.json)")
    ap.add_argument("--neighbour-kernel", choices=("on", "off"), default=None,
                    help="with --refresh-fast: the elastic coupling's slots coupled along the face (on: "
                         "face_coupling.slot_coupling_blocks, the spur neighbour kernel) or through the series wind-up "
                         "(off) (face_coupling.NEIGHBOUR_KERNEL_OVERRIDE; default: the shipped choice, off; written to "
                         "<out>_fast..._kernel<on|off>)")
    ap.add_argument("--profile-tilt", default=None, metavar="IDS",
                    help="diagnostic: the single tooth's 3-D over 2-D compliance along the profile of these helical "
                         "gears ('helical': all) against the normal-section prediction, no fit (reads the rows in "
                         "--out; writes profile_tilt.json)")
    args = ap.parse_args(argv)
    if args.normal_section:
        from gearmod.compliance import face_coupling

        face_coupling.SECTION_OVERRIDE = args.normal_section == "on"
    if args.no_axial and args.axial:
        ap.error("--axial and --no-axial exclude each other")
    if args.no_axial or args.axial:
        from gearmod.compliance import face_coupling

        face_coupling.AXIAL_OVERRIDE = (0.0, 1.0) if args.no_axial else axial_pair(ap, args.axial)
    if args.no_line_ends and args.reflection is not None:
        ap.error("--reflection and --no-line-ends exclude each other")
    if args.reflection is not None and not 0.0 <= args.reflection <= 1.0:  # also refuses nan
        ap.error(f"--reflection: a number in 0 .. 1 expected, got {args.reflection!r}")
    if args.no_line_ends or args.reflection is not None:
        from gearmod.compliance import face_coupling

        face_coupling.LINE_ENDS_OVERRIDE = 0.0 if args.no_line_ends else float(args.reflection)
    if args.narrow_face:
        if not args.refresh_fast:
            ap.error("--narrow-face applies to --refresh-fast only (the FE rows keep the shipped fast model)")
        from gearmod.compliance import face_coupling

        face_coupling.NARROW_OVERRIDE = (face_coupling.narrow_fit_coefficients() if args.narrow_face == "on"
                                         else (0.0, 1.0))
        stack.callback(setattr, face_coupling, "NARROW_OVERRIDE", None)
    if args.fast_face_ends:
        if not (args.refresh_fast or args.slot_coupling):
            ap.error("--fast-face-ends applies to --refresh-fast and --slot-coupling only")
        from gearmod.compliance import face_coupling

        face_coupling.FACE_ENDS_OVERRIDE = (face_coupling.fitted_face_end_coefficients()
                                            if args.fast_face_ends == "on" else (0.0, 0.0))
        stack.callback(setattr, face_coupling, "FACE_ENDS_OVERRIDE", None)
    if args.neighbour_kernel:
        if not args.refresh_fast:
            ap.error("--neighbour-kernel applies to --refresh-fast only (the FE rows keep the shipped fast model)")
        from gearmod.compliance import face_coupling

        face_coupling.NEIGHBOUR_KERNEL_OVERRIDE = args.neighbour_kernel == "on"
        stack.callback(setattr, face_coupling, "NEIGHBOUR_KERNEL_OVERRIDE", None)
    if args.refresh_fast:
        return _refresh_fast_main(args)
    for flag, run in (("profile_tilt", _profile_tilt_main), ("line_split", _line_split_main),
                      ("corner_growth", _corner_growth_main), ("cross_profile", _cross_profile_main),
                      ("tooth_block", _tooth_block_main), ("section_skew", _section_skew_main),
                      ("neighbour_blocks", _neighbour_blocks_main),
                      ("slot_coupling", _slot_coupling_main)):  # the helical diagnostics, first given wins
        if getattr(args, flag):
            return run(args, ap)
    if args.near_field:
        from gearmod.compliance import fe3d_pair
        from gearmod.errors import GearmodInputError

        mode, ends, cap = (args.near_field.split(":") + ["", ""])[:3]
        if cap not in NEAR_FIELD_CAPS:
            ap.error(f"--near-field: the third field must be 'uncapped', 'depth' or empty, got {cap!r}")
        try:  # for the rest of the run (the module switch, read at each model's construction and assembly); main's
            # ExitStack restores it on return
            stack.enter_context(fe3d_pair.near_field_options(mode=mode, ends=ends or "mirror",
                                                             slice_cap=NEAR_FIELD_CAPS[cap]))
        except GearmodInputError as exc:
            ap.error(f"--near-field: {exc}")
    if args.mesh:
        set_table_mesh(args.mesh)
    if args.slice_check or args.face_ends or args.end_depth:
        out, res = out_dir(args, NAME), {}
        done = _read_rows(out / "rows.jsonl")
        if args.slice_check:
            ids, _, sl = args.slice_check.partition(":")
            sl, _, which = sl.partition(":")
            if which not in ("", "all"):
                ap.error(f"--slice-check: the third field must be 'all' (both loads) or absent, got {which!r}")
            pop = population()
            try:
                gears = [pop[int(i)] if int(i) >= 0 else pop[len(pop)] for i in ids.split(",")]
                slices = [int(v) for v in sl.split(",")]
            except (ValueError, IndexError):
                ap.error(f"--slice-check: IDS:S,S[:all] with gear indices of the population (0..{len(pop) - 1}) "
                         f"and slice counts, got {args.slice_check!r}")
            if min(slices) < 1:
                ap.error(f"--slice-check: slice counts must be >= 1, got {sl!r}")
            try:
                todo = [(p, slice_check_row(done, p)) for p in gears]
            except LookupError as exc:
                ap.error(f"--slice-check: {exc.args[0]}")
            res["slice_check"] = [x for p, row in todo for x in
                                  slice_check(p, slices, row, fe3d=args.with_fe3d, all_loads=which == "all")]
        if args.face_ends:
            res["face_ends"] = [x for i in args.face_ends.split(",") for x in face_ends(population()[int(i)])]
        if args.end_depth:
            res["end_depth"] = end_depth_check()
        for k, v in res.items():
            for x in (v if isinstance(v, list) else [v]):
                print(json.dumps({k: x}))
        write_json(out / "diagnostics.json", {"study": NAME, **res})
        return 0
    if args.ppte_split:
        return _ppte_split_main(args, ap)
    if args.ste_trace:
        gid, ld_i, design = (args.ste_trace.split(":") + ["", ""])[:3]
        if design not in ("unmod", "relieved") or ld_i not in ("0", "1") or not gid.isdigit():
            ap.error(f"--ste-trace: ID:LOAD:DESIGN with LOAD 0 or 1 and DESIGN unmod or relieved, "
                     f"got {args.ste_trace!r}")
        out = out_dir(args, NAME)
        pop, done = population(), _read_rows(out / "rows.jsonl")
        ids = _diagnostic_gears("--ste-trace", [gid], pop, done)
        if isinstance(ids, str):
            ap.error(ids)
        p = pop[ids[0]]
        res = ste_trace(p, done[pop_id(p)], int(ld_i), design)
        for name, v in res["models"].items():
            print(json.dumps({"model": name, "slices": v["slices"], "ppte_um": round(v["ppte_um"], 4),
                              "ste_minus_mean_um": [round(x, 2) for x in v["ste_minus_mean_um"][::2]],
                              "pairs": "".join(str(x) for x in v["pairs_in_contact"])}))
        write_json(out / "ste_trace.json", {"study": NAME, **res})
        return 0
    if args.axial_share:
        out = out_dir(args, NAME)
        rows = [axial_share(population()[int(i)]) for i in args.axial_share.split(",")]
        for r in rows:
            print(json.dumps({"id": r["id"], "sin2_beta_b": round(r["sin2_beta_b"], 4),
                              "axial_share": [[round(v, 3) for v in x["axial_share"]] for x in r["profile_rows"]]}))
        write_json(out / "axial_share.json",
                   {"study": NAME, "what": "axial share of the fe3d normal depth displacement", "rows": rows})
        return 0
    if args.profile:
        set_table_profile(args.profile)
    out = out_dir(args, NAME)
    path, seg_path = out / "rows.jsonl", out / "segment_rows.jsonl"
    if args.fresh:
        for pth in (path, seg_path):
            if pth.exists():
                pth.unlink()
    done, seg_done = _read_rows(path), _read_rows(seg_path)
    pop = population()
    if args.quick:
        pop = [dict(pop[i], b_over_m=3.0) for i in QUICK_IDS]
    if args.gears:
        pop = [pop[int(i)] for i in args.gears.split(",")]
    rows = []
    for p in pop:
        gid = pop_id(p)
        stale = gid in done and row_layers_stale(done[gid], p)
        if stale:  # a row of the 4 layers before the helical layer rule: recomputed, the new row appended
            print(json.dumps({"id": gid, "recomputed": stale}), flush=True)
        if gid in done and not stale:
            rows.append(done[gid])
            continue
        try:
            r = run_pop_gear(p)
        except Exception as exc:  # one bad gear must not stop the population (recorded, not hidden)
            r = {"id": gid, **p, "error": f"{type(exc).__name__}: {exc}"}
        with path.open("a") as fh:
            fh.write(json.dumps(r) + "\n")
        rows.append(r)
        if "error" in r:
            print(json.dumps({"id": gid, "error": r["error"]}), flush=True)
        else:
            e = errors(r)
            print(json.dumps({"id": gid, "t_s": round(r["t_s"], 1), "n_dofs": r["n_dofs"],
                              "dk0_ind_%": [round(100 * x["independent_unmod"]["dk0_rel"], 2) for x in e],
                              "dppte_ind_um": [round(x["independent_relieved"]["dppte_um"], 3) for x in e]}),
                  flush=True)
    seg_rows = []
    if not args.quick and not args.no_segments:
        for p in SEGMENT_ROWS:
            gid = gear_id(p)
            if gid in seg_done:
                seg_rows.append(seg_done[gid])
                continue
            try:
                r = run_segment(p, False)
            except Exception as exc:
                r = {"id": gid, **p, "error": f"{type(exc).__name__}: {exc}"}
            with seg_path.open("a") as fh:
                fh.write(json.dumps(r) + "\n")
            seg_rows.append(r)
            print(json.dumps({k: r[k] for k in ("id", "c3d_over_c2d", "end_over_mid", "error") if k in r}), flush=True)
    summ = summary(rows)
    (out / "table.md").write_text(table(rows, seg_rows, summ))
    ok = [r for r in rows if "error" not in r]
    if ok:
        figure(rows, out / f"{NAME}.png")
    from s06_harmonic_objective import provenance

    write_json(out / f"{NAME}.json", {
        "study": NAME, "provenance": provenance(), "quick": args.quick, "n_gears": len(rows), "n_ok": len(ok),
        "axes": {"z": Z_LEVELS, "x": X_LEVELS, "hf_over_m": HF_LEVELS, "sR_over_m": SR_LEVELS, "b_over_m": B_LEVELS,
                 "load_N_per_mm": LOADS_N_PER_MM},
        "targets": {"k0_rel": K0_TARGET, "ppte_rel_unmod": PPTE_TARGET_REL, "ppte_um": PPTE_TARGET_UM},
        "correction": correction(), "width_effect_diagnostic": width_effect(rows), "summary": summ, "rows": rows,
        "errors": {r["id"]: errors(r) for r in ok},
        "segment_rows": seg_rows})
    print(f"{len(ok)}/{len(rows)} gears; table in {out / 'table.md'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
