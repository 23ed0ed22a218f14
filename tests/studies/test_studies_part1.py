"""Quick modes of studies 1–5 and 9 (issue 7): each script runs in a subprocess and its JSON is checked.

Every study writes ``<name>.json`` under ``--out`` and exits with status 1 when one of its own sanity
checks fails (studies/_common.py ``check``). Here: exit status 0, the documented keys present, every
number finite (the JSON writer refuses NaN/inf, and this re-checks the parsed document), and checks of
each study's own question (issue 20: "better than the original" says nothing about an optimiser). The
quick modes are coarse by design (few grid points, generations, speeds), so those checks use bounds
measured on the quick modes, stated beside them.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def run_study(name: str, tmp_path: Path, timeout: float = 240.0) -> dict:
    out = tmp_path / name
    proc = subprocess.run([sys.executable, f"studies/{name}.py", "--quick", "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{name} --quick failed ({proc.returncode}):\n{proc.stderr[-3000:]}"
    path = out / f"{name}.json"
    assert path.exists(), f"{name} wrote no {path.name}"
    doc = json.loads(path.read_text())
    for fig in doc.get("figures", []):
        assert (out / fig).exists() and (out / fig).stat().st_size > 0, f"{name}: figure {fig} missing"
    return doc


def numbers(x, where=""):
    """Every number in a JSON document, with its path."""
    if isinstance(x, dict):
        for k, v in x.items():
            yield from numbers(v, f"{where}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from numbers(v, f"{where}[{i}]")
    elif isinstance(x, (int, float)) and not isinstance(x, bool):
        yield where, x


def assert_finite(doc):
    bad = [w for w, v in numbers(doc) if not math.isfinite(v)]
    assert not bad, f"non-finite numbers at {bad[:5]}"


def assert_keys(doc, keys):
    missing = [k for k in keys if k not in doc]
    assert not missing, f"missing keys {missing}"


def test_s01_kahraman_stiffness(tmp_path):
    d = run_study("s01_kahraman_stiffness", tmp_path)
    assert_keys(d, ["k0_N_per_m", "k_pp_N_per_m", "k_harmonics_N_per_m", "omega_n_rad_per_s", "iso6336",
                    "bore_sensitivity", "fe", "fit_max_error_at_samples_rel", "samples_k_N_per_m"])
    assert_finite(d)
    assert d["samples"] == 20 and len(d["samples_k_N_per_m"]) == 20 and len(d["k_harmonics_N_per_m"]) == 5
    assert d["k0_N_per_m"] > 0 and 0 < d["k_pp_N_per_m"] < d["k0_N_per_m"]
    k0s = [s["k0_N_per_m"] for s in d["bore_sensitivity"]]
    assert [s["bore_mm"] for s in d["bore_sensitivity"]] == [30.0, 40.0, 50.0, 60.0]
    assert k0s == sorted(k0s)  # the body is clamped at the bore: a larger bore shortens the wind-up path
    # the FE extra is part of the test environment: its reference must have run (no "not available")
    import importlib.util

    if all(importlib.util.find_spec(m) is not None for m in ("skfem", "gmsh")):
        assert isinstance(d["fe"], dict), d["fe"]
        assert 0.9 < d["fe"]["k0_fe_over_fast"] < 1.1
        assert d["fe"]["k_pp_N_per_m"] > 0 and len(d["fe"]["k_harmonics_N_per_m"]) == 5
    else:
        assert d["fe"].startswith("FE: not available (the fe extra")


def test_s02_kahraman_dynamics(tmp_path):
    d = run_study("s02_kahraman_dynamics", tmp_path)
    assert_keys(d, ["sweeps", "jump_up_Omega", "hysteresis_Omega", "contact_loss_Omega_up", "continuation",
                    "linear_check", "max_dynamic_factor", "omega_n_rad_per_s"])
    assert_finite(d)
    up, down = d["sweeps"]["up"], d["sweeps"]["down"]
    assert len(up) == len(down) == d["n_points"]
    assert all(p["success"] for p in up + down)
    near = [p["contact_loss_fraction"] for p in up if abs(p["Omega"] - 1.0) < 0.06]
    assert max(near) > 0.1  # contact loss near Ω ≈ 1
    assert d["jump_up_Omega"] < 1.0 and d["continuation"]["folds"]


def test_s03_tractor_sweep(tmp_path):
    d = run_study("s03_tractor_sweep", tmp_path)
    assert_keys(d, ["baseline", "best", "steps", "maps", "n_evals", "design_file"])
    assert_finite(d)
    # the study's own question (issue 20: not "beats the original"): the maps show what the steps report,
    # the written design is the optimum, and a second pass from it gains little (quick grids: measured 0 %)
    assert d["map_minima_um"] == [s["best_ppte_um"] for s in d["steps"]]
    assert d["best"]["ppte_um"] == min(d["map_minima_um"])
    assert abs(d["design_file_ppte_um"] - d["best"]["ppte_um"]) < 1e-6
    assert 0.0 <= d["second_pass"]["gain"] + 1e-12 and d["second_pass"]["gain"] < 0.10
    assert d["second_pass"]["n_evals"] == d["n_evals"]
    assert len(d["maps"]) == 4 and len(d["steps"]) == 4
    assert d["n_evals"] == sum(n * n for n in d["grid"])
    assert (tmp_path / "s03_tractor_sweep" / d["design_file"]).exists()


def test_s04_sweep_dynamics(tmp_path):
    d = run_study("s04_sweep_dynamics", tmp_path)
    assert_keys(d, ["designs", "peak_ratio", "dynamic_factor_ratio", "dynamic_factor_excess_ratio", "rpm_range"])
    assert_finite(d)
    o, b = d["designs"]["original"], d["designs"]["optimised"]
    # the study's question: does the PPTE optimum vibrate less? (measured 0.21 and 0.26; margin 0.5)
    assert d["peak_ratio"] == b["peak_semi_amplitude"] / o["peak_semi_amplitude"] and d["peak_ratio"] < 0.5
    assert d["dynamic_factor_excess_ratio"] < 0.5 and o["max_dynamic_factor"] > 1.0
    for x in (o, b):
        assert x["all_success"] and x["peak_semi_amplitude"] > 0 and len(x["k_bar"]) >= 7
        assert len(x["sweeps"]["up"]) == d["n_points"]


def test_s05_ga_vs_sweep(tmp_path):
    d = run_study("s05_ga_vs_sweep", tmp_path)
    assert_keys(d, ["ga", "sweep", "baseline_ppte_um", "dynamics"])
    assert_finite(d)
    assert len(d["ga"]["runs"]) == len(d["seeds"]) == 2
    # the GA against random search with the same budget and seeds (measured quick: 2.053 vs 2.203 µm)
    rs = d["random_search"]
    assert len(rs["best_ppte_um"]) == 2 and rs["median_ppte_um"] > 0
    assert d["ga"]["median_ppte_um"] < 0.97 * rs["median_ppte_um"]
    assert set(d["dynamics"]) == {"original", "sweep", "ga"}


def test_s09_sampling_sensitivity(tmp_path):
    d = run_study("s09_sampling_sensitivity", tmp_path)
    assert_keys(d, ["random", "designs", "m15_optimum_converged_rank", "offset_check_max_error_um"])
    assert_finite(d)
    des = d["designs"]
    for x in des.values():
        assert len(x["offset_ppte_15_um"]) == 16
    # the study's question: the M = 15 optimum exploits the sampling grid (measured quick: median gap 1.17
    # vs 0.36 µm; converged PPTE 2.73 vs 1.98 µm)
    g, c = d["median_gap_um"], d["median_converged_ppte_um"]
    assert g["m15_optima"] > 1.3 * g["converged_optima"]
    assert c["m15_optima"] > c["converged_optima"]
    assert des["sweep_conv"]["ppte_converged_um"] <= des["sweep_m15"]["ppte_converged_um"]
    assert d["random"]["max_excess_um"] < 0.06  # the 15 samples are a subset of the cycle
    assert d["offset_check_max_error_um"] < 1e-6


@pytest.mark.parametrize("name", ["s01_kahraman_stiffness", "s02_kahraman_dynamics", "s03_tractor_sweep",
                                  "s04_sweep_dynamics", "s05_ga_vs_sweep", "s09_sampling_sensitivity"])
def test_study_documents_its_json_keys(name):
    """Each script's docstring names its JSON file and the command that runs it."""
    text = (ROOT / "studies" / f"{name}.py").read_text()
    assert f"{name}.json" in text and f"python studies/{name}.py" in text and "--quick" in text
