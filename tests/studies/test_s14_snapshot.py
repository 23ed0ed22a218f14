"""The shipped snapshot of Study 14's rows (studies/data/s14_fe3d_population_rows.jsonl): the 3-D reference the
shipped fits and docs/REPRODUCTION.md's current Study 14 tables come from, kept in the repository so that a fresh
machine can refit and re-tabulate without rebuilding the 54 gears' 3-D tables (about 30 min on both cores).

What could go wrong and is checked here: the snapshot missing gears or holding error rows; its fast entries being of
another fast model than the shipped one (a model change without ``--refresh-fast`` of the snapshot: the tables in
REPRODUCTION would then not be of the shipped model); the shipped axial factor not being the fit to these rows."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

SNAPSHOT = Path(__file__).resolve().parents[2] / "studies" / "data" / "s14_fe3d_population_rows.jsonl"
FAST = ("independent_unmod", "independent_relieved", "elastic_unmod", "elastic_relieved")


@pytest.fixture(scope="module")
def rows():
    return {r["id"]: r for r in map(json.loads, SNAPSHOT.read_text(encoding="utf-8").splitlines()) if r}


def test_snapshot_is_the_whole_population_at_the_current_rule(load_study, rows):
    s14 = load_study("s14_fe3d_population")
    pop = s14.population()
    assert sorted(rows) == sorted(s14.pop_id(p) for p in pop)  # every gear, nothing else
    for p in pop:
        r = rows[s14.pop_id(p)]
        assert "error" not in r, r["id"]
        assert r["slices"] == 10 and r["n_profile"] == 9  # the study's defaults (S = 10, 9 profile positions)
        assert s14.row_layers_stale(r, p) is None, r["id"]  # the 3-D tables of the current layer rule
        assert len(r["loads"]) == 2 and all("fe3d_unmod" in ld and "fe3d_relieved" in ld for ld in r["loads"])


@pytest.mark.parametrize("gear", ["g00", "g31", "g37", "g45", "g41"])
def test_fast_entries_are_the_shipped_fast_model(load_study, rows, gear):
    """--refresh-fast with the shipped model reproduces the snapshot's fast entries. Tolerance 1e-9 relative: the
    refresh of the same rows agreed to 7e-15 (docs/REPRODUCTION.md Study 14, *A factor per face coupling*); a
    change of the fast model moves k0 by 1e-3 or more (the axial factor's change moved helical k0 by up to 4 %)."""
    s14 = load_study("s14_fe3d_population")
    row = next(r for k, r in rows.items() if k.startswith(gear + "_"))
    new = s14.refresh_fast(row)
    for a, b in zip(new["loads"], row["loads"], strict=True):
        for k in FAST:
            for q in ("k0_N_per_m", "ppte_um"):
                assert a[k][q] == pytest.approx(b[k][q], rel=1e-9), (gear, k, q)


def test_shipped_axial_factor_is_the_fit_to_the_snapshot(load_study, rows):
    """The shipped independent-slice factor (C, n = 2) is the least-squares C of studies/fit_helical_axial.py on the
    snapshot's fit half: its recorded k0 errors are these rows' and the sum of squares rises either side of C
    (±1 %: the fit rounds C to 4 digits, 1e-4 relative, far inside)."""
    from gearmod.compliance import face_coupling

    fit = load_study("fit_helical_axial")
    gears = fit.helical_rows(SNAPSHOT, "fit")
    assert len(gears) == 11
    blk = face_coupling.data()["helical_axial_deflection"]
    C, n = face_coupling.axial_coefficients()
    assert n == 2.0 and "fixed at 2" in blk["fitted_on"]["what"]
    e = fit.k0_errors(gears, C, n)
    assert fit.stats(e)["max_abs_dk0_rel"] == pytest.approx(blk["summary"]["fit_half"]["after"]["max_abs_dk0_rel"],
                                                            rel=1e-9)
    sse = float(np.sum(e * e))
    for c in (0.99 * C, 1.01 * C):
        assert float(np.sum(fit.k0_errors(gears, c, n) ** 2)) > sse


def test_shipped_elastic_coupling_is_the_joint_fit_recorded(load_study, rows):
    """The elastic coupling's shipped C, n and reflection r (helical_axial_deflection.elastic, helical_line_ends) are
    the ones ``fit_helical_axial.py --coupling elastic --line-ends --exponent 2 --targets --write`` recorded: the two
    blocks name each other's values, the normal-section tooth and the narrow-face factor, and the recorded target
    statistics of both halves are those of the snapshot's elastic entries, which
    test_fast_entries_are_the_shipped_fast_model ties to the shipped model (no model is evaluated here: the joint
    fit's objective costs 9 s per evaluation on the 11 gears, and a minimum check needs five, too slow for this CI's
    margin; the fit is reproduced by the command above, 7–9 min)."""
    from gearmod.compliance import face_coupling
    from gearmod.compliance.calibration_data import split_enabled

    fit = load_study("fit_helical_axial")
    ela = face_coupling.data()["helical_axial_deflection"]["elastic"]
    line = face_coupling.data()["helical_line_ends"]
    C, n = face_coupling.axial_coefficients("elastic")
    r = face_coupling.line_end_reflection()
    assert (C, n) == (ela["values"]["C"], ela["values"]["n"]) and n == 2.0
    assert ela["fitted_on"]["line_end_reflection"] == r and line["fitted_on"]["axial_C_n"] == [C, n]
    assert ela["fitted_on"]["normal_section"] is True is line["fitted_on"]["normal_section"]
    assert face_coupling.normal_section_enabled("elastic")
    # fitted with the elastic coupling's shipped narrow-face factor in place (face_coupling.narrow_coefficients)
    want_narrow = list(face_coupling.narrow_coefficients("elastic"))
    assert want_narrow[0] > 0.0
    assert ela["fitted_on"]["narrow_face_C0_n0"] == want_narrow == line["fitted_on"]["narrow_face_C0_n0"]
    # ... and with its tooth tables of the split-beam calibration (calibration_data.split_enabled)
    assert ela["fitted_on"]["split_beam"] is True is line["fitted_on"]["split_beam"] is split_enabled("elastic")
    # ... with the kernel along the helical tooth (kernel_module_m) and free face ends (face_end_coefficients)
    assert (ela["fitted_on"]["helix_kernel_length"] is True is line["fitted_on"]["helix_kernel_length"]
            is face_coupling.helix_kernel_length_enabled())
    ends = list(face_coupling.face_end_coefficients())
    assert ela["fitted_on"]["face_ends"] == line["fitted_on"]["face_ends"] == ends
    for half, key in (("fit", "fit_half"), ("held-out", "held_out_half")):
        res = [v for _, row in fit.helical_rows(SNAPSHOT, half) for ld in row["loads"]
               for v in fit.target_residuals(ld, {d: ld[f"elastic_{d}"] for d in ("unmod", "relieved")})]
        got, want = fit.target_stats(np.array(res)), ela["summary"][key]["targets_after"]
        assert got["k0_misses"] == want["k0_misses"] and got["ppte_misses"] == want["ppte_misses"], half
        # 1e-9: the fit's and the refresh's evaluations are the same computation (the refresh reproduced stored
        # entries to 7e-15, docs/REPRODUCTION.md Study 14); another C or r moves these by 1e-3 or more
        for q in ("max_k0_over_target", "max_ppte_over_target", "rms"):
            assert got[q] == pytest.approx(want[q], rel=1e-9), (half, q)


def test_elastic_coupling_meets_the_targets_on_the_held_out_spur_and_15_degree_gears(load_study, rows):
    """docs/REPRODUCTION.md Study 14, *The elastic coupling with the split beam* and *The kernel along the helical
    tooth*: with the shipped elastic coupling every held-out spur gear and every held-out β = 15° gear meets both of
    issue 17's targets (k0 within 3 %; |ΔPPTE| within max(5 % of the unmodified PPTE, 0.1 µm)), unmodified and
    relieved, at both loads, and the misses left are the 9 on the β = 30° gears (4 of 6; 15 on 5 before the kernel
    along the tooth), all of them PPTE: since the tooth's normal sections no held-out gear misses k0 (g49's +3.07 %
    before). The snapshot's elastic entries are the shipped model's (test_fast_entries_are_the_shipped_fast_model),
    so a model change that loses a target here fails."""
    fit = load_study("fit_helical_axial")
    misses: dict[int, list[str]] = {0: [], 15: [], 30: []}
    k0_misses = []
    for r in rows.values():
        if r["half"] != "held-out":
            continue
        beta = round(r.get("beta_deg", 0.0) or 0.0)
        for ld in r["loads"]:
            res = np.asarray(fit.target_residuals(ld, {d: ld[f"elastic_{d}"] for d in ("unmod", "relieved")}))
            misses[beta] += [r["id"][:3]] * int(np.sum(np.abs(res) > 1.0))
            k0_misses += [r["id"][:3]] * int(np.sum(np.abs(res[0::2]) > 1.0))
    assert misses[0] == [] and misses[15] == [], misses
    assert len(misses[30]) == 9 and sorted(set(misses[30])) == ["g39", "g45", "g49", "g51"]
    assert k0_misses == []


def test_tooth_block_extract_supports_the_readings(rows):
    """docs/REPRODUCTION.md Study 14, *What the helical PPTE misses and the tooth's normal sections*, on the shipped
    ``--tooth-block helical`` extract (studies/data/s14_tooth_block.json, the 3-D reference's tables transformed):
    its as-built variant is these rows' fe3d; the cross-profile geometric mean moves no PPTE by more than 0.075 µm
    (measured 0.069); making the face ends alike lowers the unmodified PPTE at 360 N/mm of every β = 30° gear with
    b/m ≤ 10 by at least 0.08 µm (measured 0.09–0.85) and moves no b/m = 20 gear's by more than 0.07 µm (0.06, g42);
    removing the shift between profile positions stiffens every β = 30° gear's k0, by 0.5–2.2 % (0.59–2.14)."""
    data = json.loads((SNAPSHOT.parent / "s14_tooth_block.json").read_text(encoding="utf-8"))
    assert len(data["rows"]) == 22
    for t in data["rows"]:
        v = t["variants"]
        for j, ld in enumerate(rows[t["id"]]["loads"]):
            for d in ("unmod", "relieved"):
                built = v["as_built"][j][d]
                assert built["ppte_um"] == pytest.approx(ld[f"fe3d_{d}"]["ppte_um"], rel=1e-9)
                assert built["k0_N_per_m"] == pytest.approx(ld[f"fe3d_{d}"]["k0_N_per_m"], rel=1e-9)
                assert abs(v["geometric_mean"][j][d]["ppte_um"] - built["ppte_um"]) <= 0.075
        if t["beta_deg"] != 30.0:
            continue
        drop = v["as_built"][1]["unmod"]["ppte_um"] - v["symmetric_ends"][1]["unmod"]["ppte_um"]
        if t["b_over_m"] <= 10.0:
            assert drop >= 0.08, t["id"]
        else:
            assert abs(drop) <= 0.07, t["id"]
        gain = v["unskewed"][1]["unmod"]["k0_N_per_m"] / v["as_built"][1]["unmod"]["k0_N_per_m"] - 1.0
        assert 0.005 < gain < 0.022, (t["id"], gain)


def test_neighbour_blocks_extract_supports_the_readings(rows):
    """docs/REPRODUCTION.md Study 14, *The neighbour teeth*, on the shipped ``--neighbour-blocks`` extract
    (studies/data/s14_neighbour_blocks.json: the 3-D reference's neighbour-tooth blocks, the face ends made alike).
    Its symmetric-ends variant is the ``--tooth-block`` extract's (the same reference and transform: equal to 1e-9).
    Spur controls (g08, g09, g30, g31): tooth ±1 responds with no shift along the face (|centroid| ≤ 0.03 m_n,
    measured 0.027) and making its block uniform along the face moves no PPTE by more than 0.02 µm (measured 0.013)
    nor k0 by more than 0.1 % (0.075 %), where removing it moves the unmodified PPTE at 360 N/mm by more than 0.5 µm on
    g09, g30, g31 (0.63–0.89): the coupling matters, and a spur pair's is face-blind. Helical b/m = 20: the shift is
    0.85–1.05 × the normal sections' k π m_n sin β, with its sign (measured 0.87–1.02). β = 30°: the face-uniform
    variant is stiffer at every load and design (k0 +0.3 … +2.0 %) and moves the 360 N/mm PPTE of g35, g36, g39 and
    g44 by more than 0.3 µm (0.315–0.331)."""
    data = json.loads((SNAPSHOT.parent / "s14_neighbour_blocks.json").read_text(encoding="utf-8"))
    blocks = {t["id"]: t for t in json.loads((SNAPSHOT.parent / "s14_tooth_block.json").read_text(
        encoding="utf-8"))["rows"]}
    got = {t["id"]: t for t in data["rows"]}
    assert sorted(got) == sorted([i for i in rows if i[:3] in ("g08", "g09", "g30", "g31")] + list(blocks))
    for i, t in got.items():
        v = t["variants"]
        assert len(v["symmetric_ends"]) == len(rows[i]["loads"]) == 2
        move = [v["face_uniform"][j][d]["ppte_um"] - v["symmetric_ends"][j][d]["ppte_um"]
                for j in range(2) for d in ("unmod", "relieved")]
        stiff = [v["face_uniform"][j][d]["k0_N_per_m"] / v["symmetric_ends"][j][d]["k0_N_per_m"] - 1.0
                 for j in range(2) for d in ("unmod", "relieved")]
        if i in blocks:
            for j in range(2):
                for d in ("unmod", "relieved"):
                    for q in ("ppte_um", "k0_N_per_m"):
                        assert v["symmetric_ends"][j][d][q] == pytest.approx(
                            blocks[i]["variants"]["symmetric_ends"][j][d][q], rel=1e-9)
        if t["beta_deg"] == 0.0:
            assert all(abs(g[f"tooth_{k:+d}"]["centroid_m"]) <= 0.03 * g["module_m"] for g in t["gears"]
                       for k in (-1, 1)), i
            assert max(map(abs, move)) <= 0.02 and max(map(abs, stiff)) <= 1e-3, i
            if i[:3] != "g08":
                assert v["removed"][1]["unmod"]["ppte_um"] - v["symmetric_ends"][1]["unmod"]["ppte_um"] > 0.5, i
            continue
        if t["b_over_m"] == 20.0:
            for g in t["gears"]:
                for k in (-1, 1):
                    ratio = g[f"tooth_{k:+d}"]["centroid_m"] / g[f"tooth_{k:+d}"]["formula_m"]
                    assert 0.85 <= ratio <= 1.05, (i, k, ratio)
        if t["beta_deg"] == 30.0:
            assert all(0.003 <= s <= 0.021 for s in stiff), (i, stiff)
            if i[:3] in ("g35", "g36", "g39", "g44"):
                assert max(abs(x) for x in move[2:]) > 0.3, (i, move)


def test_slot_coupling_extract_supports_the_readings(rows):
    """docs/REPRODUCTION.md Study 14, *The coupling between slots*, on the shipped ``--slot-coupling`` extract
    (studies/data/s14_slot_coupling.json: the fast model's and the 3-D reference's (face ends made alike) spring
    matrices, block means per slot offset, and the reference under the fast model's own blocks).

    The routing check: the elastic coupling with its wind-up moved into the matrix is the snapshot's elastic entries
    (1e-9 relative; measured 1e-14: the same solve with the series term summed in another place). The split: a slot's
    own block is within 2 % of the reference's on the spur controls (measured 0.985–1.011) and up to 9 % softer at
    β = 30° (1.004–1.090), while the fast model's coupling to the next slot (its wind-up, the same for every slot
    offset) is 0.30–0.75 × the reference's at β = 30° (measured 0.308–0.706; g49's 0.114, its rim term clipped to 0),
    where the spur controls' is 0.95–1.25 × (0.953–1.241; the thin-rim z = 50 g06 0.663) and β = 15° 0.6–1.0 ×
    (0.620–0.969). Under the fast model's own blocks the reference comes out softer at β = 30° (k0 −0.5 … −7.5 % at
    every load and design, but g48 within ±0.3 %: the fitted axial factor carries the coupling the fast model lacks),
    and its relieved PPTE
    at 360 N/mm lands within 0.15 µm of the reference's on g34, g35, g39, g41, g44, g48, g49, g50, g51 (measured ≤ 0.14;
    the elastic coupling's own is off by up to 0.74 µm there) but not on g36 or g45 (0.87, 0.31 µm), nor on g42, whose
    error is its own blocks' (0.26 µm, the elastic coupling's 0.24)."""
    data = json.loads((SNAPSHOT.parent / "s14_slot_coupling.json").read_text(encoding="utf-8"))
    blocks = {t["id"]: t for t in json.loads((SNAPSHOT.parent / "s14_tooth_block.json").read_text(
        encoding="utf-8"))["rows"]}
    got = {t["id"]: t for t in data["rows"]}
    spur = [i for i in rows if i[:3] in ("g06", "g08", "g09", "g17", "g30", "g31")]
    assert sorted(got) == sorted(spur + list(blocks))
    assert data["variants"] == ["fast_in_matrix", "fast_within", "fast_within_face_uniform"]
    for i, t in got.items():
        v, bm = t["variants"], t["block_means"]
        for j, ld in enumerate(rows[i]["loads"]):
            for d in ("unmod", "relieved"):
                for q in ("ppte_um", "k0_N_per_m"):
                    assert v["fast_in_matrix"][j][d][q] == pytest.approx(ld[f"elastic_{d}"][q], rel=1e-9), (i, j, d)
        own, nxt = bm["fast"]["0"] / bm["reference"]["0"], bm["fast"]["1"] / bm["reference"]["1"]
        if t["beta_deg"] == 0.0:
            assert abs(own - 1.0) <= 0.02, (i, own)
            assert 0.95 <= nxt <= 1.25 or i[:3] == "g06", (i, nxt)
            continue
        if t["beta_deg"] == 15.0:
            assert 0.6 <= nxt <= 1.0, (i, nxt)
            continue
        assert 1.0 <= own <= 1.09, (i, own)
        assert 0.30 <= nxt <= 0.75 or i[:3] == "g49", (i, nxt)
        sym = blocks[i]["variants"]["symmetric_ends"]
        soft = [v["fast_within"][j][d]["k0_N_per_m"] / sym[j][d]["k0_N_per_m"] - 1.0
                for j in range(2) for d in ("unmod", "relieved")]
        if i[:3] == "g48":
            assert all(abs(s) <= 0.003 for s in soft), (i, soft)
        else:
            assert all(-0.076 <= s <= -0.004 for s in soft), (i, soft)
        err = v["fast_within"][1]["relieved"]["ppte_um"] - sym[1]["relieved"]["ppte_um"]
        if i[:3] in ("g36", "g45"):
            assert abs(err) > 0.3, (i, err)
        elif i[:3] == "g42":
            assert 0.2 < err < 0.3, (i, err)
        else:
            assert abs(err) <= 0.15, (i, err)
    g49 = next(t["block_means"] for i, t in got.items() if i[:3] == "g49")
    assert g49["fast"]["1"] < 0.2 * g49["reference"]["1"]  # its rim term clipped to 0 (measured 0.114)


#: docs/REPRODUCTION.md Study 14, *The coupling between slots*, the oracle table: (axial C, fast face ends) → misses of
#: the issue's targets on the fit half and the held-out half of the twelve β = 30° gears, for the reference's coupling
#: between slots under the fast model's own blocks (``--slot-coupling`` with ``--axial C,2 --fast-face-ends``)
ORACLE_MISSES = {("0", "on"): (18, 12), ("0.2", "on"): (16, 13), ("0.35", "on"): (12, 6),
                 ("0.7066", "on"): (12, 13), ("0.35", "off"): (23, 20)}
#: the same with the reference's neighbour blocks face-uniform (``fast_within_face_uniform``)
ORACLE_MISSES_FACE_UNIFORM = {("0", "on"): (18, 21), ("0.2", "on"): (18, 17), ("0.35", "on"): (15, 9),
                              ("0.7066", "on"): (11, 17), ("0.35", "off"): (21, 18)}


@pytest.mark.parametrize("axial, ends", sorted(ORACLE_MISSES))
def test_slot_coupling_oracle_extracts_give_the_table(load_study, rows, axial, ends):
    """The shipped oracle runs (studies/data/s14_slot_coupling_axial_<C>_2_ends<on|off>.json): the reference's
    coupling between slots under the fast model's own blocks, the fast model with the axial C given and its face
    ends (the 3-D shapes' a, o) on or off, against the snapshot's fe3d entries (the reference as built: the swap
    replaces the blocks that making the ends alike changes). The misses are counted with the study's own targets
    (k0 3 %, PPTE max(5 % of the unmodified PPTE, 0.1 µm)) at both loads and designs, and are the table's, for the
    reference's neighbour blocks as built and face-uniform. The run records its fast options, and with the ends on the
    held-out relieved PPTE's misses at C 0.35 are on g45 and g51 only."""
    s14 = load_study("s14_fe3d_population")
    data = json.loads((SNAPSHOT.parent / f"s14_slot_coupling_axial_{axial}_2_ends{ends}.json").read_text(
        encoding="utf-8"))
    assert data["fast_options"] == {"axial": f"{axial},2", "fast_face_ends": ends}
    got = {t["id"]: t for t in data["rows"]}
    assert sorted(got) == sorted(i for i, r in rows.items() if r.get("beta_deg") == 30.0)
    counts = s14.target_misses(rows, data["rows"], ("fast_within", "fast_within_face_uniform"))
    for variant, want in (("fast_within", ORACLE_MISSES), ("fast_within_face_uniform", ORACLE_MISSES_FACE_UNIFORM)):
        assert (counts[variant]["fit"], counts[variant]["held-out"], counts[variant]["gears"]) == (
            *want[axial, ends], 12), variant
    if (axial, ends) == ("0.35", "on"):
        assert sorted(counts["fast_within"]["relieved_ppte_held_out"]) == ["g45", "g51"]
