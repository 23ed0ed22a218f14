"""analyze --scatter / --sensitivity, map --scatter and optimize --robust-scatter on the command line (issue 15)."""

import json

import numpy as np
import pytest

from gearmod.cli import main
from gearmod.contact import ContactModel, ContactSettings
from gearmod.sensitivity import sensitivity
from gearmod.spec import load_case


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_analyze_scatter_and_sensitivity_json(capsys):
    code, out, _ = run(capsys, "analyze", "tractor28x43", "--samples", "15", "--slices", "1", "--json",
                       "--scatter", "magnitude=2um,start=0.5deg,torque=0.8:1.2", "--draws", "30", "--seed", "4",
                       "--sensitivity")
    assert code == 0
    d = json.loads(out)
    for key in ("scatter_ppte_um", "scatter_harmonic_objective_um"):
        assert set(d[key]) >= {"mean", "q50", "q95"} and d[key]["q50"] <= d[key]["q95"]
    assert d["scatter"]["draws"] == 30 and d["scatter"]["seed"] == 4 and d["scatter"]["flagged_draws"] == 0
    assert d["scatter"]["variants"] == 30  # torque alone: a level per draw
    sens = d["sensitivity"]
    assert sens["gear.tip_mag"]["unit"] == "um/um" and sens["gear.tip_start_roll"]["unit"] == "um/deg"
    assert sens["pinion.bore"]["unit"] == "um/mm" and sens["torque"]["unit"] == "um/N m"
    assert {"pinion.tip_edge", "gear.E", "gear.face_width"} <= set(sens)
    p = d["pressures"]
    assert p["edge_max_MPa"] > 0 and p["nominal_path_max_MPa"] > 0
    assert max(p["edge_max_MPa"], p["nominal_path_max_MPa"]) == pytest.approx(d["max_contact_pressure_MPa"])
    # the same seed gives the same numbers (common random numbers)
    code, out2, _ = run(capsys, "analyze", "tractor28x43", "--samples", "15", "--slices", "1", "--json",
                        "--scatter", "magnitude=2um,start=0.5deg,torque=0.8:1.2", "--draws", "30", "--seed", "4")
    assert json.loads(out2)["scatter_ppte_um"] == d["scatter_ppte_um"]


def test_sensitivity_is_the_difference_quotient():
    pair = load_case("tractor28x43")
    m = ContactModel(pair, ContactSettings(samples=15, slices=1))
    s = sensitivity(pair, pair.baseline, model=m)
    rows, kinds = m.rows_of(pair.baseline)
    c = 1  # pinion.tip_mag_m
    hp, hm = rows.copy(), rows.copy()
    hp[0, c] += 0.1e-6
    hm[0, c] -= 0.1e-6
    f = m.evaluate_rows(np.vstack([hp, hm]), kinds).ppte_m * 1e6
    assert s["pinion.tip_mag"]["central"] == pytest.approx((f[0] - f[1]) / 0.2, rel=1e-9)
    # a zero magnitude cannot shrink: only the forward value
    z = sensitivity(pair, None, model=m)
    assert z["pinion.tip_mag"]["backward"] is None and z["pinion.tip_mag"]["one_sided"] == "forward"


@pytest.mark.parametrize("argv, field", [
    (["analyze", "tractor28x43", "--draws", "10"], "--draws"),
    (["analyze", "tractor28x43", "--scatter", "wobble=1um"], "--scatter"),
    (["analyze", "tractor28x43", "--scatter", "magnitude=1um", "--draws", "0"], "--draws"),
    (["optimize", "tractor28x43", "--robust-stat", "q95"], "--robust-stat"),
    (["optimize", "tractor28x43", "--algorithm", "de", "--robust-scatter", "magnitude=1um", "--robust-stat", "q99"],
     "--robust-stat"),
    (["map", "tractor28x43", "--draws", "5"], "--draws"),
    # map's flag is --scatter (was named --robust-scatter, optimize's flag, in the error)
    (["map", "tractor28x43", "--samples", "15", "--grid", "3", "--scatter", "wobble=1um"], "--scatter: unknown"),
    (["optimize", "tractor28x43", "--robust-scatter", "wobble=1um"], "--robust-scatter: unknown"),
])
def test_bad_scatter_input_exits_2_naming_the_flag(capsys, argv, field, tmp_path):
    code = main(argv + ["--out", str(tmp_path / "o")])
    _, err = capsys.readouterr()
    assert code == 2 and f"gearmod: error: {field}" in err


def test_map_scatter_and_robust_nsga2_both(capsys, tmp_path):
    code, out, _ = run(capsys, "map", "tractor28x43", "--samples", "15", "--grid", "3", "--json",
                       "--scatter", "magnitude=2um", "--draws", "6")
    assert code == 0
    d = json.loads(out)
    assert d["scatter"]["robust_stat"] == "q95" and d["scatter"]["draws"] == 6
    code, out, _ = run(capsys, "optimize", "tractor28x43", "--samples", "15", "--objective", "both",
                       "--algorithm", "nsga2", "--pop", "8", "--generations", "2", "--robust-scatter",
                       "magnitude=2um", "--robust-stat", "mean", "--draws", "4", "--json", "--out", str(tmp_path / "r"))
    assert code == 0
    rec = json.loads(out)
    assert rec["settings"]["robust_stat"] == "mean" and rec["front"]
    b = rec["best"]["robust"]
    assert b["statistic"] == "mean" and b["ppte_um_mean"] == pytest.approx(rec["best"]["ppte_um"])
