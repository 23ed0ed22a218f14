"""gearmod report: folder formats, the data inlined in the page, and the one-line errors."""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest

from gearmod.report import main, make_report, save_run_json
from gearmod.report.data import knee_and_extremes


def _html(path) -> str:
    return path.read_text(encoding="utf-8")


def _self_contained(html: str) -> None:
    """No external script, style sheet, image or font: everything the page loads is inline."""
    assert not re.search(r"<script[^>]+\bsrc\s*=", html, re.I)
    assert not re.search(r"<link[^>]+\bhref\s*=", html, re.I)
    assert not re.search(r"<img[^>]+\bsrc\s*=\s*[\"']https?:", html, re.I)
    assert "Bokeh.embed" in html or "embed_items" in html


# --------------------------------------------------------------------------- knee and extremes
def test_knee_is_the_point_farthest_from_the_line_through_the_extremes():
    F = np.array([[0.0, 1.0], [0.6, 0.5], [0.1, 0.12], [1.0, 0.0], [0.3, 0.05]])
    knee, e1, e2 = knee_and_extremes(F)
    assert (e1, e2) == (0, 3)
    # distances to the line x + y = 1 (scaled objectives are the same here): 0.1, 0.78, 0.65
    assert knee == 2


def test_straight_front_has_no_knee_and_small_fronts_only_extremes():
    line = np.column_stack([np.linspace(0, 1, 5), np.linspace(1, 0, 5)])
    assert knee_and_extremes(line) == (None, 0, 4)
    assert knee_and_extremes(np.array([[1.0, 2.0], [2.0, 1.0]])) == (None, 0, 1)
    assert knee_and_extremes(np.zeros((0, 2))) == (None, None, None)


# --------------------------------------------------------------------------- optimize, two objectives
@pytest.fixture(scope="module")
def nsga_report(nsga_run, tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "nsga.html"
    assert main([str(nsga_run), "--out", str(out)]) == 0
    return out


def test_two_objective_report_inlines_front_panels_and_designs(nsga_run, nsga_report, bokeh_models):
    html = _html(nsga_report)
    _self_contained(html)
    rec = json.loads((nsga_run / "record.json").read_text())
    m = bokeh_models(html)
    for name in ("geometry", "convergence", "front", "ste_panel", "k_panel", "share_panel", "relief_pinion_panel",
                 "relief_gear_panel", "dyn_panel", "designs_table"):
        assert name in m, name
    d = m["designs"]["data"]
    n = len(rec["front"])
    assert len(d["label"]) == n + 1 and d["label"][-1] == "baseline"
    np.testing.assert_allclose(d["ppte_um"][:n], [e["ppte_um"] for e in rec["front"]], rtol=1e-12)
    np.testing.assert_allclose(d["max_pressure_MPa"][:n], [e["max_pressure_MPa"] for e in rec["front"]], rtol=1e-12)
    marks = d["marks"]
    assert sum("knee" in x for x in marks) == 1
    assert "least PPTE" in marks[0] and sum("least harmonics" in x for x in marks) == 1
    # every design has its panels; with the method's 15 samples the PPTE is max - min of the sampled
    # STE, so the panel curve (position-wise analysis) reproduces the record's PPTE (batch evaluation)
    p = m["panels"]["data"]
    assert all(p["has"])
    for i, e in enumerate(rec["front"]):
        ste = np.asarray(p["ste"][i], dtype=float)
        assert ste.shape == (15,)
        assert ste.max() - ste.min() == pytest.approx(e["ppte_um"], rel=1e-5)  # float32 storage: 6 digits
        k = np.asarray(p["k"][i], dtype=float)
        np.testing.assert_allclose(k * ste, k[0] * ste[0], rtol=1e-5)  # k = W/STE: k·STE is the load W
        share = np.asarray(p["share"][i], dtype=float).reshape(-1, 15)
        np.testing.assert_allclose(share.sum(axis=0), 1.0, atol=1e-5)  # the pairs carry the whole load
    # the reliefs: zero between the starts, the recorded magnitude at the tip of the pinion
    x = np.asarray(m["relief_pinion_selected"]["data"]["x"], dtype=float)
    y = np.asarray(p["rp"][0], dtype=float)
    prm = rec["front"][0]["params"]
    assert y[-1] == pytest.approx(prm["tip_mag_pinion"], rel=1e-5)
    mid = (x > prm["root_start_pinion"] + 0.01) & (x < prm["tip_start_pinion"] - 0.01)
    assert mid.any() and np.all(y[mid] == 0.0)
    # the baseline's curves differ from the optimised design's
    assert not np.allclose(np.asarray(p["ste"][n]), np.asarray(p["ste"][0]))
    # downloads: the DESIGN file of each row is the design of the record
    from gearmod.problems.variables import make_space

    from gearmod.spec import load_case

    pair = load_case("kahraman1997")
    space = make_space(pair, "8", "linear")
    tmp = nsga_report.parent / "row0.toml"
    tmp.write_text(d["toml"][0])
    from gearmod.spec import load_design

    x0 = space.from_modifications(load_design(tmp, pair))
    np.testing.assert_allclose(x0, [prm[k] for k in space.names], rtol=1e-9, atol=1e-9)
    assert d["csv"][0].splitlines()[0].startswith("label,marks,ppte_um")


def test_report_default_out_is_in_the_run_folder_and_json_summary(nsga_run, tmp_path, capsys):
    run = tmp_path / "run"
    shutil.copytree(nsga_run, run)
    assert main([str(run), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["report"] == str(run / "report.html") and doc["bytes"] == (run / "report.html").stat().st_size


def test_report_says_when_its_reanalysis_disagrees_with_the_record(nsga_run, tmp_path):
    # the run's own record: the re-analysis with the run's settings agrees, no note
    assert "the re-analysis differs from the record" not in _html(make_report(nsga_run, tmp_path / "r1.html"))
    # a record made with other settings (here: its PPTE values 1 % off) gets the note
    run = _damaged(nsga_run, tmp_path, lambda r: r["front"][1].__setitem__("ppte_um", 1.01 * r["front"][1]["ppte_um"]))
    assert "the re-analysis differs from the record (PPTE up to 1 %" in _html(make_report(run, tmp_path / "r2.html"))


def test_dynamics_option_computes_curves_of_the_marked_designs_only(nsga_run, tmp_path, monkeypatch, bokeh_models):
    import gearmod.report.data as D

    monkeypatch.setattr(D, "DYN_POINTS", 4)  # coarse: the test checks the plumbing, not the response
    out = make_report(nsga_run, tmp_path / "dyn.html", dynamics=True)
    m = bokeh_models(_html(out))
    d, p = m["designs"]["data"], m["panels"]["data"]
    for i, marks in enumerate(d["marks"]):
        n_up = len(p["up_x"][i])
        assert n_up == (4 if marks else 0), (d["label"][i], marks)
        if marks:
            assert len(p["dn_y"][i]) == 4 and np.all(np.asarray(p["up_x"][i]) > 0)  # rpm
            assert np.any(np.isfinite(np.asarray(p["up_y"][i], dtype=float)))


# --------------------------------------------------------------------------- single objective, other kinds
def test_single_objective_report_has_best_and_baseline(ga_run, tmp_path, bokeh_models):
    rec = json.loads((ga_run / "record.json").read_text())
    m = bokeh_models(_html(make_report(ga_run, tmp_path / "ga.html")))
    assert "front" not in m and "convergence" in m
    d = m["designs"]["data"]
    assert list(d["label"]) == ["best", "baseline"]
    assert d["ppte_um"][0] == pytest.approx(rec["best"]["ppte_um"], rel=1e-12)
    assert d["ppte_um"][1] == pytest.approx(rec["baseline"]["ppte_um"], rel=1e-12)
    assert all(m["panels"]["data"]["has"])


def test_run_without_a_feasible_design(nsga_run, tmp_path, bokeh_models):
    run = _damaged(nsga_run, tmp_path, lambda r: r.update(front=[], best=None))
    html = _html(make_report(run, tmp_path / "none.html"))
    assert "the run found no feasible design: the front is empty" in html
    d = bokeh_models(html)["designs"]["data"]
    assert list(d["label"]) == ["baseline"]


@pytest.mark.parametrize("kind", ["map", "harris", "dynamics", "analyze"])
def test_json_run_folders(json_runs, kind, tmp_path, bokeh_models):
    folder = json_runs[kind]
    doc = json.loads((folder / "record.json").read_text())
    assert doc["command"] == ("map" if kind == "harris" else kind)
    html = _html(make_report(folder, tmp_path / f"{kind}.html"))
    _self_contained(html)
    m = bokeh_models(html)
    assert "geometry" in m
    assert {"map": "map", "harris": "map", "dynamics": "dynamics", "analyze": "ste_panel"}[kind] in m


def test_analyze_folder_with_its_design_file_draws_the_reliefs(json_runs, tmp_path, bokeh_models):
    folder = tmp_path / "an"
    shutil.copytree(json_runs["analyze"], folder)
    assert "relief_pinion_panel" in bokeh_models(_html(make_report(folder, tmp_path / "a.html")))  # the baseline
    doc = json.loads((folder / "record.json").read_text())
    doc["design"] = "mine"
    (folder / "record.json").write_text(json.dumps(doc))
    html = _html(make_report(folder, tmp_path / "b.html"))
    assert "relief_pinion_panel" not in bokeh_models(html) and "no design.toml" in html
    (folder / "design.toml").write_text('case = "kahraman1997"\nlabel = "mine"\n[pinion.tip]\nstart_roll_deg = 24.0\n'
                                        'magnitude_um = 12.0\n')
    m = bokeh_models(_html(make_report(folder, tmp_path / "c.html")))
    assert "relief_pinion_panel" in m


def test_save_run_json_writes_strict_json(tmp_path):
    p = save_run_json({"case": "x", "v": float("nan"), "a": np.arange(2)}, tmp_path / "f", command="map")
    text = p.read_text()
    assert json.loads(text) == {"case": "x", "v": None, "a": [0, 1], "command": "map"}
    assert "NaN" not in text


# --------------------------------------------------------------------------- errors: one line, status 2
def _err(capsys, argv) -> str:
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("gearmod: error: "), err
    return lines[0]


def _damaged(nsga_run, tmp_path, edit):
    run = tmp_path / "bad"
    shutil.copytree(nsga_run, run)
    rec = json.loads((run / "record.json").read_text())
    text = edit(rec)
    (run / "record.json").write_text(text if isinstance(text, str) else json.dumps(rec))
    return run


def test_error_run_dir_missing_or_not_a_folder_or_not_a_run(capsys, tmp_path):
    assert "RUN_DIR: missing" in _err(capsys, [])
    assert "does not exist" in _err(capsys, [str(tmp_path / "nope")])
    f = tmp_path / "file.txt"
    f.write_text("x")
    assert "is not a folder" in _err(capsys, [str(f)])
    assert "no record.json" in _err(capsys, [str(tmp_path)])
    assert not list(tmp_path.glob("*.html"))


@pytest.mark.parametrize("edit, field", [
    (lambda r: '{"case": "kahraman1997", "front": [', "record.json: damaged"),
    (lambda r: "[1, 2]", "record.json: must be a JSON object"),
    (lambda r: '{"case": NaN}', "record.json: damaged"),
    (lambda r: json.dumps({"hello": 1, "world": []}), "RUN_DIR: record.json is not a gearmod run record"),
    (lambda r: r["front"][2].__setitem__("ppte_um", "abc"), "record.json:front[2].ppte_um: must be a finite number"),
    (lambda r: r["front"][1]["params"].__setitem__("tip_mag_gear", None), "record.json:front[1].params.tip_mag_gear"),
    (lambda r: r["front"][0]["params"].pop("tip_mag_gear"), "record.json:front[0].params: keys"),
    (lambda r: r.__setitem__("n_evals", "many"), "record.json:n_evals: must be an integer"),
    (lambda r: r["history"]["hypervolume"].pop(), "record.json:history.hypervolume: has"),
    (lambda r: r.__setitem__("front", None), "record.json:front: missing"),
    (lambda r: r.__setitem__("baseline", [1]), "record.json:baseline: must be an object"),
    (lambda r: r.__setitem__("command", "train"), "record.json:command: must be one of"),
])
def test_error_damaged_record(nsga_run, tmp_path, capsys, edit, field):
    run = _damaged(nsga_run, tmp_path, edit)
    line = _err(capsys, [str(run), "--out", str(tmp_path / "r.html")])
    assert line.startswith("gearmod: error: " + field), line
    assert not (tmp_path / "r.html").exists()


@pytest.mark.parametrize("text, field", [
    ("[1, 2]", "analyze.json: must be a JSON object"),
    ('{"case": NaN}', "analyze.json: damaged"),
    ('{"hello": 1}', "RUN_DIR: analyze.json is not a gearmod run record"),
])
def test_error_damaged_command_output_names_its_file(tmp_path, capsys, text, field):
    """A folder of `analyze --out DIR` holds analyze.json: its errors named record.json, a file not there."""
    run = tmp_path / "a"
    run.mkdir()
    (run / "analyze.json").write_text(text)
    line = _err(capsys, [str(run), "--out", str(tmp_path / "r.html")])
    assert line.startswith("gearmod: error: " + field), line


def test_error_record_that_is_not_a_regular_file(tmp_path, capsys):
    """record.json a link to /dev/zero was reported as 'no record.json'."""
    run = tmp_path / "dev"
    run.mkdir()
    (run / "record.json").symlink_to("/dev/zero")
    line = _err(capsys, [str(run), "--out", str(tmp_path / "r.html")])
    assert line.startswith("gearmod: error: RUN_DIR: ") and "record.json is not a regular file" in line, line


def test_error_case_not_builtin_or_mismatched(nsga_run, tmp_path, capsys):
    run = _damaged(nsga_run, tmp_path, lambda r: r.__setitem__("case", "my-pair"))
    line = _err(capsys, [str(run), "--out", str(tmp_path / "a.html")])
    assert "--case: the run's case 'my-pair' is not built-in" in line
    line = _err(capsys, [str(nsga_run), "--case", "tractor28x43", "--out", str(tmp_path / "b.html")])
    assert "--case" in line and "kahraman1997" in line


def test_error_out_not_writable_or_a_folder(nsga_run, tmp_path, capsys):
    assert "--out:" in _err(capsys, [str(nsga_run), "--out", str(tmp_path)])  # a folder
    assert "--out: folder" in _err(capsys, [str(nsga_run), "--out", str(tmp_path / "no" / "r.html")])
    assert "--out:" in _err(capsys, [str(nsga_run), "--out", str(tmp_path / "r.png")])
    f = tmp_path / "afile"
    f.write_text("")
    assert "--out:" in _err(capsys, [str(nsga_run), "--out", str(f / "r.html")])  # parent is a file
    # not writable: /proc refuses new files even for root; an output error, exit 3 (docs/contract.md#exit-status)
    assert main([str(nsga_run), "--out", "/proc/gearmod-report.html"]) == 3
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("gearmod: error: --out: "), lines


def test_error_bad_option_values(nsga_run, tmp_path, capsys):
    assert "--slices" in _err(capsys, [str(nsga_run), "--slices", "0", "--out", str(tmp_path / "a.html")])
    assert _err(capsys, [str(nsga_run), "--frobnicate"]).startswith("gearmod: error: report:")


def test_nan_free_inline_numbers(nsga_report):
    # strict JSON in the page: Bokeh writes non-finite numbers as {"type":"number","value":"nan"}
    html = _html(nsga_report)
    doc = re.search(r'<script type="application/json"[^>]*>(.*?)</script>', html, re.S).group(1)
    json.loads(doc, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))


def test_dynamic_objective_run(dynamic_run, tmp_path, bokeh_models):
    rec = json.loads((dynamic_run / "record.json").read_text())
    assert isinstance(rec["history"], list) and "settings" not in rec
    m = bokeh_models(_html(make_report(dynamic_run, tmp_path / "dynobj.html")))
    d = m["designs"]["data"]
    assert list(d["label"]) == ["best", "baseline"]
    assert d["dynamic_peak"][0] == pytest.approx(rec["best"]["dynamic_peak"], rel=1e-12)
    # the record has no contact pressure: the table takes the re-analysis' (finite, positive)
    assert np.all(np.asarray(d["max_pressure_MPa"], dtype=float) > 0)
    ste = np.asarray(m["panels"]["data"]["ste"][0], dtype=float)
    # converged evaluation: the PPTE comes from extrema refined on 4096 positions per cycle, the
    # panel shows 128 of them, so its range is a lower bound of the PPTE; 2 % bounds the miss of a
    # kink between display positions (slope x p_b/256; observed 0.3 % for this design)
    rng = ste.max() - ste.min()
    assert rng <= rec["best"]["ppte_um"] * (1 + 1e-6) and rng >= 0.98 * rec["best"]["ppte_um"]


@pytest.mark.parametrize("argv", [
    ["analyze", "tractor28x43", "--samples", "15"],
    ["map", "tractor28x43", "--x", "tip_mag_pinion", "--y", "tip_mag_gear", "--grid", "4", "--samples", "15"],
])
def test_a_folder_written_by_out_is_a_run_folder(tmp_path, argv):
    """`gearmod analyze|map --out DIR` writes DIR/<command>.json: the report takes that folder as it is."""
    from gearmod.cli import main as cli_main
    from gearmod.report import main as report_main

    out = tmp_path / "run"
    assert cli_main([*argv, "--out", str(out), "--no-progress"]) == 0
    assert (out / f"{argv[0]}.json").is_file()
    assert report_main([str(out), "--out", str(tmp_path / "r.html")]) == 0
    assert (tmp_path / "r.html").stat().st_size > 100_000
    (out / "record.json").write_text("{}")  # a record.json wins over <command>.json: and this one is damaged
    assert report_main([str(out), "--out", str(tmp_path / "r2.html")]) == 2


def test_helical_optimize_run_reports_its_slice_check(tmp_path, bokeh_models):
    """A helical run's report ended in an internal error (the kernel's per-slice contact kinds (M, J, S) against
    the per-slot loads (M, J)); it now draws, and says that the run's 10 slices do not resolve helical28x45's
    contact lines (its PPTE moves by about 0.05-0.06 µm at 20 slices, docs/theory.md#slice-convergence)."""
    from gearmod.cli import main as cli

    run = tmp_path / "helical"
    assert cli(["optimize", "helical28x45", "--pop", "4", "--generations", "1", "--samples", "15", "--out", str(run),
                "--no-progress"]) == 0
    html = _html(make_report(run, tmp_path / "h.html"))
    m = bokeh_models(html)
    assert list(m["designs"]["data"]["label"]) == ["best", "baseline"] and all(m["panels"]["data"]["has"])
    assert "slice check: from 10 to 20 face slices the PPTE of best" in html
    run2 = tmp_path / "helical20"
    assert cli(["optimize", "helical28x45", "--pop", "4", "--generations", "1", "--samples", "15", "--slices", "40",
                "--out", str(run2), "--no-progress"]) == 0
    html = _html(make_report(run2, tmp_path / "h2.html"))
    assert "slice check: from 40 to 80 face slices the PPTE of the marked designs and the baseline moves by" in html


def test_analyze_report_carries_the_numerical_warnings(tmp_path, capsys):
    from gearmod.cli import main as cli

    assert cli(["analyze", "helical28x45", "--samples", "15", "--json", "--no-progress"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["numerical_warnings"]  # 10 slices do not resolve helical28x45 (docs/theory.md#slice-convergence)
    save_run_json(doc, tmp_path / "an", command="analyze")
    html = _html(make_report(tmp_path / "an", tmp_path / "an.html"))
    assert "slice check: baseline at T1 = 300 N m: the PPTE changes by" in html
    assert "fast-model accuracy (face coupling independent" in html  # the record's statement, as a note
    doc["fast_model_accuracy"] = {"applies": True, "cells": 3}  # a forged statement is not a traceback
    save_run_json(doc, tmp_path / "an2", command="analyze")
    html = _html(make_report(tmp_path / "an2", tmp_path / "an2.html"))
    assert "statement is not of the expected form" in html


def test_lead_space_run_reports_its_space(tmp_path, bokeh_models):
    """A run with --variables lead or lead-pinion was refused: "none of the design spaces 8, 10, reparam"."""
    from gearmod.cli import main as cli

    for key in ("lead", "lead-pinion"):
        run = tmp_path / key
        assert cli(["optimize", "kahraman1997", "--variables", key, "--pop", "4", "--generations", "1", "--samples",
                    "15", "--out", str(run), "--no-progress"]) == 0
        html = _html(make_report(run, tmp_path / f"{key}.html"))
        assert f"{key} / linear" in html
        assert list(bokeh_models(html)["designs"]["data"]["label"]) == ["best", "baseline"]


@pytest.mark.parametrize("kind", ["map", "dynamics", "analyze"])
@pytest.mark.parametrize("flag", [["--dynamics"], ["--slices", "20"]])
def test_flags_of_an_optimize_report_are_refused_on_other_folders(json_runs, kind, flag, tmp_path, capsys):
    code = main([str(json_runs[kind]), "--out", str(tmp_path / "r.html"), *flag])
    err = capsys.readouterr().err
    assert code == 2 and f"gearmod: error: {flag[0]}: applies to the report of an optimize run" in err
    assert not (tmp_path / "r.html").exists()


def test_a_spec_named_like_a_built_in_case_is_not_drawn_as_the_built_in(tmp_path, capsys):
    """A spec file whose name is a built-in's (``gearmod show tractor28x43`` edited, or ``new-case --name``) was drawn
    as the built-in case (its geometry, spec and reliefs) with exit 0; the run's case_digest now refuses that."""
    from gearmod.cli import main as cli

    spec = tmp_path / "n2.toml"
    assert cli(["new-case", "--teeth", "28", "43", "--module", "3", "--face-width", "25", "--torque", "400",
                "--name", "tractor28x43", "--out", str(spec)]) == 0
    for cmd in (["analyze", str(spec), "--samples", "15"],
                ["map", str(spec), "--x", "tip_start_pinion", "--y", "tip_start_gear", "--grid", "2", "--samples",
                 "15"]):
        run = tmp_path / cmd[0]
        assert cli([*cmd, "--out", str(run), "--no-progress"]) == 0
        capsys.readouterr()
        assert main([str(run), "--out", str(tmp_path / f"{cmd[0]}.html")]) == 2
        assert "is not the built-in case of that name (its content differs)" in capsys.readouterr().err
        assert main([str(run), "--out", str(tmp_path / f"{cmd[0]}.html"), "--case", str(spec)]) == 0
    run = tmp_path / "builtin"
    assert cli(["analyze", "tractor28x43", "--samples", "15", "--out", str(run), "--no-progress"]) == 0
    assert main([str(run), "--out", str(tmp_path / "b.html")]) == 0


def test_an_analyze_folder_keeps_its_design_file(tmp_path, capsys):
    """A design labelled like the case's baseline got the case's reliefs drawn (its STE was the design's): an analyze
    folder of a --design run now holds the design's own design.toml, which the report draws."""
    from gearmod.cli import main as cli
    from gearmod.report import data as D
    from gearmod.report.run import load_run

    d = tmp_path / "d.toml"
    d.write_text('case = "tractor28x43"\nlabel = "baseline"\n[pinion.tip]\ntype = "linear"\nstart_roll_deg = 25.0\n'
                 'magnitude_um = 20.0\n[gear]\n', encoding="utf-8")
    run = tmp_path / "an"
    assert cli(["analyze", "tractor28x43", "--design", str(d), "--samples", "15", "--out", str(run),
                "--no-progress"]) == 0
    r = load_run(run)
    pair = D.resolve_case(r.record["case"], None, r.record.get("case_digest"))
    mods = D.analyze_design_mods(r, pair)
    assert mods.pinion.tip.magnitude_m == pytest.approx(20e-6) and pair.baseline.pinion.tip.magnitude_m != 20e-6
