"""Quick modes of studies 6, 7, 8 and 10 (issue 7): each runs as CI runs it, in a subprocess, and
the JSON it writes is checked: keys present, numbers finite, the optimised design better than the
original on its own objective, fronts non-dominated. The four subprocesses start together (one
module fixture) so the wall time is that of the slowest (about half a minute on two cores).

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
    assert d["GA harmonic"]["harmonic_objective_um"] < d["original"]["harmonic_objective_um"]
    assert d["GA PPTE"]["ppte_um"] < d["original"]["ppte_um"]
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
    o = doc["original"]
    A, B = doc["front_harmonic"], doc["front_robust"]
    for fr in (A, B):
        F = np.array(fr["front"])
        assert F.ndim == 2 and F.shape[1] == 2 and len(F) == fr["n_points"] >= 1
        assert np.all(np.diff(F[:, 0]) >= 0)
        _nondominated(F)
        assert np.array(fr["front_converged"]).shape == F.shape
        assert fr["hypervolume"] > 0
    FA, FB = np.array(A["front"]), np.array(B["front"])
    assert FA[0, 0] < o["ppte_um"] and FA[-1, 1] < o["harmonic_objective_um"]
    assert FB[0, 0] < o["ppte_um"] and FB[-1, 1] < o["ppte_worst_um"]
    assert np.all(FB[:, 1] >= FB[:, 0] - 1e-9)  # the load list holds the nominal torque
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
    assert {"tractor28x43-ppte-8", "tractor28x43-harmonics-8", "tractor28x43-both-8"} <= set(probs)
    n_grid = len(doc["eval_grid"])
    for name, e in probs.items():
        if e["kind"] == "single":
            base = e["baseline"]["value"]
            assert e["best_known"]["value"] < base
            assert e["sweep"]["best"] < base
            assert set(e["targets"]) == {"1.05", "1.01"}
            assert set(e["algorithms"]) == {"ga", "de", "cmaes", "pso", "nsga2", "random"}
            for alg, a in e["algorithms"].items():
                assert len(a["runs"]) == len(doc["seeds"])
                assert len(a["ecdf"]["1.01"]) == n_grid and np.all(np.diff(a["ecdf"]["1.01"]) >= 0)
                if alg != "random":
                    assert a["final"]["min"] < base, f"{name}: {alg} never beat the original"
                assert a["final"]["min"] >= e["best_known"]["value"] - 1e-12
            assert 0 <= e["tests"]["kruskal"]["p"] <= 1
            assert all(0 <= q["p_holm"] <= 1 for q in e["tests"]["pairwise"])
        else:
            RF = np.array(e["reference_front"])
            _nondominated(RF)
            assert e["hv_reference"] > e["hv_baseline"]
            for a in e["algorithms"].values():
                assert a["final_gap"]["min"] >= -1e-9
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
            assert mc["p05"] <= mc["median"] <= mc["p95"] <= mc["max"]
    for f in ("s10_torque.png", "s10_scatter.png"):
        assert (out / f).stat().st_size > 0


def test_registry_best_known_values_reproduce():
    from gearmod.problems.registry import REGISTRY, get_problem

    filled = [b for b in REGISTRY.values() if b.best_known_x is not None]
    if not filled:
        pytest.skip("the registry holds no best known designs (study 8 not yet re-run on this model)")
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
