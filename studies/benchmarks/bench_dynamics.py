"""Benchmark of the dynamic model (issue 6): a 200-point up+down sweep, the continuation over the same
range, and the same sweep with scipy ``solve_ivp`` as the baseline, in one run.

Inputs: kahraman1997 from the contact analysis (gearmod.dynamics.inputs.dynamic_inputs: k(t) from 20 samples
per mesh cycle, 5 harmonics as the method; m_e from the stated inertias; b from the geometry),
ζ = 0.01, σ = 1e8 1/m (σ̄ = σ·b), Ω = 0.7 … 1.3.

scipy baseline: the same settle-and-record loop (same chunks of periods, settle tolerance, outputs and
tolerances rtol 1e-8 / atol 1e-10) with ``solve_ivp(method="LSODA")`` on ``rhs_phase`` (the same CasADi
right-hand side, evaluated numerically), run on a subset of the sweep's points, each starting from the
CasADi sweep's previous end state (so both integrate the same transients). The scipy time of the full
sweep is extrapolated from the subset by the number of integrated periods, and compared with CasADi
timed serially on the same subset.

Run: ``PYTHONPATH=. python studies/benchmarks/bench_dynamics.py [--points 200] [--subset 10] [--json FILE]``.
Targets: sweep ≤ 20 s, continuation ≤ 10 s, CasADi ≥ 10× scipy. Wall times depend on the machine;
nothing here is a test.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

import numpy as np
from scipy.integrate import solve_ivp

from gearmod.dynamics.inputs import DynamicInputs
from gearmod.dynamics.model import DynamicModel
from gearmod.dynamics.orbits import continuation
from gearmod.dynamics.sweep import SweepSettings, detect_period, omega_grid, run_sweeps, steady_state


def kahraman_like() -> DynamicInputs:
    """kahraman1997's DynamicInputs from the contact analysis (20 samples, 5 harmonics)."""
    from gearmod.dynamics.inputs import dynamic_inputs

    return dynamic_inputs("kahraman1997", n_harmonics=5, samples=20)


def scipy_steady_state(model: DynamicModel, omega: float, z0, s: SweepSettings) -> tuple[float, int]:
    """The loop of :func:`gearmod.dynamics.sweep.steady_state` with solve_ivp; (semi-amplitude, periods)."""
    M, R = s.samples_per_period, s.record_periods
    z = np.asarray(z0, dtype=float)
    done = 0
    th = 2 * math.pi * np.arange(1, R * M + 1) / M
    while True:
        sol = solve_ivp(lambda t, y: model.rhs_phase(t, y, omega), (0.0, th[-1]), z, method="LSODA",
                        t_eval=th, rtol=s.integrator.rtol, atol=s.integrator.atol)
        done += R
        strobes = np.column_stack([z, sol.y[:, M - 1 :: M]])
        period = detect_period(strobes, s.settle_tol, s.max_detect_period)
        z = sol.y[:, -1].copy()
        if period is not None or done >= s.max_periods:
            return 0.5 * float(np.ptp(sol.y[0])), done


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--subset", type=int, default=10, help="scipy on every N-th point (default 10)")
    ap.add_argument("--json", default=None, help="write the numbers to this JSON file")
    args = ap.parse_args()

    model = DynamicModel(kahraman_like(), zeta=0.01)
    om = omega_grid(0.7, 1.3, args.points)
    s = SweepSettings()
    print(f"cores: {os.cpu_count()}, points per sweep: {args.points}, Omega 0.7..1.3, "
          f"T̄={model.static_load_ratio:.4f}, σ̄={model.sigma_bar:g}")

    t = time.perf_counter()
    up, down = run_sweeps([model], om, ("up", "down"), s, parallel=True, progress=False)
    t_sweep = time.perf_counter() - t
    periods = sum(p.periods_integrated for r in (up, down) for p in r.points)
    print(f"CasADi sweep up+down ({2 * args.points} points, 2 processes): {t_sweep:.2f} s "
          f"({periods} periods integrated)")

    t = time.perf_counter()
    cont = continuation(model, 0.7, 1.3)
    t_cont = time.perf_counter() - t
    n_orb = sum(len(b.orbits) for b in cont.branches)
    print(f"continuation 0.7..1.3: {t_cont:.2f} s ({n_orb} orbits, folds at Omega = "
          f"{[round(f.omega, 4) for f in cont.folds]})")

    # same subset, serial, CasADi vs scipy, from identical start states
    t_ca = t_sp = 0.0
    per_ca = per_sp = 0
    max_dev = 0.0
    for r in (up, down):
        for i in range(1, len(r.points), args.subset):
            z0 = r.points[i - 1].end_state
            w = r.points[i].omega
            t = time.perf_counter()
            pc = steady_state(model, w, z0, s)
            t_ca += time.perf_counter() - t
            per_ca += pc.periods_integrated
            t = time.perf_counter()
            a_sp, n_sp = scipy_steady_state(model, w, z0, s)
            t_sp += time.perf_counter() - t
            per_sp += n_sp
            max_dev = max(max_dev, abs(a_sp - pc.semi_amplitude))
    ratio = (t_sp / per_sp) / (t_ca / per_ca)
    t_sp_full = t_sp / per_sp * periods
    print(f"subset (every {args.subset}th point, serial): CasADi {t_ca:.2f} s / {per_ca} periods, "
          f"scipy LSODA {t_sp:.2f} s / {per_sp} periods; max |Δ semi-amplitude| = {max_dev:.2e}")
    print(f"scipy full sweep (extrapolated by periods, serial): {t_sp_full:.1f} s")
    print(f"speed per integrated period: CasADi/scipy = {ratio:.1f}× faster (target ≥ 10×)")
    print(f"targets: sweep {t_sweep:.2f} s (≤ 20), continuation {t_cont:.2f} s (≤ 10)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"points": args.points, "sweep_s": t_sweep, "continuation_s": t_cont,
                       "periods": periods, "subset_casadi_s": t_ca, "subset_scipy_s": t_sp,
                       "scipy_full_extrapolated_s": t_sp_full, "speedup": ratio,
                       "folds_Omega": [f.omega for f in cont.folds]}, fh, indent=2)


if __name__ == "__main__":
    main()
