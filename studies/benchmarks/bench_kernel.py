"""Benchmark: designs/s of the compiled load-sharing kernel and of its NumPy twin.

Targets (issue 3, one core, threads=1): (a) the method's 15 samples with 1 face slice
≥ 200 000 designs/s; (b) the converged evaluation with 10 face slices ≥ 20 000 designs/s;
the kernel ≥ 20× the NumPy twin measured in the same run. Also prints the multi-thread
kernel throughput (OpenMP over designs, all cores).

Designs: seeded random tip/root reliefs (0–40 µm, anywhere on the profile) and crowning
(0–20 µm) on both built-in cases. Mesh data (a once-per-geometry cost) are built before
timing. Per-core figures use the process CPU time of single-threaded runs (time spent
descheduled by other processes does not count; wall-clock figures are in the JSON);
kernel times are the best of ``--repeats`` (the twin, vectorised over the same designs:
best of up to 3), interleaved with the twin's; the ratio is twin CPU time / kernel CPU
time of the same run. The twin gains per design from larger batches (NumPy overhead per
call is amortised), so it is also timed on the first ``--twin-small`` (200) designs, the
batch size of the issue's measurements; the verdict uses the full batch. The
multi-thread figure is wall-clock throughput. Writes
``studies/out/bench_kernel.json``.

Run: ``python studies/benchmarks/bench_kernel.py [--designs N] [--repeats R] [--quick]``
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from functools import partial  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from gearmod import _lsa_twin as twin  # noqa: E402
from gearmod._ext import lsa_kernel as kernel  # noqa: E402
from gearmod.contact import (  # noqa: E402
    CONVERGED_COARSE,
    CONVERGED_FINE,
    N_HARMONICS,
    ContactModel,
    ContactSettings,
)
from gearmod.modifications import design_row  # noqa: E402

CASES = ("tractor28x43", "kahraman1997")
SETTINGS = {"a": ContactSettings(samples=15, slices=1), "b": ContactSettings(slices=10)}
LABELS = {"a": "(a) 15 samples, 1 slice", "b": "(b) converged, 10 slices"}
TARGETS = {"a": 200_000.0, "b": 20_000.0}
RATIO_TARGET = 20.0


def random_rows(model: ContactModel, n: int, seed: int):
    rng = np.random.default_rng(seed)
    geo = model.geo
    ra = geo.roll_angles()
    row0, kinds = design_row(model.pair.baseline, geo)
    rows = np.tile(row0, (n, 1))
    for g, w in ((0, "pinion"), (1, "gear")):
        gg = geo.gear(w)
        rows[:, 6 * g + 0] = rng.uniform(ra[w]["pitch"], ra[w]["tip"], n)
        rows[:, 6 * g + 1] = rng.uniform(0.0, 40e-6, n)
        rows[:, 6 * g + 4] = gg.roll_form_rad
        rows[:, 6 * g + 2] = rng.uniform(gg.roll_form_rad, ra[w]["pitch"], n)
        rows[:, 6 * g + 3] = rng.uniform(0.0, 40e-6, n)
        rows[:, 6 * g + 5] = rng.uniform(0.0, 20e-6, n)
    return np.ascontiguousarray(rows), kinds


def batch_args(model: ContactModel, rows, kinds):
    """The arguments ContactModel.evaluate_rows passes to evaluate_batch (same meshes, nh)."""
    st = model.settings
    if st.samples is None:
        coarse, fine = model.mesh_data(CONVERGED_COARSE), model.mesh_data(CONVERGED_FINE)
    else:
        coarse = fine = model.mesh_data(st.samples)
    nh = (st.samples - 1) // 2 if st.samples is not None and st.samples < 2 * N_HARMONICS + 1 else N_HARMONICS
    return (coarse, fine, rows, np.ascontiguousarray(kinds, dtype=np.int64), model._kernel_args(),
            model._load(None), nh, st.samples is None)


def timed(fn) -> tuple[float, float]:
    """(wall, process CPU) seconds of one call."""
    t, c = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - t, time.process_time() - c


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=2000, help="designs per case and setting (default 2000)")
    ap.add_argument("--repeats", type=int, default=5, help="timing repeats, best taken (default 5)")
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1,
                    help="threads of the multi-thread kernel run (default: all cores)")
    ap.add_argument("--twin-small", type=int, default=200,
                    help="also time the twin on the first N designs (the issue's 200-design runs)")
    ap.add_argument("--quick", action="store_true", help="400 designs, 2 repeats (CI smoke run)")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "out" / "bench_kernel.json")
    a = ap.parse_args(argv)
    n, reps = (400, 2) if a.quick else (a.designs, a.repeats)

    records = []
    print(f"{n} designs per case, best of {reps}; kernel threads=1 (per core) and threads={a.threads}")
    print(f"{'setting':28s} {'case':14s} {'kernel/s':>10s} {'twin/s':>9s} {'ratio':>6s} "
          f"{'twin' + str(min(a.twin_small, n)) + '/s':>10s} {'ratio':>6s} "
          f"{f'kernel {a.threads} thr/s':>16s} {'max rel':>9s}")
    for key, st in SETTINGS.items():
        for case in CASES:
            m = ContactModel(case, st)
            rows, kinds = random_rows(m, n, seed=2026)
            args = batch_args(m, rows, kinds)
            kernel.evaluate_batch(*args[:2], rows[:4], *args[3:])  # warm up (page in meshes)
            # interleaved (kernel, twin, kernel multi-thread) so a load burst hits all alike;
            # per-core figures from process CPU time (single-threaded runs), multi-thread wall
            ns = min(a.twin_small, n)
            small = args[:2] + (rows[:ns],) + args[3:]
            tk = tt = tm = wk = ts = float("inf")
            for rep in range(reps):
                w_, c_ = timed(partial(kernel.evaluate_batch, *args, threads=1))
                tk, wk = min(tk, c_), min(wk, w_)
                if rep < max(1, min(reps, 3)):
                    tt = min(tt, timed(partial(twin.evaluate_batch, *args))[1])
                    ts = min(ts, timed(partial(twin.evaluate_batch, *small))[1])
                tm = min(tm, timed(partial(kernel.evaluate_batch, *args, threads=a.threads))[0])
            rk = kernel.evaluate_batch(*args, threads=1)
            rt = twin.evaluate_batch(*args)
            rel = max(float(np.max(np.abs(rk[k] - rt[k]) / np.maximum(np.abs(rt[k]), 1e-300)))
                      for k in ("ppte_m", "ste_mean_m", "k_mean_N_per_m", "max_pressure_Pa"))
            rec = {"setting": key, "label": LABELS[key], "case": case, "designs": n,
                   "kernel_designs_per_s": n / tk, "kernel_designs_per_s_wall": n / wk,
                   "twin_designs_per_s": n / tt, "ratio": tt / tk,
                   "twin_small_designs": ns, "twin_small_designs_per_s": ns / ts,
                   "ratio_small": (ts / ns) / (tk / n),
                   "threads": a.threads, "kernel_mt_designs_per_s": n / tm, "max_rel_diff": rel,
                   "target_designs_per_s": TARGETS[key]}
            records.append(rec)
            print(f"{LABELS[key]:28s} {case:14s} {n / tk:10.0f} {n / tt:9.0f} {tt / tk:6.1f} "
                  f"{ns / ts:10.0f} {rec['ratio_small']:6.1f} {n / tm:16.0f} {rel:9.1e}")
    print()
    ok = True
    for key in SETTINGS:
        rs = [r for r in records if r["setting"] == key]
        worst = min(r["kernel_designs_per_s"] for r in rs)
        ratio = min(r["ratio"] for r in rs)
        ratio_s = min(r["ratio_small"] for r in rs)
        good = worst >= TARGETS[key] and ratio >= RATIO_TARGET
        ok &= good
        print(f"{LABELS[key]}: slowest case {worst:.0f} designs/s per core (target {TARGETS[key]:.0f}); "
              f"smallest ratio {ratio:.1f}x vs the twin on all {n} designs, {ratio_s:.1f}x vs the twin on "
              f"{rs[0]['twin_small_designs']} (target {RATIO_TARGET:.0f}x): {'met' if good else 'NOT met'} "
              f"(judged on the {n}-design ratio)")
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"records": records, "targets_met": bool(ok),
                                 "cpu_count": os.cpu_count()}, indent=2))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
