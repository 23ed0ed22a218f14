"""Study 1 — mesh stiffness of the validation pair kahraman1997 (issue 7 item 1, docs/theory.md#loaded-contact).

Question: what mesh stiffness k(t) does gearmod give the dynamic model of the validation pair, how
well does the method's 5-harmonic Fourier fit of 20 samples represent it, how does it compare with
ISO 6336-1 method B, and how much does the assumed bore (not given by the source) move it?

What it computes (nominal torque 340 N m, unmodified teeth, analytical compliance, 10 face slices):

- k(θ) = W/STE at the method's 20 samples per mesh cycle, its 5-harmonic Fourier fit (what the
  dynamic model uses), and a dense 256-position k(θ) as the reference curve;
- k0 (mean of the 20 samples), peak-to-peak of the samples, ω_n = sqrt(k0/m_e), the resonance
  pinion speed ω_n/z1, the fit's error at the samples and on the dense grid;
- ISO 6336-1 method B c′ and c_γα times the contact width, beside k0;
- bore sensitivity: k0 and ω_n for bore diameters 30/40/50/60 mm (full mode: every 5 mm from 30 to
  60), with the given mass and inertia held fixed (they are the source's), so only the stiffness moves;
- the finite-element reference (``ContactSettings(stiffness="fe")``) whenever the ``fe`` extra (scikit-fem,
  gmsh) is installed: a failure of it is a failure of the study, and its k0 must agree with the fast
  (FE-calibrated) model within 10 % (measured 0.8 %); without the extra, "FE: not available (...)".

Run: ``python studies/s01_kahraman_stiffness.py [--quick] [--out DIR]``

JSON ``s01_kahraman_stiffness.json`` keys:
  case, torque_Nm, bore_mm (the case's assumption), samples, n_harmonics, mode ("quick"|"full"),
  k0_N_per_m, k_pp_N_per_m (peak-to-peak of the 20 samples), k_pp_over_k0,
  k_harmonics_N_per_m (1..5 of the fit), k_phases_rad,
  fit_max_error_at_samples_rel (max |fit − sample| / k0), fit_max_error_dense_rel (on 256 positions),
  k0_dense_N_per_m, k_pp_dense_N_per_m (dense grid), k0_converged_N_per_m,
  omega_n_rad_per_s, resonance_rpm (pinion speed at Ω = 1), equivalent_mass_kg,
  static_load_ratio (T̄), backlash_half_um (b), ppte_20_um, ppte_converged_um,
  mesh_stiffness_per_width_N_per_mm_um, iso6336 {c_prime_N_per_mm_um, c_gamma_alpha_N_per_mm_um,
  c_prime_N_per_m, c_gamma_alpha_N_per_m (times the contact width)}, k0_over_iso_c_gamma_alpha,
  extended_contact_load_fraction, samples_k_N_per_m (the 20 values), sample_phase_rad,
  bore_sensitivity: list of {bore_mm, k0_N_per_m, k_pp_N_per_m, omega_n_rad_per_s, k0_rel_to_40mm},
  fe: "FE: not available (the fe extra is not installed)" or {k0_N_per_m, k_pp_N_per_m, omega_n_rad_per_s,
  k0_fe_over_fast, k_harmonics_N_per_m},
  figures (file names), provenance {commit, dirty (uncommitted package paths)}, seconds.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from _common import check, out_dir, parser, plt, write_json

NAME = "s01_kahraman_stiffness"
SAMPLES = 20
N_HARMONICS = 5
DENSE = 256


def provenance() -> dict:
    """Which code produced a study's numbers: the git commit and the uncommitted paths of the package.

    The studies run on the working tree (an editable install), which other engineers change at the same
    time; a number is reproducible from ``commit`` only when ``dirty`` is empty.
    """
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]

    def git(*a):
        try:
            return subprocess.run(["git", *a], cwd=root, capture_output=True, text=True, timeout=10).stdout
        except (OSError, subprocess.SubprocessError):
            return ""

    dirty = [ln[3:] for ln in git("status", "--porcelain", "--", "gearmod", "problems", "cython_ext").splitlines()
             if ln[:2] != "??" and ln.strip()]
    return {"commit": git("rev-parse", "HEAD").strip() or None, "dirty": dirty}


def fe_extra_installed() -> bool:
    """True when the optional ``fe`` extra (scikit-fem, gmsh) can be imported."""
    import importlib.util

    return all(importlib.util.find_spec(m) is not None for m in ("skfem", "gmsh"))


def _with_bore(pair, bore_mm: float):
    b = bore_mm / 1000.0
    return dataclasses.replace(pair, pinion=dataclasses.replace(pair.pinion, bore_diameter_m=b),
                               gear=dataclasses.replace(pair.gear, bore_diameter_m=b))


def _stiffness(pair, stiffness: str = "analytical"):
    """(k samples [N/m], Fourier series, dense k [N/m], Analysis of the samples, DynamicInputs)."""
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.dynamics.inputs import dynamic_inputs

    model = ContactModel(pair, ContactSettings(samples=SAMPLES, stiffness=stiffness))
    an = model.analyze(None)
    di = dynamic_inputs(pair, None, n_harmonics=N_HARMONICS, samples=SAMPLES,
                        settings=ContactSettings(stiffness=stiffness), model=model)
    dense = ContactModel(pair, ContactSettings(samples=None, stiffness=stiffness)).analyze(None, n_positions=DENSE)
    return an.k_N_per_m, di.stiffness, dense, an, di


def main(argv=None) -> dict:
    args = parser(NAME, __doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    out = out_dir(args, NAME)

    from gearmod import units as u
    from gearmod.analysis import analyze
    from gearmod.compliance.iso6336 import iso6336_stiffness
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.spec import load_case

    pair = load_case("kahraman1997")
    bore0 = u.m_to_mm(pair.pinion.bore_diameter_m)
    k, series, dense, an, di = _stiffness(pair)
    geo = an.model.geo
    pb = geo.base_pitch_m
    th_s = 2 * math.pi * an.mesh.positions_m / pb
    th_d = 2 * math.pi * dense.mesh.positions_m / pb
    k_dense = dense.k_N_per_m
    k0 = float(series.mean)
    fit_s = series(th_s)
    fit_d = series(th_d)
    err_s = float(np.max(np.abs(fit_s - k)) / k0)
    err_d = float(np.max(np.abs(fit_d - k_dense)) / k0)
    omega_n = di.omega_n_rad_per_s
    res_rpm = u.rad_per_s_to_rpm(omega_n / geo.pinion.z)
    iso = iso6336_stiffness(geo, pair.torque_Nm)
    width_mm = u.m_to_mm(geo.contact_width_m)
    iso_cp = iso["c_prime_N_per_mm_um"] * width_mm * 1e6
    iso_cg = iso["c_gamma_alpha_N_per_mm_um"] * width_mm * 1e6
    conv = analyze(pair, None)

    # bore sensitivity (mass and inertia are the source's, so m_e is fixed: only k moves)
    bores = [30.0, 40.0, 50.0, 60.0] if args.quick else [30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 60.0]
    sens, curves = [], {}
    for bmm in bores:
        p2 = _with_bore(pair, bmm)
        m2 = ContactModel(p2, ContactSettings(samples=SAMPLES))
        a2 = m2.analyze(None)
        k2 = a2.k_N_per_m
        k02 = float(np.mean(k2))
        sens.append({"bore_mm": bmm, "k0_N_per_m": k02, "k_pp_N_per_m": float(k2.max() - k2.min()),
                     "omega_n_rad_per_s": math.sqrt(k02 / m2.geo.equivalent_mass_kg)})
        curves[bmm] = k2
    k40 = next(s["k0_N_per_m"] for s in sens if s["bore_mm"] == 40.0)
    for s in sens:
        s["k0_rel_to_40mm"] = s["k0_N_per_m"] / k40

    # finite-element reference: whenever the optional extra is installed (no exception is swallowed)
    fe_curve = None
    if fe_extra_installed():
        kf, sf, densef, anf, dif = _stiffness(pair, "fe")
        fe = {"k0_N_per_m": float(sf.mean), "k_pp_N_per_m": float(kf.max() - kf.min()),
              "omega_n_rad_per_s": dif.omega_n_rad_per_s, "k0_fe_over_fast": float(sf.mean) / k0,
              "k_harmonics_N_per_m": sf.amplitudes}
        fe_curve = (kf, densef)
    else:
        fe = "FE: not available (the fe extra, scikit-fem and gmsh, is not installed)"

    # ---------------------------------------------------------------- figures
    P = plt()
    fig, (ax, axl) = P.subplots(1, 2, figsize=(12, 4.6), gridspec_kw={"width_ratios": [3, 2]})
    ax.plot(th_d / (2 * math.pi), k_dense / 1e6, "-", color="0.6", lw=1, label=f"dense ({DENSE} positions)")
    ax.plot(th_s / (2 * math.pi), k / 1e6, "o", color="C0", label=f"{SAMPLES} samples (method)")
    ax.plot(th_d / (2 * math.pi), fit_d / 1e6, "-", color="C1", label=f"{N_HARMONICS}-harmonic Fourier fit")
    ax.axhline(k0 / 1e6, color="C1", ls=":", lw=1, label=f"k0 = {k0 / 1e6:.1f} N/µm")
    ax.axhline(iso_cg / 1e6, color="C2", ls="--", lw=1, label=f"ISO 6336 c_γα·b = {iso_cg / 1e6:.1f} N/µm")
    ax.axhline(iso_cp / 1e6, color="C3", ls="--", lw=1, label=f"ISO 6336 c′·b = {iso_cp / 1e6:.1f} N/µm")
    if fe_curve is not None:
        ax.plot(fe_curve[1].mesh.positions_m / pb, fe_curve[1].k_N_per_m / 1e6, "-", color="C4", label="FE")
    ax.set_xlabel("mesh phase θ/2π [-] (0 = a pair enters at the SAP)")
    ax.set_ylabel("mesh stiffness k = W/STE [N/µm]")
    ax.set_title(f"kahraman1997, {pair.torque_Nm:.0f} N m, bore {bore0:.0f} mm (assumed), "
                 f"ω_n = {omega_n:.0f} rad/s", loc="left", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    loads = dense.loads_N / dense.W
    for j in range(loads.shape[1]):
        if np.any(loads[:, j] > 1e-6):
            axl.plot(th_d / (2 * math.pi), loads[:, j], lw=1.2, label=f"slot {j}")
    axl.set_xlabel("mesh phase θ/2π [-]")
    axl.set_ylabel("load share F_j / W [-]")
    axl.set_title(f"load sharing (extended contact carries {100 * conv['extended_contact_load_fraction']:.1f} %)",
                  loc="left", fontsize=9)
    axl.grid(True, alpha=0.3)
    axl.legend(fontsize=7)
    fig.tight_layout()
    f1 = out / f"{NAME}_kt.png"
    fig.savefig(f1, dpi=130)
    P.close(fig)

    fig, (a1, a2) = P.subplots(1, 2, figsize=(11, 4.2))
    for bmm in bores:
        a1.plot(th_s / (2 * math.pi), curves[bmm] / 1e6, "o-", ms=3, lw=1, label=f"bore {bmm:.0f} mm")
    a1.set_xlabel("mesh phase θ/2π [-]")
    a1.set_ylabel("k (20 samples) [N/µm]")
    a1.grid(True, alpha=0.3)
    a1.legend(fontsize=7)
    bb = [s["bore_mm"] for s in sens]
    a2.plot(bb, [s["k0_N_per_m"] / 1e6 for s in sens], "o-", color="C0")
    a2.set_xlabel("assumed bore diameter [mm]")
    a2.set_ylabel("k0 [N/µm]", color="C0")
    a2b = a2.twinx()
    a2b.plot(bb, [s["omega_n_rad_per_s"] for s in sens], "s--", color="C1")
    a2b.set_ylabel("ω_n [rad/s] (m_e fixed: given inertias)", color="C1")
    a2.axvline(bore0, color="0.5", ls=":")
    a2.grid(True, alpha=0.3)
    a2.set_title("bore sensitivity (the source gives no bore)", loc="left", fontsize=9)
    fig.tight_layout()
    f2 = out / f"{NAME}_bore.png"
    fig.savefig(f2, dpi=130)
    P.close(fig)

    doc = {
        "case": pair.name, "torque_Nm": pair.torque_Nm, "bore_mm": bore0, "samples": SAMPLES,
        "n_harmonics": N_HARMONICS, "mode": "quick" if args.quick else "full", "seed": args.seed,
        "k0_N_per_m": k0, "k_pp_N_per_m": float(k.max() - k.min()), "k_pp_over_k0": float((k.max() - k.min()) / k0),
        "k_harmonics_N_per_m": series.amplitudes, "k_phases_rad": series.phases_rad,
        "fit_max_error_at_samples_rel": err_s, "fit_max_error_dense_rel": err_d,
        "k0_dense_N_per_m": float(np.mean(k_dense)), "k_pp_dense_N_per_m": float(k_dense.max() - k_dense.min()),
        "k0_converged_N_per_m": conv["k0_N_per_m"],
        "omega_n_rad_per_s": omega_n, "resonance_rpm": res_rpm, "equivalent_mass_kg": di.equivalent_mass_kg,
        "static_load_ratio": di.static_load_ratio, "backlash_half_um": u.m_to_um(di.backlash_half_m),
        "ppte_20_um": u.m_to_um(float(an.batch.ppte_m[0])), "ppte_converged_um": conv["ppte_um"],
        "mesh_stiffness_per_width_N_per_mm_um": k0 / geo.contact_width_m / 1e9,
        "iso6336": {"c_prime_N_per_mm_um": iso["c_prime_N_per_mm_um"],
                    "c_gamma_alpha_N_per_mm_um": iso["c_gamma_alpha_N_per_mm_um"],
                    "c_prime_N_per_m": iso_cp, "c_gamma_alpha_N_per_m": iso_cg},
        "k0_over_iso_c_gamma_alpha": k0 / iso_cg,
        "extended_contact_load_fraction": conv["extended_contact_load_fraction"],
        "samples_k_N_per_m": k, "sample_phase_rad": th_s,
        "bore_sensitivity": sens, "fe": fe,
        "figures": [f1.name, f2.name], "provenance": provenance(),
        "seconds": time.perf_counter() - t0,
    }
    write_json(out / f"{NAME}.json", doc)

    # ---------------------------------------------------------------- sanity of what it shows
    check(np.all(np.isfinite(k)) and np.all(k > 0), "k(t) must be finite and positive")
    check(0.02 < doc["k_pp_over_k0"] < 1.0, f"k ripple {doc['k_pp_over_k0']:.3f} of k0 is implausible")
    check(err_s < 0.2, f"5-harmonic fit misses the samples by {err_s:.3f} k0")
    check(0.5 < k0 / iso_cg < 2.0, f"k0 / ISO c_γα·b = {k0 / iso_cg:.2f}: not within a factor 2 of ISO 6336")
    ks = [s["k0_N_per_m"] for s in sens]
    check(all(b > a for a, b in zip(ks, ks[1:], strict=False)),
          "k0 must grow with the bore (body clamped at the bore: a larger bore shortens the wind-up path)")
    check(abs(k40 - k0) / k0 < 1e-9, "the 40 mm bore run must reproduce the case's k0")
    check(abs(doc["k0_dense_N_per_m"] - k0) / k0 < 0.05, "20-sample k0 and dense k0 disagree by > 5 %")
    if isinstance(fe, dict):
        # the fast model's body term is calibrated against this FE reference: they must agree
        # (measured k0_FE / k0_fast = 1.008); 10 % is the study's tolerance, not the calibration's
        check(0.9 < fe["k0_fe_over_fast"] < 1.1, f"FE k0 / fast k0 = {fe['k0_fe_over_fast']:.3f}: not within 10 %")
    print(f"{NAME}: k0 = {k0 / 1e6:.1f} N/µm, k_pp = {doc['k_pp_N_per_m'] / 1e6:.1f} N/µm "
          f"({100 * doc['k_pp_over_k0']:.0f} %), ω_n = {omega_n:.0f} rad/s ({res_rpm:.0f} rpm at Ω=1), "
          f"ISO c_γα·b = {iso_cg / 1e6:.1f} N/µm; bore 30→60 mm: k0 ×{ks[-1] / ks[0]:.2f}; "
          f"{fe if isinstance(fe, str) else 'FE k0 = %.1f N/µm' % (fe['k0_N_per_m'] / 1e6)}; "
          f"{doc['seconds']:.1f} s")
    return doc


if __name__ == "__main__":
    main()
