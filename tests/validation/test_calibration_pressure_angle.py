"""The fast compliance model against gearmod's FE at pressure angles beyond the fit set's 20 deg.

The FE calibration (gearmod/compliance/data/calibration.json) was fitted on gears at α = 20° only; a
helical gear's thin-slice model uses its transverse section, α_t = 20.647° for helical28x45. The pairs
of tests/validation/pa_gears.py (helical28x45's transverse section as a spur pair; z 28/45 and a thin-rim
z 50/50 at α = 22.5 and 25°) compare the fast model with gearmod's own whole-gear plane-strain FE
(shipped tables, tests/data/fe_pa/, default coarse mesh, 36 roll angles), by the measures of the 20°
out-of-sample check (tests/validation/test_fast_model_out_of_sample.py) plus the per-gear fit residuals
of the calibration (b, ρ, single-tooth compliance; calibration.json ``fit_set[].residuals``). The FE is
gearmod's own model: this tests the calibration's generalisation in α, not a validation against
measurement.

Measured (``python tests/validation/test_calibration_pressure_angle.py`` prints the table; the 20°
controls of the same construction are printed when their tables are in $GEARMOD_CACHE, built by
``python tests/validation/pa_gears.py --build pa28x45_a20 ...`` into that folder; ``--record`` writes the
measurement into calibration.json ``validity.extended``): the table is in
docs/theory.md#calibration-validity-in-pressure-angle. Up to 22.5° every pair meets every target below; at
25° pa30x43_a25 misses the PPTE target (+0.44 µm against 0.34 µm; since the calibration refit of issue 17
pa50x50_a25 meets it), so the range stops at 22.5°.

Tolerances. Pair level: the targets of the 20° out-of-sample check (its docstring: single-pair compliance
5 % = issue 4's band; k_mean within 3 % and |ΔPPTE| ≤ max(5 % of the unmodified PPTE, 0.1 µm) = the
project's 3-D FE issue targets; k_pp 6 % a REGRESSION VALUE, see TOL_K_PP). Per gear: the fit set's own worst residuals
(calibration.json ``fit_set[].residuals``, read at run time, not copied): |b model − target| ≤ max over the
fit set (0.057), |ρ model / target − 1| ≤ max over the fit set (0.35), single-tooth max |fast/FE − 1| ≤
max over the fit set (0.084; the fit set since the joint refit: the original 19 gears and the population's
fit half) — "within the fit set's residual band" is the claim that extends
``validity.checked.pressure_angle_deg`` to 20 .. 25°.
"""

from __future__ import annotations

import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import fast_vs_fe  # noqa: E402
import pa_gears  # noqa: E402
from fast_vs_fe import failures  # noqa: E402

from gearmod.compliance import calibration as cal  # noqa: E402
from gearmod.compliance import fe  # noqa: E402
from gearmod.compliance.analytical import rim_modules, tooth_compliance  # noqa: E402
from gearmod.contact import ContactModel  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
NAMES = pa_gears.SHIPPED
N_POS = 64
N_PATH = 30  # studies/fit_calibration.py N_PATH

# the pair-level targets (TOL_PAIR, TOL_K_MEAN, TOL_PPTE_*) and failures(): tests/validation/fast_vs_fe.py
# REGRESSION VALUE, not a validation (k_pp has no stated target): measured worst inside the range 4.6 %
# (pa50x50_a225; 3.7 % for its 20° control, 4.4 % on tractor28x43's baseline in studies/fe_calibration.py)
# + 1.4 points margin
TOL_K_PP = 0.06


def checked_range() -> tuple[float, float]:
    lo, hi = cal.document()["validity"]["checked"]["pressure_angle_deg"]
    return lo, hi


def alpha_of(name: str) -> float:
    from gearmod.geometry import pair_geometry

    return math.degrees(pair_geometry(pa_gears.pair(name)).pinion.alpha)


def fit_band() -> dict:
    """The fit set's worst residuals (calibration.json), the per-gear band of this check."""
    rs = [e["residuals"] for e in cal.document()["fit_set"]]
    return {"b": max(abs(r["b_model_minus_target"]) for r in rs),
            "rho": max(abs(r["rho_model_over_target_minus_1"]) for r in rs),
            "single": max(r["single_tooth_fast_over_fe_minus_1"]["max_abs"] for r in rs)}


def gear_residuals(geo, which: str, table) -> dict:
    """The fit's residuals of one gear (as studies/fit_calibration.py computes them for the fit set)."""
    g = geo.pinion if which == "pinion" else geo.gear_
    shipped = cal.current()
    eps = cal.fit_path(geo, which, N_PATH)
    cross = np.diag(table.cross_q[table.T + 1])
    h_f = g.rf / g.ri
    t = cal.fit_targets(g, table.roll_rad, table.self_q, cross, eps, shipped.beam_factor_at(h_f))
    tc = tooth_compliance(g)
    err = (tc.at(eps, "q_tooth") + tc.at(eps, "q_foundation")) / np.interp(eps, table.roll_rad, table.self_q) - 1
    s_r = rim_modules(g)
    return {"alpha_deg": math.degrees(g.alpha), "z": int(g.z), "h_f": h_f,
            "b_model_minus_target": shipped.foundation_factor(h_f, g.z, s_r) - t["b"],
            "rho_model_over_target_minus_1": shipped.rim_term(h_f, g.z, s_r) / t["rho"] - 1,
            "single_tooth_max_abs": float(np.abs(err).max()), "beta_ls": t["beta_ls"]}


def measure(name: str) -> dict:
    """Fast vs FE on one pair (tests/validation/fast_vs_fe.py) plus the fit's residuals of its gears."""
    from gearmod.compliance import fe

    model = ContactModel(pa_gears.pair(name))
    t1, t2 = fe.fe_tables(model, build=False)  # a missing table is an error, never a gmsh run
    out = {"gears": [gear_residuals(model.geo, "pinion", t1)]}
    if model.geo.pinion.gear != model.geo.gear_.gear:
        out["gears"].append(gear_residuals(model.geo, "gear", t2))
    out.update(fast_vs_fe.measure_pair(model, pa_gears.relief(model), N_POS))
    return out


@pytest.fixture(scope="module")
def pa_cache(tmp_path_factory):
    """GEARMOD_CACHE pointing at a copy of the shipped tables (no gmsh, no home cache)."""
    yield from fast_vs_fe.shipped_cache(tmp_path_factory, pa_gears.DATA, "fe_pa_cache")


@pytest.fixture(scope="module")
def measured(pa_cache):
    return {n: measure(n) for n in NAMES}


#: the shipped pairs inside the checked range (the evidence of the extension) and above it (its limit)
INSIDE = tuple(n for n in NAMES if alpha_of(n) <= checked_range()[1] + 1e-9)
ABOVE = tuple(n for n in NAMES if n not in INSIDE)


def test_pairs_span_the_extended_range_and_are_inside_it():
    """The set reaches the top of the extended α range, the helical case's α_t included; every gear inside
    it is inside the checked range and Sainsot's (no other quantity extrapolated); the pairs above it are
    reported outside the fit, naming the pressure angle."""
    lo, hi = checked_range()
    assert lo == 20.0  # the fit set's own angle stays the lower end
    assert {round(alpha_of(n), 3) for n in INSIDE} == {20.647, hi}
    assert len([n for n in INSIDE if round(alpha_of(n), 9) == hi]) >= 3  # three constructions at the top of the range
    for name in INSIDE:
        for v in cal.validity(pa_gears.pair(name)):
            assert v.inside_fit and v.inside_sainsot, (name, v.reasons)
    assert ABOVE
    for name in ABOVE:
        for v in cal.validity(pa_gears.pair(name)):
            assert not v.inside_fit and any("pressure angle" in m for m in v.reasons), (name, v.reasons)


def test_extension_is_recorded_with_its_evidence():
    """calibration.json's checked α range is the fit set's, widened by the recorded extension only."""
    doc = cal.document()
    fit = [e["pressure_angle_deg"] for e in doc["fit_set"]]
    ext = [x for x in doc["validity"]["extended"] if x["quantity"] == "pressure_angle_deg"]
    assert len(ext) == 1
    lo, hi = ext[0]["range"]
    assert [min(min(fit), lo), max(max(fit), hi)] == list(checked_range())
    assert ext[0]["fit_set_range"] == [min(fit), max(fit)]
    assert ext[0]["test"].startswith("tests/validation/test_calibration_pressure_angle.py")
    recorded = {r["pair"] for r in ext[0]["results"]}
    assert set(NAMES) <= recorded
    # the FE reference's own mesh error (coarse vs 1.5 x finer, recorded by --record --convergence) is well
    # below the PPTE limits the range rests on (0.24 µm the smallest, hel28x45_t): under 0.05 µm and 0.5 %
    conv = ext[0]["mesh_convergence"]
    assert {c["pair"] for c in conv} == set(CONVERGENCE)
    for c in conv:
        for label in ("unmodified", "relieved"):
            assert abs(c[label]["ppte_coarse_minus_refined_um"]) < 0.05, c
            assert abs(c[label]["k_mean_coarse_over_refined_minus_1"]) < 0.005, c


def test_refit_keeps_the_extension():
    """studies/fit_calibration.py --write rebuilds `checked` from the fit set: the recorded extension (and its
    provenance line) must survive it, or a refit would silently put helical28x45 outside again."""
    fc = fast_vs_fe.study("fit_calibration")
    doc = cal.read(cal.DATA_FILE)
    new = fc.document(doc, fc.run_fit(doc, quick=True))
    assert new["validity"]["checked"] == doc["validity"]["checked"]
    assert new["validity"]["extended"] == doc["validity"]["extended"]
    assert new["provenance"]["validity_extended"] == doc["provenance"]["validity_extended"]
    doc["validity"].pop("extended")
    assert fc.document(doc, fc.run_fit(doc, quick=True))["validity"]["checked"]["pressure_angle_deg"] == [20.0, 20.0]


def test_range_ends_where_the_evidence_ends(measured):
    """Above the range a shipped pair misses a target (so the range is not widened further without new
    evidence); inside it none does. (Since the calibration refit of issue 17 pa50x50_a25 meets the targets,
    pa30x43_a25 misses the PPTE one: any shipped pair above the range missing is the claim.)"""
    assert any(failures(measured[n]) for n in ABOVE), {n: failures(measured[n]) for n in ABOVE}
    assert not any(failures(measured[n]) for n in INSIDE), {n: failures(measured[n]) for n in INSIDE}


def test_transverse_pair_is_the_helical_cases_section():
    """hel28x45_t's gears ARE the sections the thin-slice model of helical28x45 meshes: same FE table keys."""
    from gearmod.geometry import pair_geometry
    from gearmod.spec import load_case

    h = pair_geometry(load_case("helical28x45"))
    keys = [f"fe_{fe.table_key(g, fe.FEMeshSettings(), fe.N_ROLL, 'strain')}.npz" for g in (h.pinion, h.gear_)]
    assert keys == pa_gears.fixture_names("hel28x45_t")


def test_helical_case_is_inside_the_model(capsys):
    """With the range verified, `gearmod analyze helical28x45` exits 0 with no model warning (the pairs above
    the range stay outside: test_pairs_span_the_extended_range_and_are_inside_it)."""
    import json

    from gearmod.cli import main

    assert cal.validity_summary("helical28x45") == {"validity_status": 0, "model_warnings": []}
    capsys.readouterr()
    code = main(["analyze", "helical28x45", "--samples", "15", "--json"])
    out, err = capsys.readouterr()
    d = json.loads(out)
    assert code == 0 and d["outside_validity"] is False and d["model_warnings"] == [], (code, err)
    assert "warning" not in err


def test_fixture_keys_match_the_geometry():
    shipped = {f.name for f in pa_gears.DATA.glob("fe_*.npz")}
    want = {f for n in NAMES for f in pa_gears.fixture_names(n)}
    assert want == shipped
    total = sum(f.stat().st_size for f in pa_gears.DATA.glob("fe_*.npz"))
    assert total < 600_000  # small fixtures: 10 tables of about 53 kB each


@pytest.mark.fe
@pytest.mark.skipif(not fast_vs_fe.have_fe() and not __import__("os").environ.get("CI"),
                    reason="needs the fe extra (gmsh, scikit-fem); in CI a missing extra fails")
def test_shipped_fixture_is_current(pa_cache):
    """A fresh FE build of the 22.5° z = 28 gear equals its shipped table (tolerance 1e-6: same mesh and
    solve, BLAS rounding only)."""
    g = pa_gears.gears("pa28x45_a225")[0]
    shipped = fe.gear_table(g, build=False)
    fresh = fe.build_gear_table(g)
    assert np.allclose(fresh.self_q, shipped.self_q, rtol=1e-6, atol=0)
    assert np.allclose(fresh.cross_q[fresh.T + 1], shipped.cross_q[shipped.T + 1], rtol=1e-6, atol=0)


@pytest.mark.parametrize("name", NAMES)
def test_gear_residuals_within_the_fit_sets_band(measured, name):
    band = fit_band()
    for r in measured[name]["gears"]:
        assert abs(r["b_model_minus_target"]) <= band["b"], (name, r, band)
        assert abs(r["rho_model_over_target_minus_1"]) <= band["rho"], (name, r, band)
        assert r["single_tooth_max_abs"] <= band["single"], (name, r, band)


@pytest.mark.parametrize("name", INSIDE)
def test_pair_level_targets(measured, name):
    """Single-pair compliance, k_mean and PPTE of the unmodified and the relieved design within the
    targets of tests/validation/fast_vs_fe.py."""
    assert failures(measured[name]) == [], (name, measured[name])


@pytest.mark.parametrize("name", INSIDE)
def test_stiffness_peak_to_peak_regression(measured, name):
    """REGRESSION VALUE, not a validation (no source states a bound on k_pp): see TOL_K_PP."""
    assert fast_vs_fe.k_pp_error(measured[name]) < TOL_K_PP, (name, measured[name]["unmod:k_pp_N_per_m"])


def table(names) -> str:
    lines = [f"{'pair':14s} {'alpha':>6s} | {'1-pair':>6s} | {'k0 unmod/relieved':>17s} | {'k_pp':>6s} | "
             f"PPTE fast/FE-1 unmod (FE; delta) / relieved (FE; delta) | per gear: db, drho, single"]
    for n in names:
        r = measure(n)

        def rel(k, r=r):
            return r[k][0] / r[k][1] - 1

        gears = "; ".join(f"z{g['z']} {g['b_model_minus_target']:+.3f} {g['rho_model_over_target_minus_1']:+.3f} "
                          f"{g['single_tooth_max_abs']:.3f}" for g in r["gears"])
        lines.append(
            f"{n:14s} {r['gears'][0]['alpha_deg']:6.2f} | {r['pair_max']:6.1%} | {rel('unmod:k_mean_N_per_m'):+.1%} / "
            f"{rel('relieved:k_mean_N_per_m'):+.1%} | {rel('unmod:k_pp_N_per_m'):+.1%} | "
            f"{rel('unmod:ppte_m'):+.1%} ({r['unmod:ppte_m'][1] * 1e6:.2f}; "
            f"{(r['unmod:ppte_m'][0] - r['unmod:ppte_m'][1]) * 1e6:+.3f} µm) / {rel('relieved:ppte_m'):+.1%} "
            f"({r['relieved:ppte_m'][1] * 1e6:.2f}; "
            f"{(r['relieved:ppte_m'][0] - r['relieved:ppte_m'][1]) * 1e6:+.3f} µm)"
            f" | {gears}")
    return "\n".join(lines)


def record_row(name: str, r: dict) -> dict:
    """One pair's measured errors as recorded in calibration.json ``validity.extended[].results``."""
    def rel(k):
        return r[k][0] / r[k][1] - 1

    return {"pair": name, "alpha_deg": r["gears"][0]["alpha_deg"], "shipped_fe_tables": name in NAMES,
            "single_pair_max_abs_fast_over_fe_minus_1": r["pair_max"],
            "k_mean_fast_over_fe_minus_1": {"unmodified": rel("unmod:k_mean_N_per_m"),
                                            "relieved": rel("relieved:k_mean_N_per_m")},
            "k_pp_fast_over_fe_minus_1_unmodified": rel("unmod:k_pp_N_per_m"),
            "ppte_fe_um": {"unmodified": r["unmod:ppte_m"][1] * 1e6, "relieved": r["relieved:ppte_m"][1] * 1e6},
            "ppte_fast_minus_fe_um": {"unmodified": (r["unmod:ppte_m"][0] - r["unmod:ppte_m"][1]) * 1e6,
                                      "relieved": (r["relieved:ppte_m"][0] - r["relieved:ppte_m"][1]) * 1e6},
            "gears": r["gears"], "misses_targets": failures(r)}


#: the pairs of the mesh-convergence check of the FE reference (``--record --convergence``, gmsh needed)
CONVERGENCE = ("hel28x45_t", "pa50x50_a225", "pa30x43_a225", "pa50x50_a25")


def mesh_convergence(name: str, refine: float = 1.5) -> dict:
    """FE PPTE and k_mean of a pair on the default coarse mesh minus on a ``refine`` × finer one (builds the
    finer tables with gmsh): is the fast-vs-FE error larger than the FE's own mesh error?"""
    model = ContactModel(pa_gears.pair(name))
    out = {"pair": name, "refine": refine}
    for label, mods in (("unmodified", None), ("relieved", pa_gears.relief(model))):
        rows, kinds = model.rows_of(mods)
        a = fe.evaluate_batch_fe(model, rows, kinds)
        b = fe.evaluate_batch_fe(model, rows, kinds, fe_settings=fe.FEMeshSettings(refine=refine))
        out[label] = {"ppte_coarse_minus_refined_um": float(a["ppte_m"][0] - b["ppte_m"][0]) * 1e6,
                      "k_mean_coarse_over_refined_minus_1": float(a["k_mean_N_per_m"][0] / b["k_mean_N_per_m"][0] - 1)}
    return out


def record(rows: list[dict], lo: float, hi: float, convergence: list[dict] | None = None) -> None:
    """Write the extension of the checked α range and its evidence into calibration.json."""
    import datetime
    import subprocess

    from gearmod.io import write_json

    doc = cal.read(cal.DATA_FILE)
    fit = [e["pressure_angle_deg"] for e in doc["fit_set"]]
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                            timeout=10).stdout.strip() or "unknown"
    ext = {
        "quantity": "pressure_angle_deg", "range": [lo, hi], "fit_set_range": [min(fit), max(fit)],
        "why": "a helical gear is modelled by thin slices of its transverse section (alpha_t = 20.647 deg for "
               "helical28x45, tan alpha_t = tan alpha_n / cos beta); the fit set has 20 deg only",
        "evidence": "the shipped fast model vs gearmod's own whole-gear plane-strain FE (default coarse mesh, "
                    "36 roll angles; the fit's FE settings) on gear pairs outside the fit set at 20 (controls), "
                    "20.647, 22.5 and 25 deg (tests/validation/pa_gears.py): per gear the fit's residuals "
                    "(b, rho, single-tooth compliance) against the fit set's worst; per pair the targets of "
                    "the 20 deg out-of-sample check (single-pair compliance 5 %, k_mean 3 %, |dPPTE| <= "
                    "max(5 % of the unmodified PPTE, 0.1 um), unmodified and a 15 um tip-relieved design). "
                    "Up to 22.5 deg every pair meets every target and every gear's residuals lie inside the fit "
                    "set's; at 25 deg a pair misses the PPTE target (results[].misses_targets), so the range stops at "
                    "22.5 deg. "
                    "The PPTE error grows with alpha (up to about 0.3 um at 22.5 deg against up to 0.19 um for the "
                    "20 deg controls of the same gears): an FE comparison, not a validation against measurement.",
        "command": "python tests/validation/pa_gears.py --build; GEARMOD_CACHE=<folder with the 20/25 deg "
                   "control tables: python tests/validation/pa_gears.py --build <names> there> "
                   "python tests/validation/test_calibration_pressure_angle.py [--record]",
        "test": "tests/validation/test_calibration_pressure_angle.py (FE tables tests/data/fe_pa/)",
        "commit": commit, "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "results": rows,
    }
    old = next((x for x in doc["validity"].get("extended", []) if x["quantity"] == "pressure_angle_deg"), {})
    if convergence:
        ext["mesh_convergence"] = convergence
    elif "mesh_convergence" in old:  # the FE reference's own mesh error: independent of the fast model, kept
        ext["mesh_convergence"] = old["mesh_convergence"]
    v = doc["validity"]
    v["extended"] = [x for x in v.get("extended", []) if x["quantity"] != "pressure_angle_deg"] + [ext]
    v["checked"]["pressure_angle_deg"] = [min(min(fit), lo), max(max(fit), hi)]
    doc["provenance"]["validity_extended"] = (
        f"pressure_angle_deg {lo:g} .. {hi:g} deg from out-of-sample FE evidence, validity.extended "
        f"(tests/validation/test_calibration_pressure_angle.py --record, {ext['date']})")
    write_json(cal.DATA_FILE, doc, nonfinite="error")
    print(f"wrote {cal.DATA_FILE}")


if __name__ == "__main__":
    import os
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        extra = os.environ.get("GEARMOD_CACHE")
        for f in pa_gears.DATA.glob("fe_*.npz"):
            shutil.copy(f, Path(d) / f.name)
        have = set(NAMES)
        if extra:
            for f in Path(extra).glob("fe_*.npz"):
                shutil.copy(f, Path(d) / f.name)
            have |= {n for n in pa_gears.CONTROLS
                     if all((Path(d) / f).exists() for f in pa_gears.fixture_names(n))}
        os.environ["GEARMOD_CACHE"] = d
        names = [n for n in pa_gears.PAIRS if n in have]
        print(f"fit-set band (calibration.json): {fit_band()}")
        print(table(names))
        if "--record" in sys.argv:
            rows = [record_row(n, measure(n)) for n in names]
            ok = sorted({round(r["alpha_deg"], 9) for r in rows if not r["misses_targets"]})
            bad = [r["alpha_deg"] for r in rows if r["misses_targets"]]
            hi = max(a for a in ok if not any(b <= a for b in bad))
            conv = None
            if "--convergence" in sys.argv:
                conv = [mesh_convergence(n) for n in CONVERGENCE]
                for c in conv:
                    print(c)
            record(rows, 20.0, hi, conv)
