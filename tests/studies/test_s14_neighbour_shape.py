"""studies/s14_neighbour_shape.py: the transforms of the 3-D reference's neighbour-tooth tables, the single-gear sizes,
the donor choice, the refusals of its command line, and the shipped run's readings
(studies/data/s14_neighbour_shape_axial_0.35_2_endson.json; docs/REPRODUCTION.md Study 14, *What a coupling between
slots has to carry*)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "studies" / "data"
SNAPSHOT = DATA / "s14_fe3d_population_rows.jsonl"
EXTRACT = DATA / "s14_neighbour_shape_axial_0.35_2_endson.json"


def _reciprocal_table(rng, T: int, na: int, nf: int) -> np.ndarray:
    """A random (2T + 1, na, nf, na, nf) table with C_k[a, j, b, l] = C_−k[b, l, a, j] (what the 3-D tables have by
    Betti and rotational invariance) and row T NaN, as the tables."""
    C = np.full((2 * T + 1, na, nf, na, nf), np.nan)
    for k in range(1, T + 1):
        X = rng.uniform(0.1, 1.0, size=(na, nf, na, nf))
        C[T + k] = X
        C[T - k] = X.transpose(2, 3, 0, 1)
    return C


@pytest.fixture
def ns(load_study):
    return load_study("s14_neighbour_shape")


def test_translation_invariant_and_separable_tables(ns):
    """translation_invariant: each neighbour block a function of the face offset l − j only (per profile pair), each
    offset class's sum kept, reciprocity between k and −k kept, row T untouched (NaN), and a table that is already
    translation-invariant unchanged. separable: the face profile F[a, b, d] of each block of rank 1, reciprocity kept,
    and a table already separable unchanged."""
    rng = np.random.default_rng(17)
    T, na, nf = 2, 3, 5
    C = _reciprocal_table(rng, T, na, nf)
    ti = ns.translation_invariant(C)
    D = np.arange(nf)[None, :] - np.arange(nf)[:, None]
    for k in range(2 * T + 1):
        if k == T:
            assert np.isnan(ti[k]).all()
            continue
        for d in range(-nf + 1, nf):
            cls = ti[k].transpose(0, 2, 1, 3)[:, :, D == d]  # (a, b, pairs of offset d)
            np.testing.assert_allclose(cls, cls[:, :, :1] * np.ones_like(cls), rtol=1e-13)
            np.testing.assert_allclose(cls.sum(-1), C[k].transpose(0, 2, 1, 3)[:, :, D == d].sum(-1), rtol=1e-12)
    for k in range(1, T + 1):
        np.testing.assert_allclose(ti[T + k], ti[T - k].transpose(2, 3, 0, 1), rtol=1e-13)
    np.testing.assert_allclose(ns.translation_invariant(ti)[T + 1], ti[T + 1], rtol=1e-13)
    sep = ns.separable(C)
    for k in range(1, T + 1):
        F = ns._face_profile(sep[T + k])
        s = np.linalg.svd(F.reshape(-1, F.shape[-1]), compute_uv=False)
        assert s[1] < 1e-12 * s[0]  # rank 1
        np.testing.assert_allclose(sep[T + k], sep[T - k].transpose(2, 3, 0, 1), rtol=1e-12)
    np.testing.assert_allclose(ns.separable(sep)[T + 1], sep[T + 1], rtol=1e-12)
    assert not np.allclose(ti[T + 1], C[T + 1])  # the random table was not translation-invariant: it did change


def test_toeplitz_hankel_is_the_projection_onto_distance_and_end_kernels(ns):
    """toeplitz_hankel: a table of the form T(l − j) + H(l + j) per profile pair is unchanged; a random reciprocal table
    keeps its reciprocity; the approximation is at least as close as the translation-invariant one (whose Toeplitz
    matrices it contains: both are orthogonal projections, the mean per offset class is the Toeplitz one) and, with
    the face ends, closer on a table that has them; row T untouched. separable_toeplitz_hankel: its rank-1 part over
    profile pairs, still of the form, reciprocal, and exact on a table P(a, b) G(j, l) of the form."""
    rng = np.random.default_rng(11)
    T, na, nf = 1, 2, 5
    j, l_ = np.meshgrid(np.arange(nf), np.arange(nf), indexing="ij")
    Tt, H = rng.uniform(size=(na, na, 2 * nf - 1)), rng.uniform(size=(na, na, 2 * nf - 1))
    B = (Tt[:, :, l_ - j + nf - 1] + H[:, :, l_ + j]).transpose(0, 2, 1, 3)  # [a, j, b, l]
    C = np.full((2 * T + 1, na, nf, na, nf), np.nan)
    C[T + 1], C[T - 1] = B, B.transpose(2, 3, 0, 1)
    got = ns.toeplitz_hankel(C)
    np.testing.assert_allclose(got[T + 1], B, rtol=1e-12)
    assert np.isnan(got[T]).all()
    R = _reciprocal_table(rng, T, na, nf)
    th, ti = ns.toeplitz_hankel(R), ns.translation_invariant(R)
    np.testing.assert_allclose(th[T + 1], th[T - 1].transpose(2, 3, 0, 1), rtol=1e-12)
    err_th, err_ti = np.linalg.norm(th[T + 1] - R[T + 1]), np.linalg.norm(ti[T + 1] - R[T + 1])
    assert err_th <= err_ti + 1e-12
    E = np.full((2 * T + 1, na, nf, na, nf), np.nan)  # a Toeplitz block plus a bump where load and measure share an end
    E[T + 1] = (Tt[:, :, l_ - j + nf - 1] + 3.0 * np.exp(-(l_ + j))[None, None]).transpose(0, 2, 1, 3)
    E[T - 1] = E[T + 1].transpose(2, 3, 0, 1)
    assert np.linalg.norm(ns.toeplitz_hankel(E)[T + 1] - E[T + 1]) < 1e-9 < np.linalg.norm(
        ns.translation_invariant(E)[T + 1] - E[T + 1])
    # separable_toeplitz_hankel: rank 1 over profile pairs against cell pairs, of the Toeplitz + Hankel form,
    # reciprocal, and a table already of that form (P(a, b) times a Toeplitz + Hankel G) unchanged
    st = ns.separable_toeplitz_hankel(R)
    for k in (T - 1, T + 1):
        Y = st[k].transpose(0, 2, 1, 3).reshape(na * na, nf * nf)
        sv = np.linalg.svd(Y, compute_uv=False)
        assert sv[1] < 1e-12 * sv[0]
        np.testing.assert_allclose(ns.toeplitz_hankel(st)[k], st[k], rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(st[T + 1], st[T - 1].transpose(2, 3, 0, 1), rtol=1e-10)
    P = rng.uniform(size=(na, na))
    G = Tt[0, 0][l_ - j + nf - 1] + H[0, 0][l_ + j]
    S1 = np.full_like(C, np.nan)
    S1[T + 1] = (P[:, :, None, None] * G[None, None]).transpose(0, 2, 1, 3)
    S1[T - 1] = S1[T + 1].transpose(2, 3, 0, 1)
    np.testing.assert_allclose(ns.separable_toeplitz_hankel(S1)[T + 1], S1[T + 1], rtol=1e-10)


def test_donor_shape_keeps_the_size_and_aligns_by_tooth_offset(ns):
    """donor_shape: each neighbour block is the donor's block at the same tooth offset scaled to the gear's own mean;
    with another T (a donor with fewer teeth measured) the offsets align, and an offset the donor lacks keeps the
    gear's block; a block whose mean is not positive keeps the gear's; other flank grids are refused."""
    rng = np.random.default_rng(3)
    C = _reciprocal_table(rng, 3, 2, 4)
    D = _reciprocal_table(rng, 2, 2, 4)
    out = ns.donor_shape(C, D)
    for k in (-2, -1, 1, 2):
        assert out[3 + k].mean() == pytest.approx(C[3 + k].mean(), rel=1e-12)
        np.testing.assert_allclose(out[3 + k] / out[3 + k].mean(), D[2 + k] / D[2 + k].mean(), rtol=1e-12)
    for k in (-3, 3):
        np.testing.assert_array_equal(out[3 + k], C[3 + k])
    D2 = D.copy()
    D2[3] = -D2[3]  # a donor block of negative mean
    np.testing.assert_array_equal(ns.donor_shape(C, D2)[4], C[4])
    with pytest.raises(ValueError, match="the donor's flank grid"):
        ns.donor_shape(C, _reciprocal_table(rng, 3, 2, 5))


def test_spur_twin_tables_align_by_offset_shift_and_keep_reciprocity(ns):
    """spur_twin_tables: at zero shift each neighbour block is the twin's at the same tooth offset (an offset the twin
    lacks is 0; the loaded row untouched); a translation-invariant twin shifted by two cells is the same kernel moved
    by k·2 cells (inside the face), with reciprocity between k and −k kept for any table; other grids are refused."""
    rng = np.random.default_rng(5)
    C = _reciprocal_table(rng, 2, 2, 8)
    D = _reciprocal_table(rng, 1, 2, 8)
    ze = np.linspace(0.0, 8e-3, 9)  # cells of 1 mm
    out = ns.spur_twin_tables(C, ze, D, ze)
    np.testing.assert_array_equal(out[3], D[2])
    np.testing.assert_array_equal(out[1], D[0])
    assert not np.any(out[0]) and not np.any(out[4])
    assert np.isnan(out[2]).all()
    sh = ns.spur_twin_tables(C, ze, D, ze, shift_m=2e-3)
    np.testing.assert_allclose(sh[3], sh[1].transpose(2, 3, 0, 1), rtol=1e-12)  # C_k[a,j,b,l] = C_-k[b,l,a,j]
    f = rng.uniform(0.1, 1.0, size=(2, 2, 15))  # a kernel of l - j per profile pair
    ti = np.full((3, 2, 8, 2, 8), np.nan)
    d = np.arange(8)[None, :] - np.arange(8)[:, None] + 7  # [j, l] -> l - j + 7
    ti[2] = f[:, :, d].transpose(0, 2, 1, 3)
    ti[0] = ti[2].transpose(2, 3, 0, 1)
    moved = ns.spur_twin_tables(C, ze, ti, ze, shift_m=2e-3)
    for j in range(1, 6):  # load and measure points inside the face after the half shifts (±1 cell)
        for l_ in range(3, 7):
            np.testing.assert_allclose(moved[3][:, j, :, l_], ti[2][:, j, :, l_ - 2], rtol=1e-12)
    with pytest.raises(ValueError, match="the twin's flank grid"):
        ns.spur_twin_tables(C, ze, D, np.linspace(0.0, 9e-3, 9))


def test_spur_kernel_tables_keep_the_profile_part_and_the_size(ns):
    """spur_kernel_tables: a table that is already P_k(a, b) times the fitted kernel is returned as it is (the
    profile part and the size are the table's own, only the face shape is replaced); any table keeps each block's
    sum over the profile and face pairs to the rank-1 approximation's, keeps reciprocity (C_k[a, j, b, l] =
    C_−k[b, l, a, j]) and the loaded row; an all-zero block stays zero; neighbour_kernel_sigma is the documented form
    with the rim taken to 3 modules."""
    from gearmod.compliance import face_coupling as fc

    coeffs = {"1": {"a": 1.6, "b": 0.35, "c": 0.5, "w": 1.0}, "2": {"a": 2.7, "b": 0.5, "c": 0.0, "w": 1.2}}
    assert fc.neighbour_kernel_sigma(coeffs["1"], 36, 5.0) == pytest.approx(1.6 + 0.35 * 3.0 + 0.5 * 0.5)
    assert fc.neighbour_kernel_sigma(coeffs["1"], 18, 1.2) == pytest.approx(1.6 + 0.35 * 1.2 + 0.5)
    m, nf, na = 2e-3, 8, 3
    ze = np.linspace(0.0, 10 * m, nf + 1)
    rng = np.random.default_rng(3)
    C = np.full((5, na, nf, na, nf), np.nan)
    for k in (1, 2):
        P = rng.uniform(0.5, 1.0, size=(na, na))
        G = fc.neighbour_image_kernel(ze / m, fc.neighbour_kernel_sigma(coeffs[str(k)], 25, 2.0), coeffs[str(k)]["w"])
        C[2 + k] = P[:, None, :, None] * G[None, :, None, :]
        C[2 - k] = C[2 + k].transpose(2, 3, 0, 1)
    np.testing.assert_allclose(ns.spur_kernel_tables(C, ze, m, 25, 2.0, coeffs)[[0, 1, 3, 4]], C[[0, 1, 3, 4]],
                               rtol=1e-10)
    R = _reciprocal_table(rng, 2, na, nf)
    R[0] = 0.0
    R[4] = 0.0
    out = ns.spur_kernel_tables(R, ze, m, 25, 2.0, coeffs)
    assert np.isnan(out[2]).all() and not np.any(out[0]) and not np.any(out[4])
    np.testing.assert_allclose(out[3], out[1].transpose(2, 3, 0, 1), rtol=1e-10)
    P, G = ns.profile_face_parts(R[3])
    assert out[3].sum() == pytest.approx(P.sum() * G.sum(), rel=1e-10)
    assert G.sum(axis=1).mean() == pytest.approx(1.0, rel=1e-12)


def test_fitted_spur_neighbour_kernel_data():
    """The shipped fit (studies/fit_spur_neighbour_kernel.py --write: face_coupling.json's ``neighbour_kernel``) has
    both classes with the form's keys, the fit on the 16 spur gears of the fit half, its check on the 16 held-out
    spur gears and on the twelve β = 30° gears' spur twins, each with rms and worst gear within what
    docs/REPRODUCTION.md quotes (rms ≤ 0.045, worst ≤ 0.28 of a gear's largest entry, the worst at b/m = 3), and
    k = ±1's end image weight 1 to 2 % (a free end)."""
    from gearmod.compliance import face_coupling as fc

    doc = fc.data()["neighbour_kernel"]
    assert set(doc["classes"]) == {"1", "2"}
    for c in doc["classes"].values():
        assert {"a", "b", "c", "w", "fit", "held_out", "check", "sigma_over_m_range"} <= set(c)
        for part in ("fit", "held_out", "check"):
            assert c[part]["rms"] <= 0.045 and c[part]["worst"]["max_rel"] <= 0.28
            assert c[part]["worst"]["id"].split(" ")[0].endswith(("_b3", "_b3_beta30")), c[part]["worst"]
    assert doc["classes"]["1"]["w"] == pytest.approx(1.0, abs=0.02)
    assert "16 spur gears of Study 14's fit half" in doc["fitted_on"]


def test_twin_of_keeps_the_shift_unless_the_spur_tooth_is_undercut(load_study, ns):
    """twin_of: the gear with β = 0; g39's (z = 18, x = 0) is undercut as a spur gear, so it takes the spur
    population's shift for z 18, h_f 1.40 m and the level 0 (0.288), with a note saying so."""
    s14 = load_study("s14_fe3d_population")
    by = {p["i"]: p for p in s14.population()}
    twin, note = ns.twin_of(by[49])
    assert note is None and twin["beta_deg"] == 0.0 and twin["x"] == by[49]["x"]
    twin, note = ns.twin_of(by[39])
    assert twin["x"] == s14.spur_shift(18, 1.40, 0.0) == 0.288
    assert "undercut" in note and "0.288" in note
    spur18 = [p for p in s14.population() if p["z"] == 18 and not p.get("beta_deg")]
    assert spur18 and all(p["x"] == s14.spur_shift(18, p["hf"], p["x_level"]) > p["x_level"] for p in spur18)


def test_neighbour_over_own_is_the_mean_ratio_at_equal_profile_positions(ns):
    """neighbour_over_own: the mean of cross_q[T + k, a, :, a, :] over a and the cell pairs over the same mean of
    self_q; entries at other profile pairs (a ≠ b) do not count, and only the offsets the table has are given."""
    na, nf, T = 3, 4, 1
    self_q = np.full((na, nf, na, nf), 1e9)  # off the profile diagonal: must not count
    cross = np.full((2 * T + 1, na, nf, na, nf), 1e9)
    for a in range(na):
        self_q[a, :, a, :] = 2.0
        cross[T - 1, a, :, a, :] = 0.5
        cross[T + 1, a, :, a, :] = 0.5
    got = ns.neighbour_over_own(SimpleNamespace(self_q=self_q, cross_q=cross, T=T))
    assert got == pytest.approx({"-1": 0.25, "1": 0.25})


def test_donor_of_is_a_fit_gear_of_the_same_helix_and_face(load_study, ns):
    """donor_of: another gear of the fit half with the same β and b/m and a finished row; none for the only such
    gear (g48 is the fit half's only β = 30°, b/m = 6 gear) or when the candidates have no row or an error row."""
    s14 = load_study("s14_fe3d_population")
    pop = s14.population()
    done = {s14.pop_id(p): {"id": s14.pop_id(p)} for p in pop}
    by = {p["i"]: p for p in pop}
    assert ns.donor_of(by[49], pop, done)["i"] == 48
    assert ns.donor_of(by[51], pop, done)["i"] == 48
    assert ns.donor_of(by[45], pop, done)["i"] == 36
    assert ns.donor_of(by[36], pop, done)["i"] == 44
    assert ns.donor_of(by[48], pop, done) is None
    for q in (by[36], by[44]):
        done[s14.pop_id(q)] = {"id": s14.pop_id(q), "error": "x"}
    assert ns.donor_of(by[45], pop, done) is None


@pytest.mark.parametrize(("argv", "says"), [
    (["99"], "IDS: '99' is not a gear of the population"),
    (["33,x"], "IDS: 'x' is not a gear of the population"),
    (["helical"], "IDS: no helical gear has a row"),
    (["49"], "IDS: gear 49"),
    (["1"], "IDS: 1 is a spur gear; this diagnostic is of helical pairs"),
    (["49", "--axial", "1,x"], "--axial: two non-negative numbers C,N expected"),
    (["49", "--fast-face-ends", "maybe"], "--fast-face-ends: invalid choice"),
])
def test_neighbour_shape_refusals(tmp_path, argv, says):
    """A bad gear list, gears without rows in --out, a spur gear, a bad --axial or --fast-face-ends: one usage line
    naming the argument (exit 2), no traceback. --out holds the snapshot's row of gear 1 (a spur gear) only."""
    out = tmp_path / "out"
    out.mkdir()
    spur = next(line for line in SNAPSHOT.read_text(encoding="utf-8").splitlines() if line.startswith('{"id": "g01_'))
    (out / "rows.jsonl").write_text(spur + "\n", encoding="utf-8")
    res = subprocess.run([sys.executable, str(ROOT / "studies" / "s14_neighbour_shape.py"), *argv, "--out", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2, res.stderr[-2000:]
    assert "Traceback" not in res.stderr
    assert says in res.stderr.strip().splitlines()[-1]


def test_neighbour_shape_extract_supports_the_readings(ns):
    """The shipped run (the 12 β = 30° gears, the fast model with axial C 0.35 and the 3-D face ends) against the
    snapshot's fe3d entries: the misses it records are recounted with the study's targets, and docs/REPRODUCTION.md's
    readings hold (the bounds are the measured ranges, rounded outwards in the last digit):

    * ``as_built`` is ``--slot-coupling``'s ``fast_within`` of the same fast model, bit for bit (one computation);
    * the neighbour tables without their face ends (``translation_invariant``) lose what the reference's coupling
      gains: held-out misses 6 → 15, relieved PPTE misses on five held-out gears against two;
    * a profile part times a face part (``separable``) is the translation-invariant table to 0.2 % in k0 and 0.05 µm
      in PPTE;
    * a kernel of the distance along the face plus one of the distance to the face ends (``toeplitz_hankel``) gives
      most of it back: misses 13 / 8, k0 within 0.1 % of as built and the PPTE within 0.031 µm (g35, g39: 0.11 µm);
      and a profile part times such a face part (``separable_toeplitz_hankel``) is that to 0.2 % and 0.05 µm;
    * a donor's shape at b/m 6 and 20 gives the gear's own results to 0.7 % in k0 and 0.05 µm in PPTE, at b/m = 10
      (g34, z = 50, to g35 and g39, z = 25 and 18) up to 1.9 % softer;
    * single gear, the next tooth's mean coefficient over the own tooth's is the spur twin's × 0.93–1.17 at b/m ≥ 6
      and × 1.14–1.82 at b/m = 3; g39's twin (z = 18, x = 0 is undercut as a spur gear) takes the spur population's
      shift 0.288 and is × 0.77;
    * the spur twin's neighbour tables in place of the gear's own (``spur_twin``) give misses 14 / 5 (held-out
      relieved PPTE misses g35, g39), a distance plus end kernel of them (``spur_twin_toeplitz_hankel``) the same
      results to 0.006 µm and 1e-4 in k0 (13 / 5); without their face ends (``spur_twin_translation_invariant``)
      14 / 12, face-uniform (``spur_twin_uniform``) 13 / 13, moved by the normal section's offset
      (``spur_twin_shifted``) 16 / 7; against the gear's own tables (as built) k0 within 0.9 % on the b/m ≥ 6 gears
      but g35 and g51 (within 2.7 %), 0.7–7.6 % stiffer at b/m = 3;
    * the twin's profile part times the fitted face kernel (``spur_twin_kernel``) gives misses 14 / 4 (no held-out
      relieved PPTE miss), the twin's results to 0.4 % in k0 and 0.022 µm in PPTE (g35, g39: 0.125 µm);
    * the pair's next-slot coupling from the spur twin to the helical gear grows 1.09–1.72 × in the reference (b/m ≥ 6;
      1.78–3.40 × at b/m = 3) and shrinks to 0.69–0.87 × in the fast model; the helical reference's block means are
      ``--slot-coupling``'s, bit for bit."""
    rows = {r["id"]: r for r in map(json.loads, SNAPSHOT.read_text(encoding="utf-8").splitlines()) if r}
    data = json.loads(EXTRACT.read_text(encoding="utf-8"))
    assert data["fast_options"] == {"axial": "0.35,2", "fast_face_ends": "on"}
    assert data["variants"] == list(ns.VARIANTS)
    got = {t["id"]: t for t in data["rows"]}
    assert sorted(got) == sorted(i for i, r in rows.items() if r.get("beta_deg") == 30.0)
    counts = ns.misses(rows, data["rows"])
    assert counts == data["misses"]
    assert {k: (v["fit"], v["held-out"], v["gears"]) for k, v in counts.items()} == {
        "as_built": (12, 6, 12), "translation_invariant": (14, 15, 12), "separable": (14, 15, 12),
        "toeplitz_hankel": (13, 8, 12), "separable_toeplitz_hankel": (13, 8, 12), "donor_shape": (15, 12, 10),
        "spur_twin": (14, 5, 12), "spur_twin_shifted": (16, 7, 12), "spur_twin_translation_invariant": (14, 12, 12),
        "spur_twin_toeplitz_hankel": (13, 5, 12), "spur_twin_uniform": (13, 13, 12), "spur_twin_kernel": (14, 4, 12)}
    assert counts["spur_twin_kernel"]["relieved_ppte_held_out"] == []
    assert counts["as_built"]["relieved_ppte_held_out"] == ["g45", "g51"]
    assert sorted(counts["translation_invariant"]["relieved_ppte_held_out"]) == ["g35", "g39", "g45", "g49", "g51"]
    assert sorted(counts["toeplitz_hankel"]["relieved_ppte_held_out"]) == ["g39", "g45", "g49", "g51"]
    for name in ("spur_twin", "spur_twin_toeplitz_hankel"):
        assert sorted(counts[name]["relieved_ppte_held_out"]) == ["g35", "g39"]
    oracle = json.loads((DATA / "s14_slot_coupling_axial_0.35_2_endson.json").read_text(encoding="utf-8"))
    for t in oracle["rows"]:
        assert got[t["id"]]["variants"]["as_built"] == t["variants"]["fast_within"]

    def gaps(t, a, b):
        dk, dp = [], []
        for x, y in zip(t["variants"][a], t["variants"][b], strict=True):
            for d in ("unmod", "relieved"):
                dk.append(y[d]["k0_N_per_m"] / x[d]["k0_N_per_m"] - 1.0)
                dp.append(y[d]["ppte_um"] - x[d]["ppte_um"])
        return np.array(dk), np.array(dp)

    for t in got.values():
        dk, dp = gaps(t, "translation_invariant", "separable")
        assert np.abs(dk).max() < 0.002 and np.abs(dp).max() < 0.05, t["id"]
        dk, dp = gaps(t, "as_built", "toeplitz_hankel")
        lim = 0.11 if t["id"][:3] in ("g35", "g39") else 0.031
        assert np.abs(dk).max() < 0.001 and np.abs(dp).max() < lim, t["id"]
        dk, dp = gaps(t, "toeplitz_hankel", "separable_toeplitz_hankel")
        assert np.abs(dk).max() < 0.002 and np.abs(dp).max() < 0.05, t["id"]
        if t["donor"] is None:
            assert t["id"][:3] in ("g34", "g48") and t["variants"]["donor_shape"] is None
            continue
        dk, dp = gaps(t, "as_built", "donor_shape")
        if t["b_over_m"] in (6.0, 20.0):
            assert np.abs(dk).max() < 0.007 and np.abs(dp).max() < 0.05, t["id"]
        if t["id"][:3] in ("g35", "g39"):
            assert t["donor"].startswith("g34_") and -0.019 < dk.min() < -0.004 and dk.max() < 0.0, t["id"]
    slot = {t["id"]: t for t in json.loads((DATA / "s14_slot_coupling.json").read_text(encoding="utf-8"))["rows"]}
    for t in got.values():
        twin, hel = t["single_gear"]["spur_twin"], t["single_gear"]["helical"]
        pm = t["pair_block_means"]
        assert pm["helical"]["reference"] == slot[t["id"]]["block_means"]["reference"]  # one computation
        dk, dp = gaps(t, "spur_twin", "spur_twin_toeplitz_hankel")
        assert np.abs(dk).max() < 1e-4 and np.abs(dp).max() < 0.006, t["id"]
        dk, dp = gaps(t, "spur_twin", "spur_twin_kernel")  # the fitted face kernel in place of the twin's face shape
        assert np.abs(dk).max() < 0.004 and np.abs(dp).max() < (0.125 if t["id"][:3] in ("g35", "g39") else 0.022), \
            t["id"]
        dk, _ = gaps(t, "as_built", "spur_twin")
        if t["b_over_m"] == 3.0:
            assert 0.006 < dk.min() and dk.max() < 0.08, t["id"]
        else:
            assert np.abs(dk).max() < (0.028 if t["id"][:3] in ("g35", "g51") else 0.009), t["id"]
        ratio = hel["1"] / twin["1"]
        if t["id"].startswith("g39_"):  # its x = 0 spur twin is undercut: the spur population's shift instead
            assert "undercut" in t["spur_twin_note"] and "0.288" in t["spur_twin_note"]
            assert 0.76 <= ratio <= 0.78, ratio
        else:
            assert t["spur_twin_note"] is None
            assert (0.93 <= ratio <= 1.17) if t["b_over_m"] >= 6 else (1.14 <= ratio <= 1.82), (t["id"], ratio)
        # the pair's next-slot coupling from the spur twin to beta = 30 deg: the reference's grows, the fast model's
        # shared term shrinks; on the twins the fast model is 0.82-1.45 x the reference's below (g49 5.3)
        h, w = pm["helical"], pm["spur_twin"]
        ref_growth, fast_growth = h["reference"]["1"] / w["reference"]["1"], h["fast"]["1"] / w["fast"]["1"]
        assert (1.08 <= ref_growth <= 1.73) if t["b_over_m"] >= 6 else (1.77 <= ref_growth <= 3.41), t["id"]
        assert 0.68 <= fast_growth <= 0.88, t["id"]
        twin_ratio = w["reference"]["1"] / w["fast"]["1"]
        assert (5.2 <= twin_ratio <= 5.3) if t["id"].startswith("g49_") else (0.81 <= twin_ratio <= 1.46), t["id"]


@pytest.mark.parametrize("script", [["s14_neighbour_shape.py", "49"],
                                    ["s14_fe3d_population.py", "--slot-coupling", "49"]])
def test_foreign_out_and_broken_rows_end_with_a_message(tmp_path, script):
    """--out naming a file, a rows.jsonl cut by an interrupted write (its last line incomplete), and a rows.jsonl of
    something else: each ends the script with one message naming --out or the file and its line (status 1), no
    traceback and nothing written (the Study 14 diagnostics share studies/_common.out_dir and the rows reader)."""
    row = SNAPSHOT.read_text(encoding="utf-8").splitlines()[0]
    cases = {"file": (None, "exists and is not a folder"),
             "torn": (row + "\n" + row[:40], "rows.jsonl, line 2: not a row of the study"),
             "foreign": ('[1, 2]\n', "rows.jsonl, line 1: not a row of the study (a JSON object with an 'id')")}
    for name, (rows, says) in cases.items():
        out = tmp_path / name
        if rows is None:
            out.write_text("not a folder", encoding="utf-8")
        else:
            out.mkdir()
            (out / "rows.jsonl").write_text(rows, encoding="utf-8")
        res = subprocess.run([sys.executable, str(ROOT / "studies" / script[0]), *script[1:], "--out", str(out)],
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == 1, (name, res.stderr[-2000:])
        assert "Traceback" not in res.stderr, name
        assert says in res.stderr.strip().splitlines()[-1], name
        if rows is not None:
            assert sorted(p.name for p in out.iterdir()) == ["rows.jsonl"], name
