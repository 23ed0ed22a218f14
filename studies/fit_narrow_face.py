"""Fit the narrow-face factor of the fast model (the plane-strain constraint) to the 3-D FE reference (issue 17 item 6).

Theory: docs/theory.md, section "Narrow faces: the plane-strain constraint"; the factor is
gearmod.compliance.face_coupling.narrow_face_factor,

    q_tooth → (1 + φ₀) q_tooth,   φ₀ = C₀ ((r_a − r_in) / b)^n₀     (each gear, spur or helical, analytical stiffness),

r_in = max(r_i, r_f − 3 m) the radius where the 3-D reference clamps its segment (the lever of the helical axial
factor, face_coupling.axial_lever_m). C₀ and n₀ by least squares of the relative k0 error k0_fast / k0_fe3d − 1 of
the unmodified pair, independent slices, both loads, over the SPUR gears of the FIT HALF of Study 14 only (even
indices, 16 gears; a spur pair has no axial factor, so the fit is of this term alone); the fe3d k0 are the rows of
studies/out/s14_fe3d_population/rows.jsonl (``--rows``). The held-out half's errors are reported, not used. The PPTE
is not fitted. The helical axial factor is fitted after it, with it in place (studies/fit_helical_axial.py).

How: the fast model's k0 of each gear-load is evaluated at three uniform factors φ₀ = 0, 0.03, 0.06
(face_coupling.NARROW_OVERRIDE = (φ₀, 0)) and interpolated quadratically in φ₀; the least squares runs on that
interpolant, and the fitted (C₀, n₀) are then evaluated exactly (the summary's numbers).

Run: ``GEARMOD_CACHE=... PYTHONPATH=. nice -n 10 python studies/fit_narrow_face.py [--write] [--rows FILE]``
(about 1 min; ``--write`` stores the block ``narrow_face`` in gearmod/compliance/data/face_coupling.json, the rest
unchanged).
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from _common import git_commit, write_data_block  # noqa: E402

ROWS = Path(__file__).resolve().parent / "out" / "s14_fe3d_population" / "rows.jsonl"
PHI_SAMPLES = (0.0, 0.03, 0.06)  # uniform φ₀ of the interpolant (the fitted φ₀ lie in 0 … 0.05: inside it)
X0 = (0.02, 1.0)  # start (an assumption; least_squares converges from it)


def spur_rows(path: Path, half: str) -> list[tuple[dict, dict]]:
    """(population entry, row) of the spur gears of ``half`` with a finished row."""
    import s14_fe3d_population as s14

    done = s14._read_rows(path)
    out = []
    for p in s14.population():
        r = done.get(s14.pop_id(p))
        if not p.get("beta_deg") and p["half"] == half and r is not None and "error" not in r:
            out.append((p, r))
    return out


def k0_fast(gears, override) -> np.ndarray:
    """The fast model's unmodified k0 [N/m] (each gear-load) with face_coupling.NARROW_OVERRIDE = ``override``."""
    import s14_fe3d_population as s14

    from gearmod.compliance import face_coupling
    from gearmod.contact import ContactModel, ContactSettings

    face_coupling.NARROW_OVERRIDE = override
    try:
        out = []
        for p, row in gears:
            m = ContactModel(s14.spur_pair(p), ContactSettings(slices=int(row["slices"])))
            for ld in row["loads"]:
                out.append(float(m.evaluate_rows(*m.rows_of(None), ld["torque_Nm"]).k_mean_N_per_m[0]))
        return np.array(out)
    finally:
        face_coupling.NARROW_OVERRIDE = None


def reference(gears) -> np.ndarray:
    return np.array([ld["fe3d_unmod"]["k0_N_per_m"] for _, r in gears for ld in r["loads"]])


def levers(gears) -> np.ndarray:
    """(r_a − r_in)/b per gear-load, the mean of the pinion's and the gear's (the interpolant's abscissa)."""
    import s14_fe3d_population as s14

    from gearmod.compliance import face_coupling
    from gearmod.geometry import pair_geometry

    out = []
    for p, r in gears:
        geo = pair_geometry(s14.spur_pair(p))
        v = np.mean([face_coupling.axial_lever_m(g) / g.gear.face_width_m for g in (geo.pinion, geo.gear_)])
        out += [v] * len(r["loads"])
    return np.array(out)


def _repo_relative(path: Path) -> str:
    """``path`` relative to the repository when inside it (the block records no machine's absolute path)."""
    root = Path(__file__).resolve().parent.parent
    try:
        return str(Path(path).resolve().relative_to(root))
    except ValueError:
        return Path(path).name


def stats(e: np.ndarray) -> dict:
    return {"max_abs_dk0_rel": float(np.abs(e).max()), "rms_dk0_rel": float(np.sqrt(np.mean(e * e))),
            "mean_dk0_rel": float(e.mean())}


def main(argv=None) -> int:
    from scipy.optimize import least_squares

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="store the block narrow_face in face_coupling.json")
    ap.add_argument("--rows", type=Path, default=ROWS,
                    help="Study 14 rows.jsonl with the fe3d k0 (default: %(default)s)")
    args = ap.parse_args(argv)
    fit, held = spur_rows(args.rows, "fit"), spur_rows(args.rows, "held-out")
    if not fit:
        raise SystemExit(f"no spur fit-half rows in {args.rows}")
    samples = np.array([k0_fast(fit, (phi, 0.0)) for phi in PHI_SAMPLES])  # [phi, gear-load]
    coef = np.polyfit(np.array(PHI_SAMPLES), samples, 2)  # per gear-load: k0(φ₀) quadratic
    ref, lev = reference(fit), levers(fit)

    def resid(x):
        phi = x[0] * lev ** x[1]
        k = coef[0] * phi**2 + coef[1] * phi + coef[2]
        return k / ref - 1.0

    sol = least_squares(resid, X0, bounds=([0.0, 0.0], [1.0, 4.0]), xtol=1e-8, ftol=1e-10)
    C0, n0 = (round(float(v), 4) for v in sol.x)
    from gearmod.compliance import face_coupling

    old = face_coupling.data().get("narrow_face") or {}
    old_cn = (old["values"]["C0"], old["values"]["n0"]) if old else (0.0, 1.0)
    summ = {}
    for half, g in (("fit_half", fit), ("held_out_half", held)):
        r = reference(g)
        summ[half] = {"before": stats(k0_fast(g, (0.0, 1.0)) / r - 1.0),
                      "after": stats(k0_fast(g, (C0, n0)) / r - 1.0),
                      "previous_block": {**stats(k0_fast(g, old_cn) / r - 1.0), "C0_n0": list(old_cn)}}
    lev_all = levers(fit + held)
    lo, hi = float(lev_all.min()), float(lev_all.max())
    # the switch (which couplings take it) is a decision, not the fit's
    keep = {k: old[k] for k in ("enabled", "couplings", "why_off") if k in old}
    block = {**keep,
             "form": "q_tooth -> (1 + phi0) q_tooth, phi0 = C0 ((r_a - r_in) / b)^n0, r_in = max(r_i, r_f - 3 m), "
                     "each gear, spur or helical, analytical stiffness (gearmod.compliance.face_coupling."
                     "narrow_face_factor; docs/theory.md)",
             "values": {"C0": C0, "n0": n0},
             "fitted_on": {"what": "k0_fast / k0_fe3d - 1, unmodified, independent slices, both loads (least "
                                   "squares), spur gears of the fit half",
                           "gears": [r["id"] for _, r in fit], "reference": "Study 14 rows, fe3d 9 profile positions",
                           "rows": _repo_relative(args.rows), "date": datetime.date.today().isoformat(),
                           "commit": git_commit()},
             "range": {"b_over_m": [3.0, 20.0], "lever_over_b": [round(lo, 3), round(hi, 3)],
                       "note": "solid discs clamped at r_in (the FE reference); webs and other supports are outside "
                               "the fit"},
             "summary": summ}
    print(json.dumps(block, indent=1))
    if args.write:
        write_data_block(face_coupling.DATA_FILE, "narrow_face", block)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
