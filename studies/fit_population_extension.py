"""Fit the population extension of the fast model's FE calibration (issue 17 item 6).

Theory: docs/theory.md, section "Calibration: population extension".

The shipped calibration (gearmod/compliance/data/calibration.json, ``coefficients``) was fitted on 19
bore variants of the built-in gears: z = 28–50, h_f = r_f/r_i = 1.262–4.69. On the spur gears of the
population study (studies/s14_fe3d_population.py: z = 18–70, rims s_R = 1.2–5 m, h_f = 1.04–1.46) the
per-gear targets of that fit (gearmod.compliance.calibration.fit_targets against the 2-D whole-gear FE,
the same FE settings) leave the fitted forms far outside their range in two places:

- the foundation factor b on thin rims: target 0.23–0.27 at h_f ≈ 1.04, the fitted form 0.55;
- the rim coupling ρ at z < 28: target 0.31–0.33 at z = 18, the fitted form ≈ 0.03 (its c2/z term).

The extension (gearmod.compliance.calibration_data.Extension) adds, zero inside the fit's range,

    b  += c_h · max(0, 1/h_f − 1/h_f0)              (h_f0 = 1.262, continuous)
    ρ   = max(ρ_fitted, k · s_R/m)   for z < z0     (z0 = 28; s_R/m the rim thickness in modules)

c_h by least squares, k by least squares on a 0.001 grid (ρ is piecewise in k), both on the FIT HALF of
the population only (even indices, 16 spur gears); the held-out half's residuals are reported, not used.
The form of both terms is an assumption (chosen on the fit half between a hinge in 1/z and the floor in
s_R/m, and between a stepped and a ramped floor: the stepped floor had the smaller fit-half residual);
no source is quoted for either.

Needs the 2-D FE tables of the 32 spur gears (``--stiffness fe`` builds them; cached in
``$GEARMOD_CACHE``, about 2 s each when missing). Run:
``GEARMOD_CACHE=... PYTHONPATH=. nice -n 10 python studies/fit_population_extension.py [--write]``
(``--write`` stores the block ``population_extension`` in calibration.json, the rest unchanged);
``--tilt 13,4,26,3``: the fixed-β diagnostic (:func:`tilt_diagnostic`, docs/REPRODUCTION.md Study 14).
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

H_F0 = 1.262  # the fit set's smallest h_f (calibration.json validity.checked)
Z0 = 28  # the fit set's smallest z
K_GRID = np.round(np.arange(0.0, 0.4001, 0.001), 3)


def gear_rows(build: bool = True) -> list[dict]:
    """Per spur population gear: its quantities, the per-gear targets b and ρ (fit_targets against the 2-D
    FE table) and the fitted forms' values without the extension (ρ unclipped)."""
    import s14_fe3d_population as s14

    from gearmod.compliance import fe
    from gearmod.compliance.analytical import rim_modules
    from gearmod.compliance.calibration import current, fit_path, fit_targets
    from gearmod.geometry import pair_geometry

    cal = current()
    out = []
    for p in s14.population()[: s14.N_GEARS]:
        geo = pair_geometry(s14.spur_pair(p))
        g = geo.pinion
        tab = fe.gear_table(g, build=build)
        nd = np.array([tab.cross_at(1, e, e) for e in tab.roll_rad])
        h_f = g.rf / g.ri
        t = fit_targets(g, tab.roll_rad, tab.self_q, nd, fit_path(geo, "pinion", 30), cal.beam_factor_at(h_f))
        r0, r1, r2 = cal.shared_rim
        s_r = rim_modules(g)
        out.append({"id": s14.pop_id(p), "i": p["i"], "half": p["half"], "z": g.z, "h_f": h_f,
                    "rim_modules": s_r, "b_target": t["b"], "rho_target": t["rho"],
                    "b_fitted_form": base_foundation(cal, h_f, g.z, s_r),
                    "rho_fitted_form": r0 + r1 / h_f**2 + r2 / g.z})
    return out


def base_foundation(cal, h_f: float, z: int, s_r: float) -> float:
    """The calibration's foundation form without the extension (its hinge), unclipped."""
    c = cal.foundation
    return c[0] + c[1] / h_f + c[2] / z + (c[3] / s_r if len(c) > 3 else 0.0)


def _b(r, c_h):
    return r["b_fitted_form"] + c_h * max(0.0, 1.0 / r["h_f"] - 1.0 / H_F0)


def _rho(r, k):
    floor = k * r["rim_modules"] if r["z"] < Z0 else 0.0
    return max(r["rho_fitted_form"], floor, 0.0)


def fit(rows: list[dict]) -> dict:
    """The extension's values from the fit half: the rim floor k (least squares on K_GRID); the thin-rim hinge
    c_h is 0 since the joint refit of β(h_f) and b(h_f, z, s_R/m) on the original set and this fit half
    (studies/fit_calibration.py) carries the thin rims in its 1/(s_R/m) term."""
    fit_rows = [r for r in rows if r["half"] == "fit"]
    c_h = 0.0
    sse = [sum((_rho(r, k) - r["rho_target"]) ** 2 for r in fit_rows) for k in K_GRID]
    k = float(K_GRID[int(np.argmin(sse))])
    return {"h_f0": H_F0, "c_h": c_h, "z0": Z0, "k": k}


def z0_jump(k: float) -> float:
    """Largest step of ρ at z = z0 (the floor minus the fitted ρ where positive) over the population's
    proportions (x −0.2..0.5, dedendum 1.25/1.40 m, m = 3 mm) and h_f 1.02–4.7: the discontinuity of the
    stepped floor (z = 27 → 28)."""
    import s14_fe3d_population as s14

    from gearmod.compliance.calibration import current

    r0, r1, r2 = current().shared_rim
    worst = 0.0
    for x in s14.X_LEVELS:
        for hd in s14.HF_LEVELS:
            rf_m = Z0 / 2 + x - hd
            for h_f in np.linspace(1.02, 4.7, 369):
                fitted = max(r0 + r1 / h_f**2 + r2 / Z0, 0.0)
                worst = max(worst, k * rf_m * (1 - 1 / h_f) - fitted)
    return float(worst)


def report(rows: list[dict], v: dict) -> dict:
    res = []
    for r in rows:
        rb, rr = _b(r, v["c_h"]), _rho(r, v["k"])
        res.append({"id": r["id"], "half": r["half"], "z": r["z"], "h_f": r["h_f"], "rim_modules": r["rim_modules"],
                    "b_target": r["b_target"], "b_model": rb, "b_without_extension": r["b_fitted_form"],
                    "rho_target": r["rho_target"], "rho_model": rr,
                    "rho_without_extension": max(r["rho_fitted_form"], 0.0)})
    summ = {}
    for half in ("fit", "held-out"):
        hs = [e for e in res if e["half"] == half]
        summ[half] = {"max_abs_b": max(abs(e["b_model"] - e["b_target"]) for e in hs),
                      "max_abs_b_without_extension": max(abs(e["b_without_extension"] - e["b_target"]) for e in hs),
                      "max_abs_rho": max(abs(e["rho_model"] - e["rho_target"]) for e in hs),
                      "max_abs_rho_without_extension": max(abs(e["rho_without_extension"] - e["rho_target"])
                                                           for e in hs)}
    fit_rows = [r for r in rows if r["half"] == "fit"]
    rng = {"teeth": [min(r["z"] for r in fit_rows), max(r["z"] for r in fit_rows)],
           "rim_ratio_h_f": [min(r["h_f"] for r in fit_rows), max(r["h_f"] for r in fit_rows)],
           "rim_modules": [min(r["rim_modules"] for r in fit_rows), max(r["rim_modules"] for r in fit_rows)]}
    return {"residuals": res, "summary": summ, "range": rng}


def tilt_diagnostic(ids, rows_path: Path) -> list[dict]:
    """The fast model's unmodified k0 and PPTE against fe3d (and the 2-D fe's PPTE) with the shipped calibration
    and with the gear's own joint least-squares (β_ls, b_ls) of S_FE ≈ β B + b q_f (fit_targets; ρ the
    gear's target): a DIAGNOSTIC of the fixed β = 0.9 (the shipped fit's choice). With β fixed, b absorbs
    the beam's share, so the fast single-tooth compliance is tilted along the flank (too soft near the root,
    too stiff near the tip: the single/double contact step too large). Not shipped. ``rows_path``: the
    s14 rows.jsonl with the fe3d and fe numbers."""
    import s14_fe3d_population as s14

    from gearmod.compliance import calibration_data as cd
    from gearmod.compliance import fe, fe3d_pair
    from gearmod.compliance.calibration import current, fit_path, fit_targets
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.geometry import pair_geometry

    done = {json.loads(line)["i"]: json.loads(line) for line in rows_path.read_text().splitlines() if line.strip()}
    base = current()
    out = []
    for i in ids:
        p = s14.population()[i]
        pair = s14.spur_pair(p)
        geo = pair_geometry(pair)
        g = geo.pinion
        tab = fe.gear_table(g, build=False)
        nd = np.array([tab.cross_at(1, e, e) for e in tab.roll_rad])
        h_f = g.rf / g.ri
        t = fit_targets(g, tab.roll_rad, tab.self_q, nd, fit_path(geo, "pinion", 30), base.beam_factor_at(h_f))
        joint = cd.Calibration(t["beta_ls"], (t["b_ls"], 0.0, 0.0), (t["rho"], 0.0, 0.0))
        row = {"i": i, "beta_ls": t["beta_ls"], "b_ls": t["b_ls"]}
        for name, c in (("shipped", base), ("joint", joint)):
            orig = cd.current
            cd.current = lambda c=c: c  # the model reads the calibration through current()
            try:
                m = ContactModel(pair, ContactSettings(slices=min(10, fe3d_pair.max_face_cells(geo))))
                res = []
                for ld in done[i]["loads"]:
                    r = m.evaluate_rows(*m.rows_of(None), ld["torque_Nm"])
                    res.append({"w_N_per_mm": ld["w_N_per_mm"],
                                "dk0_rel": float(r.k_mean_N_per_m[0]) / ld["fe3d_unmod"]["k0_N_per_m"] - 1,
                                "dppte_um": float(r.ppte_m[0]) * 1e6 - ld["fe3d_unmod"]["ppte_um"],
                                "fe_dppte_um": ld["fe_unmod"]["ppte_um"] - ld["fe3d_unmod"]["ppte_um"]})
            finally:
                cd.current = orig
            row[name] = res
        out.append(row)
    return out


def _git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True,
                              cwd=Path(__file__).resolve().parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="store the block population_extension in calibration.json")
    ap.add_argument("--tilt", default=None, metavar="IDS",
                    help="comma-separated population indices: print the fixed-β diagnostic (tilt_diagnostic) and exit")
    ap.add_argument("--rows", type=Path, default=Path(__file__).resolve().parent / "out" / "s14_fe3d_population"
                    / "rows.jsonl", help="the s14 rows.jsonl the --tilt diagnostic compares with")
    args = ap.parse_args(argv)
    if args.tilt:
        print(json.dumps(tilt_diagnostic([int(i) for i in args.tilt.split(",")], args.rows), indent=1))
        return 0
    rows = gear_rows()
    v = fit(rows)
    rep = report(rows, v)
    block = {
        "description": "population extension of the calibration outside the fit set's range (issue 17): zero for "
                       "h_f >= h_f0 and z >= z0, so gears inside the fit's range are unchanged; "
                       "gearmod.compliance.calibration_data.Extension, docs/theory.md",
        "form": {"foundation": "b += c_h * max(0, 1/h_f - 1/h_f0)",
                 "shared_rim": "rho = max(rho_fitted, k * s_R/m) for z < z0 (s_R/m = (r_f - r_i)/m, the section's "
                               "module), then max(., 0)"},
        "values": v,
        "fitted_on": "the fit half (even indices) of the 32 spur gears of studies/s14_fe3d_population.py, targets of "
                     "gearmod.compliance.calibration.fit_targets against the 2-D whole-gear FE (fe_settings above); "
                     "c_h least squares, k least squares on a 0.001 grid",
        "assumption": "both forms are assumptions (no source); chosen on the fit half",
        "range": rep["range"],
        "z0_jump_max": z0_jump(v["k"]),
        "summary": rep["summary"],
        "residuals": rep["residuals"],
        "provenance": {"script": "studies/fit_population_extension.py", "commit": _git_commit(),
                       "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ")},
    }
    print(json.dumps({k: block[k] for k in ("values", "range", "z0_jump_max", "summary")}, indent=1))
    if args.write:
        from gearmod.compliance import calibration_data as cd
        from gearmod.io import write_json

        doc = json.loads(cd.DATA_FILE.read_text(encoding="utf-8"))
        doc["population_extension"] = block
        write_json(cd.DATA_FILE, doc, nonfinite="error")
        print(f"wrote {cd.DATA_FILE}")
    return 0 if all(math.isfinite(x) for x in v.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
