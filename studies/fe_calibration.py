"""Fast analytical compliance vs the finite-element reference (issue 4, docs/theory.md#loaded-contact).

For both built-in cases: single-pair compliance along the path of contact, mean mesh
stiffness, stiffness peak-to-peak and PPTE (unmodified and baseline design), fast model
(gearmod.compliance.analytical through the uncoupled kernel) vs FE (whole-gear plane-strain
tables through the coupled kernel). Writes ``fe_calibration.json``, ``fe_calibration.md``
and figures under ``--out``; the full mode adds the mesh convergence study (three
refinements, gmsh + scikit-fem needed) and a bore sweep: the FE against the UNCALIBRATED
terms (``calibration=None``) next to the shipped fit (studies/fit_calibration.py re-derives the
fit itself). The checks (``checks``: FE values plausible, fast vs FE within ``BANDS``, mesh
converged) end the script with status 1 and their messages when one fails.

    python studies/fe_calibration.py --out studies/out/fe            # full (≈ 2 min)
    python studies/fe_calibration.py --quick --out /tmp/fe_quick     # shipped fixtures only (CI)
    python studies/fe_calibration.py --build-fixtures                # re-bless gearmod/compliance/data/

Assumptions shown with every number: bore diameters as in the case files (kahraman1997:
40 mm, an assumption of the case; docs/theory.md#tooth-compliance: the mean stiffness depends strongly on it),
plane strain, the case's nominal torque, 10 face slices.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from gearmod.compliance import fe
from gearmod.contact import ContactModel, ContactSettings
from gearmod.spec import load_case

CASES = ("kahraman1997", "tractor28x43")
BANDS = {"pair_compliance": 0.05, "ppte": 0.10}  # issue 4 targets: checks() fails beyond these


def single_pair(model: ContactModel, n: int = 41) -> dict:
    """Structural single-pair compliance per unit width along the nominal path [m²/N].

    Fast: q_local1 + q_local2 + c_w1 L + c_w2 L (a single loaded pair sees all of
    Sainsot's foundation). FE: g¹₀(ε₁) + g²₀(ε₂) at the reference depth. Hertz is the same
    Weber term in both models and is left out.
    """
    geo = model.geo
    t1, t2 = model.tooth_tables
    f1, f2 = fe.fe_tables(model)
    rho1 = np.linspace(geo.rho_sap1, geo.rho_tip1, n)
    e1 = rho1 / geo.pinion.rb
    e2 = (geo.loa_length_m - rho1) / geo.gear_.rb
    q_fast = t1.at(e1) + t2.at(e2) + t1.windup_q + t2.windup_q
    q_fe = f1.self_at(e1) + f2.self_at(e2)
    # coupling between neighbouring pairs (slot j, load at j±1) at the same path positions
    pb = geo.base_pitch_m
    e1n = (rho1 - pb) / geo.pinion.rb
    e2n = (geo.loa_length_m - rho1 + pb) / geo.gear_.rb
    c_fe = f1.cross_at(1, e1n, e1) + f2.cross_at(-1, e2n, e2)
    c_fast = np.full_like(rho1, t1.windup_q + t2.windup_q)
    return {"rho1_m": rho1, "q_fast": q_fast, "q_fe": q_fe, "c_fe": c_fe, "c_fast": c_fast}


def cycle(model: ContactModel, mods, n_positions: int) -> dict:
    """STE and secant stiffness over one mesh cycle, and converged objectives, both models."""
    rows, kinds = model.rows_of(mods)
    W = model.load_N()
    fast_det = model.analyze(mods, n_positions=n_positions).detail
    fast = model.evaluate_rows(rows, kinds)
    fe_det = fe.evaluate_positions_fe(model, rows[0], kinds, n_positions=n_positions)
    fe_b = fe.evaluate_batch_fe(model, rows, kinds)
    out = {}
    for name, det, b in (("fast", fast_det, fast), ("fe", fe_det, fe_b)):
        ste = np.asarray(det["ste_m"])
        k = W / ste
        ppte = float(np.asarray(b.ppte_m if hasattr(b, "ppte_m") else b["ppte_m"])[0])
        kmean = float(np.asarray(b.k_mean_N_per_m if hasattr(b, "k_mean_N_per_m") else b["k_mean_N_per_m"])[0])
        ext = float(np.asarray(b.extended_load_fraction if hasattr(b, "extended_load_fraction")
                               else b["extended_load_fraction"])[0])
        out[name] = {"ste_m": ste, "k_N_per_m": k, "loads_N": np.asarray(det["loads_N"]), "ppte_m": ppte,
                     "k_mean_N_per_m": kmean, "k_pp_N_per_m": float(k.max() - k.min()),
                     "extended_load_fraction": ext}
    return out


def convergence(case: str, refines=(1.0, 1.5, 2.0)) -> list[dict]:
    """Mean single-pair compliance along the path for three mesh refinements (gmsh run)."""
    model = ContactModel(case)
    geo = model.geo
    rho1 = np.linspace(geo.rho_sap1, geo.rho_tip1, 21)
    e1, e2 = rho1 / geo.pinion.rb, (geo.loa_length_m - rho1) / geo.gear_.rb
    res = []
    for r in refines:
        st = fe.FEMeshSettings(refine=r)
        t0 = time.perf_counter()
        a = fe.build_gear_table(geo.pinion, st)
        b = a if geo.pinion.gear == geo.gear_.gear else fe.build_gear_table(geo.gear_, st)
        q = a.self_at(e1) + b.self_at(e2)
        c = a.cross_at(1, e1 - geo.base_pitch_m / geo.pinion.rb, e1) + b.cross_at(-1, e2 + geo.base_pitch_m /
                                                                                   geo.gear_.rb, e2)
        res.append({"refine": r, "q_mean": float(q.mean()), "c_mean": float(c.mean()),
                    "n_dofs": a.meta["n_dofs"] + (0 if b is a else b.meta["n_dofs"]),
                    "time_s": time.perf_counter() - t0})
    return res


def structure_check(model: ContactModel, pair) -> dict:
    """Is the fast kernel's structure (local terms + one shared series term) adequate?

    Feed the *uncoupled* kernel the FE values — local = g₀¹ + g₀² − (N¹ + N²), shared
    c_s = N¹ + N² (N the FE neighbour coupling, mean over the mid flank) — and compare
    PPTE and mean stiffness with the fully coupled FE. Small differences mean that fixing
    the sizes of the fast model's terms is enough; no new coupling structure is needed.
    """
    import dataclasses

    from gearmod._ext import load
    from gearmod.contact import CONVERGED_COARSE, CONVERGED_FINE

    f1, f2 = fe.fe_tables(model)
    t1, t2 = model.tooth_tables
    L = model.geo.contact_width_m
    Ls = L / model.settings.n_slices

    def ncoup(t):
        d = np.diag(t.cross_q[t.T + 1])
        return float(d[len(d) // 4: 3 * len(d) // 4].mean())

    N1, N2 = ncoup(f1), ncoup(f2)

    def md(M):
        base = model.mesh_data(M)
        r1 = np.clip(base.roll1, t1.roll_rad[0], t1.roll_rad[-1])
        r2 = np.clip(base.roll2, t2.roll_rad[0], t2.roll_rad[-1])
        A = base.lam0 - (t1.at(r1) + t2.at(r2)) / Ls
        q = f1.self_at(r1) - N1 + f2.self_at(r2) - N2
        return dataclasses.replace(base, lam0=np.ascontiguousarray(q / Ls + A), windup_m_per_N=(N1 + N2) / L)

    out = {"N_pinion_m2_per_N": N1, "N_gear_m2_per_N": N2}
    W = model.load_N()
    for label, mods in (("unmodified", None), ("baseline", pair.baseline)):
        rows, kinds = model.rows_of(mods)
        a = load("lsa_kernel").evaluate_batch(md(CONVERGED_COARSE), md(CONVERGED_FINE), rows, kinds, model.kernel_args,
                                      W, 7, True)
        ref = fe.evaluate_batch_fe(model, rows, kinds)
        out[label] = {"ppte_rel_err": float(a["ppte_m"][0] / ref["ppte_m"][0] - 1),
                      "k_mean_rel_err": float(a["k_mean_N_per_m"][0] / ref["k_mean_N_per_m"][0] - 1)}
    return out


def bore_sweep(case: str) -> list[dict]:
    """FE vs the UNCALIBRATED analytical terms of one gear for several bores (basis of the fit).

    Per gear (gearmod.compliance.calibration.fit_targets, as studies/fit_calibration.py):
    b = least-squares factor of Sainsot's uncalibrated term in S_FE ≈ β B + b q_f along the path
    (B the uncalibrated PE beam terms, β the shipped beam factor β(h_f)), and ρ = (N − c_w) E, the rim
    part of the FE neighbour coupling N beyond the annulus torsion c_w; next to them the shipped
    fit's b(h_f, z, s_R/m) and ρ(h_f, z).
    """
    import dataclasses

    from gearmod.compliance import calibration as cal
    from gearmod.compliance.analytical import rim_modules
    from gearmod.geometry import pair_geometry

    shipped = cal.current()
    pair = load_case(case)
    out = []
    for which in ("pinion", "gear"):
        if which == "gear" and pair.gear == pair.pinion:
            continue
        g0 = getattr(pair, which)
        rf = g0.root_diameter_m / 2
        for frac in (0.35, 0.55, 0.75):
            bd = 2 * frac * rf
            geo = pair_geometry(dataclasses.replace(pair, **{which: dataclasses.replace(g0, bore_diameter_m=bd)}))
            g = geo.pinion if which == "pinion" else geo.gear_
            ft = fe.gear_table(g)
            h_f = g.rf / g.ri
            t = cal.fit_targets(g, ft.roll_rad, ft.self_q, np.diag(ft.cross_q[ft.T + 1]), cal.fit_path(geo, which),
                                shipped.beam_factor_at(h_f))
            s_r = rim_modules(g)
            out.append({"gear": which, "z": g.z, "bore_mm": bd * 1e3, "h_f": h_f,
                        "b_foundation": t["b"], "rho_rim": t["rho"],
                        "b_fit": shipped.foundation_factor(h_f, g.z, s_r), "rho_fit": shipped.rim_term(h_f, g.z, s_r),
                        "N_m2_per_N": t["N_m2_per_N"], "c_w_m2_per_N": t["c_w_m2_per_N"]})
    return out


def checks(report: dict) -> list[str]:
    """Sanity and band checks of a report; the messages of the failed ones (empty: all passed).

    Bands (``BANDS``, the issue-4 targets): single-pair compliance fast vs FE within
    ``pair_compliance`` everywhere along the path, PPTE within ``ppte`` for every design.
    """
    bad = []
    for case, rc in report["cases"].items():
        pc = rc["pair_compliance"]
        if not 1e-12 < pc["fe_mean_m2_per_N"] < 1e-9:
            bad.append(f"{case}: FE single-pair compliance {pc['fe_mean_m2_per_N']:.3e} m²/N outside 1e-12..1e-9")
        if not pc["rel_err_max_abs"] < BANDS["pair_compliance"]:
            bad.append(f"{case}: single-pair compliance fast vs FE {pc['rel_err_max_abs']:.1%} beyond the band "
                       f"{BANDS['pair_compliance']:.0%}")
        for label, d in rc["designs"].items():
            if not (d["k_mean_N_per_m"]["fe"] > 0 and math.isfinite(d["ppte_m"]["fe"])):
                bad.append(f"{case} {label}: FE k_mean {d['k_mean_N_per_m']['fe']} / PPTE {d['ppte_m']['fe']} "
                           "not positive and finite")
            re = d["ppte_m"]["rel_err"]
            if re is None or not abs(re) < BANDS["ppte"]:
                bad.append(f"{case} {label}: PPTE fast vs FE {re if re is None else f'{re:+.1%}'} beyond the band "
                           f"{BANDS['ppte']:.0%}")
        conv = rc.get("convergence", [])
        for cv in conv:
            dq = cv["q_mean"] / conv[-1]["q_mean"] - 1
            if not abs(dq) < 0.02:
                bad.append(f"{case}: mesh refine {cv['refine']} changes the pair compliance by {dq:+.2%} vs the "
                           "finest (mesh not converged, band 2 %)")
    return bad


def _rel(a, b):
    return (a - b) / b


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("studies/out/fe_calibration"))
    ap.add_argument("--quick", action="store_true", help="shipped fixtures only, 64 positions, no gmsh")
    ap.add_argument("--build-fixtures", action="store_true",
                    help="rebuild the shipped coarse-mesh tables in gearmod/compliance/data/ and exit")
    args = ap.parse_args(argv)
    if args.build_fixtures:
        for case in CASES:
            model = ContactModel(case)
            for g in (model.geo.pinion, model.geo.gear_):
                st = fe.FEMeshSettings()
                name = f"fe_{fe.table_key(g, st, fe.N_ROLL, 'strain')}.npz"
                fe.save_table(fe.build_gear_table(g, st), fe.DATA_DIR / name)
                print(case, g.name, name)
        return 0
    args.out.mkdir(parents=True, exist_ok=True)
    n_pos = 64 if args.quick else 256
    report = {"settings": {"plane": "strain", "slices": 10, "positions": n_pos, "mesh": fe.FEMeshSettings().key(),
                           "evaluation": "converged"}, "cases": {}}
    figs = []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for case in CASES:
        pair = load_case(case)
        model = ContactModel(case, ContactSettings())
        # make sure the shipped fixtures are used (quick mode must not run gmsh)
        fe.fe_tables(model, build=not args.quick)
        sp = single_pair(model)
        err = _rel(sp["q_fast"], sp["q_fe"])
        rc = {"bore_diameter_mm": [pair.pinion.bore_diameter_m * 1e3, pair.gear.bore_diameter_m * 1e3],
              "torque_Nm": pair.torque_Nm,
              "pair_compliance": {"fe_mean_m2_per_N": float(sp["q_fe"].mean()),
                                  "fast_mean_m2_per_N": float(sp["q_fast"].mean()),
                                  "rel_err_mean": float(err.mean()), "rel_err_max_abs": float(np.abs(err).max()),
                                  "rel_err_at_ends": [float(err[0]), float(err[-1])]},
              "neighbour_coupling": {"fe_mean_m2_per_N": float(sp["c_fe"].mean()),
                                     "fast_m2_per_N": float(sp["c_fast"][0]),
                                     "ratio_fe_over_fast": float(sp["c_fe"].mean() / sp["c_fast"][0])},
              "designs": {}}
        fig, ax = plt.subplots(1, 2, figsize=(11, 4))
        ax[0].plot(sp["rho1_m"] * 1e3, sp["q_fe"] * 1e9, label="FE self (ref. depth)")
        ax[0].plot(sp["rho1_m"] * 1e3, sp["q_fast"] * 1e9, "--", label="fast: PE + Sainsot")
        ax[0].plot(sp["rho1_m"] * 1e3, sp["c_fe"] * 1e9, label="FE coupling to the next pair")
        ax[0].plot(sp["rho1_m"] * 1e3, sp["c_fast"] * 1e9, "--", label="fast: shared wind-up")
        ax[0].set_xlabel("pinion roll distance [mm]")
        ax[0].set_ylabel("compliance × width [1e-9 m²/N]")
        ax[0].set_title(f"{case}: single pair (bore {rc['bore_diameter_mm'][0]:.0f} mm)")
        ax[0].legend(fontsize=7)
        for label, mods in (("unmodified", None), ("baseline", pair.baseline)):
            if label == "baseline" and np.array_equal(model.rows_of(mods)[0], model.rows_of(None)[0]):
                continue  # the case has no baseline modifications
            cy = cycle(model, mods, n_pos)
            d = {}
            for key in ("k_mean_N_per_m", "k_pp_N_per_m", "ppte_m", "extended_load_fraction"):
                d[key] = {"fast": cy["fast"][key], "fe": cy["fe"][key],
                          "rel_err": _rel(cy["fast"][key], cy["fe"][key]) if cy["fe"][key] else None}
            rc["designs"][label] = d
            s = np.arange(n_pos) / n_pos
            ax[1].plot(s, cy["fe"]["k_N_per_m"] * 1e-6, label=f"FE {label}")
            ax[1].plot(s, cy["fast"]["k_N_per_m"] * 1e-6, "--", label=f"fast {label}")
        ax[1].set_xlabel("mesh position [cycles]")
        ax[1].set_ylabel("secant mesh stiffness [N/µm]")
        ax[1].legend(fontsize=7)
        fig.tight_layout()
        f = args.out / f"fe_calibration_{case}.png"
        fig.savefig(f, dpi=120)
        plt.close(fig)
        figs.append(f.name)
        rc["structure_check"] = structure_check(model, pair)
        if not args.quick:
            rc["convergence"] = convergence(case)
            rc["bore_sweep"] = bore_sweep(case)
        report["cases"][case] = rc
    report["figures"] = figs
    (args.out / "fe_calibration.json").write_text(json.dumps(report, indent=2))
    (args.out / "fe_calibration.md").write_text(markdown(report))
    print(markdown(report))
    failed = checks(report)
    if failed:
        sys.stderr.write("fe_calibration: check failed:\n  " + "\n  ".join(failed) + "\n")
        return 1
    return 0


def markdown(rep: dict) -> str:
    L = ["# Fast model vs FE reference (issue 4)", "",
         f"plane strain, {rep['settings']['slices']} slices, converged evaluation, nominal torque; "
         "bore diameters as in the case files (kahraman1997: 40 mm assumed).", "",
         "| case | quantity | fast | FE | fast/FE − 1 | band |", "|---|---|---|---|---|---|"]
    for case, rc in rep["cases"].items():
        pc = rc["pair_compliance"]
        L.append(f"| {case} | single-pair compliance, path mean [1e-11 m²/N] | {pc['fast_mean_m2_per_N'] * 1e11:.3f} "
                 f"| {pc['fe_mean_m2_per_N'] * 1e11:.3f} | {pc['rel_err_mean']:+.1%} (max {pc['rel_err_max_abs']:.1%}) "
                 f"| {BANDS['pair_compliance']:.0%} |")
        nc = rc["neighbour_coupling"]
        L.append(f"| {case} | coupling to the neighbour pair [1e-11 m²/N] | {nc['fast_m2_per_N'] * 1e11:.3f} "
                 f"| {nc['fe_mean_m2_per_N'] * 1e11:.3f} | {1 / nc['ratio_fe_over_fast'] - 1:+.1%} | – |")
        for label, d in rc["designs"].items():
            for key, unit, scale, band in (("k_mean_N_per_m", "N/µm", 1e-6, "–"), ("k_pp_N_per_m", "N/µm", 1e-6, "–"),
                                           ("ppte_m", "µm", 1e6, f"{BANDS['ppte']:.0%}"),
                                           ("extended_load_fraction", "–", 1, "–")):
                v = d[key]
                re = f"{v['rel_err']:+.1%}" if v["rel_err"] is not None else "–"
                L.append(f"| {case} | {label}: {key} [{unit}] | {v['fast'] * scale:.3f} | {v['fe'] * scale:.3f} | {re} "
                         f"| {band} |")
        sc = rc.get("structure_check")
        if sc:
            for label in ("unmodified", "baseline"):
                L.append(f"| {case} | uncoupled kernel fed the FE local + shared terms, {label}: PPTE / k_mean "
                         f"vs coupled FE | | | {sc[label]['ppte_rel_err']:+.1%} / {sc[label]['k_mean_rel_err']:+.1%} "
                         "| – |")
        for bs in rc.get("bore_sweep", []):
            L.append(f"| {case} | bore sweep {bs['gear']} z={bs['z']} bore {bs['bore_mm']:.0f} mm "
                     f"(h_f {bs['h_f']:.2f}): "
                     f"Sainsot factor b / rim term ρ (uncalibrated terms) | {bs['b_fit']:.3f} / {bs['rho_fit']:.3f} "
                     f"| {bs['b_foundation']:.3f} / {bs['rho_rim']:.3f} | | – |")
        for cv in rc.get("convergence", []):
            L.append(f"| {case} | mesh refine {cv['refine']}: pair compliance [1e-11 m²/N], {cv['n_dofs']} DOF, "
                     f"{cv['time_s']:.1f} s | | {cv['q_mean'] * 1e11:.4f} | "
                     f"{cv['q_mean'] / rc['convergence'][-1]['q_mean'] - 1:+.2%} vs finest | 2 % |")
    return "\n".join(L) + "\n"


if __name__ == "__main__":
    sys.exit(main())
