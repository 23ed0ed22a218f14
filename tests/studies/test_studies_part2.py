"""Quick modes of studies 6, 7, 8 and 10 (issue 7): each runs as CI runs it, in a subprocess, and
the JSON it writes is checked: keys present, numbers finite, and each study's answer to its own
question (s06: the resonances come down with the harmonic content, as the linear prediction says;
s07: the fronts beat random search with the same budget; s08: the winner beats random search with
the same budget and seeds). Checks that hold by construction (a front is non-dominated and
sorted, f* is the least value seen, a worst case is >= its nominal, p05 <= median <= p95) are
not made. The four subprocesses start together (one module fixture) so the wall time is that of
the slowest.

Also (a golden check, re-blessed on purpose): the best known values that study 8 recorded in
:mod:`gearmod.problems.registry` are reproduced by re-evaluating their design vectors on the
current model; a model change makes them stale and this test says how to refresh them.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
STUDIES = {
    "s06_harmonic_objective": 600,
    "s07_pareto_front": 600,
    "s08_optimiser_benchmark": 600,
    "s10_robustness": 600,
}


@pytest.fixture(scope="module")
def quick_runs(tmp_path_factory):
    """Start every quick study at once; {name: (returncode, stdout+stderr, json or None)}."""
    procs = {}
    for name in STUDIES:
        out = tmp_path_factory.mktemp(name)
        cmd = [sys.executable, str(ROOT / "studies" / f"{name}.py"), "--quick", "--out", str(out)]
        procs[name] = (subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True),
                       out)
    results = {}
    for name, (proc, out) in procs.items():
        try:
            text, _ = proc.communicate(timeout=STUDIES[name])
        except subprocess.TimeoutExpired:
            proc.kill()
            text, _ = proc.communicate()
        path = out / f"{name}.json"
        doc = json.loads(path.read_text()) if path.exists() else None
        results[name] = (proc.returncode, text, doc, out)
    return results


def _get(quick_runs, name):
    rc, text, doc, out = quick_runs[name]
    assert rc == 0, f"{name} --quick failed (status {rc}):\n{text[-3000:]}"
    assert doc is not None, f"{name} wrote no JSON"
    return doc, out


def _all_finite(x, path="doc"):
    if isinstance(x, dict):
        for k, v in x.items():
            _all_finite(v, f"{path}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            _all_finite(v, f"{path}[{i}]")
    elif isinstance(x, float):
        assert math.isfinite(x), f"{path} = {x}"


def _nondominated(F):
    F = np.asarray(F, dtype=float)
    for i in range(len(F)):
        dom = np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1)
        assert not dom.any(), f"front point {i} {F[i]} is dominated by {F[dom][0]}"


def test_s06_harmonic_objective(quick_runs):
    doc, out = _get(quick_runs, "s06_harmonic_objective")
    assert {"designs", "runs", "improvement", "seeds", "samples_per_cycle", "dynamics_settings"} <= set(doc)
    _all_finite(doc)
    d = doc["designs"]
    assert set(d) == {"original", "GA harmonic", "GA PPTE"}
    imp = doc["improvement"]
    # the question: the harmonic content goes (measured ratio 0.20 at M = 15, 0.24 converged) and
    # the primary resonance with it, as the first-order prediction says (peak ratio 0.030 vs 0.024)
    assert imp["harmonic_ratio_sampled"] < 0.5 and imp["harmonic_ratio_converged"] < 0.5
    pr, lr = imp["superharmonic_peak_ratio"], imp["linear_prediction_ratio"]
    assert pr["1"] < 0.2 and 0.5 < pr["1"] / lr["1"] < 2.0
    assert np.median(list(pr.values())) < 0.75
    po = {q["i"]: q for q in d["original"]["dynamics"]["superharmonic_peaks"]}
    for q in d["GA harmonic"]["dynamics"]["superharmonic_peaks"]:  # the ratios are of the reported peaks
        assert pr[str(q["i"])] == pytest.approx(q["semi_amplitude"] / po[q["i"]]["semi_amplitude"], rel=1e-12)
    for v in d.values():
        assert len(v["ste_harmonics_um"]) == 7 and len(v["ste_harmonics_um_converged"]) == 7
        assert np.isclose(np.mean(v["ste_harmonics_um"]), v["harmonic_objective_um"], rtol=1e-9)
        dyn = v["dynamics"]
        assert dyn["n_failed"] == 0 and dyn["max_semi_amplitude"] > 0
        assert len(dyn["k_bar"]) == 7 and dyn["superharmonic_peaks"]
    for f in ("s06_dynamics.png", "s06_harmonics.png", "s06_ste.png", "s06_convergence.png"):
        assert (out / f).stat().st_size > 0


def test_s07_pareto_front(quick_runs):
    doc, out = _get(quick_runs, "s07_pareto_front")
    assert {"front_harmonic", "front_robust", "original", "nsga2", "original_dynamics"} <= set(doc)
    _all_finite(doc)
    from pymoo.indicators.hv import HV

    o = doc["original"]
    A, B = doc["front_harmonic"], doc["front_robust"]
    for fr, evals in ((A, doc["nsga2"]["n_evals_front_harmonic"]), (B, doc["nsga2"]["n_evals_front_robust"])):
        F = np.array(fr["front"])
        assert F.ndim == 2 and F.shape[1] == 2 and len(F) == fr["n_points"] >= 1
        assert np.array(fr["front_converged"]).shape == F.shape
        # the reported hypervolume is that of the reported front ...
        assert fr["hypervolume"] == pytest.approx(float(HV(ref_point=np.array(fr["reference_point"]))(F)), rel=1e-9)
        # ... and 5 % above random search's with the same budget (the question needs a real front;
        # measured x1.16 and x1.21 in quick mode)
        rs = fr["random_search"]
        assert rs["n_evals"] == sum(evals) and fr["hypervolume"] >= 1.05 * rs["hypervolume"] > 0
        # the full mode's printed finding (its margin is NSGA-II-path dependent, not checked there)
        vr = fr["vs_random"]
        assert vr["hv_ratio"] == pytest.approx(fr["hypervolume"] / rs["hypervolume"], rel=1e-12)
        assert vr["margin_5pct"] == (vr["hv_ratio"] >= 1.05)
    FA, FB = np.array(A["front"]), np.array(B["front"])
    assert FA[0, 0] < o["ppte_um"] and FA[-1, 1] < o["harmonic_objective_um"]
    assert FB[0, 0] < o["ppte_um"] and FB[-1, 1] < o["ppte_worst_um"]
    assert set(A["marked"]) == {"min_ppte", "knee", "min_harmonic"}
    assert all("dynamics" in m for m in A["marked"].values())
    for f in ("s07_front_harmonic.png", "s07_dynamics.png", "s07_front_robust.png"):
        assert (out / f).stat().st_size > 0


def test_s08_optimiser_benchmark(quick_runs):
    doc, out = _get(quick_runs, "s08_optimiser_benchmark")
    assert {"problems", "registry", "eval_grid", "seeds", "budget_evals", "dask"} <= set(doc)
    _all_finite(doc)
    assert doc["dask"]["n_workers"] == 2
    probs = doc["problems"]
    assert {"tractor28x43-ppte-8-m15", "tractor28x43-harmonics-8-m15", "tractor28x43-both-8-m15"} <= set(probs)
    n_grid = len(doc["eval_grid"])
    for name, e in probs.items():
        vr = e["vs_random"]
        assert set(vr) == set(e["algorithms"]) - {"random"}
        key = "final" if e["kind"] == "single" else "final_gap"
        for alg, v in vr.items():  # the comparison is of the reported runs, random search with their seeds
            assert v["median"] == pytest.approx(e["algorithms"][alg][key]["median"], rel=1e-12)
            assert v["random_best"] == pytest.approx(e["algorithms"]["random"][key]["min"], rel=1e-12)
            assert v["beats_random"] == (v["median"] < v["random_best"])
        if e["kind"] == "single":
            base = e["baseline"]["value"]
            assert e["sweep"]["best"] < base
            assert set(e["targets"]) == {"1.05", "1.01"}
            assert set(e["algorithms"]) == {"ga", "de", "cmaes", "pso", "nsga2", "random"}
            for a in e["algorithms"].values():
                assert len(a["runs"]) == len(doc["seeds"])
                assert len(a["ecdf"]["1.01"]) == n_grid
            # the question (which optimiser is best at equal budget): the winner beats random search
            # (quick mode: CMA-ES median 1.353 vs random best 2.016 µm on PPTE, 0.169 vs 0.219 µm on harmonics)
            winner = min(vr, key=lambda a: vr[a]["median"])
            assert vr[winner]["beats_random"], (name, winner, vr[winner])
            assert 0 <= e["tests"]["kruskal"]["p"] <= 1
            assert all(0 <= q["p_holm"] <= 1 for q in e["tests"]["pairwise"])
        else:
            assert e["hv_reference"] > e["hv_baseline"]
    for f in ("s08_best_so_far.png", "s08_ecdf.png", "s08_front_hv.png", "s08_final.png"):
        assert (out / f).stat().st_size > 0


def test_s10_robustness(quick_runs):
    doc, out = _get(quick_runs, "s10_robustness")
    assert {"designs", "mc", "torque_fractions", "ranking_by_converged_p95_under_scatter"} <= set(doc)
    _all_finite(doc)
    d = doc["designs"]
    assert {"original", "heuristic sweep", "GA PPTE", "GA harmonic", "Pareto knee"} <= set(d)
    o = d["original"]["nominal"]
    assert d["heuristic sweep"]["nominal"]["ppte_um_sampled"] < o["ppte_um_sampled"]
    assert d["GA PPTE"]["nominal"]["ppte_um_sampled"] < o["ppte_um_sampled"]
    assert d["GA harmonic"]["nominal"]["harmonic_objective_um_sampled"] < o["harmonic_objective_um_sampled"]
    n = len(doc["torque_fractions"])
    for v in d.values():
        for tag in ("sampled", "converged"):
            assert len(v["torque"][f"ppte_um_{tag}"]) == n
            mc = v["mc_nominal"][tag]
            assert mc["n_failed"] == 0 and len(mc["values"]) == doc["mc"]["n_draws"]
            # the summary is of the reported draws (numpy's default percentiles)
            vals = np.array(mc["values"], dtype=float)
            assert mc["median"] == pytest.approx(float(np.median(vals)), rel=1e-12)
            assert mc["p95"] == pytest.approx(float(np.percentile(vals, 95)), rel=1e-12)
    for f in ("s10_torque.png", "s10_scatter.png"):
        assert (out / f).stat().st_size > 0


def test_registry_best_known_values_reproduce():
    from gearmod.problems.registry import REGISTRY, get_problem

    filled = [b for b in REGISTRY.values() if b.best_known_x is not None]
    assert filled, "the registry holds no best known designs: run studies/s08_optimiser_benchmark.py"
    for b in filled:
        p = get_problem(b.name)
        F = p.evaluate(np.array([b.best_known_x]), return_as_dictionary=True)["F"]
        assert F[0, 0] == pytest.approx(b.best_known, rel=1e-8), (
            f"{b.name}: the registry's best known value ({b.best_known}) is not what its design gives on the "
            f"current model ({F[0, 0]}): the model changed, so re-run studies/s08_optimiser_benchmark.py and "
            "paste its s08_registry_known.txt into problems/registry.py (golden values, re-blessed on purpose)"
        )
    fronts = [b for b in REGISTRY.values() if b.reference_front is not None]
    for b in fronts:
        from pymoo.indicators.hv import HV

        RF = np.array(b.reference_front)
        _nondominated(RF)
        assert float(HV(ref_point=np.array(b.reference_point))(RF)) == pytest.approx(b.best_known_hv, rel=1e-6)
