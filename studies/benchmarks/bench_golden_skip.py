"""Evidence for the converged evaluation's dominated-search skip and early stop (kernel and twin: DOMINANCE).

Converged mode refines the NTOP = 3 best coarse local maxima and minima of the STE by golden
section on the 4096-position fine grid. A search beyond the first of its kind is skipped when its
coarse extremum c trails the best value so far by more than DOMINANCE x D (D: the largest change
between adjacent coarse samples), i.e. it is assumed that no search gains more than D over its
coarse extremum; a running search stops once its best value trails by more than that margin scaled
by its bracket's width (2b). This script measures, on the built-in cases:

1. the largest gain (refined extremum - coarse extremum) / D of every search, all searches run
   (the NumPy twin with the skip off), ``--designs`` seeded random designs per case, 10 slices;
2. the share of searches the skip removes (same designs);
2b. the early stop of a running search (``_beaten``: it stops before a step once its best value so far
   trails the best extremum by more than DOMINANCE x D x width / (2 stride), width its bracket in fine
   indices, stride the fine indices per coarse interval; at the first step that is the skip's margin):
   the largest remaining gain (refined extremum - best value so far) / (D x width / (2 stride)) over
   every step of every search (same designs, every search run to its end), and how many searches the
   rule stops;
3. the converged PPTE (kernel, skip on) against a brute-force evaluation at all 4096 positions
   (``--dense`` other random designs per case, 4 slices): largest and mean error [µm], and the
   largest error of the same evaluation with every search run (twin, skip off).

Designs: tip/root reliefs 0–40 µm anywhere on the profile, crowning 0–20 µm
(``gearmod.modifications.random_designs``). Writes ``studies/out/bench_golden_skip.json``.

Run: ``python studies/benchmarks/bench_golden_skip.py [--designs N] [--dense N]`` (~1 min)
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from gearmod import _lsa_twin as twin  # noqa: E402
from gearmod._ext import load  # noqa: E402
from gearmod.contact import CONVERGED_FINE, ContactModel, ContactSettings  # noqa: E402
from gearmod.modifications import random_designs  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
CASES = ("tractor28x43", "kahraman1997")


def search_gains(case: str, n: int, seed: int) -> dict:
    """Gain / D of every golden search (skip off) and the share the skip would remove."""
    m = ContactModel(case, ContactSettings(slices=10))
    b = random_designs(m.geo, m.pair.baseline, n, seed)
    inp = m.kernel_inputs()
    found = []  # per search: (sign, refined extremum per design)
    steps = []  # per search: its (best so far, bracket width, running) before every step
    golden = twin._golden
    stride = inp.fine.n_positions // inp.coarse.n_positions

    def logged(fine, rows, kinds, kargs, W, k_star, stride, sign, F_warm, solve, *rest):
        trace = []
        r = golden(fine, rows, kinds, kargs, W, k_star, stride, sign, F_warm, solve, *rest,
                   trace=lambda best, width, run: trace.append((best.copy(), float(width[0]), run)))
        found.append((sign, r[0].copy()))
        steps.append(trace)
        return r

    keep = twin.DOMINANCE
    twin._golden, twin.DOMINANCE = logged, np.inf  # every search runs (inf x D never exceeds the gap)
    try:
        out = twin.evaluate_batch(inp.coarse, inp.fine, b.rows, b.kinds, *inp.args(), ste_samples=True)
    finally:
        twin._golden, twin.DOMINANCE = golden, keep
    ste = out["ste_samples_m"]
    rr = np.arange(n)
    dstep = np.abs(np.roll(ste, -1, axis=1) - ste).max(axis=1)
    worst, skipped, total, i = 0.0, 0, 0, 0
    # early stop (_beaten): the largest remaining gain of a running search (refined extremum - best so
    # far) over D x width / (2 stride), width the bracket before that step; the searches it stops
    worst_run, stopped = 0.0, 0
    for sign in (1.0, -1.0):
        tops = twin._topk(sign * ste)
        best = (sign * ste).max(axis=1)
        for t in range(twin.NTOP):
            has = tops[:, t] >= 0
            if not has.any():
                continue
            v = sign * found[i][1]
            i += 1
            c = (sign * ste)[rr, np.maximum(tops[:, t], 0)]
            gain = np.where(has, (v - c) / np.where(dstep > 0, dstep, np.inf), 0.0)
            worst = max(worst, float(gain.max()))
            skip = has & (c < best - keep * dstep)
            skipped += int(skip.sum())
            total += int(has.sum())
            run = has & ~skip
            for bnow, width, _ in steps[i - 1]:
                scale = dstep * width / (2.0 * stride)
                rem = np.where(has, (v - bnow) / np.where(scale > 0, scale, np.inf), 0.0)
                worst_run = max(worst_run, float(rem.max()))
                run = run & ~(bnow < best - keep * scale)  # twin._beaten, sign-space values
            stopped += int((run != (has & ~skip)).sum())
            best = np.where(has, np.maximum(best, v), best)
    return {"designs": n, "max_gain_over_D": worst, "searches": total, "skipped": skipped,
            "max_remaining_gain_over_D_width": worst_run, "stopped": stopped}


def dense_error(case: str, n: int, seed: int) -> dict:
    """Converged PPTE (kernel, 4 slices) minus the 4096-position brute force [µm]."""
    kernel = load("lsa_kernel")
    m = ContactModel(case, ContactSettings(slices=4))
    b = random_designs(m.geo, m.pair.baseline, n, seed)
    res = m.evaluate_rows(b.rows, b.kinds)
    inp = m.kernel_inputs()
    keep = twin.DOMINANCE
    twin.DOMINANCE = np.inf  # the same evaluation with every search run (twin = kernel to 1e-9)
    try:
        off = twin.evaluate_batch(inp.coarse, inp.fine, b.rows, b.kinds, *inp.args())["ppte_m"]
    finally:
        twin.DOMINANCE = keep
    dense = m.mesh_data(CONVERGED_FINE)
    err, err_off = [], []
    for i, row in enumerate(b.rows):
        ste = kernel.evaluate_positions(dense, row, b.kinds, m.kernel_args, res.W)["ste_m"]
        err.append(abs(res.ppte_m[i] - (ste.max() - ste.min())) * 1e6)
        err_off.append(abs(off[i] - (ste.max() - ste.min())) * 1e6)
    return {"designs": n, "max_error_um": float(max(err)), "mean_error_um": float(np.mean(err)),
            "max_error_all_searches_um": float(max(err_off))}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=1000, help="designs per case for the search gains")
    ap.add_argument("--dense", type=int, default=100, help="designs per case for the brute-force check")
    ap.add_argument("--out", type=Path, default=ROOT / "studies" / "out" / "bench_golden_skip.json")
    a = ap.parse_args(argv)
    print(f"DOMINANCE = {twin.DOMINANCE}")
    recs = []
    for case in CASES:
        g = search_gains(case, a.designs, seed=2026)
        d = dense_error(case, a.dense, seed=77)
        recs.append({"case": case, **{f"gain_{k}": v for k, v in g.items()}, **{f"dense_{k}": v for k, v in d.items()}})
        print(f"{case:14s} max gain/D {g['max_gain_over_D']:.3f} ({g['designs']} designs, 10 slices); "
              f"searches skipped {g['skipped']} of {g['searches']} ({100 * g['skipped'] / g['searches']:.0f} %); "
              f"running searches: max remaining gain / (D x width / 2 stride) "
              f"{g['max_remaining_gain_over_D_width']:.3f}, stopped early {g['stopped']}; "
              f"converged PPTE vs 4096-position brute force ({d['designs']} designs, 4 slices): "
              f"max {d['max_error_um']:.2g} µm, mean {d['mean_error_um']:.2g} µm "
              f"(every search run: max {d['max_error_all_searches_um']:.2g} µm)", flush=True)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"dominance": twin.DOMINANCE, "records": recs}, indent=2))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
