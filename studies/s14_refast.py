"""Re-evaluate the fast model's entries of the Study 14 population rows, reusing the FE entries (issue 17 item 6).

A change of the fast model's calibration (gearmod/compliance/data/calibration.json) moves only the fast
model's entries (``independent_*``, ``elastic_*``) of ``studies/out/s14_fe3d_population/rows.jsonl``; the
3-D reference (``fe3d_*``) and the 2-D FE (``fe_*``) entries do not depend on it. This script recomputes the
fast entries of every spur row (or ``--gears``) with the current calibration and writes the rows, with the
FE entries copied unchanged, to ``--out`` (default ``studies/out/s14_refast/``; a rows.jsonl there is then
read by ``s14_fe3d_population.py --out`` as a finished run, and ``summary`` of that module is printed).

The relieved design is KEPT: the same tip relief and crowning as the row (``relief_um``, δ̄ = W/k0 of the
fast model that wrote the row), so the fe3d and fe relieved entries stay the reference of the same
design. (A fresh ``s14_fe3d_population.py`` run would take δ̄ from the new fast model, hence new designs
and new fe3d relieved entries; the difference in δ̄ is reported per row as ``relief_um_current``.)

Run: ``GEARMOD_CACHE=... PYTHONPATH=. nice -n 10 python studies/s14_refast.py [--rows R] [--out DIR]
[--gears 1,3]`` (the 2-D and 3-D tables are not needed: only the fast model is evaluated; ≈ 1–3 s per gear).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

HERE = Path(__file__).resolve().parent
FAST_MODELS = (("independent", {}), ("elastic", {"face_coupling": "elastic"}))


def refast_row(row: dict) -> dict:
    import s14_fe3d_population as s14

    from gearmod.compliance.calibration import validity_summary
    from gearmod.contact import ContactModel, ContactSettings

    p = s14.population()[row["i"]]
    pair = s14.spur_pair(p)
    models = {name: ContactModel(pair, ContactSettings(slices=row["slices"], **kw)) for name, kw in FAST_MODELS}
    geo = models["independent"].geo
    out = dict(row)
    v = validity_summary(geo, models["independent"].tooth_tables)
    out.update(calibration_in_range=v["validity_status"] == 0, calibration_warnings=v["model_warnings"])
    out.update(s14.extension_range_and_terms(geo.pinion))
    loads = []
    for ld in row["loads"]:
        ld = dict(ld)
        T = ld["torque_Nm"]
        mods = s14.relieved(geo, ld["relief_um"] * 1e-6)
        for name, mdl in models.items():
            for label, mm in (("unmod", None), ("relieved", mods)):
                r = mdl.evaluate_rows(*mdl.rows_of(mm), T)
                if int(r.status[0]) != 0:
                    raise RuntimeError(f"{row['id']} {name} {label}: status {int(r.status[0])}")
                ld[f"{name}_{label}"] = {"k0_N_per_m": float(r.k_mean_N_per_m[0]),
                                         "ppte_um": float(r.ppte_m[0]) * 1e6,
                                         "ste_mean_um": float(r.ste_mean_m[0]) * 1e6}
        ld["relief_um_current"] = ld["W_N"] / ld["independent_unmod"]["k0_N_per_m"] * 1e6
        loads.append(ld)
    out["loads"] = loads
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=Path, default=HERE / "out" / "s14_fe3d_population" / "rows.jsonl")
    ap.add_argument("--out", type=Path, default=HERE / "out" / "s14_refast")
    ap.add_argument("--gears", default=None, help="comma-separated population indices (default: every spur row)")
    args = ap.parse_args(argv)
    import s14_fe3d_population as s14

    rows = [json.loads(line) for line in args.rows.read_text().splitlines() if line.strip()]
    keep = None if args.gears is None else {int(i) for i in args.gears.split(",")}
    new = []
    for r in rows:
        if "error" not in r and not r.get("beta_deg") and (keep is None or r["i"] in keep):
            r = refast_row(r)
        new.append(r)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "rows.jsonl").write_text("".join(json.dumps(r) + "\n" for r in new))
    summ = s14.summary([r for r in new if not r.get("beta_deg")])
    print(json.dumps({h: {k: v for k, v in s.items()} for h, s in summ.items()
                      if h in ("fit", "held-out")}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
