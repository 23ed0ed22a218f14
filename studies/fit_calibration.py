"""Re-derive the FE calibration of the fast compliance model (issue 11, item 7).

The fast model's corrections (gearmod/compliance/data/calibration.json, read by
gearmod.compliance.calibration) are refitted here from

- the UNCALIBRATED analytical terms, ``tooth_compliance(g, calibration=None)`` (PE beam terms,
  Sainsot's foundation term, annulus torsion), and
- the FE reference of every gear of the fit set: gearmod's whole-gear plane-strain FE
  (gearmod.compliance.fe, default coarse mesh, 36 roll angles): the self term at the
  reference depth and the coupling to the next tooth.

Beam and foundation factors (issue 17 item 6): ONE joint least squares over every fit-set gear's path of
contact (30 points), S_FE ≈ β(h_f) B + b(h_f, z, s_R/m) q_f with β = a0 + a1/h_f and
b = c0 + c1/h_f + c2/z + c3/(s_R/m), each row divided by S_FE (gearmod.compliance.calibration.fit_joint).
Per gear the targets are still reported: b = least-squares factor of Sainsot's term at the shipped β(h_f);
ρ = (N − c_w) E, the rim part of the FE neighbour coupling N (mean over the mid half of the flank) beyond
the annulus torsion c_w; ρ ≈ c0 + c1/h_f² + c2/z is fitted on the original 19 gears (its target does not
depend on β). The check: every refitted coefficient, rounded to the decimals the shipped value is written
with, equals the shipped value.

The fit set has two halves. "fit": the 16 even-indexed spur gears of the population study
(studies/s14_fe3d_population.py; the odd-indexed held-out half never enters); "original": the 19
gear/bore variants of the built-in gears (m = 3 mm, z = 28/43/50, h_f = 1.26–4.69), not recorded when
the coefficients were first fitted (commit d0d7474) and reconstructed: the bore fractions 0.35/0.55/0.75
of the root radius of the study's bore sweep for each gear plus round bores, the 19-variant subset of
(those + 30..110 mm bores) that reproduced the six coefficients of that first fit (β = 0.90 fixed) and its
documented residuals. Only the three case bores (40 mm) are shipped FE fixtures
(gearmod/compliance/data/fe_*.npz); the other 32 FE tables are built with gmsh (cached in
$GEARMOD_CACHE, about 2 s each). The FE reference values of the whole fit set are stored in
calibration.json, so the quick mode re-derives the fit with neither gmsh nor a cache.

    python studies/fit_calibration.py --quick --out /tmp/fit   # stored FE reference (seconds)
    python studies/fit_calibration.py --out studies/out/fit     # FE rebuilt with gmsh (≈ 1 min)
    python studies/fit_calibration.py --write                   # full, then rewrite calibration.json
                                                                # (coefficient values kept)
    python studies/fit_calibration.py --write --refit           # ... storing the refitted values
    python studies/fit_calibration.py --write --split           # ... (re)writing the split_beam block with the
                                                                # refitted split-beam values (the rest kept)

Split beam (block ``split_beam``, the elastic face coupling's calibration; docs/theory.md, Calibration: the split
beam): the same least squares with the bending term and the shear + axial terms as two columns each,
S_FE ≈ β_b(h_f) B_b + β_s(h_f) (B − B_b) + b q_f (gearmod.compliance.calibration.fit_joint(split=True)); the check
covers its values too.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from gearmod.compliance import calibration as cal
from gearmod.compliance import fe
from gearmod.geometry import pair_geometry
from gearmod.spec import load_case

ROOT = Path(__file__).resolve().parents[1]
N_PATH = 30
BORE_FRACTIONS = (0.35, 0.55, 0.75)  # of the root radius (studies/fe_calibration.py bore sweep)
ROUND_BORES_MM = {("kahraman1997", "pinion"): (30.0, 40.0, 60.0, 90.0),
                  ("tractor28x43", "pinion"): (30.0, 40.0, 50.0),
                  ("tractor28x43", "gear"): (40.0, 70.0, 100.0)}


def fit_set() -> list[tuple[str, str, float, str]]:
    """(case, gear, bore diameter [m], rule) of the 19 variants (module docstring)."""
    out = []
    for (case, which), bores in ROUND_BORES_MM.items():
        g0 = getattr(load_case(case), which)
        rf = g0.root_diameter_m / 2
        for frac in BORE_FRACTIONS:
            out.append((case, which, 2 * frac * rf, f"bore = 2 x {frac} x root radius"))
        for bmm in bores:
            out.append((case, which, bmm * 1e-3, f"bore {bmm:g} mm"))
    return out


def variant(case: str, which: str, bore_m: float):
    """(PairGeometry, GearGeometry) of the case with ``which`` gear's bore set to ``bore_m``."""
    pair = load_case(case)
    g0 = getattr(pair, which)
    geo = pair_geometry(dataclasses.replace(pair, **{which: dataclasses.replace(g0, bore_diameter_m=bore_m)}))
    return geo, (geo.pinion if which == "pinion" else geo.gear_)


def entry_id(case, which, bore_m) -> str:
    return f"{case}/{which}/bore_{bore_m * 1e3:.3f}mm"


def fe_reference_of(table: fe.GearFETable) -> dict:
    return {"roll_rad": table.roll_rad.tolist(), "self_q_m2_per_N": table.self_q.tolist(),
            "cross_next_diag_m2_per_N": np.diag(table.cross_q[table.T + 1]).tolist()}


def population_fit_half():
    """(entry id, PairGeometry, GearGeometry, population index) of the FIT HALF (even indices) of the spur
    population of studies/s14_fe3d_population.py (the held-out half never enters the fit)."""
    import s14_fe3d_population as s14

    out = []
    for p in s14.population()[: s14.N_GEARS]:
        if p["half"] != "fit":
            continue
        geo = pair_geometry(s14.spur_pair(p))
        out.append((f"s14_fe3d_population/{s14.pop_id(p)}", geo, geo.pinion, p["i"]))
    return out


def _row(eid, case, which, rule, geo, g, ref, shipped, key, fixture, half):
    from gearmod.compliance.analytical import rim_modules, tooth_compliance

    eps = cal.fit_path(geo, which, N_PATH)
    h_f = g.rf / g.ri
    t = cal.fit_targets(g, ref["roll_rad"], ref["self_q_m2_per_N"], ref["cross_next_diag_m2_per_N"], eps,
                        shipped.beam_factor_at(h_f))
    B, Q, S, Bb = cal.joint_terms(g, ref["roll_rad"], ref["self_q_m2_per_N"], eps)
    # residuals of the shipped (calibrated) fast model against the FE, this gear
    tc = tooth_compliance(g, calibration=shipped)
    q_fast = tc.at(eps, "q_tooth") + tc.at(eps, "q_foundation")  # one loaded tooth sees all of Sainsot
    err = q_fast / S - 1
    s_r = rim_modules(g)
    b_model, rho_model = shipped.foundation_factor(h_f, g.z, s_r), shipped.rim_term(h_f, g.z, s_r)
    gr = g.gear
    row = {
        "id": eid, "case": case, "gear": which, "bore_rule": rule, "half": half,
        "z": int(g.z), "module_mm": gr.module_m * 1e3, "h_f": h_f, "rim_modules": s_r,
        "x_generating_shift": g.generating_shift_m / g.m,
        "x_addendum_modification": (None if gr.addendum_modification_m is None
                                    else gr.addendum_modification_m / gr.module_m),
        "bore_diameter_mm": gr.bore_diameter_m * 1e3, "root_diameter_mm": gr.root_diameter_m * 1e3,
        "tip_diameter_mm": gr.tip_diameter_m * 1e3, "thickness_mm": gr.thickness_m * 1e3,
        "hob_tip_radius_mm": gr.hob_tip_radius_m * 1e3,
        "pressure_angle_deg": math.degrees(gr.pressure_angle_rad),
        "youngs_modulus_MPa": gr.material.youngs_modulus_Pa * 1e-6, "poisson_ratio": gr.material.poisson_ratio,
        "root_half_angle_deg": math.degrees(g.root_half_angle),
        "fe_table_key": key, "shipped_fixture": fixture,
        "targets": {"b": t["b"], "rho": t["rho"]},
        "diagnostics": {"beta_ls": t["beta_ls"], "b_ls": t["b_ls"], "N_m2_per_N": t["N_m2_per_N"],
                        "c_w_m2_per_N": t["c_w_m2_per_N"], "beta_model": shipped.beam_factor_at(h_f)},
        "residuals": {
            "b_model_minus_target": b_model - t["b"],
            "rho_model_over_target_minus_1": rho_model / t["rho"] - 1,
            "single_tooth_fast_over_fe_minus_1": {"mean": float(err.mean()), "max_abs": float(np.abs(err).max())},
            "neighbour_coupling_fast_over_fe_minus_1": tc.windup_q / t["N_m2_per_N"] - 1,
        },
        "fe_reference": ref,
    }
    joint = {"half": half, "h_f": h_f, "z": int(g.z), "rim_modules": s_r, "B": B, "Q": Q, "S": S, "Bb": Bb}
    return row, joint


def run_fit(doc: dict, quick: bool) -> dict:
    """Targets per gear and the refitted coefficients (FE from ``doc`` in quick mode, else rebuilt)."""
    shipped = cal.from_document(doc)
    stored = {e["id"]: e for e in doc.get("fit_set", [])}
    rows, joint, diffs = [], [], []

    def reference(eid, g):
        if quick:
            if eid not in stored:
                raise SystemExit(f"fit_calibration --quick: {eid} has no stored FE reference in "
                                 f"{cal.DATA_FILE}; run the full mode with --write")
            return stored[eid]["fe_reference"]
        ref = fe_reference_of(fe.gear_table(g))
        old = stored.get(eid, {}).get("fe_reference")
        if old is not None:
            diffs.append(max(float(np.max(np.abs(np.asarray(ref[k]) / np.asarray(old[k]) - 1))) for k in ref))
        return ref

    items = [(entry_id(case, which, bore_m), case, which, rule, *variant(case, which, bore_m), "original")
             for case, which, bore_m, rule in fit_set()]
    items += [(eid, "s14_fe3d_population", "pinion", f"population gear {i} (fit half)", geo, g, "fit")
              for eid, geo, g, i in population_fit_half()]
    for eid, case, which, rule, geo, g, half in items:
        key = fe.table_key(g, fe.FEMeshSettings(), fe.N_ROLL, "strain")
        fixture = (fe.DATA_DIR / f"fe_{key}.npz").exists()
        row, j = _row(eid, case, which, rule, geo, g, reference(eid, g), shipped, key, fixture, half)
        rows.append(row)
        joint.append(j)
    beam, found = cal.fit_joint(joint)
    split = cal.fit_joint(joint, split=True)
    orig = [r for r in rows if r["half"] == "original"]  # ρ: the original fit (its target does not depend on β)
    _, cr = cal.fit_coefficients([r["h_f"] for r in orig], [r["z"] for r in orig],
                                 [r["targets"]["b"] for r in orig], [r["targets"]["rho"] for r in orig])
    return {"rows": rows, "joint": joint, "beam_factor": beam, "foundation": found, "shared_rim": cr,
            "split": {"bending": split[0], "shear_axial": split[1], "foundation": split[2]},
            "rms": {"joint": cal.fit_residual_rms(joint, (beam, found)),
                    "split": cal.fit_residual_rms(joint, split, split=True)},
            "rebuilt_max_rel_diff": max(diffs) if diffs else None}


#: the parts of the split_beam block (calibration.json) and the decimals its values are written with
SPLIT_PARTS = ("bending", "shear_axial", "foundation")
SPLIT_DECIMALS = 4


def compare(doc: dict, fit: dict) -> tuple[list[dict], list[str]]:
    """Refit vs shipped, per coefficient; failures where the rounded refit differs from the shipped value."""
    table, failures = [], []
    for name in ("beam_factor", "foundation", "shared_rim"):
        co = doc["coefficients"][name]
        for i, (v, d, f) in enumerate(zip(co["values"], co["decimals"], fit[name], strict=True)):
            ok = round(f, d) == v
            table.append({"coefficient": f"{name}[{'a' if name == 'beam_factor' else 'c'}{i}]", "shipped": v,
                          "decimals": d, "refit": f, "rel_diff": f / v - 1, "reproduced": ok})
            if not ok:
                failures.append(f"{name} c{i}: refit {f:.6g} rounds to {round(f, d)} at {d} decimals, "
                                f"shipped {v}")
    blk = doc.get(cal.SPLIT_BLOCK)
    for name in SPLIT_PARTS if blk is not None else ():
        for i, (v, f) in enumerate(zip(blk["values"][name], fit["split"][name], strict=True)):
            ok = round(f, SPLIT_DECIMALS) == v
            table.append({"coefficient": f"split_beam.{name}[{i}]", "shipped": v, "decimals": SPLIT_DECIMALS,
                          "refit": f, "rel_diff": f / v - 1, "reproduced": ok})
            if not ok:
                failures.append(f"split_beam {name}[{i}]: refit {f:.6g} rounds to {round(f, SPLIT_DECIMALS)}, "
                                f"shipped {v}")
    return table, failures


def split_block(old: dict, fit: dict) -> dict:
    """The ``split_beam`` block of calibration.json from ``fit`` (values rounded to 4 decimals); its ``couplings``
    those of ``old``'s block, else the elastic coupling's."""
    prev = old.get(cal.SPLIT_BLOCK) or {}
    return {
        "form": "beta_b = a0 + a1/h_f on the PE bending term q_b; beta_s = a2 + a3/h_f on the shear and axial terms "
                "q_s, q_a; b = max(c0 + c1/h_f + c2/z + c3/(s_R/m), 0) on Sainsot's q_f; the rim term rho and the "
                "population extension those of 'coefficients'",
        "values": {k: [round(v, SPLIT_DECIMALS) for v in fit["split"][k]] for k in SPLIT_PARTS},
        "couplings": prev.get("couplings", ["elastic"]),
        "target": "the joint least squares of fit_method.joint with bending and shear + axial as two terms "
                  "(gearmod.compliance.calibration.fit_joint(split=True)), same fit set and rows",
        "fit_rms": {"joint": round(fit["rms"]["joint"], 5), "split": round(fit["rms"]["split"], 5),
                    "what": "rms over the fit set's path points of (model / S_FE - 1), the fit's own residual"},
        "assumption": "the split is an assumption (no source): one factor on all three PE terms leaves a hump of "
                      "the fast/FE ratio in mid-path (up to +4 % over its path ends on profile-shifted gears), "
                      "which raises the unmodified PPTE; separate bending and shear factors remove it (docs/"
                      "theory.md, Calibration: the split beam). Used by the couplings listed; the independent "
                      "slices keep the joint factors and every built-in result",
        "provenance": {"script": "studies/fit_calibration.py --write --split", "commit": _git_commit(),
                       "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")},
    }


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"


NOTE = ("a gear is outside the fit when a 'checked' quantity lies outside [min, max] of the fit set, widened only "
        "where 'extended' records out-of-sample FE evidence for a wider range (gearmod.compliance.calibration."
        "validity). The module is not limited: E q of a plane-strain body is invariant under a uniform scaling, "
        "so every calibrated term is dimensionless.")


def document(old: dict, fit: dict) -> dict:
    """The calibration document rewritten from a full fit (the coefficient values of ``old`` kept)."""
    co = old["coefficients"]
    rows = fit["rows"]

    def span(key):
        v = [r[key] for r in rows]
        return [min(v), max(v)]

    checked = {"teeth": span("z"), "rim_ratio_h_f": span("h_f"), "rim_modules": span("rim_modules"),
               "pressure_angle_deg": span("pressure_angle_deg"),
               "generating_shift_x": span("x_generating_shift"), "poisson_ratio": span("poisson_ratio")}
    # a checked range widened beyond the fit set by recorded out-of-sample evidence (validity.extended,
    # written by its check, e.g. tests/validation/test_calibration_pressure_angle.py --record) is kept
    extended = old.get("validity", {}).get("extended", [])
    for ext in extended:
        lo, hi = checked[ext["quantity"]]
        checked[ext["quantity"]] = [min(lo, ext["range"][0]), max(hi, ext["range"][1])]
    return {
        "schema": cal.SCHEMA,
        "schema_version": cal.SCHEMA_VERSION,
        "description": "FE calibration of gearmod's fast tooth-pair compliance model "
                       "(gearmod/compliance/analytical.py); see gearmod/compliance/data/README.md.",
        "coefficients": {
            "beam_factor": {
                "form": "beta = a0 + a1/h_f", "basis": ["1", "1/h_f"],
                "values": co["beam_factor"]["values"], "decimals": co["beam_factor"]["decimals"],
                "multiplies": "the potential-energy bending, shear and axial compliances q_b, q_s, q_a",
                "fitted": True,
                "target": "joint least squares with the foundation factor (fit_method.joint)",
                "assumption": "the form in 1/h_f is an assumption (no source): the per-gear joint least-squares "
                              "beta (fit_set[].diagnostics.beta_ls) rises from 0.86 to 1.11 as h_f falls from "
                              "4.7 to 1.04; 1/h_f alone explains it to rms 0.019 (a constant: 0.062), adding z, "
                              "x, the dedendum, s_R/m or the root half angle lowers that by at most 0.004"},
            "foundation": {
                "form": "b = max(c0 + c1/h_f + c2/z + c3/(s_R/m), 0)", "basis": ["1", "1/h_f", "1/z", "1/(s_R/m)"],
                "values": co["foundation"]["values"], "decimals": co["foundation"]["decimals"],
                "multiplies": "Sainsot, Velex & Duverger (2004) fillet-foundation compliance q_f",
                "fitted": True,
                "target": "joint least squares with the beam factor (fit_method.joint); fit_set[].targets.b is "
                          "the per-gear factor b of q_f in S_FE = beta(h_f) B + b q_f along the path (a check)",
                "assumption": "the 1/(s_R/m) term (s_R/m = (r_f - r_i)/m, the rim thickness in modules) is an "
                              "assumption (no source): it replaces the earlier thin-rim hinge in 1/h_f, which "
                              "put a 5-module rim of z = 70 (h_f 1.17) among the thin rims"},
            "shared_rim": {
                "form": "rho = max(c0 + c1/h_f^2 + c2/z, 0)", "basis": ["1", "1/h_f^2", "1/z"],
                "values": co["shared_rim"]["values"], "decimals": co["shared_rim"]["decimals"],
                "multiplies": "1/(E L): rim term added to the shared body compliance c_s = c_w + rho/(E L)",
                "fitted": True,
                "target": "per gear: rho = (N - c_w) E, N the FE coupling to the next tooth (mean over the mid "
                          "half of the flank), c_w the annulus torsion"},
        },
        "fit_method": {
            "uncalibrated_model": "gearmod.compliance.analytical.tooth_compliance(g, calibration=None)",
            "path_points": N_PATH,
            "path": "pinion: SAP..tip roll angle of the pair; gear: (LOA - rho_tip1)/r_b .. rho_tip2/r_b",
            "least_squares": "numpy.linalg.lstsq, unweighted, over fit_set",
            "joint": "beam_factor and foundation: one linear least squares of S_FE = beta(h_f) B + b(h_f, z, "
                     "s_R/m) q_f over the path points of every fit_set entry (half 'original': the 19 bore "
                     "variants; half 'fit': the even-indexed spur gears of studies/s14_fe3d_population.py; "
                     "the held-out half never enters), each row divided by S_FE (relative residuals; "
                     "gearmod.compliance.calibration.fit_joint). shared_rim: least squares over the 'original' "
                     "entries (its target does not depend on beta); the population extension adds its rim floor",
            "reproduction": "each refitted coefficient rounded to its 'decimals' equals the shipped value",
        },
        "fe_settings": {"solver": "gearmod.compliance.fe (gmsh mesh, scikit-fem P2, plane strain, bore clamped)",
                        "mesh": fe.FEMeshSettings().key(), "n_roll": fe.N_ROLL, "plane": "strain",
                        "fe_version": fe.FE_VERSION},
        "fit_set_note": "half 'original': reconstructed: the original fit (commit d0d7474) did not record its 19 "
                        "variants; this is the 19-variant subset of the bore-sweep fractions 0.35/0.55/0.75 and "
                        "round bores 30..110 mm that reproduces the six coefficients of that fit and the residuals "
                        "documented then (studies/fit_calibration.py docstring). half 'fit': the 16 fit-half spur "
                        "gears of the population study (issue 17 item 6), added to the joint fit of beta and b "
                        "(2026-12-16)",
        "fit_set": rows,
        "validity": {
            "checked": checked,
            "recorded": {"module_mm": span("module_mm"), "hob_tip_radius_modules": [
                min(r["hob_tip_radius_mm"] / r["module_mm"] for r in rows),
                max(r["hob_tip_radius_mm"] / r["module_mm"] for r in rows)],
                "root_half_angle_deg": span("root_half_angle_deg")},
            "note": NOTE,
            **({"extended": extended} if extended else {}),
        },
        # the population extension (studies/fit_population_extension.py) and the split beam are kept as they are
        **({"population_extension": old["population_extension"]} if "population_extension" in old else {}),
        **({cal.SPLIT_BLOCK: old[cal.SPLIT_BLOCK]} if cal.SPLIT_BLOCK in old else {}),
        "provenance": {"script": "studies/fit_calibration.py", "commit": _git_commit(),
                       "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
                       "coefficients_first_fitted": "commit d0d7474 (2026-12-13)",
                       **{k: v for k, v in old.get("provenance", {}).items() if k == "validity_extended"}},
    }


def with_refitted_values(doc: dict, fit: dict) -> dict:
    """``doc`` with the beam_factor, foundation and shared_rim values replaced by the refit, rounded to their
    decimals (4), the population extension's thin-rim hinge set to 0 (superseded by the 1/(s_R/m) term)."""
    import copy

    new = copy.deepcopy(doc)
    for name in ("beam_factor", "foundation", "shared_rim"):
        co = new["coefficients"].setdefault(name, {})
        co.pop("value", None)
        dec = co.get("decimals") or [4] * len(fit[name])
        if len(dec) != len(fit[name]):
            dec = [4] * len(fit[name])
        co["decimals"] = dec
        co["values"] = [round(v, d) for v, d in zip(fit[name], dec, strict=True)]
    if "population_extension" in new:
        new["population_extension"]["values"]["c_h"] = 0.0
    return new


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="studies/fit_calibration.py", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="FE reference stored in calibration.json (no gmsh)")
    ap.add_argument("--out", type=Path, default=None, help="folder of fit_calibration.json (default: none)")
    ap.add_argument("--write", action="store_true", help="full mode, then rewrite gearmod/compliance/data/"
                                                         "calibration.json (coefficient values kept)")
    ap.add_argument("--refit", action="store_true", help="with --write: store the refitted coefficient values "
                                                         "(rounded to their decimals) instead of keeping them")
    ap.add_argument("--split", action="store_true", help="with --write: (re)write the split_beam block with the "
                                                         "refitted split-beam values (docs/theory.md, Calibration: "
                                                         "the split beam)")
    args = ap.parse_args(argv)
    if args.split and not args.write:
        ap.error("--split needs --write")
    if args.write and args.quick:
        ap.error("--write needs the full mode (FE rebuilt)")
    if args.refit and not args.write:
        ap.error("--refit needs --write")
    doc = cal.read(cal.DATA_FILE)
    fit = run_fit(doc, quick=args.quick)
    if args.refit:
        doc = with_refitted_values(doc, fit)
        fit = run_fit(doc, quick=False)  # residuals of the refitted model (cached FE tables)
    if args.split:
        doc = {**doc, cal.SPLIT_BLOCK: split_block(doc, fit)}
    table, failures = compare(doc, fit)
    print(f"{'coefficient':18s} {'shipped':>10s} {'refit':>12s} {'rel diff':>10s}")
    for t in table:
        print(f"{t['coefficient']:18s} {t['shipped']:>10g} {t['refit']:>12.6g} {t['rel_diff']:>+10.2e}"
              f"{'' if t['reproduced'] else '  NOT REPRODUCED'}")
    rows = fit["rows"]
    print(f"fit residual rms (model / S_FE - 1 over the fit set): joint {fit['rms']['joint']:.4f}, split beam "
          f"{fit['rms']['split']:.4f}")
    if fit["rebuilt_max_rel_diff"] is not None:
        print(f"rebuilt FE reference vs stored: max rel diff {fit['rebuilt_max_rel_diff']:.2e}")
    for half in ("original", "fit"):
        hs = [r for r in rows if r["half"] == half]
        print(f"fit set {half}: {len(hs)} gears; single-tooth fast/FE - 1 max abs "
              f"{max(r['residuals']['single_tooth_fast_over_fe_minus_1']['max_abs'] for r in hs):.4f}, |mean| max "
              f"{max(abs(r['residuals']['single_tooth_fast_over_fe_minus_1']['mean']) for r in hs):.4f}; "
              f"beta_ls {min(r['diagnostics']['beta_ls'] for r in hs):.3f} .. "
              f"{max(r['diagnostics']['beta_ls'] for r in hs):.3f}")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        rep = {"mode": "quick" if args.quick else "full", "coefficients": table, "failures": failures,
               "fit_set": [{k: v for k, v in r.items() if k != "fe_reference"} for r in rows]}
        (args.out / "fit_calibration.json").write_text(json.dumps(rep, indent=1, allow_nan=False) + "\n")
    if failures:
        sys.stderr.write("fit_calibration: the refit does not reproduce the shipped coefficients:\n  "
                         + "\n  ".join(failures) + "\n")
        return 1
    if args.write:
        from gearmod.io import write_json

        write_json(cal.DATA_FILE, document(doc, fit), nonfinite="error")
        print(f"wrote {cal.DATA_FILE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
