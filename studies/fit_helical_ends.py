"""Fit the elastic face coupling's acute and obtuse face ends of helical teeth to the 3-D FE reference (issue 17
items 4 and 6).

Theory: docs/theory.md#elastic-coupling-along-the-face, *Helical teeth: acute and obtuse face ends*; the model is
gearmod.compliance.face_coupling.face_end_weights: the kernel's first image at a face end weighs ρ = 1 + a tan β at
the tooth's acute end and 1 − o tan β at its obtuse end (the free ends' images plus ρ − 1 times the first one; free
ends: ρ = 1).

The reference: under a load uniform along the face at one profile position (1 N on every face cell), the normal
depth displacement of each face cell of the loaded tooth, from the cached ``--stiffness fe3d`` single-tooth tables
of Study 14's helical gears (pinion and gear, S = 10 cells), each divided by its mid-face cell's (cell S // 2):
the shape of the tooth's response along the face. On a spur tooth both ends are alike, 2–4 % below mid-face; on a
helical tooth the acute end is 9–38 % above the mid-face cell at β = 30°, the obtuse end 3–29 % below (3–15 % and
3–18 % at β = 15°; both gears, interior profile positions), the gear's ends mirrored from the pinion's. The fast
model's shape is the row sums of its coupling matrix (:func:`gearmod.compliance.face_coupling.coupling_matrix` with
the gear's end weights, the kernel at the profile position, lengths ``kernel_module_m``), divided the same way.
a and o by least squares of the shape differences (every interior profile position of the roll grid, every cell,
both gears) over the helical gears of the FIT HALF of Study 14 only; the held-out half's residuals are reported, not
used.

Modes:

- ``--extract`` (needs the 3-D tables in ``$GEARMOD_CACHE``, i.e. Study 14 run there; seconds per gear, no FE
  solve): writes the reference shapes to ``studies/data/s14_helical_end_shapes.json`` (shipped, so the fit runs on
  a fresh machine).
- default: the fit from that file; prints (a, o) and the residuals of both halves; ``--write`` stores the block
  ``helical_face_ends`` in gearmod/compliance/data/face_coupling.json (the rest unchanged; its ``enabled``, false
  since the pair model is not better with it on Study 14's fit half, carried over).
- ``--quick``: the fit and a check that it reproduces the shipped block's values (about 20 s; the unit test
  tests/unit/test_helical_face_ends.py runs the same fit).

Run: ``PYTHONPATH=. python studies/fit_helical_ends.py [--write]`` (about 20 s).
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from _common import git_commit, write_data_block  # noqa: E402

SHAPES = Path(__file__).resolve().parent / "data" / "s14_helical_end_shapes.json"
ROWS = Path(__file__).resolve().parent / "data" / "s14_fe3d_population_rows.jsonl"
X0 = (0.5, 0.3)  # start (an assumption; least_squares converges from it)


def _mid(S: int) -> int:
    return S // 2


def extract(rows_path: Path = ROWS) -> dict:
    """The reference shapes of every helical gear with a row (module docstring), in the model's slice order: the 3-D
    tables of a helical pair are in the segment's frame, cell c(s) = S − 1 − s of model slice s
    (gearmod.compliance.fe3d_pair, Helical pairs), so each table's cells are reversed here."""
    import s14_fe3d_population as s14

    from gearmod.compliance import fe3d_pair
    from gearmod.compliance.face_coupling import profile_fraction
    from gearmod.contact import ContactModel, ContactSettings

    pop = s14.population()
    out = []
    for line in rows_path.read_text().splitlines():
        r = json.loads(line)
        if not r.get("beta_deg") or "error" in r:
            continue
        p = pop[int(r["i"])]
        S = int(r["slices"])
        model = ContactModel(s14.spur_pair(p), ContactSettings(slices=S, stiffness="fe3d"))
        tabs = fe3d_pair.fe3d_tables(model)
        gears = (model.geo.pinion, model.geo.gear_)
        ent = {"id": r["id"], "i": int(r["i"]), "half": r["half"], "beta_deg": float(r["beta_deg"]),
               "b_over_m": float(p["b_over_m"]),
               "slices": S, "hand_sign": int(model.geo.hand_sign), "gears": []}
        for t, g in zip(tabs, gears, strict=True):
            U = np.einsum("ajak->ak", np.asarray(t.self_q))[:, ::-1]  # (profile a, model slice k)
            ent["gears"].append({"profile_fraction": profile_fraction(g, np.asarray(t.roll_rad)).tolist(),
                                 "shape": (U / U[:, _mid(S)][:, None]).tolist(),
                                 "z_edges_m": (np.asarray(t.z_edges_m) - 0.5 * (t.z_edges_m[0] + t.z_edges_m[-1])
                                               ).tolist()})
        out.append(ent)
    return {"what": "Study 14's helical gears: the 3-D single-tooth response along the face under a load uniform "
                    "along it, per profile position of the roll grid (root -> tip), each face cell's normal depth "
                    "displacement over the mid-face cell's (cell S // 2), in the fast model's slice order; pinion "
                    "then gear (studies/fit_helical_ends.py --extract)",
            "rows": str(rows_path.name), "date": datetime.date.today().isoformat(), "gears": out}


def model_shapes(ent: dict, a: float, o: float) -> list[np.ndarray]:
    """The fast model's shapes (profile a, slice k) of one gear entry for end coefficients (a, o)."""
    import s14_fe3d_population as s14

    from gearmod.compliance import face_coupling as fc
    from gearmod.geometry import pair_geometry

    geo = pair_geometry(s14.spur_pair(s14.population()[int(ent["i"])]))
    keep = fc.FACE_ENDS_OVERRIDE
    fc.FACE_ENDS_OVERRIDE = (a, o)
    try:
        out = []
        for which, (g, ge) in enumerate(zip((geo.pinion, geo.gear_), ent["gears"], strict=True)):
            ends = fc.face_end_weights(g, int(ent["hand_sign"]), which)
            z = np.asarray(ge["z_edges_m"], dtype=float)
            L = np.diff(z)
            S = L.size
            rows = []
            for f in ge["profile_fraction"]:
                A = fc.coupling_matrix(z, fc.kernel_module_m(g), f, ends=ends)
                u = A @ L
                rows.append(u / u[_mid(S)])
            out.append(np.array(rows))
        return out
    finally:
        fc.FACE_ENDS_OVERRIDE = keep


def residuals(gears: list[dict], a: float, o: float) -> np.ndarray:
    """Model − reference shapes of ``gears`` (interior profile positions: the roll grid's end rows are the root and
    tip cells, where the 3-D single-tooth table mixes in the fillet and the tip edge), flattened."""
    res = []
    for ent in gears:
        for ge, ms in zip(ent["gears"], model_shapes(ent, a, o), strict=True):
            ref = np.asarray(ge["shape"], dtype=float)
            res.append((ms - ref)[1:-1].ravel())
    return np.concatenate(res)


def stats(e: np.ndarray) -> dict:
    return {"rms": float(np.sqrt(np.mean(e * e))), "max_abs": float(np.abs(e).max())}


def fit(shapes: dict) -> dict:
    from scipy.optimize import least_squares

    fit_g = [g for g in shapes["gears"] if g["half"] == "fit"]
    held = [g for g in shapes["gears"] if g["half"] != "fit"]
    sol = least_squares(lambda x: residuals(fit_g, *x), X0, bounds=([0.0, 0.0], [1.7, 1.7]), xtol=1e-8)
    a, o = (round(float(v), 4) for v in sol.x)
    summ = {half: {"free_ends": stats(residuals(g, 0.0, 0.0)), "fitted": stats(residuals(g, a, o)),
                   "by_beta": {str(int(b)): {"free_ends": stats(residuals([x for x in g if x["beta_deg"] == b], 0, 0)),
                                             "fitted": stats(residuals([x for x in g if x["beta_deg"] == b], a, o))}
                               for b in sorted({x["beta_deg"] for x in g})}}
            for half, g in (("fit_half", fit_g), ("held_out_half", held))}
    return {"a": a, "o": o, "fit_gears": [g["id"] for g in fit_g], "summary": summ}


def block(res: dict, old: dict | None = None) -> dict:
    """The ``helical_face_ends`` block of the fit ``res``; ``enabled`` and ``why_not_enabled`` carried over from the
    previous block ``old`` (whether the pair model uses the ends is Study 14's choice, not the shape fit's)."""
    old = old or {}
    keep = {k: old[k] for k in ("enabled", "why_not_enabled") if k in old}
    form = ("helical pairs, --face-coupling elastic: the kernel's first image at a face end weighs rho = 1 + a "
            "tan(beta) at the tooth's acute end and 1 - o tan(beta) at its obtuse end (the free ends' images plus "
            "rho - 1 times the first one; 1: the free ends of spur teeth); the acute end the one the tooth's axial "
            "load points to: +b/2 of a right-hand pinion (gearmod.compliance.face_coupling.face_end_weights; "
            "docs/theory.md)")
    return {**({"enabled": False} | keep), "form": form,
            "values": {"acute": res["a"], "obtuse": res["o"]},
            "fitted_on": {"what": "the 3-D single-tooth response along the face under a load uniform along it, over "
                                  "its mid-face cell's, interior profile positions, both gears; least squares of a, o "
                                  "(studies/fit_helical_ends.py, data studies/data/s14_helical_end_shapes.json)",
                          "gears": res["fit_gears"], "helix_kernel_length": True,
                          "date": datetime.date.today().isoformat(), "commit": git_commit()},
            "range": {"beta_deg": [15.0, 30.0], "b_over_m": [3.0, 20.0],
                      "note": "the helical gears of Study 14's fit half (solid discs, right-hand pinions); spur pairs "
                              "do not use it"},
            "summary": res["summary"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="studies/fit_helical_ends.py", description=__doc__.split("\n")[0])
    ap.add_argument("--extract", action="store_true", help="write the reference shapes from the cached 3-D tables")
    ap.add_argument("--write", action="store_true", help="store the block helical_face_ends in face_coupling.json")
    ap.add_argument("--quick", action="store_true", help="fit and check the shipped block's values (CI)")
    args = ap.parse_args(argv)
    from gearmod.compliance import face_coupling as fc

    if args.extract:
        doc = extract()
        SHAPES.write_text(json.dumps(doc, indent=None, separators=(",", ":")) + "\n")
        print(f"wrote {len(doc['gears'])} gears to {SHAPES}")
        return 0
    if not SHAPES.is_file():
        raise SystemExit(f"{SHAPES}: no reference shapes (run --extract where Study 14's 3-D tables are cached)")
    res = fit(json.loads(SHAPES.read_text()))
    print(json.dumps(res, indent=1))
    if args.quick:
        shipped = dict(zip(("acute", "obtuse"), fc.fitted_face_end_coefficients(), strict=True))
        got = {"acute": res["a"], "obtuse": res["o"]}
        bad = {k: (shipped.get(k), v) for k, v in got.items()
               if shipped.get(k) is None or not math.isclose(shipped[k], v, abs_tol=2e-4)}
        if bad:
            print(f"FAIL: the fit does not reproduce the shipped helical_face_ends (shipped, fitted): {bad}")
            return 1
        print("ok: the fit reproduces the shipped helical_face_ends")
    if args.write:
        write_data_block(fc.DATA_FILE, "helical_face_ends", block(res, fc.data().get("helical_face_ends")))
        print(f"wrote helical_face_ends to {fc.DATA_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
