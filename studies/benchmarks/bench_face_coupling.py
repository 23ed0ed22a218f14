"""Cost of the elastic face coupling (``--face-coupling elastic``, the compiled kernel's full-matrix solver
SOLVER_FULL) against its NumPy twin and against the independent slices (the compiled springs solver),
measured in the same run.

Per case (kahraman1997 spur, helical28x45) and evaluation (sampled M = 20, converged): the median over
``--repeats`` runs (default 10) of one ``evaluate_rows`` call on ``--designs`` random designs (default 20;
tip/root reliefs and crowning drawn with a fixed seed), one kernel thread, mesh data built beforehand
(not timed; the build of the elastic mesh data is timed once and reported apart). Printed: the
throughput [designs/s] of the three paths, the ratio elastic (compiled) / independent and the speed-up
of the compiled full-matrix solver over the twin (twin / compiled), and the largest relative difference
of the PPTE between the two (rounding only: the twin is the test oracle). ``--no-twin`` skips the twin
(slow: seconds per call). ``--clock cpu`` times the process's CPU time (``time.process_time``) instead
of the wall clock: on a machine shared with other jobs it is the comparable one (one kernel thread, so
CPU time is the single-core run time).

Run: ``PYTHONPATH=. taskset -c 0 python studies/benchmarks/bench_face_coupling.py [--repeats 10]
[--designs 20] [--json F]``. Wall times depend on the machine and its load; nothing here is a test.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from functools import partial

import numpy as np


def _designs(model, n: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    from gearmod.design_batch import gear_column

    rows, kinds = model.rows_of(None)
    rng = np.random.default_rng(seed)
    geo = model.geo
    out = np.repeat(rows, n, axis=0)
    for gi, g in enumerate((geo.pinion, geo.gear_)):
        lo, hi = g.roll_form_rad, g.roll_tip_rad
        out[:, gear_column(gi, "tip_start_roll_rad")] = rng.uniform(lo + 0.6 * (hi - lo), hi, n)
        out[:, gear_column(gi, "tip_mag_m")] = rng.uniform(0.0, 20e-6, n)
        out[:, gear_column(gi, "crowning_m")] = rng.uniform(0.0, 10e-6, n)
    return np.ascontiguousarray(out), kinds


def _median_time(fn, repeats: int, clock=time.perf_counter) -> float:
    ts = []
    for _ in range(repeats):
        t = clock()
        fn()
        ts.append(clock() - t)
    return statistics.median(ts)


def main(argv=None) -> dict:
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.engine import CONVERGED_COARSE, CONVERGED_FINE

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=10)
    ap.add_argument("--designs", type=int, default=20)
    ap.add_argument("--no-twin", dest="twin", action="store_false", help="skip the NumPy twin (slow)")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="wall clock (time.perf_counter) or the process's CPU time (time.process_time)")
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    clock = time.process_time if a.clock == "cpu" else time.perf_counter
    rows_out = []
    n = a.designs
    for case in ("kahraman1997", "helical28x45"):
        for samples in (20, None):
            ind = ContactModel(case, ContactSettings(samples=samples))
            ela = ContactModel(case, ContactSettings(samples=samples, face_coupling="elastic"))
            rows, kinds = _designs(ind, n)
            ms = (samples,) if samples else (CONVERGED_COARSE, CONVERGED_FINE)
            t = time.perf_counter()
            for M in ms:
                ela.elastic_mesh_data(M)
            t_build = time.perf_counter() - t
            ind.evaluate_rows(rows, kinds, threads=1)  # warm (kernel load, caches)
            ref = ela.evaluate_rows(rows, kinds, threads=1)
            ti = _median_time(partial(ind.evaluate_rows, rows, kinds, threads=1), a.repeats, clock)
            te = _median_time(partial(ela.evaluate_rows, rows, kinds, threads=1), a.repeats, clock)
            r = {"case": case, "evaluation": "converged" if samples is None else f"sampled M={samples}",
                 "designs": n, "independent_s": ti, "elastic_s": te, "ratio": te / ti,
                 "elastic_mesh_build_s": t_build}
            line = (f"{case:14s} {r['evaluation']:14s} designs/s: independent {n / ti:9.0f}  "
                    f"elastic {n / te:8.0f} (x{te / ti:5.1f} the time)")
            if a.twin:
                tw = ela.evaluate_rows(rows, kinds, backend="numpy")
                tt = _median_time(partial(ela.evaluate_rows, rows, kinds, backend="numpy"), a.repeats, clock)
                dp = float(np.max(np.abs(tw.ppte_m - ref.ppte_m) / np.abs(tw.ppte_m)))
                r.update(twin_s=tt, speedup_vs_twin=tt / te, ppte_rel_diff_vs_twin=dp)
                line += f"  twin {n / tt:7.1f} (compiled x{tt / te:5.0f} faster, PPTE rel diff {dp:.1e})"
            rows_out.append(r)
            print(line + f"  [elastic mesh data built in {t_build:.2f} s]", flush=True)
    doc = {"repeats": a.repeats, "clock": a.clock, "rows": rows_out}
    if a.json:
        with open(a.json, "w") as f:
            json.dump(doc, f, indent=1)
    return doc


if __name__ == "__main__":
    main()
