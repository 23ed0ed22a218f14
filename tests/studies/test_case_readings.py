"""Quick mode of study 11 (issue 19: the paper's tables read several ways): run as CI runs it, in a
subprocess, and check the JSON it writes.

The study exits with status 1 when one of its own checks fails (studies/_common.py ``check``): the
case reading fits the paper's stated ranges, the SAP/form datum readings fall off the tooth, the case's
original PPTE differs from the paper's by more than the model's uncertainty, the readings move the
original design more than the optimum, the closest reading is the same at 15 samples and converged,
and the speed-axis readings. Here: status 0, the documented keys, every number finite, and relations
between the numbers that do not depend on the quick mode's coarse optimisations.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
NAME = "s11_case_readings"


def _numbers(x, where=""):
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _numbers(v, f"{where}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from _numbers(v, f"{where}[{i}]")
    elif isinstance(x, (int, float)) and not isinstance(x, bool):
        yield where, x


def test_s11_case_readings_quick(tmp_path):
    out = tmp_path / NAME
    proc = subprocess.run([sys.executable, f"studies/{NAME}.py", "--quick", "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f"{NAME} --quick failed ({proc.returncode}):\n{proc.stderr[-3000:]}"
    doc = json.loads((out / f"{NAME}.json").read_text())
    for fig in doc["figures"]:
        assert (out / fig).stat().st_size > 0
    for key in ("mode", "paper", "tractor", "kahraman", "provenance", "seconds"):
        assert key in doc, key
    bad = [w for w, v in _numbers(doc) if not math.isfinite(v)]
    assert not bad, f"non-finite numbers at {bad[:5]}"
    assert doc["mode"] == "quick" and "commit" in doc["provenance"]

    t = doc["tractor"]
    for key in ("landmarks_deg", "readings", "closest_original", "ga_vs_sweep", "datum_offset", "uncertainty",
                "spread", "static_threshold", "speed_axis", "counts"):
        assert key in t, key
    rows = {r["key"]: r for r in t["readings"]}
    # the paper's quoted numbers are carried with their place in the paper
    assert doc["paper"]["tractor_ppte_original_um"]["value"] == 5.1
    assert all("where" in v for v in doc["paper"].values())
    # every valid reading carries its PPTE beside the paper's figure; the ratio is the one it reports
    for r in rows.values():
        if r["valid"]:
            assert r["original_ppte_um"] > 0 and r["sweep"]["ppte_um"] > 0
            assert abs(r["vs_paper_original"] * 5.1 - r["original_ppte_um"]) < 1e-9
            # the sweep starts from the reading's original design: it cannot end worse than it
            assert r["sweep"]["ppte_um"] <= r["original_ppte_um"] + 1e-9
        else:
            assert r["invalid_reason"] and "original_ppte_um" not in r
    # the "case" reading is the built-in case itself, unchanged: the same PPTE as analysing the case directly
    from gearmod.analysis import analyze
    from gearmod.contact import ContactSettings
    from gearmod.spec import load_case

    pair = load_case("tractor28x43")
    for key, samples in (("original_ppte_um", None), ("original_ppte_15_um", 15)):
        direct = analyze(pair, pair.baseline, settings=ContactSettings(samples=samples))["ppte_um"]
        assert abs(rows["case"][key] - direct) <= 1e-9 * direct, (key, rows["case"][key], direct)
    # readings that only move the crowning or tip round leave the relief table as stated
    assert rows["no_crowning"]["relief_table_deg_um"] == rows["case"]["relief_table_deg_um"]
    valid = {k for k, r in rows.items() if r["valid"]}
    assert set(t["closest_original"].values()) <= valid
    assert t["ga_vs_sweep"]["n_readings"] == len(valid) and set(t["ga_vs_sweep"]["ga_best_below_sweep"]) <= valid
    # the datum offset reproduces the paper's original PPTE by moving the tip starts later (positive)
    assert t["datum_offset"]["delta_deg_converged"] > 0 and t["datum_offset"]["slope_um_per_deg_at_case"] < 0
    # sweep grids × 15 samples: the paper's count is a fixed arithmetic fact of the method's grids
    assert t["counts"]["sweep_fe_computations_at_15"] == 125430
    k = doc["kahraman"]
    assert k["bore_for_omega_mm"] is not None and 30.0 <= k["bore_for_omega_mm"] <= 60.0
    omegas = [g["omega_n_mean_rad_per_s"] for g in k["grid"] if g["tip_round_mm"] == k["grid"][0]["tip_round_mm"]]
    assert omegas == sorted(omegas)  # k0 (hence ω_n, m_e given) grows with the bore
