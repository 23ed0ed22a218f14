"""Fit the helical narrow-face axial-deflection factor of the fast model to the 3-D FE reference (issue 17 item 6).

Theory: docs/theory.md, section "Helical narrow faces: axial deflection"; the factor is
gearmod.compliance.face_coupling.axial_factor,

    q_tooth → (1 + φ) q_tooth,   φ = C sin²β_b ((r_a − r_in) / b)ⁿ    (each gear),

r_in = max(r_i, r_f − k m) where the 3-D reference clamps its segment (k = the reference's rim,
gearmod.compliance.fe3d_mesh.SegmentMeshSettings().rim = 3 modules; face_coupling.axial_lever_m),

on the fast model's tooth compliance of helical pairs (zero for spur). C and n by least squares
(scipy.optimize.least_squares) of the relative k0 error k0_fast / k0_fe3d − 1 of the unmodified pair,
independent slices, both loads, over the helical gears of the FIT HALF of Study 14 only (even indices,
11 gears); the fe3d k0 are the rows of studies/out/s14_fe3d_population/rows.jsonl (the 9-position
reference, same slices: S = 10 on every gear since 2026-12-17). The held-out half's errors are reported, not
used. The PPTE is not fitted.

Run: ``GEARMOD_CACHE=... PYTHONPATH=. nice -n 10 python studies/fit_helical_axial.py [--exponent 2] [--write]
[--rows studies/data/s14_fe3d_population_rows.jsonl]`` (about 1–4 min; ``--write`` stores the block
``helical_axial_deflection`` in gearmod/compliance/data/face_coupling.json, the rest unchanged; the shipped fit is
``--exponent 2``, n fixed). The block's ``values`` are the independent slices'; its ``elastic`` entry, the elastic
coupling's own (C, n) (face_coupling.axial_coefficients("elastic")), is carried over unchanged by ``--write``
(:func:`elastic_entry`). ``--coupling elastic``: the same fit of the fast model with elastic face coupling (about
10 min; with ``--write`` it stores the ``elastic`` entry only).

``--coupling elastic --line-ends [--exponent 2] [--targets]``: the elastic coupling's C (and n) and its contact-line
end reflection r fitted together (:func:`fit_elastic_joint`; ``--targets``: the residuals are k0 and PPTE of the
unmodified pair and the relieved design, each divided by issue 17's target, :func:`_target_errors`); ``--write``
stores the ``elastic`` entry and ``helical_line_ends``. The shipped elastic coupling is ``--coupling elastic
--line-ends --exponent 2 --targets --write`` with its tooth the normal section (docs/REPRODUCTION.md Study 14, *The
elastic coupling's tooth: the normal section*; 7–9 min).

``--line-ends``: the fit of the elastic face coupling's contact-line end reflection r ∈ [0, 1] instead
(gearmod.compliance.face_coupling.helical_line_blocks, line_end_reflection; docs/theory.md, In the contact model):
the same least squares of the unmodified k0 errors, both loads, fit half only, of the fast model with elastic face
coupling and the shipped axial factor (C, n) (``--axial C,N``: these instead, e.g. a refit not yet written; with
``--write`` they must be the shipped ones, so the block records the factor it was fitted with); ``--write`` stores the
block ``helical_line_ends`` (about 1 min; 10 slices on every gear: a few minutes).

``--neighbour-kernel on --face-ends on`` with ``--coupling elastic [--line-ends ...]``: the fit of the elastic
coupling with its slots coupled along the face (gearmod.compliance.face_coupling.slot_coupling_blocks) and the
acute and obtuse face ends, both fitted but not enabled; printed only (docs/REPRODUCTION.md Study 14, *The
elastic coupling with the neighbour kernel*).

``--normal-section on|off``: any of these fits with the helical tooth's normal-section parts switched on or off
(gearmod.compliance.face_coupling.SECTION_OVERRIDE; docs/theory.md, Helical teeth: the normal section);
``--no-line-ends`` with ``--coupling elastic``: the elastic coupling over the whole face (r = 0). What
docs/REPRODUCTION.md Study 14 (the g41 paragraph) reports: ``--normal-section on`` (independent), ``--coupling elastic
--normal-section on --no-line-ends`` and ``--line-ends --normal-section on``, printed only.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from _common import axial_pair, git_commit, write_data_block  # noqa: E402

from gearmod.compliance.calibration_data import split_enabled  # noqa: E402

ROWS = Path(__file__).resolve().parent / "out" / "s14_fe3d_population" / "rows.jsonl"
#: the shipped snapshot of the default rows (s14_fe3d_population's docstring, *Snapshot*): ``--rows`` on a fresh machine
SNAPSHOT = Path(__file__).resolve().parent / "data" / "s14_fe3d_population_rows.jsonl"
#: the reference the blocks record (Study 14's default rows since 2026-12-17: S = 10 on every gear)
REFERENCE = "Study 14 rows, fe3d 9 profile positions, S = 10 on every gear (near-field correction where dz < d)"
X0 = (1.0, 1.0)  # start (an assumption; the fit is insensitive to it, least_squares converges from it)


def helical_rows(path: Path, half: str) -> list[tuple[dict, dict]]:
    """(population entry, row) of the helical gears of ``half`` with a finished row."""
    import s14_fe3d_population as s14

    done = s14._read_rows(path)
    out = []
    for p in s14.population():
        r = done.get(s14.pop_id(p))
        if p.get("beta_deg") and p["half"] == half and r is not None and "error" not in r:
            out.append((p, r))
    return out


def _k0_errors(gears, coupling: str) -> np.ndarray:
    """k0_fast / k0_fe3d − 1 (unmodified, each load) of the fast model with face coupling ``coupling`` and
    whatever face_coupling overrides the caller has set."""
    import s14_fe3d_population as s14

    from gearmod.contact import ContactModel, ContactSettings

    out = []
    for p, row in gears:
        m = ContactModel(s14.spur_pair(p), ContactSettings(slices=int(row["slices"]), face_coupling=coupling))
        for ld in row["loads"]:
            res = m.evaluate_rows(*m.rows_of(None), ld["torque_Nm"])
            out.append(float(res.k_mean_N_per_m[0]) / ld["fe3d_unmod"]["k0_N_per_m"] - 1.0)
    return np.array(out)


#: the issue's targets (issue 17 item 6) the ``--targets`` residuals are divided by: |Δk0| 3 % and |ΔPPTE| the larger
#: of 5 % of the unmodified fe3d PPTE and 0.1 µm (s14_fe3d_population's miss rule)
K0_TARGET, PPTE_SHARE, PPTE_FLOOR_UM = 0.03, 0.05, 0.1


def _target_errors(gears, coupling: str) -> np.ndarray:
    """The ``--targets`` residuals of the fast model with face coupling ``coupling`` (and the caller's face_coupling
    overrides): per gear and load, for the unmodified pair and the row's relieved design, (k0_fast / k0_fe3d − 1) /
    :data:`K0_TARGET` and (PPTE_fast − PPTE_fe3d) / max(:data:`PPTE_SHARE` PPTE_fe3d,unmod, :data:`PPTE_FLOOR_UM`):
    each error in units of its target, so 1 is a miss by the study's rule."""
    import s14_fe3d_population as s14

    from gearmod.contact import ContactModel, ContactSettings

    out = []
    for p, row in gears:
        m = ContactModel(s14.spur_pair(p), ContactSettings(slices=int(row["slices"]), face_coupling=coupling))
        for ld in row["loads"]:
            fast = {}
            for label, mm in (("unmod", None), ("relieved", s14.relieved(m.geo, ld["relief_um"] * 1e-6))):
                res = m.evaluate_rows(*m.rows_of(mm), ld["torque_Nm"])
                fast[label] = {"k0_N_per_m": float(res.k_mean_N_per_m[0]), "ppte_um": float(res.ppte_m[0]) * 1e6}
            out += target_residuals(ld, fast)
    return np.array(out)


def target_residuals(ld: dict, fast: dict) -> list[float]:
    """The four ``--targets`` residuals of one load ``ld`` of a Study 14 row (its ``fe3d_unmod``, ``fe3d_relieved``)
    for the fast model's entries ``fast`` (``{"unmod": {"k0_N_per_m", "ppte_um"}, "relieved": {...}}``, a row's
    entries' form): k0, PPTE of the unmodified pair, then of the relieved design."""
    lim = max(PPTE_SHARE * ld["fe3d_unmod"]["ppte_um"], PPTE_FLOOR_UM)
    out = []
    for label in ("unmod", "relieved"):
        ref, got = ld[f"fe3d_{label}"], fast[label]
        out += [(got["k0_N_per_m"] / ref["k0_N_per_m"] - 1.0) / K0_TARGET, (got["ppte_um"] - ref["ppte_um"]) / lim]
    return out


def k0_errors(gears, C: float, n: float, lever: float | None = -1.0, coupling: str = "independent",
              of=_k0_errors) -> np.ndarray:
    """k0_fast / k0_fe3d − 1 (unmodified, each load; ``coupling`` the fast model's face coupling, independent
    slices by default) with the term (C, n) and the lever's rim modules ``lever`` (default: the reference's,
    :func:`lever_rim_modules`; None: the shipped block's); ``of``: the residuals taken (:func:`_target_errors` for
    ``--targets``)."""
    from gearmod.compliance import face_coupling

    face_coupling.AXIAL_OVERRIDE = (float(C), float(n))
    face_coupling.AXIAL_LEVER_OVERRIDE = lever_rim_modules() if lever == -1.0 else lever
    try:
        return of(gears, coupling)
    finally:
        face_coupling.AXIAL_OVERRIDE = None
        face_coupling.AXIAL_LEVER_OVERRIDE = None


def line_end_errors(gears, r: float) -> np.ndarray:
    """k0_fast / k0_fe3d − 1 (unmodified, each load) of the fast model with elastic face coupling, the shipped axial
    factor and the contact-line end reflection ``r`` (face_coupling.LINE_ENDS_OVERRIDE)."""
    from gearmod.compliance import face_coupling

    face_coupling.LINE_ENDS_OVERRIDE = float(r)
    try:
        return _k0_errors(gears, "elastic")
    finally:
        face_coupling.LINE_ENDS_OVERRIDE = None


def fit_line_ends(fit, held, write: bool) -> int:
    """``--line-ends``: r by bounded least squares (scipy.optimize.minimize_scalar on the sum of squares, r in
    [0, 1]); prints the block and with ``write`` stores it as ``helical_line_ends`` in face_coupling.json."""
    from scipy.optimize import minimize_scalar

    from gearmod.compliance import face_coupling

    sol = minimize_scalar(lambda r: float(np.sum(line_end_errors(fit, r) ** 2)), bounds=(0.0, 1.0), method="bounded",
                          options={"xatol": 1e-3})
    r = round(float(sol.x), 3)
    summ = {half: {"before": stats(line_end_errors(g, 0.0)), "after": stats(line_end_errors(g, r)),
                   "fully_reflected": stats(line_end_errors(g, 1.0))}
            for half, g in (("fit_half", fit), ("held_out_half", held))}
    block = line_ends_block(fit, r, face_coupling.axial_coefficients("elastic"), summ,
                            "k0_fast / k0_fe3d - 1, unmodified, elastic face coupling with the shipped axial factor, "
                            "both loads (least squares over r in [0, 1])")
    print(json.dumps(block, indent=1))
    if write:
        write_data_block(face_coupling.DATA_FILE, "helical_line_ends", block)
    return 0


def line_ends_block(fit, r: float, axial_cn, summ: dict, what: str) -> dict:
    """The ``helical_line_ends`` block of face_coupling.json for the reflection ``r`` fitted on ``fit`` with the
    elastic coupling's axial factor ``axial_cn``."""
    from gearmod.compliance import face_coupling

    return {"form": "helical pairs, --face-coupling elastic: each slot's tooth block (1 - r) K_face + r K_line, "
                    "K_face the kernel over the whole face, K_line over the slot's contact line on the path of "
                    "contact, reflected at its ends (gearmod.compliance.face_coupling.helical_line_blocks; "
                    "docs/theory.md)",
            "values": {"reflection": float(r)},
            "fitted_on": {"what": what, "gears": [row["id"] for _, row in fit], "reference": REFERENCE,
                          "axial_C_n": [float(v) for v in axial_cn],
                          "normal_section": face_coupling.normal_section_enabled("elastic"),
                          "narrow_face_C0_n0": list(face_coupling.narrow_coefficients("elastic")),
                          "split_beam": split_enabled("elastic"),
                          "helix_kernel_length": face_coupling.helix_kernel_length_enabled(),
                          "face_ends": list(face_coupling.face_end_coefficients()),
                          "neighbour_kernel": face_coupling.neighbour_kernel_enabled("elastic"),
                          "section_skew": face_coupling.helix_skew_enabled(),
                          "date": datetime.date.today().isoformat(), "commit": git_commit()},
            "range": {"beta_deg": [15.0, 30.0], "b_over_m": [3.0, 20.0],
                      "note": "the helical gears of Study 14's fit half (solid discs); spur pairs do not use it"},
            "summary": summ}


def joint_errors(gears, C: float, n: float, r: float, targets: bool = False) -> np.ndarray:
    """k0_fast / k0_fe3d − 1 (unmodified, each load) of the fast model with elastic face coupling, the axial factor
    (C, n) and the contact-line end reflection ``r``; with ``targets`` the residuals of :func:`_target_errors`."""
    from gearmod.compliance import face_coupling

    face_coupling.LINE_ENDS_OVERRIDE = float(r)
    try:
        return k0_errors(gears, C, n, coupling="elastic", of=_target_errors if targets else _k0_errors)
    finally:
        face_coupling.LINE_ENDS_OVERRIDE = None


def target_stats(e: np.ndarray) -> dict:
    """Summary of :func:`_target_errors` residuals (k0 and PPTE interleaved): the largest of each in units of its
    target and the number of misses (> 1)."""
    k, p = np.abs(e[0::2]), np.abs(e[1::2])
    return {"max_k0_over_target": float(k.max()), "max_ppte_over_target": float(p.max()),
            "k0_misses": int((k > 1).sum()), "ppte_misses": int((p > 1).sum()), "rms": float(np.sqrt(np.mean(e * e)))}


def fit_elastic_joint(fit, held, exponent: float | None, write: bool, targets: bool = False) -> int:
    """``--coupling elastic --line-ends``: the elastic coupling's own axial factor C (and n unless ``exponent`` fixes
    it) and its contact-line end reflection r together, by bounded least squares of the fit half's unmodified k0
    errors (both loads; with ``targets`` the residuals of :func:`_target_errors`), with the elastic coupling's
    shipped tooth (normal section or not, the data's choice). One
    joint fit, since the two trade against each other (fitting them in turn does not settle: r 0.303 → 0.418
    after one round, docs/REPRODUCTION.md Study 14, *The elastic coupling's tooth: the normal section*). With
    ``write`` stores the elastic entry of ``helical_axial_deflection`` (its other entries unchanged) and the block
    ``helical_line_ends``."""
    from scipy.optimize import least_squares

    from gearmod.compliance import face_coupling

    if exponent is None:
        x0, lo, hi = (1.0, 1.0, 0.5), [0.0, 0.0, 0.0], [50.0, 4.0, 1.0]
        unpack = tuple
    else:
        x0, lo, hi = (1.0, 0.5), [0.0, 0.0], [50.0, 1.0]

        def unpack(x):
            return x[0], exponent, x[1]
    sol = least_squares(lambda x: joint_errors(fit, *unpack(x), targets=targets), x0, bounds=(lo, hi),
                        diff_step=1e-3, xtol=1e-4, ftol=1e-6)
    C, n, r = unpack(sol.x)
    C, n, r = round(float(C), 4), round(float(n), 4), round(float(r), 3)
    previous = (*face_coupling.axial_coefficients("elastic"), face_coupling.line_end_reflection())
    # "previous": the data's C, n, r before this fit, with the tooth of this fit (the normal section or not)
    summ = {half: {"previous": {**stats(joint_errors(g, *previous)), "C_n_r": list(previous)},
                   "after": stats(joint_errors(g, C, n, r))}
            for half, g in (("fit_half", fit), ("held_out_half", held))}
    if targets:
        for half, g in (("fit_half", fit), ("held_out_half", held)):
            summ[half]["targets_previous"] = target_stats(joint_errors(g, *previous, targets=True))
            summ[half]["targets_after"] = target_stats(joint_errors(g, C, n, r, targets=True))
    obj = ("(k0_fast / k0_fe3d - 1) / 3 % and (PPTE_fast - PPTE_fe3d) / max(5 % PPTE_fe3d,unmod, 0.1 um), "
           "unmodified and relieved" if targets else "k0_fast / k0_fe3d - 1, unmodified")
    what = (f"{obj}, elastic face coupling, both loads (least squares of C" + ("" if exponent is not None else ", n")
            + " and r together" + (f", n fixed at {n:g})" if exponent is not None else ")"))
    entry = {"values": {"C": C, "n": n},
             "what": "the elastic coupling's own (C, n), fitted together with its contact-line end reflection "
                     f"r = {r:g} (helical_line_ends), with its tooth's normal section "
                     f"{'on' if face_coupling.normal_section_enabled('elastic') else 'off'}",
             "fitted_on": {"what": what, "gears": [row["id"] for _, row in fit], "reference": REFERENCE,
                           "normal_section": face_coupling.normal_section_enabled("elastic"),
                           "narrow_face_C0_n0": list(face_coupling.narrow_coefficients("elastic")),
                           "split_beam": split_enabled("elastic"),
                          "helix_kernel_length": face_coupling.helix_kernel_length_enabled(),
                          "face_ends": list(face_coupling.face_end_coefficients()),
                          "neighbour_kernel": face_coupling.neighbour_kernel_enabled("elastic"),
                          "section_skew": face_coupling.helix_skew_enabled(),
                           "line_end_reflection": r, "date": datetime.date.today().isoformat(),
                           "commit": git_commit()},
             "summary": summ}
    line = line_ends_block(fit, r, (C, n), summ, what)
    print(json.dumps({"coupling": "elastic", "reflection": r, **entry}, indent=1))
    if write:
        old = face_coupling.data().get("helical_axial_deflection") or {}
        if not old:
            raise SystemExit("--write: face_coupling.json has no helical_axial_deflection block (fit the independent "
                             "slices first)")
        write_data_block(face_coupling.DATA_FILE, "helical_axial_deflection", {**old, "elastic": entry})
        write_data_block(face_coupling.DATA_FILE, "helical_line_ends", line)
    return 0


def elastic_entry(old: dict) -> dict:
    """The elastic coupling's own (C, n) of a new block (face_coupling.axial_coefficients("elastic")): the previous
    block's ``elastic`` entry, unchanged; a block without one (before 2026-12-17) hands its own values on, since the
    elastic coupling used them; with no previous block the entry has no values, so the elastic coupling shares the
    new fit, as before the factor per coupling. ``--write`` of the independent slices' fit leaves the elastic
    coupling's entry alone: that one is refitted by ``--coupling elastic [--line-ends] --write``
    (docs/REPRODUCTION.md Study 14, *The elastic coupling's tooth: the normal section*)."""
    if "elastic" in old:
        return old["elastic"]
    if not old:  # no "values": axial_coefficients("elastic") falls back to the block's own, the independent fit
        return {"what": "no previous block: the elastic coupling takes the independent slices' values"}
    return {"values": dict(old["values"]),
            "what": "the elastic coupling's (C, n): the values it used before the independent slices got their own "
                    "fit (the previous block's, fitted on the independent slices; kept because the elastic "
                    "coupling's own fits did not improve its held-out maxima)",
            "fitted_on": old.get("fitted_on"), "summary": old.get("summary")}


def lever_rim_modules() -> float:
    """k of the lever's r_in = max(r_i, r_f − k m): the reference's own segment rim (fe3d_mesh default, used by
    fe3d_pair.TABLE_MESH), so the factor has no axial deflection where the reference has none."""
    from gearmod.compliance import fe3d_pair
    from gearmod.compliance.fe3d_mesh import SegmentMeshSettings

    return float(SegmentMeshSettings(**fe3d_pair.TABLE_MESH).rim)


def stats(e: np.ndarray) -> dict:
    return {"max_abs_dk0_rel": float(np.abs(e).max()), "rms_dk0_rel": float(np.sqrt(np.mean(e * e))),
            "mean_dk0_rel": float(e.mean())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true",
                    help="store the block helical_axial_deflection in face_coupling.json")
    ap.add_argument("--rows", type=Path, default=ROWS,
                    help="Study 14 rows.jsonl with the fe3d k0 (default: %(default)s)")
    ap.add_argument("--coupling", choices=("independent", "elastic"), default="independent",
                    help="the fast model fitted (default %(default)s; 'elastic': the elastic face coupling's own "
                         "C, n, with --line-ends jointly with its reflection r; --write stores its entry)")
    ap.add_argument("--line-ends", action="store_true",
                    help="fit the elastic coupling's contact-line end reflection r instead (with --write: the block "
                         "helical_line_ends)")
    ap.add_argument("--normal-section", choices=("on", "off"), default=None,
                    help="the fast model's helical tooth with (on) or without (off) its normal-section parts "
                         "(face_coupling.SECTION_OVERRIDE; default: the shipped choice per coupling, on for the "
                         "elastic coupling, off for the independent slices)")
    ap.add_argument("--axial", default=None, metavar="C,N",
                    help="with --line-ends: fit r with this narrow-face axial factor instead of the shipped one "
                         "(face_coupling.AXIAL_OVERRIDE; not with --write)")
    ap.add_argument("--exponent", type=float, default=None, metavar="N",
                    help="fit C only, with the exponent n fixed at N (e.g. 2: a tooth bent axially across its face "
                         "width, deflection ~ (h/b)^2; docs/REPRODUCTION.md Study 14); printed and, with --write, "
                         "stored like the free fit")
    ap.add_argument("--no-line-ends", action="store_true",
                    help="with --coupling elastic: the elastic coupling over the whole face, reflection r = 0 "
                         "(face_coupling.LINE_ENDS_OVERRIDE)")
    ap.add_argument("--targets", action="store_true",
                    help="with --coupling elastic --line-ends: fit C (n) and r to the issue's two targets, k0 and "
                         "PPTE of the unmodified pair and the relieved design, each residual in units of its target "
                         "(3 %%; max(5 %% of the unmodified fe3d PPTE, 0.1 um)), instead of the unmodified k0 alone")
    ap.add_argument("--neighbour-kernel", choices=("on", "off"), default=None,
                    help="with --coupling elastic: the elastic coupling's slots coupled along the face (on: "
                         "face_coupling.slot_coupling_blocks) or through the series wind-up (off) "
                         "(face_coupling.NEIGHBOUR_KERNEL_OVERRIDE; default: the shipped choice, off; not with "
                         "--write)")
    ap.add_argument("--face-ends", choices=("on", "off"), default=None,
                    help="with --coupling elastic: the fast model with (on: the fitted a, o of helical_face_ends) or "
                         "without (off) the acute and obtuse face ends (face_coupling.FACE_ENDS_OVERRIDE; default: "
                         "the shipped choice, off; not with --write)")
    args = ap.parse_args(argv)
    from gearmod.compliance import face_coupling

    # every check before any face_coupling switch is set, so a refused command leaves the module as it was
    for flag, value in (("--neighbour-kernel", args.neighbour_kernel), ("--face-ends", args.face_ends)):
        if value and args.coupling != "elastic":
            ap.error(f"{flag} applies to --coupling elastic only")
        if value and args.write:
            ap.error(f"{flag} with --write would store a fit of another model than the shipped one")
    joint = args.line_ends and args.coupling == "elastic"
    if args.normal_section:
        written = "elastic" if args.line_ends else args.coupling  # the coupling whose fit --write would store
        if args.write and (args.normal_section == "on") != face_coupling.normal_section_enabled(written):
            raise SystemExit(f"--write with --normal-section other than the shipped choice of the {written} coupling "
                             "(helical_normal_section in face_coupling.json) would store a fit of another model")
    if args.no_line_ends and args.line_ends:
        raise SystemExit("--no-line-ends fixes r = 0; --line-ends fits r")
    if args.write and args.no_line_ends:
        raise SystemExit("--write with --no-line-ends would store a fit of another model (r = 0, not the shipped r)")
    cn = None
    if args.axial is not None:
        cn = axial_pair(ap, args.axial)
        if not args.line_ends:
            ap.error("--axial applies to --line-ends only (the axial fit fits C, n itself)")
        if joint:
            ap.error("--axial with --coupling elastic --line-ends: the joint fit fits the axial factor itself")
        if args.write and cn != face_coupling.axial_coefficients("elastic"):
            ap.error("--axial with --write: the reflection would be stored with a factor that is not the shipped one")
    if args.exponent is not None and not (0.0 < args.exponent <= 4.0):
        ap.error(f"--exponent must be in (0, 4], got {args.exponent!r}")
    if args.exponent is not None and args.line_ends and not joint:
        ap.error("--exponent applies to the axial fit (or, with --coupling elastic --line-ends, the joint fit), not to "
                 "--line-ends alone")
    if args.targets and not joint:
        ap.error("--targets applies to the joint fit, --coupling elastic --line-ends")
    fit, held = helical_rows(args.rows, "fit"), helical_rows(args.rows, "held-out")
    if not fit:
        raise SystemExit(f"no helical fit-half rows in {args.rows} (without a Study 14 run: --rows {SNAPSHOT}, the "
                         f"shipped snapshot)")
    keep = (face_coupling.SECTION_OVERRIDE, face_coupling.LINE_ENDS_OVERRIDE, face_coupling.AXIAL_OVERRIDE,
            face_coupling.NEIGHBOUR_KERNEL_OVERRIDE, face_coupling.FACE_ENDS_OVERRIDE)
    if args.neighbour_kernel:
        face_coupling.NEIGHBOUR_KERNEL_OVERRIDE = args.neighbour_kernel == "on"
    if args.face_ends:
        face_coupling.FACE_ENDS_OVERRIDE = (face_coupling.fitted_face_end_coefficients() if args.face_ends == "on"
                                            else (0.0, 0.0))
    if args.normal_section:
        face_coupling.SECTION_OVERRIDE = args.normal_section == "on"
    if args.no_line_ends:
        face_coupling.LINE_ENDS_OVERRIDE = 0.0
    if cn is not None:
        face_coupling.AXIAL_OVERRIDE = cn
    try:
        return _run(args, fit, held)
    finally:
        (face_coupling.SECTION_OVERRIDE, face_coupling.LINE_ENDS_OVERRIDE, face_coupling.AXIAL_OVERRIDE,
         face_coupling.NEIGHBOUR_KERNEL_OVERRIDE, face_coupling.FACE_ENDS_OVERRIDE) = keep


def _run(args, fit, held) -> int:
    """The fit :func:`main` asked for, its arguments checked and the face_coupling switches set."""
    from scipy.optimize import least_squares

    from gearmod.compliance import face_coupling

    cp = args.coupling
    if args.line_ends and cp == "elastic":
        return fit_elastic_joint(fit, held, args.exponent, args.write, args.targets)
    if args.line_ends:
        return fit_line_ends(fit, held, args.write)
    if args.exponent is not None:
        nx = float(args.exponent)
        sol = least_squares(lambda x: k0_errors(fit, x[0], nx, coupling=cp), X0[:1], bounds=([0.0], [50.0]),
                            diff_step=1e-3, xtol=1e-4, ftol=1e-6)
        C, n = round(float(sol.x[0]), 4), nx
    else:
        sol = least_squares(lambda x: k0_errors(fit, x[0], x[1], coupling=cp), X0, bounds=([0.0, 0.0], [50.0, 4.0]),
                            diff_step=1e-3, xtol=1e-4, ftol=1e-6)
        C, n = (round(float(v), 4) for v in sol.x)

    old = face_coupling.data().get("helical_axial_deflection") or {}
    old_cn = face_coupling.axial_coefficients(cp) if old else (0.0, 1.0)
    summ = {half: {"before": stats(k0_errors(g, 0.0, n, coupling=cp)), "after": stats(k0_errors(g, C, n, coupling=cp)),
                   "previous_block": {**stats(k0_errors(g, *old_cn, lever=None, coupling=cp)), "C_n": list(old_cn),
                                      "lever_rim_modules": (old.get("lever") or {}).get("rim_modules")}}
            for half, g in (("fit_half", fit), ("held_out_half", held))}
    if cp != "independent":
        entry = {"values": {"C": C, "n": n},
                 "what": "the elastic coupling's own (C, n), fitted with its shipped tooth (normal section: "
                         f"{face_coupling.normal_section_enabled(cp)}) and contact-line end reflection "
                         f"r = {face_coupling.line_end_reflection():g}",
                 "fitted_on": {"what": "k0_fast / k0_fe3d - 1, unmodified, elastic face coupling, both loads (least "
                                       "squares" + (f" of C, n fixed at {n:g})" if args.exponent is not None else ")"),
                               "gears": [r["id"] for _, r in fit], "reference": REFERENCE,
                               "normal_section": face_coupling.normal_section_enabled(cp),
                               "narrow_face_C0_n0": list(face_coupling.narrow_coefficients(cp)),
                               "split_beam": split_enabled(cp),
                               "helix_kernel_length": face_coupling.helix_kernel_length_enabled(),
                               "face_ends": list(face_coupling.face_end_coefficients()),
                               "neighbour_kernel": face_coupling.neighbour_kernel_enabled("elastic"),
                               "section_skew": face_coupling.helix_skew_enabled(),
                               "line_end_reflection": face_coupling.line_end_reflection(),
                               "date": datetime.date.today().isoformat(), "commit": git_commit()},
                 "summary": summ}
        print(json.dumps({"coupling": cp, **entry}, indent=1))
        if args.write and not old:
            raise SystemExit("--write: face_coupling.json has no helical_axial_deflection block (fit the independent "
                             "slices first)")
        if args.write:  # the block's other entries (the independent slices' values, lever, range) unchanged
            write_data_block(face_coupling.DATA_FILE, "helical_axial_deflection", {**old, cp: entry})
        return 0
    import s14_fe3d_population as s14

    from gearmod.geometry import pair_geometry

    k = lever_rim_modules()
    face_coupling.AXIAL_LEVER_OVERRIDE = k
    geos = [pair_geometry(s14.spur_pair(p)).pinion for p, _ in fit]
    ratio = [face_coupling.axial_lever_m(g) / g.gear.face_width_m for g in geos]
    face_coupling.AXIAL_LEVER_OVERRIDE = None
    block = {"form": "q_tooth -> (1 + phi) q_tooth, phi = C sin^2(beta_b) ((r_a - r_in) / b)^n, r_in = max(r_i, "
                     "r_f - k m), each gear of a helical pair (gearmod.compliance.face_coupling.axial_factor; "
                     "docs/theory.md)",
             "values": {"C": C, "n": n},
             "lever": {"rim_modules": k,
                       "what": "r_in = max(r_i, r_f - rim_modules * m), m the transverse module: the radius where "
                               "the 3-D reference clamps its segment (fe3d_mesh.rim_radius, fe3d_pair.TABLE_MESH); "
                               "the reference's body below it (the 2-D body term) takes no axial load"},
             "fitted_on": {"what": "k0_fast / k0_fe3d - 1, unmodified, independent slices, both loads (least squares"
                                   + (f" of C, n fixed at {n:g})" if args.exponent is not None else ")"),
                           "gears": [r["id"] for _, r in fit], "reference": REFERENCE,
                           "date": datetime.date.today().isoformat(),
                           "commit": git_commit()},
             "range": {"beta_deg": [15.0, 30.0], "b_over_m": [3.0, 20.0],
                       "lever_over_b": [round(float(min(ratio)), 3), round(float(max(ratio)), 3)],
                       "note": "solid discs (the FE reference: 3-D segment clamped at r_in, 2-D body term down to "
                               "the clamped bore); webs and other supports are outside the fit"},
             "summary": summ,
             "elastic": elastic_entry(old)}
    print(json.dumps(block, indent=1))
    if args.write:
        write_data_block(face_coupling.DATA_FILE, "helical_axial_deflection", block)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
