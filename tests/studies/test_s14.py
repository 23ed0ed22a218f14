"""Study 14 (issue 17 item 6: the fast model against the 3-D FE reference on a population of gears).

- the population and its split (no FE): >= 30 distinct gears, the fit and held-out halves disjoint,
  each half covering every level of every axis and holding helical gears at β = 15° and 30°;
- quick mode (two spur gears at b/m = 3, one per half, the --stiffness fe3d tables, ~30–70 s): k0 of the
  fast model and of the 3-D reference within a stated band, the relieved design lowering the PPTE in
  every model, the JSON summary per half, the figure, and a rerun that resumes (skips the gears already
  in rows.jsonl) instead of recomputing.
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


def test_s14_population_split_is_disjoint_and_spans_the_axes(load_study):
    s14 = load_study("s14_fe3d_population")
    pop = s14.population()
    ids = [s14.pop_id(p) for p in pop]
    assert len(pop) >= 30 and len(set(ids)) == len(ids)
    keys = ("z", "hf", "sR", "b_over_m")
    distinct = {tuple(p[k] for k in keys + ("x",)) + (p.get("beta_deg", 0.0),) for p in pop}
    assert len(distinct) == len(pop)  # distinct gears, not only ids
    fit = [p for p in pop if p["half"] == "fit"]
    held = [p for p in pop if p["half"] == "held-out"]
    assert len(fit) + len(held) == len(pop) and not {s14.pop_id(p) for p in fit} & {s14.pop_id(p) for p in held}
    assert abs(len(fit) - len(held)) <= 1
    for half in (fit, held):  # every level of every axis in both halves (x by its lattice level)
        assert {p["z"] for p in half} == set(s14.Z_LEVELS)
        assert {p["x_level"] for p in half} == set(s14.X_LEVELS)
        assert {p["hf"] for p in half} == set(s14.HF_LEVELS)
        assert {p["sR"] for p in half} == set(s14.SR_LEVELS)
        assert {p["b_over_m"] for p in half} == set(s14.B_LEVELS)
        # issue 17 item 6 asks for β = 0–30°: spur and both helix angles in each half
        assert {p.get("beta_deg", 0.0) for p in half} == {0.0, 15.0, 30.0}
        assert sum(p.get("beta_deg", 0.0) > 0 for p in half) >= 4
    # the ranges: z from <= 18 to >= 50, b/m = 3..20, thin rims, two load levels
    assert min(s14.Z_LEVELS) <= 18 and max(s14.Z_LEVELS) >= 50
    assert min(s14.B_LEVELS) <= 3 and max(s14.B_LEVELS) >= 20 and min(s14.SR_LEVELS) <= 1.5
    assert len(s14.LOADS_N_PER_MM) >= 2
    # the shift rule keeps x above the undercut limit where the lattice level is below it
    for p in pop:
        assert p["x"] >= p["x_level"] - 1e-12


def _run(out):
    cmd = [sys.executable, str(ROOT / "studies" / "s14_fe3d_population.py"), "--quick", "--out", str(out)]
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return r


@pytest.mark.fe
def test_s14_quick_and_resume(tmp_path):
    _run(tmp_path)
    doc = json.loads((tmp_path / "s14_fe3d_population.json").read_text())
    assert doc["n_gears"] == doc["n_ok"] == 2
    assert {r["half"] for r in doc["rows"]} == {"fit", "held-out"}
    summ = doc["summary"]
    assert set(summ) == {"fit", "held-out", "held-out, r_f/r_i >= 1.1", "held-out, spur",
                         "held-out, spur, r_f/r_i >= 1.1", "held-out, helical"}
    assert summ["held-out"]["n_gears"] == summ["held-out, spur"]["n_gears"] == 1  # quick mode: spur gears only
    assert summ["held-out, helical"]["n_gears"] == 0
    # the held-out maximum is the held-out gear's own worst load (one gear per half in quick mode)
    held = next(r for r in doc["rows"] if r["half"] == "held-out")
    worst = max(abs(e["independent_unmod"]["dk0_rel"]) for e in doc["errors"][held["id"]])
    assert summ["held-out"]["independent_unmod"]["max_abs_dk0_rel"] == pytest.approx(worst, rel=1e-12)
    # the fast model's fitted correction is the calibration's population extension, named with its values;
    # quick mode's gears: g00 (z = 18, h_f 1.345) takes the rim floor; g01 (z = 35, h_f 1.225) would take the
    # thin-rim term, which the joint refit set to zero (c_h = 0), so none
    from gearmod.compliance.calibration_data import document

    assert doc["correction"]["values"] == document()["population_extension"]["values"]
    terms = {r["i"]: r["extension_terms"] for r in doc["rows"]}
    assert terms == {0: ["rim_floor"], 1: []}
    assert all(r["extension_in_range"] for r in doc["rows"])
    for row in doc["rows"]:
        assert row["n_dofs"] > 10_000 and row["slices"] >= 1
        for ld in row["loads"]:
            ratio = ld["independent_unmod"]["k0_N_per_m"] / ld["fe3d_unmod"]["k0_N_per_m"]
            # Band: (1) the fast model's k0 against the 2-D plane-strain FE, within ±3 % on these two gears
            # (issue 17 states ±2.5 % out of sample except thin rims; this study's fe diagnostic measures
            # +2.6, +2.8 % (z = 18) and −2.3 % (z = 35)); (2) a face of finite width is at most as soft as
            # plane stress: the elastic compliance grows by <= 1/(1 − ν²) = 1.099 (ν = 0.3), and the 3-D
            # reference is not stiffer than plane strain. So 0.97 <= k0_fast / k0_fe3d <= 1.099 × 1.03.
            # Measured (b/m = 3, both loads, S = 10, the study's default since 2026-12-17; the shipped fast model,
            # the 9-position fe3d tables): 1.025, 1.026 (z = 18) and 1.029, 1.030 (z = 35). At the earlier
            # S = min(10, floor(b/d)) = 3, 2 (the fast model with the calibration's population extension, the
            # 9-position fe3d tables): 1.013, 1.014 (z = 18) and 1.028, 1.030 (z = 35); with the earlier
            # 3-position tables 1.052, 1.053 and 1.063, 1.064; before the extension 1.071, 1.075 and 1.041, 1.042.
            assert 0.97 <= ratio <= 1.099 * 1.03, (row["id"], ld["w_N_per_mm"], ratio)
            for model in ("fe3d", "independent", "elastic"):  # the relieved design relieves, in every model
                assert ld[f"{model}_relieved"]["ppte_um"] < ld[f"{model}_unmod"]["ppte_um"], (row["id"], model)
            # a higher load deflects more: the PPTE of the unmodified pair grows with the load
        assert row["loads"][1]["fe3d_unmod"]["ppte_um"] > row["loads"][0]["fe3d_unmod"]["ppte_um"]
    assert (tmp_path / "s14_fe3d_population.png").stat().st_size > 10_000
    lines = (tmp_path / "rows.jsonl").read_text().splitlines()
    assert len(lines) == 2
    r = _run(tmp_path)  # resumes: nothing recomputed, nothing appended
    assert (tmp_path / "rows.jsonl").read_text().splitlines() == lines
    assert r.stdout.strip().splitlines()[-1].startswith("2/2 gears")


def test_s14_profile_option_keeps_its_rows_apart(monkeypatch, load_study):
    """``--profile N`` (the reference's profile-grid check) changes the 3-D tables' grid and the row ids, so a
    convergence run never resumes from, or mixes with, rows of the default grid; bad values are refused."""
    from gearmod.compliance import fe3d_pair

    s14 = load_study("s14_fe3d_population")
    p = s14.population()[0]
    monkeypatch.setattr(fe3d_pair, "TABLE_GRID", dict(fe3d_pair.TABLE_GRID))
    default_id = s14.pop_id(p)
    # the shipped grid is the converged one (9 positions, docs/REPRODUCTION.md Study 14) and its ids carry no mark
    assert fe3d_pair.TABLE_GRID["n_profile"] == s14.DEFAULT_PROFILE == 9 and "_prof" not in default_id
    s14.set_table_profile(3)
    assert fe3d_pair.TABLE_GRID["n_profile"] == 3 and s14.pop_id(p) == default_id + "_prof3"
    s14.set_table_profile(9)
    assert s14.pop_id(p) == default_id
    with pytest.raises(SystemExit, match="--profile"):
        s14.set_table_profile(1)


def test_s14_rows_of_fewer_layers_than_the_rule_are_recomputed(load_study):
    """A finished row whose 3-D tables have fewer layers along the face than fe3d_pair.table_layers gives now (the
    4-layer rows of the wide helical gears before the layer rule) is stale, so the default command recomputes it
    rather than resuming a reference of another mesh; rows of the rule's layers, spur rows and error rows are
    resumed."""
    from gearmod.compliance import fe3d_pair

    s14 = load_study("s14_fe3d_population")
    pop = s14.population()
    wide = next(p for p in pop if p.get("beta_deg") == 30.0 and p["b_over_m"] == 20.0)
    spur = next(p for p in pop if not p.get("beta_deg") and p["b_over_m"] == 20.0)
    mesh4 = dict(fe3d_pair.TABLE_MESH)
    why = s14.row_layers_stale({"id": s14.pop_id(wide), "mesh": mesh4}, wide)
    assert why and "4 layers" in why
    n = int(why.split("gives ")[1])
    assert n > 4
    assert s14.row_layers_stale({"id": s14.pop_id(wide), "mesh": dict(mesh4, n_layers=n)}, wide) is None
    assert s14.row_layers_stale({"id": s14.pop_id(wide)}, wide)  # no layers recorded: the 4 of before
    assert s14.row_layers_stale({"id": s14.pop_id(spur), "mesh": mesh4}, spur) is None
    assert s14.row_layers_stale({"id": s14.pop_id(wide), "error": "x"}, wide) is None


def test_s14_default_is_ten_slices_and_near_field_choices_keep_their_rows_apart(tmp_path, load_study, capsys):
    """The study's default is S = 10 on every gear (the 3-D reference's near-field correction where Δz < d): the
    ContactModel's fe3d slice cap (cells of >= 2.5 Hertz half-widths) keeps 10 on all 54 gears (no FE: the cap is
    geometry), and those rows' ids carry no near-field mark; a non-default --near-field choice suffixes them (so a
    run never resumes from another choice's rows). --near-field sets the module switch for the run inside a with
    block: after main returns (here by a usage error) fe3d_pair.NEAR_FIELD is the shipped one again."""
    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    s14 = load_study("s14_fe3d_population")
    shipped = dict(fe3d_pair.NEAR_FIELD)
    assert (shipped["mode"], shipped["ends"], shipped["slice_cap"]) == s14.NEAR_FIELD_DEFAULT
    pop = s14.population()
    for p in pop:
        m = ContactModel(s14.spur_pair(p), ContactSettings(slices=s14.MAX_SLICES, stiffness="fe3d"))
        assert m.settings.slices == s14.MAX_SLICES == 10, p["i"]
    p = pop[45]  # β = 30°, b/m = 3: ⌊b/d⌋ = 2, so S = 10 takes the near-field correction
    default_id = s14.pop_id(p)
    assert "_nf" not in default_id and default_id.endswith("_b3_beta30")
    for kw, tail in ((dict(slice_cap=False), "_nfbelow_depth_mirror_uncapped"),
                     (dict(slice_cap="depth"), "_nfbelow_depth_mirror_depthcap"),
                     (dict(mode="always", ends="half_space"), "_nfalways_half_space")):
        with fe3d_pair.near_field_options(**kw):
            assert s14.pop_id(p) == default_id + tail
    assert s14.pop_id(p) == default_id
    with pytest.raises(SystemExit):  # the gear has no row in the empty --out: a usage error after --near-field
        s14.main(["--near-field", "always:half_space:uncapped", "--ste-trace", "45:1:unmod", "--out", str(tmp_path)])
    assert "--ste-trace: gear 45" in capsys.readouterr().err
    assert fe3d_pair.NEAR_FIELD == shipped
    with pytest.raises(SystemExit):
        s14.main(["--near-field", "below_depth:mirror:never", "--out", str(tmp_path)])
    assert "--near-field: the third field" in capsys.readouterr().err
    assert fe3d_pair.NEAR_FIELD == shipped


def test_s14_refresh_fast_reevaluates_only_the_fast_entries(monkeypatch, load_study):
    """--refresh-fast (no FE): a row whose fast entries were computed without the helical axial factor is
    reproduced by refresh_fast with the factor off (to rounding), and with the shipped factor only the fast
    entries change (a narrow helical gear, g45: softer, so k0 falls), the other models' entries and the
    relieved design kept as they were."""
    s14 = load_study("s14_fe3d_population")
    from gearmod.compliance import face_coupling
    from gearmod.contact import ContactModel, ContactSettings

    p = s14.population()[45]  # β = 30°, b/m = 3 (held-out)
    assert p["beta_deg"] == 30.0 and p["b_over_m"] == 3.0
    monkeypatch.setattr(face_coupling, "AXIAL_OVERRIDE", (0.0, 1.0))
    pair = s14.spur_pair(p)
    S = 2
    row = {"id": s14.pop_id(p), **p, "slices": S, "loads": []}
    for w in (360.0,):
        mdl = {n: ContactModel(pair, ContactSettings(slices=S, **kw)) for n, kw in s14.MODELS if n in s14.FAST}
        geo = mdl["independent"].geo
        W = w * 1e3 * geo.contact_width_m * np.cos(geo.base_helix_angle_rad)
        T = W * geo.pinion.rb
        ld = {"w_N_per_mm": w, "torque_Nm": T, "W_N": W, "relief_um": 9.0,
              "fe3d_unmod": {"k0_N_per_m": 1.5e8, "ppte_um": 7.0, "ste_mean_um": 20.0}}  # carried, not used
        for n, m in mdl.items():
            for lab, mods in (("unmod", None), ("relieved", s14.relieved(geo, 9e-6))):
                r = m.evaluate_rows(*m.rows_of(mods), T)
                ld[f"{n}_{lab}"] = {"k0_N_per_m": float(r.k_mean_N_per_m[0]), "ppte_um": float(r.ppte_m[0]) * 1e6,
                                    "ste_mean_um": float(r.ste_mean_m[0]) * 1e6}
        row["loads"].append(ld)
    same = s14.refresh_fast(row)
    for a, b in zip(same["loads"], row["loads"], strict=True):
        for k in ("independent_unmod", "independent_relieved", "elastic_unmod", "elastic_relieved"):
            for q in ("k0_N_per_m", "ppte_um"):
                assert a[k][q] == pytest.approx(b[k][q], rel=1e-12)
    monkeypatch.setattr(face_coupling, "AXIAL_OVERRIDE", None)
    new = s14.refresh_fast(row)
    assert new["fast_refreshed"]["helical_axial_C_n"] == list(face_coupling.axial_coefficients())
    assert new["fast_refreshed"]["helical_axial_C_n_elastic"] == list(face_coupling.axial_coefficients("elastic"))
    a, b = new["loads"][0], row["loads"][0]
    assert a["fe3d_unmod"] == b["fe3d_unmod"] and a["relief_um"] == b["relief_um"]
    for k in ("independent_unmod", "elastic_unmod", "independent_relieved"):
        assert a[k]["k0_N_per_m"] < 0.97 * b[k]["k0_N_per_m"]  # φ = 0.50 on each gear of g45 (b/m = 3, β = 30°)


def test_s14_ppte_split_counts_a_miss_unconverged_by_the_fast_models_own_step(monkeypatch, load_study):
    """--ppte-split (no FE): each record's PPTE error is the fast model's PPTE at the row's S minus the row's fe3d
    PPTE, a miss when beyond max(5 % of the unmodified fe3d PPTE, 0.1 µm); unconverged when the fast model's own
    step to the finer slicing exceeds that limit, or S is at most NARROW_SLICES (checked by moving it). g33 (β 15°,
    b/m 6, S = 5) with a finer slicing of 8 / 6 slices to keep it short."""
    s14 = load_study("s14_fe3d_population")
    from gearmod.contact import ContactModel, ContactSettings

    monkeypatch.setattr(s14, "SPLIT_SLICES", {"independent": 8, "elastic": 6})
    p = s14.population()[33]
    assert p["beta_deg"] == 15.0 and p["b_over_m"] == 6.0
    pair, S, w = s14.spur_pair(p), 5, 360.0
    m = ContactModel(pair, ContactSettings(slices=S))
    geo = m.geo
    T = w * 1e3 * geo.contact_width_m * np.cos(geo.base_helix_angle_rad) * geo.pinion.rb
    fast_u = float(m.evaluate_rows(*m.rows_of(None), T).ppte_m[0]) * 1e6
    ld = {"w_N_per_mm": w, "torque_Nm": T, "relief_um": 9.0,
          "fe3d_unmod": {"ppte_um": fast_u - 0.5}, "fe3d_relieved": {"ppte_um": 1.0}}  # a miss of +0.5 µm unmod.
    row = {"id": s14.pop_id(p), "half": p["half"], "b_over_m": 6.0, "beta_deg": 15.0, "slices": S, "loads": [ld]}
    recs = {(r["model"], r["design"]): r for r in s14.ppte_split(p, row)}
    assert set(recs) == {(n, d) for n in s14.FAST for d in ("unmod", "relieved")}
    limit = max(0.05 * (fast_u - 0.5), 0.1)
    ind = recs[("independent", "unmod")]
    assert ind["ppte_S_um"] == pytest.approx(fast_u, rel=1e-12) and ind["dppte_um"] == pytest.approx(0.5, rel=1e-9)
    assert ind["miss"] and ind["limit_um"] == pytest.approx(limit, rel=1e-12)
    for r in recs.values():
        assert r["S_fine"] == s14.SPLIT_SLICES[r["model"]]
        assert r["step_um"] == pytest.approx(r["ppte_fine_um"] - r["ppte_S_um"], rel=1e-12)
        assert r["unconverged"] == (abs(r["step_um"]) > r["limit_um"])  # S = 5 > NARROW_SLICES = 3
        assert r["miss"] == (abs(r["dppte_um"]) > r["limit_um"])
    monkeypatch.setattr(s14, "NARROW_SLICES", S)
    assert all(r["unconverged"] and r["reason"] is not None for r in s14.ppte_split(p, row))


def test_s14_corner_growth_splits_k0_growth_by_the_corner_contacts(load_study):
    """--corner-growth (fast models only here: no FE): per model k0 at the row's loads with the corner contacts past
    the tips (the rows' model, equal to a plain evaluation) and without them; the corner contacts only add stiffness
    (k0 path only ≤ extended), and the growth is k0(last load) / k0(first) − 1 of each. g45 (β 30°, b/m 3) at
    S = 4 to keep it short."""
    s14 = load_study("s14_fe3d_population")
    from gearmod.contact import ContactModel, ContactSettings

    p = s14.population()[45]
    pair = s14.spur_pair(p)
    m = ContactModel(pair, ContactSettings(slices=4))
    geo = m.geo
    loads = [{"w_N_per_mm": w, "torque_Nm": w * 1e3 * geo.contact_width_m * np.cos(geo.base_helix_angle_rad)
              * geo.pinion.rb} for w in (120.0, 360.0)]
    row = {"id": s14.pop_id(p), "half": p["half"], "beta_deg": 30.0, "slices": 4, "loads": loads}
    res = s14.corner_growth(p, row, models=s14.FAST)
    assert set(res["models"]) == set(s14.FAST) and res["w_N_per_mm"] == [120.0, 360.0]
    k_plain = float(m.evaluate_rows(*m.rows_of(None), loads[0]["torque_Nm"]).k_mean_N_per_m[0])
    ind = res["models"]["independent"]
    assert ind["extended"]["k0_N_per_m"][0] == pytest.approx(k_plain, rel=1e-12)
    for rec in res["models"].values():
        for tag in ("extended", "path_only"):
            k = rec[tag]["k0_N_per_m"]
            assert rec[tag]["growth"] == pytest.approx(k[1] / k[0] - 1.0, rel=1e-12) and rec[tag]["growth"] > 0.0
        assert all(a <= b * (1 + 1e-12) for a, b in zip(rec["path_only"]["k0_N_per_m"], rec["extended"]["k0_N_per_m"],
                                                          strict=True))
        assert rec["path_only"]["k0_N_per_m"][1] < rec["extended"]["k0_N_per_m"][1] * (1 - 1e-3)  # they carry load


def test_s14_cross_profile_correlation_of_a_known_table(monkeypatch, load_study):
    """--cross-profile on a synthetic 3-D table (no FE): self_q[a, j, b, l] = c_a c_b ρ^|a−b| K_jl with K symmetric,
    so the uniform-face response at the mid cell is U_ab = c_a c_b ρ^|a−b| Σ_j K_j,mid and R_ab = ρ^|a−b| exactly;
    the self ratio is the table's mid-cell diagonal over the fast block's q_a A_mid,mid."""
    import types

    s14 = load_study("s14_fe3d_population")
    from gearmod.compliance import face_coupling as fc
    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    p = s14.population()[45]
    pair = s14.spur_pair(p)
    fast = ContactModel(pair, ContactSettings(slices=4, face_coupling="elastic"))
    tooth, _ = fast.tooth_tables
    eps = np.linspace(tooth.roll_rad[0], tooth.roll_rad[-1], 5)
    S, b, rho = 4, fast.geo.contact_width_m, 0.8
    edges = np.linspace(-b / 2, b / 2, S + 1)
    c = np.linspace(1.0, 2.0, 5) * 1e-9
    K = np.exp(-np.abs(np.subtract.outer(np.arange(S), np.arange(S))) / 1.5)
    dist = np.abs(np.subtract.outer(np.arange(5), np.arange(5)))
    self_q = np.einsum("a,b,ab,jl->ajbl", c, c, rho ** dist, K) * 1e9
    tab = types.SimpleNamespace(roll_rad=eps, z_edges_m=edges, self_q=self_q, dz_m=b / S)
    monkeypatch.setattr(fe3d_pair, "fe3d_tables", lambda model, **kw: (tab, tab))
    row = {"id": s14.pop_id(p), "half": p["half"], "beta_deg": 30.0, "slices": S, "loads": []}
    res = s14.cross_profile(p, row)
    np.testing.assert_allclose(res["R"], rho ** dist, rtol=1e-12)
    g = fast.geo.pinion
    ends = fc.face_end_weights(g, fast.geo.hand_sign, 0)[::-1]  # (1, 1) while the ends are not enabled
    mats = fc.gear_face_matrices(0.5 * (edges[:-1] + edges[1:]), b / S, g.gear.face_width_m, fc.kernel_module_m(g),
                                 ends=ends)
    f = fc.profile_fraction(g, eps)
    q = fast.axial_factors[0] * tooth.at(eps)
    want = [self_q[a, 2, a, 2] / (q[a] * fc.blend(mats, np.full(S, f[a]))[2, 2]) for a in range(5)]
    np.testing.assert_allclose(res["self_ratio_fe3d_over_fast"], want, rtol=1e-12)


def test_s14_neighbour_block_transforms_and_offsets(load_study):
    """--neighbour-blocks' transforms of a 3-D table's neighbour blocks C[T + k, a, t, b, s]: uniform along the face
    keeps every block's sum over its cells and reciprocity between offsets k and −k (C_k[a, t, b, s] = C_−k[b, s, a,
    t]), makes each block constant over t and s and is idempotent; removing sets every neighbour block to 0; neither
    touches the loaded tooth's own entry (offset 0, not a number in the tables). The normal sections' offset of tooth k
    is k π m_n sin β along the face: 0 for spur, reversed for the gear and for a left-hand pinion."""
    from types import SimpleNamespace

    s14 = load_study("s14_fe3d_population")
    rng = np.random.default_rng(11)
    T, P, S = 2, 3, 4
    C = np.empty((2 * T + 1, P, S, P, S))
    for k in range(1, T + 1):
        C[T + k] = rng.normal(size=(P, S, P, S))
        C[T - k] = np.transpose(C[T + k], (2, 3, 0, 1))  # reciprocity
    C[T] = np.nan
    U = s14.neighbour_blocks_face_uniform(C)
    assert np.isnan(U[T]).all()
    for k in range(2 * T + 1):
        if k == T:
            continue
        np.testing.assert_allclose(U[k].sum(axis=(1, 3)), C[k].sum(axis=(1, 3)), rtol=1e-12)
        np.testing.assert_allclose(U[k], np.broadcast_to(U[k][:, :1, :, :1], U[k].shape), rtol=1e-15)
        np.testing.assert_allclose(U[2 * T - k], np.transpose(U[k], (2, 3, 0, 1)), rtol=1e-12)
    assert not np.allclose(U[T + 1], C[T + 1])
    np.testing.assert_allclose(s14.neighbour_blocks_face_uniform(U)[T + 1], U[T + 1], rtol=1e-15)
    R = s14.neighbour_blocks_removed(C)
    assert np.isnan(R[T]).all() and not R[:T].any() and not R[T + 1:].any()
    assert [n for n, _ in s14.NEIGHBOUR_BLOCK_VARIANTS] == ["symmetric_ends", "face_uniform", "removed"]
    g = SimpleNamespace(helix_angle_rad=math.radians(30.0), normal_module_m=0.003)
    want = math.pi * 0.003 * 0.5
    assert s14.neighbour_offset_m(g, +1, 0, +1) == pytest.approx(want, rel=1e-12)
    assert s14.neighbour_offset_m(g, -1, 0, +1) == pytest.approx(-want, rel=1e-12)
    assert s14.neighbour_offset_m(g, +1, 1, +1) == pytest.approx(-want, rel=1e-12)
    assert s14.neighbour_offset_m(g, +1, 0, -1) == pytest.approx(-want, rel=1e-12)
    assert s14.neighbour_offset_m(g, +2, 0, +1) == pytest.approx(2 * want, rel=1e-12)
    assert s14.neighbour_offset_m(SimpleNamespace(helix_angle_rad=0.0, normal_module_m=0.003), 1, 0, 1) == 0.0


def test_s14_slot_coupling_block_means_and_fast_within(load_study):
    """--slot-coupling's helpers on spring matrices C (K, J·S, J·S). The block mean of slot offset d is the mean entry
    over the slice pairs both on the path of contact of every slot pair |j − k| = d (both orders), so a matrix made of
    one constant per offset gives that constant back, and slices off the path do not count; an offset no pair reaches
    is None. fast_within_slots puts the fast model's own blocks plus its shared series term under the reference's
    blocks between slots: with the reference equal to fast + shared everywhere it is the reference, and otherwise its
    blocks between slots are the reference's and its own blocks the fast model's + shared. (That the evaluation takes
    the matrices is checked at run time: the partial fine grid must have been filled.)"""
    s14 = load_study("s14_fe3d_population")
    rng = np.random.default_rng(5)
    K, J, S = 3, 3, 4
    level = {0: 5.0, 1: 0.7, 2: 0.2}
    C = np.zeros((K, J, S, J, S))
    for j in range(J):
        for k in range(J):
            C[:, j, :, k, :] = level[abs(j - k)]
    on = np.ones((K, J, S), dtype=bool)
    on[:, 0, 0] = False  # a slice off the path: its entries (set huge) must not count
    C[:, 0, 0, :, :] = 1e9
    C[:, :, :, 0, 0] = 1e9
    got = s14.slot_block_means(C.reshape(K, J * S, J * S), on)
    assert got == pytest.approx({"0": 5.0, "1": 0.7, "2": 0.2}, rel=1e-12)
    assert s14.slot_block_means(C.reshape(K, J * S, J * S), on, max_offset=3)["3"] is None
    Cf = rng.normal(size=(K, J * S, J * S))
    shared = 0.25
    np.testing.assert_array_equal(s14.fast_within_slots(Cf, Cf + shared, S, shared), Cf + shared)
    Cr = rng.normal(size=(K, J * S, J * S))
    H = s14.fast_within_slots(Cf, Cr, S, shared)
    for j in range(J):
        for k in range(J):
            a, b = slice(j * S, (j + 1) * S), slice(k * S, (k + 1) * S)
            np.testing.assert_array_equal(H[:, a, b], Cf[:, a, b] + shared if j == k else Cr[:, a, b])
    assert s14.SLOT_COUPLING_VARIANTS == ("fast_in_matrix", "fast_within", "fast_within_face_uniform")
    from types import SimpleNamespace  # the output's name says which fast model the run had

    assert s14._fast_options_tail(SimpleNamespace(axial=None, fast_face_ends=None)) == ""
    assert s14._fast_options_tail(SimpleNamespace(axial="0.35,2", fast_face_ends="on")) == "_axial_0.35_2_endson"
    assert s14._fast_options_tail(SimpleNamespace(axial=None, fast_face_ends="off")) == "_endsoff"
    grid = {"roll1": np.zeros((4, J, S)), "roll2": np.zeros((4, J, S))}  # both models' positions must be the same
    s14._same_positions({"id": "g49"}, grid, dict(grid))
    for other in ({"roll1": np.zeros((4, J + 1, S)), "roll2": grid["roll2"]},
                  {"roll1": grid["roll1"], "roll2": np.full((4, J, S), 1e-6)}):
        with pytest.raises(RuntimeError, match="g49: the fast model's and the reference's positions differ"):
            s14._same_positions({"id": "g49"}, grid, other)


def test_s14_slot_coupling_refuses_without_the_partial_fine_grid(load_study, monkeypatch):
    """--slot-coupling puts its spring matrices in the elastic model's cache at the converged grids; without the
    partial fine grid (gearmod.engine.PARTIAL_FINE off) the evaluation would build the fine grid's own matrices and
    the variants would silently be the elastic coupling: refused before anything is built."""
    from gearmod import engine

    s14 = load_study("s14_fe3d_population")
    monkeypatch.setattr(engine, "PARTIAL_FINE", False)
    with pytest.raises(RuntimeError, match="PARTIAL_FINE"):
        s14._slot_coupling_fast(None, 10, {"id": "g49"}, None, {})


def test_s14_tooth_block_transforms(load_study):
    """--tooth-block's transforms of a 3-D single-tooth table Q[a, t, b, s]: the geometric mean keeps the own face
    blocks (a = b) and gives every cross-profile block √(Q_aa Q_bb) elementwise, so where the own blocks are
    proportional (the elastic coupling's are, c_a K) the uniform-face correlation R_ab of :func:`cross_profile` is
    1; the symmetric ends are the mean of Q and its mirror along the face, so they are
    mirror-invariant, leave a mirror-symmetric table alone and keep every load's total response along the face; the
    unskewed table has every block symmetric along the face, keeps reciprocity and every load's total response."""
    s14 = load_study("s14_fe3d_population")
    rng = np.random.default_rng(7)
    P, S = 4, 5
    X = rng.normal(size=(P * S, P * S))
    Q = (X @ X.T + P * S * np.eye(P * S)).reshape(P, S, P, S) * 1e-10  # SPD, no symmetry along the face
    G = s14.tooth_block_geometric_mean(Q)
    for a in range(P):
        np.testing.assert_array_equal(G[a, :, a, :], np.clip(Q[a, :, a, :], 0.0, None))
    D = np.clip(np.einsum("atas->ats", Q), 0.0, None)
    np.testing.assert_allclose(G[1, :, 3, :], np.sqrt(D[1] * D[3]), rtol=1e-12)
    assert not np.allclose(G, Q, rtol=1e-3, atol=0.0)  # the random table's cross blocks are not geometric means
    c = np.array([1.0, 1.5, 2.0, 3.0])  # own blocks proportional (c_a K): R_ab = 1, as the elastic block's
    Qp = np.einsum("a,b,ts->atbs", c, c, D[0]) * 0.5 + 0.5 * Q  # cross blocks free, own blocks c_a² K + ½ Q_aa
    Qp[np.arange(P), :, np.arange(P), :] = np.einsum("a,ts->ats", c * c, D[0])
    U = s14.tooth_block_geometric_mean(Qp)[:, :, :, S // 2].sum(axis=1)
    np.testing.assert_allclose(U / np.sqrt(np.outer(np.diag(U), np.diag(U))), np.ones((P, P)), rtol=1e-12)
    E = s14.tooth_block_symmetric_ends(Q)
    np.testing.assert_allclose(E, E[:, ::-1, :, ::-1], rtol=1e-15)
    np.testing.assert_allclose(E.sum(axis=(1, 3)), Q.sum(axis=(1, 3)), rtol=1e-12)
    np.testing.assert_allclose(s14.tooth_block_symmetric_ends(E), E, rtol=1e-15)
    assert not np.allclose(E, Q, rtol=1e-3, atol=0.0)
    U = s14.tooth_block_unskewed(Q)
    np.testing.assert_allclose(U, np.transpose(U, (0, 3, 2, 1)), rtol=1e-15)  # each block symmetric along the face
    np.testing.assert_allclose(U, np.transpose(U, (2, 3, 0, 1)), rtol=1e-15)  # reciprocity kept
    np.testing.assert_allclose(U.sum(axis=(1, 3)), Q.sum(axis=(1, 3)), rtol=1e-12)
    np.testing.assert_allclose(s14.tooth_block_unskewed(U), U, rtol=1e-15)
    assert not np.allclose(U, Q, rtol=1e-3, atol=0.0)
    assert [n for n, _ in s14.TOOTH_BLOCK_VARIANTS] == ["as_built", "geometric_mean", "symmetric_ends", "unskewed",
                                                        "unskewed_symmetric_ends"]


def test_s14_axial_option_names_a_bad_value(load_study, capsys):
    """--axial C,N: two non-negative numbers, else a usage error naming the flag; not with --no-axial; and
    --ste-trace's ID:LOAD:DESIGN checked before any model is built."""
    s14 = load_study("s14_fe3d_population")
    for bad in ("1.0", "a,b", "-1,1", "nan,1"):
        with pytest.raises(SystemExit):
            s14.main(["--axial", bad, "--refresh-fast"])
        assert "--axial" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        s14.main(["--axial", "1,1", "--no-axial", "--refresh-fast"])
    assert "exclude each other" in capsys.readouterr().err
    for bad in ("1.5", "-0.1", "nan"):  # --reflection R: the contact-line end reflection, 0 .. 1
        with pytest.raises(SystemExit):
            s14.main(["--reflection", bad, "--refresh-fast"])
        assert "--reflection: a number in 0 .. 1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        s14.main(["--reflection", "0.5", "--no-line-ends", "--refresh-fast"])
    assert "exclude each other" in capsys.readouterr().err
    for bad in ("33:2:unmod", "33:1:crowned", "g33:1:unmod", "33"):  # --ste-trace ID:LOAD:DESIGN
        with pytest.raises(SystemExit):
            s14.main(["--ste-trace", bad])
        assert "--ste-trace" in capsys.readouterr().err


@pytest.mark.parametrize(("argv", "says"), [
    (["--ppte-split", "99"], "--ppte-split: '99' is not a gear of the population"),
    (["--ppte-split", "33,x"], "--ppte-split: 'x' is not a gear of the population"),
    (["--ppte-split", "33"], "--ppte-split: gear 33"),
    (["--ppte-split", "helical"], "--ppte-split: no helical gear has a row"),
    (["--ste-trace", "999:1:unmod"], "--ste-trace: '999' is not a gear of the population"),
    (["--ste-trace", "33:1:unmod"], "--ste-trace: gear 33"),
    (["--ste-trace", "33:2:unmod"], "--ste-trace: ID:LOAD:DESIGN"),
    (["--line-split", "99"], "--line-split: '99' is not a gear of the population"),
    (["--line-split", "33"], "--line-split: gear 33"),
    (["--line-split", "helical"], "--line-split: no helical gear has a row"),
    (["--cross-profile", "99"], "--cross-profile: '99' is not a gear of the population"),
    (["--cross-profile", "helical"], "--cross-profile: no helical gear has a row"),
    (["--corner-growth", "99"], "--corner-growth: '99' is not a gear of the population"),
    (["--corner-growth", "33"], "--corner-growth: gear 33"),
    (["--corner-growth", "helical"], "--corner-growth: no helical gear has a row"),
    (["--tooth-block", "99"], "--tooth-block: '99' is not a gear of the population"),
    (["--tooth-block", "helical"], "--tooth-block: no helical gear has a row"),
    (["--section-skew", "33"], "--section-skew: gear 33"),
    (["--section-skew", "helical"], "--section-skew: no helical gear has a row"),
    (["--neighbour-blocks", "99"], "--neighbour-blocks: '99' is not a gear of the population"),
    (["--neighbour-blocks", "33"], "--neighbour-blocks: gear 33"),
    (["--neighbour-blocks", "helical"], "--neighbour-blocks: no helical gear has a row"),
    (["--slot-coupling", "99"], "--slot-coupling: '99' is not a gear of the population"),
    (["--slot-coupling", "33"], "--slot-coupling: gear 33"),
    (["--slot-coupling", "helical"], "--slot-coupling: no helical gear has a row"),
    (["--fast-face-ends", "on"], "--fast-face-ends applies to --refresh-fast and --slot-coupling only"),
    (["--fast-face-ends", "on", "--tooth-block", "33"], "--fast-face-ends applies to --refresh-fast and"),
    (["--neighbour-kernel", "on"], "--neighbour-kernel applies to --refresh-fast only"),
    (["--neighbour-kernel", "on", "--slot-coupling", "33"], "--neighbour-kernel applies to --refresh-fast only"),
])
def test_s14_diagnostics_refuse_unknown_gears_and_missing_rows(tmp_path, argv, says):
    # the diagnostic flags read the rows of --out: an id outside the population, a gear without a row there (an
    # empty --out) or a malformed ID:LOAD:DESIGN is one usage line naming the flag (exit 2), not a traceback
    res = subprocess.run([sys.executable, str(ROOT / "studies" / "s14_fe3d_population.py"), *argv,
                          "--out", str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr[-2000:]
    assert "Traceback" not in res.stderr
    assert says in res.stderr.strip().splitlines()[-1]


def test_s14_narrow_face_only_with_refresh_fast_and_restored(load_study, capsys, tmp_path):
    """--narrow-face on|off re-evaluates the fast model only: without --refresh-fast it is refused naming the flag
    (the FE rows keep the shipped fast model), and a refresh leaves face_coupling.NARROW_OVERRIDE as it found it."""
    from gearmod.compliance import face_coupling

    s14 = load_study("s14_fe3d_population")
    with pytest.raises(SystemExit):
        s14.main(["--narrow-face", "on", "--out", str(tmp_path)])
    assert "--narrow-face applies to --refresh-fast only" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # no rows in the folder: refused, and the switch restored on the way out
        s14.main(["--narrow-face", "on", "--refresh-fast", "--out", str(tmp_path)])
    assert face_coupling.NARROW_OVERRIDE is None
