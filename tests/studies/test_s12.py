"""Study 12 (issue 15) quick mode, as CI runs it: the JSON it writes is complete, finite and consistent.

Checks of the study's own question that could fail: the fresh-draw statistics are ordered
(q50 <= q95 <= max), every fresh draw is evaluated or counted as flagged, the bootstrap interval
of each q95 contains it, the robust optimum is no worse than the nominal optimum on its own
objective (the q95 over the optimisation's draws: the robust run minimised exactly that, from the
same DE seed, so a worse value would mean the robust objective is not what the run optimised) and
the nominal optimum no worse on the nominal PPTE.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _finite(x, path="doc"):
    if isinstance(x, dict):
        for k, v in x.items():
            _finite(v, f"{path}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            _finite(v, f"{path}[{i}]")
    elif isinstance(x, float):
        assert math.isfinite(x), path


def test_s12_quick(tmp_path):
    cmd = [sys.executable, str(ROOT / "studies" / "s12_robust_optima.py"), "--quick", "--out", str(tmp_path)]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    doc = json.loads((tmp_path / "s12_robust_optima.json").read_text())
    _finite(doc)
    assert doc["mode"] == "quick" and doc["provenance"]["commit"]
    n = doc["settings"]["fresh_draws"]
    for tag in ("nominal", "robust"):
        d = doc["designs"][tag]
        f = d["fresh"]["ppte"]
        assert f["q50"] <= f["q95"] <= f["max"]
        assert 0 <= d["fresh"]["flagged"] < n
        assert d["q95_ci"][0] <= f["q95"] <= d["q95_ci"][1]
        assert set(d["sensitivity"]) >= {"pinion.tip_mag", "gear.tip_start_roll", "torque", "pinion.bore"}
    nom, rob = doc["designs"]["nominal"], doc["designs"]["robust"]
    assert rob["own_draws"]["q95"] <= nom["own_draws"]["q95"] + 1e-9
    assert abs(rob["own_draws"]["q95"] - rob["objective_own"]) <= 1e-9 * max(1.0, rob["objective_own"])
    assert nom["nominal_ppte_um"] <= rob["nominal_ppte_um"] + 1e-9
    assert len(doc["assumptions"]) == 8
    assert (tmp_path / "s12_fresh.png").exists()
