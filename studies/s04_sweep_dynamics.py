"""Study 4 — dynamic effect of the sweep's design on tractor28x43 (issue 7 item 4, docs/theory.md#dynamics).

Question: does the heuristic sweep's PPTE optimum (study 3) also vibrate less than the original
reliefs when the pinion speed is swept over 500–22000 rpm (the method's range)?

What it computes: the sweep (study 3's function; quick mode on its coarse grids), then for the
original and the optimised design the dynamic inputs from the contact model (k(t) from 20 samples
per mesh cycle, 7 harmonics — the source marks superharmonics up to ω_n/7 — equivalent mass from the
generated sections, backlash from the geometry), ζ = 0.01, and upward and downward sweeps over
500–22000 rpm (full: 216 speeds, quick: 8), each design on its own ω_n. Per design: the peak
semi-amplitude of x̄ = x/b and where it occurs, the largest dynamic factor, the speeds with contact
loss, the largest response near each superharmonic Ω = 1/i (i = 2..7), and the STE harmonics.

Run: ``python studies/s04_sweep_dynamics.py [--quick] [--out DIR]``

JSON ``s04_sweep_dynamics.json`` keys:
  case, torque_Nm, zeta, samples, n_harmonics, rpm_range, n_points, mode,
  designs: {original, optimised}: {params, ppte_um (converged), ppte_20_um, k0_N_per_m, k_bar,
  omega_n_rad_per_s, resonance_rpm (Ω = 1), static_load_ratio, backlash_half_um, equivalent_mass_kg,
  ste_harmonics_um, peak_semi_amplitude, peak_rpm, peak_Omega, max_dynamic_factor,
  rms_mean (mean over the speeds of the up sweep's RMS of x̄), contact_loss_rpm ([min, max] or null),
  max_backside_fraction, superharmonic_peaks ({"1/i": max semi-amplitude within ±4 % of Ω = 1/i}),
  all_success, not_period_one_rpm {up, down} (speeds whose response is not period-one, e.g. the
  period-2 principal parametric resonance near Ω = 2), sweeps {up, down}: [{rpm, Omega,
  semi_amplitude, dynamic_factor, contact_loss_fraction, backside_fraction, period, success}]},
  peak_ratio (optimised / original peak semi-amplitude), dynamic_factor_ratio, dynamic_factor_excess_ratio
  ((DF_opt − 1)/(DF_orig − 1): the dynamic part of the load), rms_ratio,
  figures, provenance {commit, dirty},
  seconds.
"""

from __future__ import annotations

import time

import numpy as np
from _common import check, out_dir, parser, plt, write_json

NAME = "s04_sweep_dynamics"
ZETA = 0.01
SAMPLES = 20
N_HARMONICS = 7
RPM = (500.0, 22000.0)


def dynamic_models(pair, designs: dict):
    """{label: DynamicModel} of Modifications (or None) at the study settings."""
    from gearmod.dynamics import DynamicModel
    from gearmod.dynamics.inputs import dynamic_inputs

    return {lab: DynamicModel(dynamic_inputs(pair, mods, n_harmonics=N_HARMONICS, samples=SAMPLES, label=lab),
                              zeta=ZETA) for lab, mods in designs.items()}


def sweep_designs(models: dict, n_points: int):
    """Up and down sweeps over the rpm range, each design on its own ω_n: {label: (up, down)}."""
    from gearmod.dynamics import run_sweeps

    rpm = np.linspace(*RPM, n_points)
    ms = list(models.values())
    res = run_sweeps(ms, [m.omega_from_rpm(rpm) for m in ms], ("up", "down"), parallel=True, progress=False)
    return {lab: (res[2 * k], res[2 * k + 1]) for k, lab in enumerate(models)}


def summarize(model, up, down) -> dict:
    """Peak response numbers of one design's sweeps (keys of the module docstring)."""
    pts = list(up.points) + list(down.points)
    ok = [p for p in pts if p.success]
    pk = max(ok, key=lambda p: p.semi_amplitude)
    loss = [p.rpm for p in ok if p.contact_loss_fraction > 0]
    sup = {}
    for i in range(2, 8):
        near = [p.semi_amplitude for p in ok if abs(p.omega * i - 1.0) < 0.04]
        sup[f"1/{i}"] = float(max(near)) if near else None

    def rows(s):
        return [{"rpm": p.rpm, "Omega": p.omega, "semi_amplitude": p.semi_amplitude,
                 "dynamic_factor": p.dynamic_factor, "contact_loss_fraction": p.contact_loss_fraction,
                 "backside_fraction": p.backside_fraction, "period": p.period, "success": p.success}
                for p in s.points]

    return {
        "k0_N_per_m": float(model.inputs.stiffness.mean), "k_bar": model.k_bar,
        "omega_n_rad_per_s": model.omega_n_rad_per_s, "resonance_rpm": float(model.rpm_from_omega(1.0)),
        "static_load_ratio": model.static_load_ratio, "backlash_half_um": model.inputs.backlash_half_m * 1e6,
        "equivalent_mass_kg": model.inputs.equivalent_mass_kg,
        "ste_harmonics_um": np.asarray(model.inputs.ste_harmonics_m) * 1e6,
        "peak_semi_amplitude": pk.semi_amplitude, "peak_rpm": pk.rpm, "peak_Omega": pk.omega,
        "max_dynamic_factor": float(max(p.dynamic_factor for p in ok)),
        "rms_mean": float(np.mean([p.rms for p in up.points if p.success])),
        "contact_loss_rpm": [float(min(loss)), float(max(loss))] if loss else None,
        "max_backside_fraction": float(max(p.backside_fraction for p in ok)),
        "superharmonic_peaks": sup, "all_success": all(p.success for p in pts),
        "not_period_one_rpm": {s.direction: [float(p.rpm) for p in s.points if p.period != 1] for s in (up, down)},
        "sweeps": {"up": rows(up), "down": rows(down)},
    }


def main(argv=None) -> dict:
    args = parser(NAME, __doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    out = out_dir(args, NAME)

    from gearmod.problems import make_problem
    from s01_kahraman_stiffness import provenance
    from s03_tractor_sweep import run_sweep

    from gearmod.dynamics.plots import plot_amplitude_frequency

    problem, res, _, _ = run_sweep(args.quick)
    pair = problem.pair
    x0 = problem.space.baseline_x()
    xb = np.asarray(res.X, dtype=float).reshape(-1)
    p20 = make_problem(pair, "ppte", samples=SAMPLES)
    designs = {"original": problem.to_modifications(x0, "original"),
               "optimised": problem.to_modifications(xb, "sweep optimum")}
    models = dynamic_models(pair, designs)
    n = 8 if args.quick else 216
    sw = sweep_designs(models, n)
    doc_designs = {}
    for lab, x in (("original", x0), ("optimised", xb)):
        d = {"params": problem.params(x),
             "ppte_um": float(problem.metrics(x[None])["ppte_um"][0]),
             "ppte_20_um": float(p20.metrics(x[None])["ppte_um"][0])}
        d.update(summarize(models[lab], *sw[lab]))
        doc_designs[lab] = d
    o, b = doc_designs["original"], doc_designs["optimised"]

    f1 = out / f"{NAME}_af.png"
    plot_amplitude_frequency(f1, list(models.values()), [list(sw[k]) for k in models], x_axis="rpm",
                             n_superharmonics=N_HARMONICS,
                             title=f"tractor28x43, {pair.torque_Nm:.2f} N m, ζ = {ZETA}, k(t) {SAMPLES} samples / "
                                   f"{N_HARMONICS} harmonics: original vs sweep optimum")
    P = plt()
    fig, ax = P.subplots(figsize=(9, 4))
    for k, lab in enumerate(models):
        up, down = sw[lab]
        ax.plot([p.rpm for p in up.points], [p.dynamic_factor for p in up.points], "^-", ms=3, lw=0.8,
                color=f"C{k}", label=f"{lab} up")
        ax.plot([p.rpm for p in down.points], [p.dynamic_factor for p in down.points], "v--", ms=3, lw=0.8,
                mfc="none", color=f"C{k}", label=f"{lab} down")
    ax.set_xlabel("pinion speed [rpm]")
    ax.set_ylabel("dynamic factor max k̄f̄/T̄ [-]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    f2 = out / f"{NAME}_dynamic_factor.png"
    fig.savefig(f2, dpi=130)
    P.close(fig)

    doc = {
        "case": pair.name, "torque_Nm": pair.torque_Nm, "zeta": ZETA, "samples": SAMPLES,
        "n_harmonics": N_HARMONICS, "rpm_range": list(RPM), "n_points": n,
        "mode": "quick" if args.quick else "full", "seed": args.seed,
        "designs": doc_designs,
        "peak_ratio": b["peak_semi_amplitude"] / o["peak_semi_amplitude"],
        "dynamic_factor_ratio": b["max_dynamic_factor"] / o["max_dynamic_factor"],
        "dynamic_factor_excess_ratio": (b["max_dynamic_factor"] - 1.0) / (o["max_dynamic_factor"] - 1.0),
        "rms_ratio": b["rms_mean"] / o["rms_mean"],
        "figures": [f1.name, f2.name], "provenance": provenance(),
        "seconds": time.perf_counter() - t0,
    }
    write_json(out / f"{NAME}.json", doc)

    check(o["all_success"] and b["all_success"], "every sweep point must integrate")
    check(b["ppte_um"] < o["ppte_um"], "the optimised design must beat the original on PPTE")
    # the study's question, with the answer it found and a margin (quick mode, 8 speeds: peak ratio
    # 0.21, dynamic-factor excess ratio 0.26): the PPTE optimum vibrates at most half as much
    check(o["max_dynamic_factor"] > 1.0, "the original's dynamic factor must exceed 1 (a dynamic load at all)")
    check(doc["peak_ratio"] < 0.5, f"peak semi-amplitude ratio {doc['peak_ratio']:.2f}: the PPTE optimum does not "
                                   "halve the vibration")
    check(doc["dynamic_factor_excess_ratio"] < 0.5,
          f"dynamic-factor excess ratio {doc['dynamic_factor_excess_ratio']:.2f}: the PPTE optimum does not halve "
          "the dynamic load")
    for lab, d in doc_designs.items():
        check(np.isfinite(d["peak_semi_amplitude"]) and d["peak_semi_amplitude"] > 0, f"{lab}: finite peak")
        check(d["max_dynamic_factor"] >= 1.0, f"{lab}: the dynamic factor cannot be below 1")
    print(f"{NAME}: PPTE {o['ppte_um']:.3f} → {b['ppte_um']:.3f} µm; "
          f"peak semi-amplitude {o['peak_semi_amplitude']:.3f} "
          f"@ {o['peak_rpm']:.0f} rpm → {b['peak_semi_amplitude']:.3f} @ {b['peak_rpm']:.0f} rpm; max DF "
          f"{o['max_dynamic_factor']:.2f} → {b['max_dynamic_factor']:.2f}; mean RMS ratio {doc['rms_ratio']:.2f}; "
          f"Ω=1 at {o['resonance_rpm']:.0f} / {b['resonance_rpm']:.0f} rpm; {doc['seconds']:.1f} s")
    return doc


if __name__ == "__main__":
    main()
