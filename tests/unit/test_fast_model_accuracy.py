"""The fast model's accuracy statement (gearmod.compliance.accuracy; docs/theory.md#fast-model-accuracy)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from gearmod.compliance import accuracy
from gearmod.contact import ContactModel, ContactSettings
from gearmod.spec import load_case

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "studies"))
import s14_accuracy_envelope as study  # noqa: E402


def test_shipped_envelope_is_the_shipped_rows_reduction():
    """The shipped data file is what the study script makes of the shipped rows (a refreshed population run that
    was not carried into the envelope fails here)."""
    assert json.loads(accuracy.DATA_FILE.read_text()) == json.loads(json.dumps(study.build()))


def _load(w, fe_u, fe_r, fast_u, fast_r, coupling="independent"):
    def e(k, p):
        return {"k0_N_per_m": k, "ppte_um": p}
    ld = {"w_N_per_mm": w, "fe3d_unmod": e(*fe_u), "fe3d_relieved": e(*fe_r)}
    other = "elastic" if coupling == "independent" else "independent"
    ld[f"{coupling}_unmod"], ld[f"{coupling}_relieved"] = e(*fast_u), e(*fast_r)
    ld[f"{other}_unmod"], ld[f"{other}_relieved"] = e(*fe_u), e(*fe_r)  # the other coupling exact
    return ld


def _row(i, half, beta, b_over_m, loads):
    return {"id": f"g{i:02d}_x", "half": half, "z": 25 + i, "x": 0.1 * i, "hf": 1.25, "sR": 2.0,
            "b_over_m": b_over_m, "beta_deg": beta, "loads": loads}


def test_envelope_takes_the_largest_error_and_counts_the_misses():
    # gear 0: k0 +4 % (a miss), PPTE +0.05 um unmodified (limit max(5 % of 4, 0.1) = 0.2: inside), relieved -0.3 um
    # (a miss); gear 1 (same cell): k0 -1 %, PPTE +0.25 unmodified (limit 0.2: a miss, 1.25 x), relieved exact
    rows = [
        _row(0, "fit", None, 6.0, [_load(120.0, (1e9, 4.0), (1e9, 1.0), (1.04e9, 4.05), (1e9, 0.7))]),
        _row(1, "held-out", None, 6.0, [_load(360.0, (1e9, 4.0), (1e9, 1.0), (0.99e9, 4.25), (1e9, 1.0))]),
        _row(2, "held-out", 30.0, 3.0, [_load(120.0, (1e9, 1.0), (1e9, 0.5), (1e9, 1.0), (1e9, 0.5))]),
        {"id": "g03_x", "error": "meshing failed"},
    ]
    env = accuracy.envelope_from_rows(rows)
    cell = next(c for c in env["cells"] if c["coupling"] == "independent" and c["beta_deg"] == 0.0)
    assert cell["gears"] == ["g00", "g01"] and cell["fit_half"] == 1 and cell["held_out"] == 1
    assert cell["k0_error_pct_max"] == pytest.approx(4.0, abs=1e-3)
    assert cell["ppte_error_um_max"] == pytest.approx({"unmodified": 0.25, "relieved": 0.3}, abs=1e-4)
    assert cell["ppte_error_over_target_max"] == pytest.approx(1.5, abs=1e-3)  # 0.3 / 0.2
    assert cell["checks"] == 8 and cell["misses"] == 3
    exact = next(c for c in env["cells"] if c["coupling"] == "elastic" and c["beta_deg"] == 0.0)
    assert exact["misses"] == 0 and exact["k0_error_pct_max"] == 0.0
    assert env["ranges"]["beta_deg"] == [0.0, 30.0] and env["ranges"]["w_N_per_mm"] == [120.0, 360.0]
    assert env["ranges"]["z"] == [25.0, 27.0]


@pytest.mark.parametrize("v, expect", [(0.0, [0.0]), (15.0, [15.0]), (20.0, [15.0, 30.0]), (45.0, [30.0]),
                                       (14.9999999, [15.0]), (-1.0, [0.0])])
def test_bracket(v, expect):
    assert accuracy._bracket(v, [0.0, 15.0, 30.0, 15.0]) == expect


def test_helical28x45_statement_names_its_cell_and_the_other_coupling():
    m = ContactModel(load_case("helical28x45"), ContactSettings())
    acc = accuracy.fast_model_accuracy(m)
    assert acc["applies"] and acc["coupling"] == "independent"
    assert acc["cells"] == [{"beta_deg": 15.0, "b_over_m": 10.0}]
    cell = next(c for c in accuracy.data()["cells"]
                if c["coupling"] == "independent" and c["beta_deg"] == 15.0 and c["b_over_m"] == 10.0)
    assert acc["k0_error_pct_max"] == cell["k0_error_pct_max"] and acc["gears"] == len(cell["gears"])
    assert acc["meets_targets"] == (cell["misses"] == 0)
    assert acc["other_coupling"]["coupling"] == "elastic"
    # its rims and dedendum are not the population's (thick solid discs, a 1.22 m_n dedendum)
    assert any(s.startswith("dedendum") for s in acc["outside_population"])
    assert any(s.startswith("rim thickness") for s in acc["outside_population"])
    lines = accuracy.text_lines(acc)
    assert lines[0].startswith("fast-model accuracy (face coupling independent") and "beta 15 deg b/m 10" in lines[0]


def test_between_cells_the_statement_is_the_largest_of_the_bracketing_cells(monkeypatch):
    m = ContactModel(load_case("helical28x45"), ContactSettings(face_coupling="elastic"))
    q = accuracy.pair_quantities(m)
    assert q["b_over_m"] == [pytest.approx(10.0)] and q["beta_deg"] == [pytest.approx(15.0)]
    # the same lookup with the pair's β and b/m moved between the grid's values (the lookup reads only these)
    monkeypatch.setattr(accuracy, "pair_quantities",
                        lambda model, torque_Nm=None: {**q, "beta_deg": [22.0], "b_over_m": [8.0]})
    acc = accuracy.fast_model_accuracy(m)
    cells = [c for c in accuracy.data()["cells"] if c["coupling"] == "elastic"
             and c["beta_deg"] in (15.0, 30.0) and c["b_over_m"] in (6.0, 10.0)]
    assert len(acc["cells"]) == 4 == len(cells)
    assert acc["k0_error_pct_max"] == max(c["k0_error_pct_max"] for c in cells)
    assert acc["ppte_error_um_max"]["relieved"] == max(c["ppte_error_um_max"]["relieved"] for c in cells)
    assert acc["misses"] == sum(c["misses"] for c in cells)
    assert acc["meets_targets"] is False  # the β = 30° cells miss


@pytest.mark.parametrize("settings, word", [(dict(stiffness="fe3d"), "fe3d"),
                                            (dict(oracle_stiffness_N_per_m=2e8, slices=1), "oracle")])
def test_not_stated_for_other_stiffness_models(settings, word):
    m = ContactModel(load_case("kahraman1997"), ContactSettings(**settings))
    acc = accuracy.fast_model_accuracy(m)
    assert acc["applies"] is False and word in acc["reason"] and accuracy.text_lines(acc) == []


def test_load_outside_the_population_is_listed():
    m = ContactModel(load_case("tractor28x43"), ContactSettings())
    acc = accuracy.fast_model_accuracy(m)  # its nominal 530 N/mm is above the population's 360
    assert any(s.startswith("load intensity") for s in acc["outside_population"])
    acc = accuracy.fast_model_accuracy(m, torque_Nm=m.geo.pair.torque_Nm * 0.5)
    assert not any(s.startswith("load intensity") for s in acc["outside_population"])


def test_analyze_carries_the_statement(capsys):
    from gearmod.cli import main

    assert main(["analyze", "kahraman1997", "--samples", "15", "--slices", "1", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["fast_model_accuracy"]["applies"] and d["fast_model_accuracy"]["coupling"] == "independent"
    assert main(["analyze", "kahraman1997", "--samples", "15", "--slices", "1"]) == 0
    out = capsys.readouterr().out
    assert "fast-model accuracy (face coupling independent" in out
