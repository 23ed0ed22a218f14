"""Benchmark of the FE path (issue 4): time to build the FE compliances of each built-in
case (gmsh + scikit-fem, coarse default mesh, no cache) and designs/s of the kernel's coupled
solver at 15 samples on one core, against its springs solver and the NumPy twin in the same run.

    PYTHONPATH=. python studies/benchmarks/bench_fe.py [--designs 20000] [--no-build]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np

from gearmod import _lsa_twin as twin
from gearmod._ext import load
from gearmod.compliance import fe
from gearmod.contact import ContactModel, ContactSettings
from gearmod.design_batch import DesignBatch
from gearmod.spec import load_case

lsa_kernel = load("lsa_kernel")

CASES = ("kahraman1997", "tractor28x43")


def designs(model, n, seed=0):
    rng = np.random.default_rng(seed)
    row, kinds = model.rows_of(load_case(model.pair.name).baseline)
    b = DesignBatch.of(np.repeat(row, n, axis=0), kinds)
    p, g = model.geo.pinion, model.geo.gear_
    b.pinion.tip_start_roll_rad = rng.uniform(p.roll_form_rad + 0.5 * (p.roll_tip_rad - p.roll_form_rad),
                                              p.roll_tip_rad, n)
    b.gear.tip_start_roll_rad = rng.uniform(g.roll_form_rad + 0.5 * (g.roll_tip_rad - g.roll_form_rad),
                                            g.roll_tip_rad, n)
    mags = rng.uniform(0.0, 40e-6, (n, 4))
    b.pinion.tip_mag_m, b.pinion.root_mag_m, b.gear.tip_mag_m, b.gear.root_mag_m = mags.T
    crown = rng.uniform(0.0, 20e-6, (n, 2))
    b.pinion.crowning_m, b.gear.crowning_m = crown.T
    return b.rows, b.kinds


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--designs", type=int, default=20000)
    ap.add_argument("--no-build", action="store_true", help="skip the FE build timing (no gmsh)")
    a = ap.parse_args(argv)
    if not a.no_build:
        with tempfile.TemporaryDirectory() as tmp:
            os.environ["GEARMOD_CACHE"] = tmp
            for case in CASES:
                model = ContactModel(case)
                t0 = time.perf_counter()
                t1 = fe.build_gear_table(model.geo.pinion)
                t2 = t1 if model.geo.pinion.gear == model.geo.gear_.gear else fe.build_gear_table(model.geo.gear_)
                dt = time.perf_counter() - t0
                print(f"FE build {case}: {dt:6.1f} s ({t1.meta['n_dofs']} + "
                      f"{0 if t2 is t1 else t2.meta['n_dofs']} DOF, {len(t1.roll_rad)} load cases per gear)")
    for case in CASES:
        model = ContactModel(case, ContactSettings(samples=15))
        rows, kinds = designs(model, a.designs)
        W = model.load_N()
        md = fe.fe_mesh_data(model, 15)
        an = model.mesh_data(15)
        ka = model.kernel_args
        lsa_kernel.evaluate_batch(md, md, rows[:100], kinds, ka, W, 7, False)  # warm-up (coupled: md carries C)
        t0 = time.perf_counter()
        lsa_kernel.evaluate_batch(md, md, rows, kinds, ka, W, 7, False, threads=1, solver="coupled")
        t_c = time.perf_counter() - t0
        t0 = time.perf_counter()
        lsa_kernel.evaluate_batch(an, an, rows, kinds, ka, W, 7, False, threads=1, solver="springs")
        t_u = time.perf_counter() - t0
        nt = 20
        t0 = time.perf_counter()
        twin.evaluate_batch(md, md, rows[:nt], kinds, ka, W, 7, False)
        t_t = (time.perf_counter() - t0) / nt * a.designs
        print(f"{case}: coupled kernel {a.designs / t_c:9.0f} designs/s (15 samples, 10 slices, 1 core); "
              f"uncoupled kernel {a.designs / t_u:9.0f}/s (ratio {t_c / t_u:.2f}); "
              f"NumPy twin {a.designs / t_t:7.1f}/s (kernel ×{t_t / t_c:.0f})")


if __name__ == "__main__":
    main()
