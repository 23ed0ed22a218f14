"""Partial fine data of the full-matrix models against the whole fine grid, measured in the same run.

In converged mode a full-matrix model (``--face-coupling elastic``, ``--stiffness fe3d``) needs its spring matrices
(slots·slices)² only where the golden refinement can look (brackets around each design's coarse extrema;
gearmod.engine.PartialFullMatrix, docs/architecture.md#partial-fine-data). Per case: one converged
``evaluate_rows`` of one design on a fresh model (its first call: the fine data built inside it) with
``gearmod.engine.PARTIAL_FINE`` off (the whole grid, the behaviour before) and on, the median over ``--repeats``
fresh models; then, on the same model, a second call with another design (the partial grid grows; the whole grid
is built already). Printed: the times, the ratio whole / partial (> 1: the partial grid is faster), the fine
spring-matrix memory actually written [MB] of both, and whether the PPTE and k0 are equal bit for bit. fe3d cases
need the 3-D tables (built on first use, ``$GEARMOD_CACHE``; skipped with ``--no-fe3d``).

Run: ``GEARMOD_CACHE=... PYTHONPATH=. OPENBLAS_NUM_THREADS=1 taskset -c 0 python
studies/benchmarks/bench_partial_fine.py [--repeats 3] [--no-fe3d] [--json F]``. Wall times depend on the machine
and its load; nothing here is a test.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

CASES = [("kahraman1997", dict(slices=10, face_coupling="elastic")),
         ("helical28x45", dict(slices=10, face_coupling="elastic")),
         ("helical28x45", dict(slices=20, face_coupling="elastic")),
         ("kahraman1997", dict(slices=10, stiffness="fe3d")),
         ("helical28x45", dict(slices=10, stiffness="fe3d"))]


def _other_design(model):
    from gearmod.spec import GearModifications, Modifications, Relief

    geo = model.geo

    def one(gg):
        start = gg.roll_tip_rad - 0.5 * (geo.contact_ratio - 1.0) * geo.base_pitch_m / gg.rb
        return GearModifications(tip=Relief(1, start, 8e-6), crowning_m=4e-6)

    return model.rows_of(Modifications(one(geo.pinion), one(geo.gear_)))


def _written_mb(model, partial: bool) -> float:
    from gearmod.engine import CONVERGED_FINE

    if partial:
        p = model._partial_fine()
        n = p.mesh.C_full.shape[1]
        return 8.0 * int(p.filled.sum()) * n * n / 1e6
    key = ("fe3d_mesh", CONVERGED_FINE) if model.settings.stiffness == "fe3d" else ("elastic_mesh", CONVERGED_FINE)
    hit = [v for k, v in model.cache._data.items() if k[:2] == key]
    return hit[0].C_full.nbytes / 1e6 if hit else float("nan")


def one_case(case: str, kw: dict, repeats: int) -> dict:
    from gearmod import engine
    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.spec import load_case

    out = {"case": case, **kw}
    res = {}
    for partial in (False, True):
        engine.PARTIAL_FINE = partial
        first, second, r1 = [], [], None
        for _ in range(repeats):
            m = ContactModel(load_case(case), ContactSettings(**kw))
            if kw.get("stiffness") == "fe3d":
                fe3d_pair.fe3d_tables(m)  # the tables (cache) are not what is measured
            m.mesh_data(engine.CONVERGED_FINE)  # nor the analytical mesh data both paths share
            t0 = time.perf_counter()
            r1 = m.evaluate_rows(*m.rows_of(None))
            t1 = time.perf_counter()
            m.evaluate_rows(*_other_design(m))
            t2 = time.perf_counter()
            first.append(t1 - t0)
            second.append(t2 - t1)
        res[partial] = dict(first_s=statistics.median(first), second_s=statistics.median(second),
                            written_MB=_written_mb(m, partial), ppte=float(r1.ppte_m[0]),
                            k0=float(r1.k_mean_N_per_m[0]))
    engine.PARTIAL_FINE = True
    w, p = res[False], res[True]
    out.update(whole=w, partial=p, ratio_first=w["first_s"] / p["first_s"], ratio_second=w["second_s"] / p["second_s"],
               equal=(w["ppte"] == p["ppte"] and w["k0"] == p["k0"]))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-fe3d", action="store_true", help="skip the fe3d cases (they need the 3-D tables)")
    ap.add_argument("--json", default=None, help="also write the results to this JSON file")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        ap.error("--repeats must be >= 1")
    rows = []
    for case, kw in CASES:
        if args.no_fe3d and kw.get("stiffness") == "fe3d":
            continue
        r = one_case(case, kw, args.repeats)
        rows.append(r)
        model = kw.get("stiffness", kw.get("face_coupling"))
        print(f"{case:13s} {model:8s} S={kw['slices']:2d}: first call whole {r['whole']['first_s']:.2f} s, partial "
              f"{r['partial']['first_s']:.2f} s (x{r['ratio_first']:.1f}); second call {r['whole']['second_s']:.2f} / "
              f"{r['partial']['second_s']:.2f} s (x{r['ratio_second']:.2f}); fine matrices written "
              f"{r['whole']['written_MB']:.0f} / {r['partial']['written_MB']:.0f} MB; equal: {r['equal']}", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
