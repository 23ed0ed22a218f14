"""`--stiffness fe3d` on helical pairs against the fast model: k0 and PPTE of helical28x45 (β = 15°)
and of helical pairs with helical28x45's transverse section at small β, down to the spur pair
(β = 0, the same transverse section): continuity in β (docs/REPRODUCTION.md, 3-D FE: helical pairs).

Command: ``PYTHONPATH=. nice -n 10 python studies/fe3d_helical_pair.py [--quick]`` (cold cache:
about 20 s of FE builds per helical pair, 10 s for the spur pair, on one core; the tables go to
``$GEARMOD_CACHE``). ``--quick``: helical28x45 only, sampled. Writes ``fe3d_helical_pair.json``.

Models: ``fe3d`` (the 3-D tables of gearmod.compliance.fe3d_pair.TABLE_MESH and TABLE_GRID, slices = face
cells = the most the reference depth allows, 8 here), ``analytical`` with independent slices (the
default fast model) and with ``--face-coupling elastic``; all unmodified, nominal torque, aligned.
"""

from __future__ import annotations

import dataclasses
import math
import time

from _common import check, out_dir, parser, write_json

NAME = "fe3d_helical_pair"
BETAS_DEG = (0.0, 0.5, 1.0, 3.0, 15.0)  # 0: the spur pair of the transverse section


def spur_section(pair):
    """The transverse section of helical ``pair`` as a spur pair (the inverse of
    gearmod.helical_variant.helical_variant: m = m_n/cos β, tan α = tan α_n/cos β, s = s_n/cos β,
    ρ = ρ_n/cos²β; x m, diameters, face widths, centre distance kept; the tip round radius made
    explicit, 0.1 m_n, so that it does not follow the module)."""
    cb = math.cos(pair.helix_angle_rad)

    def transverse(g):
        return dataclasses.replace(g, module_m=g.module_m / cb,
                                   pressure_angle_rad=math.atan(math.tan(g.pressure_angle_rad) / cb),
                                   thickness_m=g.thickness_m / cb, hob_tip_radius_m=g.hob_tip_radius_m / cb**2,
                                   tip_round_radius_m=g.tip_round_m)

    return dataclasses.replace(pair, pinion=transverse(pair.pinion), gear=transverse(pair.gear), helix_angle_rad=0.0,
                               name=f"{pair.name}-transverse-spur")


def pairs(quick: bool):
    from gearmod.helical_variant import helical_variant
    from gearmod.spec import load_case

    h = load_case("helical28x45")
    if quick:
        return [(15.0, h)]
    spur = spur_section(h)
    out = []
    for b in BETAS_DEG:
        if b == 0.0:
            out.append((b, spur))
        elif b == 15.0:
            out.append((b, h))
        else:
            out.append((b, helical_variant(spur, math.radians(b), "right", name=f"helical28x45-beta{b:g}")))
    return out


def evaluate(pair, samples):
    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    S = fe3d_pair.max_face_cells(ContactModel(pair).geo)
    row = {}
    models = (("fe3d", dict(stiffness="fe3d")), ("independent", {}), ("elastic", dict(face_coupling="elastic")))
    for label, kw in models:
        t0 = time.perf_counter()
        m = ContactModel(pair, ContactSettings(samples=samples, slices=S, **kw))
        b = m.evaluate_rows(*m.rows_of(None))
        row[label] = {"k0_N_per_m": float(b.k_mean_N_per_m[0]), "ppte_um": float(b.ppte_m[0] * 1e6),
                      "status": int(b.status[0]), "t_s": time.perf_counter() - t0}
    row["slices"] = S
    f = row["fe3d"]
    for label in ("independent", "elastic"):
        r = row[label]
        r["k0_gap_rel"] = r["k0_N_per_m"] / f["k0_N_per_m"] - 1.0
        r["ppte_gap_um"] = r["ppte_um"] - f["ppte_um"]
        r["ppte_gap_rel"] = r["ppte_um"] / f["ppte_um"] - 1.0
    return row


def main(argv=None) -> int:
    args = parser(NAME, __doc__.splitlines()[0]).parse_args(argv)
    out = out_dir(args, NAME)
    doc = {"cases": []}
    for samples in ((16,) if args.quick else (16, None)):
        for beta, pair in pairs(args.quick):
            row = evaluate(pair, samples)
            row.update(beta_deg=beta, case=pair.name, samples=samples if samples else "converged")
            doc["cases"].append(row)
            f, i, e = row["fe3d"], row["independent"], row["elastic"]
            print(f"beta {beta:4g} deg {row['samples']!s:>9}: k0 fe3d {f['k0_N_per_m'] / 1e6:7.2f} N/um "
                  f"(indep {100 * i['k0_gap_rel']:+.2f} %, elastic {100 * e['k0_gap_rel']:+.2f} %); PPTE fe3d "
                  f"{f['ppte_um']:.4f} um (indep {i['ppte_gap_um']:+.4f}, elastic {e['ppte_gap_um']:+.4f} um); "
                  f"fe3d {f['t_s']:.1f} s", flush=True)
            check(f["status"] == 0, f"fe3d status {f['status']} at beta {beta}")
    if not args.quick:
        for samples in (16, "converged"):
            rows = {r["beta_deg"]: r for r in doc["cases"] if r["samples"] == samples}
            spur = rows[0.0]["fe3d"]
            gaps = {b: rows[b]["fe3d"]["k0_N_per_m"] / spur["k0_N_per_m"] - 1.0 for b in rows if b}
            doc[f"k0_vs_spur_rel_{samples}"] = gaps
            check(abs(gaps[0.5]) < abs(gaps[3.0]) + 1e-4, f"continuity in beta: {gaps}")
    write_json(out / f"{NAME}.json", doc)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
