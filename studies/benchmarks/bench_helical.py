"""Benchmark: helical pairs with 20 independent face slices, converged (issue 16 target >= 10 000 designs/s per core).

The helical pair is :func:`gearmod.helical_variant.helical_variant` of a built-in spur case at β = 15°
(same transverse section), unmodified baseline plus seeded random tip/root reliefs and crowning
(``gearmod.modifications.random_designs``), and the same designs on the spur case (20 slices, mirrored:
10 solved) as the baseline of the same run. Per pair: median process CPU time of ``--repeats``
single-threaded runs (default 11), designs/s and the ratio helical/spur, for the PPTE objective's
call (``harmonics=False``: a PPTE problem asks for no harmonics; the target is read there) and
with the harmonics (what the run records and maps ask for). Writes ``studies/out/bench_helical.json``.

With ``--baseline-ref REF`` the helical kernel call (no harmonics) is also timed against the kernel
at git ``REF`` (built as ``bench_kernel.py`` builds its baseline), interleaved in the same process,
and the ratio new/REF printed; ``--baseline-so PATH`` instead takes a kernel already built by setup.py
(``bench_kernel.py --baseline-so``: the same flags as this build).

Run: ``python studies/benchmarks/bench_helical.py [--designs N] [--repeats R] [--baseline-ref REF]``
(~30 s; ``taskset -c 0`` pins it to one core)
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from gearmod.contact import ContactModel, ContactSettings  # noqa: E402
from gearmod.helical_variant import helical_variant  # noqa: E402
from gearmod.modifications import random_designs  # noqa: E402
from gearmod.spec import load_case  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
TARGET = 10_000.0  # issue 16: designs/s per core, 20 slices, converged


def _rate(model, batch, repeats, harmonics):
    model.evaluate_rows(batch.rows[:4], batch.kinds, threads=1)  # mesh data built before timing
    ts = []
    for _ in range(repeats):
        c = time.process_time()
        model.evaluate_rows(batch, threads=1, harmonics=harmonics)
        ts.append(time.process_time() - c)
    return len(batch) / float(np.median(ts))


def _versus(ref, model, batch, repeats, so=None):
    """Median CPU-time ratio REF (or the kernel ``so``) / new of the kernel call without harmonics (interleaved)."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_kernel import baseline_kernel, prebuilt_kernel

    from gearmod._ext import load

    new = load("lsa_kernel")
    base, commit = prebuilt_kernel(so) if so else baseline_kernel(ref)
    inp = model.kernel_inputs()
    args = (inp.coarse, inp.fine, batch.rows, batch.kinds, *inp.args())
    ts = {"new": [], "base": []}
    for rep in range(repeats):
        for name in (("new", "base") if rep % 2 == 0 else ("base", "new")):
            k = new if name == "new" else base
            c = time.process_time()
            k.evaluate_batch(*args, threads=1, harmonics=False)
            ts[name].append(time.process_time() - c)
    return float(np.median(ts["base"]) / np.median(ts["new"])), commit


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=11)
    ap.add_argument("--baseline-ref", default=None, help="also time against the kernel at this git ref")
    ap.add_argument("--baseline-so", default=None, help="also time against this kernel extension built by setup.py")
    ap.add_argument("--out", type=Path, default=ROOT / "studies" / "out" / "bench_helical.json")
    a = ap.parse_args(argv)
    st = ContactSettings(slices=20)
    recs = []
    print(f"{'case':14s} {'harmonics':>9s} {'helical/s':>10s} {'spur/s':>10s} {'ratio':>7s}  target {TARGET:.0f}/s")
    for case in ("tractor28x43", "kahraman1997"):
        sp = load_case(case)
        hm = ContactModel(helical_variant(sp, math.radians(15.0)), st)
        sm = ContactModel(sp, st)
        b = random_designs(sm.geo, sp.baseline, a.designs, seed=2026)
        for harm in (False, True):
            h, s = _rate(hm, b, a.repeats, harm), _rate(sm, b, a.repeats, harm)
            recs.append({"case": case, "helix_angle_deg": 15.0, "slices": 20, "designs": a.designs,
                         "repeats": a.repeats, "harmonics": harm, "helical_designs_per_s": h,
                         "spur_designs_per_s": s, "target_met": h >= TARGET})
            verdict = ("met" if h >= TARGET else "NOT met") if not harm else "(records and maps)"
            print(f"{case:14s} {'with' if harm else 'without':>9s} {h:10.0f} {s:10.0f} {h / s:7.3f}  {verdict}",
                  flush=True)
        if a.baseline_ref or a.baseline_so:
            ratio, commit = _versus(a.baseline_ref, hm, b, a.repeats, a.baseline_so)
            recs[-1].update(baseline_commit=commit, kernel_ratio_new_over_baseline=ratio)
            print(f"{case:14s} helical kernel call without harmonics, new / {commit}: {ratio:.3f}", flush=True)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"records": recs}, indent=2))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
