"""Benchmark of the dynamic model (issues 6, 13): a 200-point up+down sweep, the continuation over the same
range, and the same steady states with scipy ``solve_ivp`` as the baseline, in one run.

Inputs: kahraman1997 from the contact analysis (gearmod.dynamics.inputs.dynamic_inputs: k(t) from 20 samples
per mesh cycle, 5 harmonics as the method; m_e from the stated inertias; b from the geometry),
ζ = 0.01, σ = 1e8 1/m (σ̄ = σ·b), Ω = 0.7 … 1.3.

Sweep: wall time of ``--sweep-repeats`` runs (median) of ``run_sweeps`` in 2 processes, with the user and
system CPU time of the worker processes (``resource.getrusage(RUSAGE_CHILDREN)``): the system share is
CasADi's per-call timing of the right-hand side (a ``clock()`` system call before and after every
evaluation, docs/theory.md#numerical-integration).

scipy baselines: the same settle-and-record loop (same chunks of periods, settle tolerance, outputs and
tolerances rtol 1e-8 / atol 1e-10) with ``solve_ivp(method="LSODA")``, on two right-hand sides:

* ``numpy``: ``rhs_phase`` (the model's CasADi right-hand side, evaluated numerically with NumPy arrays);
* ``scalar``: :func:`scalar_rhs`, the same law written with plain Python floats and ``math`` (the fair
  baseline: what a careful scipy user would write).

They run on a subset of the sweep's points, each starting from the CasADi sweep's previous end state
(so all integrate the same transients); process CPU time, median of ``--repeats`` passes over the
subset. The ratio is per integrated period (the loops may integrate different numbers of periods).

Run: ``PYTHONPATH=. python studies/benchmarks/bench_dynamics.py [--points 200] [--subset 20] [--repeats 3]
[--json FILE]``. Targets (issue 13): sweep ≤ 5 s on 2 cores, continuation ≤ 1.5 s, CasADi ≥ 10× the
scalar scipy baseline. Times depend on the machine and its load; nothing here is a test.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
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


def scalar_rhs(model: DynamicModel, omega: float):
    """dz/dθ of the 1-DOF model with plain Python floats and ``math``, for the scipy baseline only.

    A second implementation of the law of :mod:`gearmod.dynamics.model` (tanh smoothing):
    dx̄/dθ = v̄/Ω, dv̄/dθ = (T̄ − 2ζ v̄ − k̄(θ) f̄(x̄))/Ω, k̄(θ) = 1 + Σ k̄_i cos(iθ − φ_i),
    f̄(x̄) = ½(x̄−1)(1 + tanh σ̄(x̄−1)) + ½(x̄+1)(1 − tanh σ̄(x̄+1)). It exists to time scipy fairly (no NumPy
    arrays in the hot path); the model itself never uses it (its NumPy right-hand side is the CasADi
    expression). tests/unit/test_dynamics_speed_paths.py checks it against the CasADi right-hand side.
    """
    if model.smoothing != "tanh":
        raise ValueError("scalar_rhs implements the tanh smoothing only")
    om, zeta, tbar, sig = float(omega), float(model.zeta), float(model.static_load_ratio), float(model.sigma_bar)
    terms = tuple((i + 1, float(k), float(ph)) for i, (k, ph) in enumerate(zip(model.k_bar, model.phases_rad,
                                                                                strict=True)))
    cos, tanh = math.cos, math.tanh

    def rhs(theta, y):
        x, v = float(y[0]), float(y[1])
        k = 1.0
        for i, ki, ph in terms:
            k += ki * cos(i * theta - ph)
        f = 0.5 * (x - 1.0) * (1.0 + tanh(sig * (x - 1.0))) + 0.5 * (x + 1.0) * (1.0 - tanh(sig * (x + 1.0)))
        return [v / om, (tbar - 2.0 * zeta * v - k * f) / om]

    return rhs


def scipy_steady_state(model: DynamicModel, omega: float, z0, s: SweepSettings,
                       rhs: str = "numpy") -> tuple[float, int]:
    """The loop of :func:`gearmod.dynamics.sweep.steady_state` with solve_ivp; (semi-amplitude, periods).

    ``rhs``: "numpy" (the model's ``rhs_phase``) or "scalar" (:func:`scalar_rhs`).
    """
    M, R = s.samples_per_period, s.record_periods
    z = np.asarray(z0, dtype=float)
    done = 0
    th = 2 * math.pi * np.arange(1, R * M + 1) / M
    fun = scalar_rhs(model, omega) if rhs == "scalar" else (lambda t, y: model.rhs_phase(t, y, omega))
    while True:
        sol = solve_ivp(fun, (0.0, th[-1]), z, method="LSODA",
                        t_eval=th, rtol=s.integrator.rtol, atol=s.integrator.atol)
        done += R
        strobes = np.column_stack([z, sol.y[:, M - 1 :: M]])
        period = detect_period(strobes, s.settle_tol, s.max_detect_period)
        z = sol.y[:, -1].copy()
        if period is not None or done >= s.max_periods:
            return 0.5 * float(np.ptp(sol.y[0])), done


def _subset_pass(model, starts, s, which):
    """CPU seconds and integrated periods of one pass over the subset with one integrator."""
    t = time.process_time()
    periods, amps = 0, []
    for w, z0 in starts:
        if which == "casadi":
            p = steady_state(model, w, z0, s)
            a, n = p.semi_amplitude, p.periods_integrated
        else:
            a, n = scipy_steady_state(model, w, z0, s, rhs=which)
        periods += n
        amps.append(a)
    return time.process_time() - t, periods, np.array(amps)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--subset", type=int, default=20, help="scipy on every N-th point (default 20)")
    ap.add_argument("--repeats", type=int, default=3, help="passes over the subset (median CPU time)")
    ap.add_argument("--sweep-repeats", type=int, default=1, help="runs of the 2-process sweep (median wall)")
    ap.add_argument("--json", default=None, help="write the numbers to this JSON file")
    args = ap.parse_args()

    model = DynamicModel(kahraman_like(), zeta=0.01)
    om = omega_grid(0.7, 1.3, args.points)
    s = SweepSettings()
    print(f"cores: {os.cpu_count()}, load average {os.getloadavg()[0]:.1f}, points per sweep: {args.points}, "
          f"Omega 0.7..1.3, T̄={model.static_load_ratio:.4f}, σ̄={model.sigma_bar:g}")

    walls = []
    for _ in range(max(1, args.sweep_repeats)):
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        up, down = run_sweeps([model], om, ("up", "down"), s, parallel=True, progress=False)
        walls.append(time.perf_counter() - t)
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t_sweep = statistics.median(walls)
    user, system = r1.ru_utime - r0.ru_utime, r1.ru_stime - r0.ru_stime
    periods = sum(p.periods_integrated for r in (up, down) for p in r.points)
    per_dir = {r.direction: sum(p.periods_integrated for p in r.points) for r in (up, down)}
    print(f"CasADi sweep up+down ({2 * args.points} points, 2 processes): {t_sweep:.2f} s wall (median of "
          f"{len(walls)}); workers' CPU user {user:.2f} s + system {system:.2f} s "
          f"(system share {system / max(user + system, 1e-12):.0%}); periods integrated {periods} "
          f"(up {per_dir['up']}, down {per_dir['down']})")

    t = time.process_time()
    cont = continuation(model, 0.7, 1.3)
    t_cont = time.process_time() - t
    n_orb = sum(len(b.orbits) for b in cont.branches)
    print(f"continuation 0.7..1.3: {t_cont:.2f} s CPU ({n_orb} orbits, folds at Omega = "
          f"{[round(f.omega, 4) for f in cont.folds]})")

    # the same subset, serial, CasADi vs scipy (two right-hand sides), from identical start states
    starts = [(r.points[i].omega, r.points[i - 1].end_state) for r in (up, down)
              for i in range(1, len(r.points), args.subset)]
    runs = {k: [] for k in ("casadi", "numpy", "scalar")}
    for _ in range(max(1, args.repeats)):
        for k in runs:  # interleaved: the load of the machine hits all three alike
            runs[k].append(_subset_pass(model, starts, s, k))
    per_period = {k: statistics.median(c / n for c, n, _ in v) for k, v in runs.items()}
    dev = {k: float(np.nanmax(np.abs(runs[k][0][2] - runs["casadi"][0][2]))) for k in ("numpy", "scalar")}
    for k in ("casadi", "numpy", "scalar"):
        print(f"  {k:6s}: {1e3 * per_period[k]:.3f} ms CPU per integrated period (median of {len(runs[k])} "
              f"passes over {len(starts)} points, {runs[k][0][1]} periods)")
    ratio_np = per_period["numpy"] / per_period["casadi"]
    ratio_sc = per_period["scalar"] / per_period["casadi"]
    print(f"max |Δ semi-amplitude| vs CasADi: numpy rhs {dev['numpy']:.2e}, scalar rhs {dev['scalar']:.2e}")
    print(f"CasADi/scipy per integrated period: {ratio_np:.1f}× vs the NumPy rhs, {ratio_sc:.1f}× vs the "
          f"scalar-math rhs (target ≥ 10× vs scalar)")
    print(f"scipy full sweep (scalar rhs, extrapolated by periods, serial CPU): {per_period['scalar'] * periods:.1f} s")
    print(f"targets: sweep {t_sweep:.2f} s (≤ 5), continuation {t_cont:.2f} s (≤ 1.5)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"points": args.points, "sweep_wall_s": walls, "sweep_user_s": user, "sweep_system_s": system,
                       "continuation_cpu_s": t_cont, "periods": periods, "periods_by_direction": per_dir,
                       "per_period_cpu_s": per_period, "speedup_vs_numpy_rhs": ratio_np,
                       "speedup_vs_scalar_rhs": ratio_sc, "folds_Omega": [f.omega for f in cont.folds]},
                      fh, indent=2)


if __name__ == "__main__":
    main()
