"""Study 2 — dynamic validation: amplitude–frequency diagram of kahraman1997 (issue 7 item 2, docs/theory.md#dynamics).

Question: does gearmod's one-degree-of-freedom model with backlash, fed with the contact model's own
k(t) (20 samples, 5 harmonics, as the method), show the behaviour of Kahraman & Blankenship's
oscillator at the nominal torque 340 N m and ζ = 0.01: loss of contact near Ω ≈ 1, a softening jump
and hysteresis between the upward and downward sweeps, superharmonic resonance near Ω = 1/2, and
period-one branches that fold where the sweeps jump?

What it computes: upward and downward sweeps (each point from the previous end state, transients
discarded, settled by stroboscopic period detection) over Ω = 0.5–1.3 (full: 161 points; quick:
0.85–1.15, 13 points), the steady semi-amplitude of x̄ = x/b, contact-loss and back-side fractions and
dynamic factor; pseudo-arclength continuation of the period-one orbits with Floquet stability and
folds over the same range; the coexisting attractors at Ω = 0.8 (steady states from displaced
starts); the linear check of docs/theory.md#dynamics at the top of the range (harmonic 1 of the response vs
T̄ k̄_1 / sqrt((1 − Ω²)² + (2ζΩ)²)).

Run: ``python studies/s02_kahraman_dynamics.py [--quick] [--out DIR]``

JSON ``s02_kahraman_dynamics.json`` keys:
  case, torque_Nm, zeta, samples, n_harmonics, mode, omega_range, n_points,
  omega_n_rad_per_s, resonance_rpm, static_load_ratio (T̄), sigma_bar, k_bar (k̄_1..5),
  sweeps: {up, down}: lists of points {Omega, rpm, semi_amplitude, rms, contact_loss_fraction,
  backside_fraction, dynamic_factor, period, success},
  jump_up_Omega (upward sweep: Ω after the largest upward amplitude jump between Ω = 0.8 and 1.2, the
  primary resonance), jump_up_size, not_period_one_Omega {up, down} (speeds whose steady response is not
  period-one: period-2 subharmonic windows or unsettled points),
  jump_down_Omega (downward sweep: Ω after its largest downward jump; null when the downward sweep
  stays on the contact-loss branch to the end of the range), jump_down_size,
  hysteresis_Omega (range of Ω where down − up > 0.05), contact_loss_Omega_up / _down (range of Ω with
  contact loss), max_semi_amplitude, max_dynamic_factor, max_backside_fraction,
  superharmonic_half (largest up-sweep amplitude for Ω < 0.6, full mode only),
  linear_check {Omega, harmonic1, predicted, rel_error},
  coexisting_attractors_Omega_0_8: [{x0, semi_amplitude, mean, period, contact_loss_fraction,
  backside_fraction, success}] steady states at Ω = 0.8 from the static state and from x̄0 = −5, 8,
  5 (at rest): no contact loss, single-sided and double-sided (back-side impact) attractors coexist,
  continuation: {seconds, branches: [{n_orbits, Omega_min, Omega_max, success, message, n_unstable,
  orbits: [{Omega, semi_amplitude, stable, contact_loss_fraction}] in arclength order}],
  folds: [{Omega, semi_amplitude}]}, figures, provenance
  {commit, dirty}, seconds.
"""

from __future__ import annotations

import math
import time

import numpy as np
from _common import check, out_dir, parser, plt, write_json

NAME = "s02_kahraman_dynamics"
ZETA = 0.01
SAMPLES = 20
N_HARMONICS = 5


def _range(omega, mask):
    om = np.asarray(omega)[np.asarray(mask, dtype=bool)]
    return [float(om.min()), float(om.max())] if om.size else None


def main(argv=None) -> dict:
    args = parser(NAME, __doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    out = out_dir(args, NAME)

    from s01_kahraman_stiffness import provenance

    from gearmod import units as u
    from gearmod.dynamics import (
        ContinuationSettings,
        DynamicModel,
        continuation,
        omega_grid,
        run_sweeps,
        steady_state,
    )
    from gearmod.dynamics.inputs import dynamic_inputs
    from gearmod.dynamics.plots import amplitude_frequency_figure
    from gearmod.spec import load_case

    pair = load_case("kahraman1997")
    inputs = dynamic_inputs(pair, None, n_harmonics=N_HARMONICS, samples=SAMPLES, label="kahraman1997")
    model = DynamicModel(inputs, zeta=ZETA)
    lo, hi, n = (0.85, 1.15, 13) if args.quick else (0.5, 1.3, 161)
    omegas = omega_grid(lo, hi, n)
    up, down = run_sweeps([model], omegas, ("up", "down"), parallel=True, progress=False)
    t_sweep = time.perf_counter() - t0
    # continuation: looser than the defaults (rtol 1e-9, h_min 1e-4) — the branches stop at the grazing
    # points where contact loss begins either way (the tanh dead zone with σ̄ = σ b ≈ 7e3 is nearly
    # non-smooth there); these settings reach them in a fraction of the time
    cs = ContinuationSettings(max_steps=150 if args.quick else 600, newton_tol=1e-7, rtol=1e-9, atol=1e-11,
                              samples_per_period=64, h_min=1e-4)
    cont = continuation(model, lo, hi, cs)
    # coexisting attractors at Ω = 0.8 (below the jump): the sweeps sit on the no-contact-loss orbit; start
    # from displaced states to find the single-sided (contact-loss) and double-sided (back-side impact) ones
    coexist = []
    for x0 in (None, -5.0, 8.0, 5.0):
        p = steady_state(model, 0.8, None if x0 is None else (x0, 0.0))
        coexist.append({"x0": model.static_deflection if x0 is None else x0, "semi_amplitude": p.semi_amplitude,
                        "mean": p.mean, "period": p.period, "contact_loss_fraction": p.contact_loss_fraction,
                        "backside_fraction": p.backside_fraction, "success": p.success})

    # ---------------------------------------------------------------- numbers
    w = up.omega
    a_up = up.semi_amplitude
    wd = down.omega[::-1]
    a_dn = down.semi_amplitude[::-1]
    loss_up = np.array([p.contact_loss_fraction for p in up.points])
    loss_dn = np.array([p.contact_loss_fraction for p in down.points])[::-1]
    # the primary-resonance jump: the largest upward step of the up sweep between Ω = 0.8 and 1.2 (elsewhere
    # subharmonic/superharmonic windows, e.g. the period-2 tongue near Ω = 2/3, can jump too)
    d_up = np.where((w[:-1] >= 0.8) & (w[1:] <= 1.2), np.diff(a_up), -np.inf)
    iu = int(np.argmax(d_up))
    d_dn = np.diff(a_dn)  # ascending Ω: a downward sweep's drop is a large positive step here
    idn = int(np.argmax(d_dn))
    not_p1 = {s.direction: [float(p.omega) for p in s.points if p.period != 1] for s in (up, down)}
    hyst = (a_dn - a_up) > 0.05
    pts = list(up.points) + list(down.points)
    top = up.points[-1]
    kb1 = float(model.k_bar[0])
    pred = model.static_load_ratio * kb1 / math.hypot(1 - top.omega**2, 2 * ZETA * top.omega)
    h1 = float(top.harmonics[0])
    branches = []
    for b in cont.branches:
        ok = np.array([o.success for o in b.orbits], dtype=bool)
        branches.append({"n_orbits": len(b.orbits), "Omega_min": float(b.omega[ok].min()) if ok.any() else None,
                         "Omega_max": float(b.omega[ok].max()) if ok.any() else None, "success": bool(b.success),
                         "message": b.message, "n_unstable": int(np.sum(~b.stable[ok])),
                         "orbits": [{"Omega": o.omega, "semi_amplitude": o.semi_amplitude, "stable": o.stable,
                                     "contact_loss_fraction": o.contact_loss_fraction}
                                    for o in b.orbits if o.success]})
    folds = [{"Omega": f.omega, "semi_amplitude": f.semi_amplitude} for f in cont.folds]

    def pdict(p):
        return {"Omega": p.omega, "rpm": p.rpm, "semi_amplitude": p.semi_amplitude, "rms": p.rms,
                "contact_loss_fraction": p.contact_loss_fraction, "backside_fraction": p.backside_fraction,
                "dynamic_factor": p.dynamic_factor, "period": p.period, "success": p.success}

    # ---------------------------------------------------------------- figures
    P = plt()
    title = (f"kahraman1997, {pair.torque_Nm:.0f} N m, ζ = {ZETA}, k(t) from {SAMPLES} samples, "
             f"{N_HARMONICS} harmonics, ω_n = {model.omega_n_rad_per_s:.0f} rad/s")
    fig = amplitude_frequency_figure([model], [[up, down]], [cont], x_axis="Omega", n_superharmonics=3, title=title)
    f1 = out / f"{NAME}_af.png"
    fig.savefig(f1, dpi=130)
    fig.axes[0].set_ylim(0, 1.1 * max(p.semi_amplitude for p in list(up.points) + list(down.points)))
    f1z = out / f"{NAME}_af_zoom.png"  # the sweeps' range (the continuation also finds large double-sided orbits)
    fig.savefig(f1z, dpi=130)
    P.close(fig)
    fig, (ax1, ax2) = P.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax1.plot(w, loss_up, "^-", ms=3, lw=0.8, label="contact lost, up")
    ax1.plot(wd, loss_dn, "v-", ms=3, lw=0.8, mfc="none", label="contact lost, down")
    ax1.plot(w, [p.backside_fraction for p in up.points], "k:", lw=1, label="back-side contact, up")
    ax1.plot(wd, [p.backside_fraction for p in down.points][::-1], "k--", lw=1, label="back-side contact, down")
    ax1.set_ylabel("time fraction [-]")
    ax1.grid(True, alpha=0.3)
    ax1.legend(fontsize=7)
    ax2.plot(w, [p.dynamic_factor for p in up.points], "^-", ms=3, lw=0.8, label="up")
    ax2.plot(wd, [p.dynamic_factor for p in down.points][::-1], "v-", ms=3, lw=0.8, mfc="none", label="down")
    ax2.set_ylabel("dynamic factor max k̄f̄/T̄ [-]")
    ax2.set_xlabel("Ω = ω_m/ω_n [-]")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=7)
    fig.tight_layout()
    f2 = out / f"{NAME}_contact.png"
    fig.savefig(f2, dpi=130)
    P.close(fig)

    doc = {
        "case": pair.name, "torque_Nm": pair.torque_Nm, "zeta": ZETA, "samples": SAMPLES,
        "n_harmonics": N_HARMONICS, "mode": "quick" if args.quick else "full", "seed": args.seed,
        "omega_range": [lo, hi], "n_points": n,
        "omega_n_rad_per_s": model.omega_n_rad_per_s,
        "resonance_rpm": float(model.rpm_from_omega(1.0)),
        "static_load_ratio": model.static_load_ratio, "sigma_bar": model.sigma_bar, "k_bar": model.k_bar,
        "backlash_half_um": u.m_to_um(inputs.backlash_half_m),
        "sweeps": {"up": [pdict(p) for p in up.points], "down": [pdict(p) for p in down.points]},
        "jump_up_Omega": float(w[iu + 1]), "jump_up_size": float(d_up[iu]),
        "jump_down_Omega": float(wd[idn]) if d_dn[idn] > 0.05 else None,
        "jump_down_size": float(d_dn[idn]) if d_dn[idn] > 0.05 else None,
        "hysteresis_Omega": _range(w, hyst), "not_period_one_Omega": not_p1,
        "contact_loss_Omega_up": _range(w, loss_up > 0), "contact_loss_Omega_down": _range(wd, loss_dn > 0),
        "max_semi_amplitude": float(max(p.semi_amplitude for p in pts)),
        "max_dynamic_factor": float(max(p.dynamic_factor for p in pts)),
        "max_backside_fraction": float(max(p.backside_fraction for p in pts)),
        "superharmonic_half": (float(a_up[w < 0.6].max()) if not args.quick else None),
        "linear_check": {"Omega": top.omega, "harmonic1": h1, "predicted": pred, "rel_error": abs(h1 - pred) / pred},
        "continuation": {"seconds": cont.seconds, "branches": branches, "folds": folds},
        "sweep_seconds": t_sweep,
        "coexisting_attractors_Omega_0_8": coexist,
        "figures": [f1.name, f1z.name, f2.name],
        "seconds": time.perf_counter() - t0,
        "provenance": provenance(),
    }
    write_json(out / f"{NAME}.json", doc)

    # ---------------------------------------------------------------- sanity of what it shows
    check(all(p.success for p in pts), "every sweep point must integrate")
    check(np.all(np.isfinite(a_up)) and np.all(np.isfinite(a_dn)), "finite amplitudes")
    near = np.abs(w - 1.0) < 0.06
    check(loss_up[near].max() > 0.1 and loss_dn[near].max() > 0.1, "contact loss expected near Ω ≈ 1")
    check(loss_up[-1] == 0.0 and loss_dn[-1] == 0.0, f"no contact loss expected at Ω = {hi}")
    check(w[iu] < 1.0 and d_up[iu] > 0.05, "softening: the upward sweep jumps up below Ω = 1")
    check(hyst.any() and np.all(w[hyst] < 1.0), "hysteresis (down above up) expected below Ω = 1")
    check(doc["linear_check"]["rel_error"] < 0.25,
          f"linear check at Ω={top.omega:.2f}: harmonic 1 {h1:.4f} vs {pred:.4f}")
    check(len(folds) >= 1, "continuation must find the fold of the jump")
    amps = sorted(c["semi_amplitude"] for c in coexist)
    check(all(c["success"] for c in coexist) and amps[-1] - amps[0] > 0.1,
          "coexisting attractors expected at Ω = 0.8 (below the jump, inside the hysteresis loop)")
    check(max(c["backside_fraction"] for c in coexist) > 0, "the largest attractor at Ω = 0.8 has back-side impacts")
    check(any(abs(f["Omega"] - w[iu]) < 0.05 for f in folds), "a fold must lie at the upward jump")
    print(f"{NAME}: jump up at Ω={doc['jump_up_Omega']:.3f} (+{doc['jump_up_size']:.2f}), down at "
          f"Ω={doc['jump_down_Omega']}; hysteresis {doc['hysteresis_Omega']}; contact loss up "
          f"{doc['contact_loss_Omega_up']} down {doc['contact_loss_Omega_down']}; "
          f"max a={doc['max_semi_amplitude']:.2f} "
          f"DF={doc['max_dynamic_factor']:.2f}; folds {[round(f['Omega'], 3) for f in folds]}; "
          f"{doc['seconds']:.1f} s")
    return doc


if __name__ == "__main__":
    main()
