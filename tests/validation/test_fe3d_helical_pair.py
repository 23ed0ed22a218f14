"""`--stiffness fe3d` on helical pairs (gearmod.compliance.fe3d_pair) against the fast model, and its
continuity in β (issue 17 items 1 and 3, the helical part).

The module fixture builds helical28x45's coarse 3-D tables (fe3d_pair.TABLE_MESH and TABLE_GRID: 9 profile
× 8 face cells, ≈ 27 k P2 DOFs per gear) and 2-D body tables into a temporary cache: about 15 s on one core. Numbers
are docs/REPRODUCTION.md#3-d-fe-helical-pairs (studies/fe3d_helical_pair.py).
"""

from __future__ import annotations

import importlib.util
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))  # the helpers of tests/validation (import mode importlib)
from fast_vs_fe import needs_fe  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
M = 16
CASE = "helical28x45"
pytestmark = needs_fe


def _study():
    spec = importlib.util.spec_from_file_location("fe3d_helical_pair", ROOT / "studies" / "fe3d_helical_pair.py")
    mod = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(ROOT / "studies"))
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    d = tmp_path_factory.mktemp("fe3d_helical") / "cache"
    d.mkdir()
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GEARMOD_CACHE", str(d))
        yield d


def _ppte_k0(pair, slices=8, **kw):
    from gearmod.contact import ContactModel, ContactSettings

    m = ContactModel(pair, ContactSettings(samples=M, slices=slices, **kw))
    b = m.evaluate_rows(*m.rows_of(None))
    assert b.status[0] == 0
    return float(b.ppte_m[0]), float(b.k_mean_N_per_m[0])


def test_helical28x45_against_the_fast_model(cache):
    """k0 and PPTE of the unmodified, aligned helical28x45 (β = 15°, 8 slices, 16 samples): fe3d against
    the fast model with independent slices and with --face-coupling elastic.

    Measured (the tables' 9 profile positions, fe3d_pair.TABLE_GRID; the fast model of the joint calibration
    refit with the helical narrow-face axial factor per face coupling, gearmod.compliance.face_coupling.
    axial_coefficients: independent slices n = 2, 1 + φ = 1.014 / 1.016 here, the elastic coupling 1.022 / 1.024
    with its narrow-face factor, face_coupling.narrow_coefficients; 2026-12-17, docs/REPRODUCTION.md 3-D FE: helical
    pairs): k0 fe3d 535.50 N/µm; independent +1.21 %, elastic +2.94 %; PPTE fe3d 1.1032 µm, independent −0.063 µm,
    elastic −0.139 µm (the elastic coupling with its tooth's normal section, its narrow-face factor, C 0.7001, n 2 and
    the contact-line end reflection r = 0.204, fitted together, gearmod.compliance.face_coupling.
    normal_section_enabled, line_end_reflection; without the narrow-face factor, C 0.7742, r = 0.209: +3.38 %,
    −0.146 µm; with the transverse tooth and r = 0.825 +2.31 %, −0.192 µm; r = 0.914 +2.13 %, −0.177 µm; over the
    whole face before it: +4.39 %, −0.110 µm).
    With the factor shared by both
    couplings (1.026 / 1.029, d17c2f9) the independent slices were +0.67 %, −0.059 µm; with the lever to the bore,
    1 + φ = 1.063 / 1.125: −2.10 %, +1.61 %, −0.033, −0.059 µm; before the factor and the refit: +2.16 %, +5.86 %;
    −0.064, −0.124 µm). The independent slices meet issue 17's
    targets against the 3-D reference here (k0 within 3 %, |ΔPPTE| ≤ 5 % of the unmodified PPTE or 0.1 µm; the
    converged evaluation in docs/REPRODUCTION.md, 3-D FE: helical pairs), the elastic coupling meets k0 (+2.94 %) and
    misses the PPTE (−0.139 µm; without its narrow-face factor it missed both, narrowly; docs/REPRODUCTION.md, Study
    14, *The elastic coupling with the narrow-face factor*). helical28x45 is not among the
    gears the factor and r were fitted on. Bands: PPTE and the elastic k0 the measured value ± 0.05 µm / ± 1.5
    points, the tables' own uncertainty
    (the mesh within 1.1 % / 0.12 µm and the 9-position grid within 0.3 % / 0.05 µm of finer ones on population
    gears, docs/REPRODUCTION.md Study 14; not shown for this gear), and so that an omitted normal → transverse
    projection (fe3d k0 +3.1 %, PPTE −3.7 %, measured) or a reversed face coordinate (fe3d k0 +1.0 %,
    PPTE −6.2 %, measured; both with 3 profile positions) fails; the independent k0 ± 0.5 points, narrower than
    that uncertainty, so that the factor left out (independent k0 +1.84 %, measured: +0.63 points) and the elastic
    coupling's factor taken by the independent slices (+0.67 %: −0.54 points) fail — a
    regression band of one deterministic computation (the 3-D tables rebuild bit for bit,
    tests/validation/test_fe3d.py::test_beta0_segment_matches_shipped_fixture), not an accuracy claim."""
    p3, k3 = _ppte_k0(CASE, stiffness="fe3d")
    pi, ki = _ppte_k0(CASE)
    pe, ke = _ppte_k0(CASE, face_coupling="elastic")
    assert 0.0071 <= ki / k3 - 1 <= 0.0171, ki / k3
    assert -0.113e-6 <= pi - p3 <= -0.013e-6, pi - p3
    assert 0.0144 <= ke / k3 - 1 <= 0.0444, ke / k3
    assert -0.189e-6 <= pe - p3 <= -0.089e-6, pe - p3
    assert abs(ki / k3 - 1) <= 0.03 and abs(pi - p3) <= 0.1e-6  # issue 17's targets, met by independent slices


def test_helical_matrix_symmetric_positive_and_the_twin_path(cache):
    """The assembled (J·S)² matrices are symmetric and positive definite at every position (the Hertz
    part on the diagonal included); the twin's full-matrix path (run_positions on fe3d mesh data)
    equals the module-level solve (fe3d_pair.ste_fe3d: its own assembly and Hertz iteration) to 1e-9
    relative (the Hertz stop rule; both exact active-set LCP solves), and the batch's sampled PPTE is
    the peak-to-peak of those STEs."""
    from gearmod.compliance import fe3d_pair as fp
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.engine import run_positions

    model = ContactModel(CASE, ContactSettings(samples=M, stiffness="fe3d"))
    md = fp.fe3d_mesh_data(model, M)
    assert md.phased and md.C_full.shape[1] == md.gap0.shape[1] * 10  # the default slices, none capped
    for k in range(M):
        C = md.C_full[k]
        assert np.array_equal(C, C.T)
        assert np.linalg.eigvalsh(C).min() > 0
    row, kinds = model.rows_of(None)
    det = run_positions(md, row[0], kinds, model.kernel_args, model.load_N(), backend="cython")
    t1, t2 = fp.fe3d_tables(model)
    body = (fp.body_table(model.geo.pinion, t1), fp.body_table(model.geo.gear_, t2))
    ste, F, W, ok = fp.ste_fe3d(model, t1, t2, None, M, body=body)
    assert ok and (det["status"] == 0).all()
    np.testing.assert_allclose(det["ste_m"], ste, rtol=1e-9, atol=0)
    assert F.sum(axis=(1, 2)) == pytest.approx(np.full(M, W), rel=1e-12)
    b = model.evaluate_rows(row, kinds)
    assert b.ppte_m[0] == pytest.approx(np.ptp(ste), rel=1e-9)
    # the face carries load at every cell, the contact lines sweeping across the face
    assert (F.sum(axis=(0, 1)) > 0.05 * W * M / 8).all()


def test_cli_analyze_map_dynamics_helical_fe3d(cache, tmp_path, monkeypatch):
    """`gearmod analyze/map/dynamics helical28x45 --stiffness fe3d` from the cache: exit 0, the settings
    reported, the analyze k0 the module's (1e-9: the same sampled evaluation), the map's unmodified
    point its PPTE, the dynamics' natural frequency from that k0."""
    monkeypatch.setenv("PYTHONPATH", str(ROOT))
    p3, k3 = _ppte_k0(CASE, slices=10, stiffness="fe3d")  # the CLI's default slices (cells below the depth d)

    def run(*args):
        r = subprocess.run([sys.executable, "-m", "gearmod", *args, "--samples", str(M), "--json", "--no-progress"],
                           capture_output=True, text=True, cwd=tmp_path, timeout=300)
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout)

    d = run("analyze", CASE, "--stiffness", "fe3d")
    assert d["stiffness_model"] == "fe3d" and d["slices"] == 10 and d["status"] == 0
    assert d["k0_N_per_m"] == pytest.approx(k3, rel=1e-9)
    assert d["ppte_um"] == pytest.approx(p3 * 1e6, rel=1e-9)
    mp = run("map", CASE, "--stiffness", "fe3d", "--x", "tip_start_pinion", "--y", "tip_mag_pinion",
             "--grid", "3")
    vals = np.asarray(mp["values_um"])
    assert vals[0, 0] == pytest.approx(p3 * 1e6, rel=1e-9)  # tip relief of zero magnitude
    assert np.ptp(vals) > 0.1  # the relief acts through the fe3d path
    dy = run("dynamics", CASE, "--stiffness", "fe3d")
    assert dy["omega_n_rad_per_s"] == pytest.approx(d["omega_n_rad_per_s"], rel=1e-12)


@pytest.mark.slow
def test_small_beta_approaches_the_spur_pair(cache):
    """Continuity in β: helical pairs with helical28x45's transverse section (gearmod.helical_variant)
    at β = 0.5° and 3° against the spur pair of that section (studies/fe3d_helical_pair.spur_section),
    all fe3d, 8 slices, 16 samples. Measured k0 −0.029 % (0.5°), +0.033 % (3°); PPTE +0.04 %, −2.6 %
    (9 profile positions; with 3: −0.011 %, +0.12 %; +0.04 %, −3.8 %).
    Bound at 0.5°: 0.1 % in k0 and 0.5 % in PPTE — the β = 0.5° segment differs from the spur
    prism by a twist of 0.2° over the face, a β² effect (the segment's own mid-face compliance moves
    by < 0.1 % at β = 2.5°, docs/REPRODUCTION.md, helical segment); and the gap grows with β."""
    from gearmod.helical_variant import helical_variant
    from gearmod.spec import load_case

    study = _study()
    spur = study.spur_section(load_case(CASE))
    ps, ks = _ppte_k0(spur, stiffness="fe3d")
    out = {}
    for b in (0.5, 3.0):
        pair = helical_variant(spur, math.radians(b), "right", name=f"{CASE}-beta{b:g}")
        out[b] = _ppte_k0(pair, stiffness="fe3d")
    p05, k05 = out[0.5]
    assert abs(k05 / ks - 1) < 1e-3, k05 / ks
    assert abs(p05 / ps - 1) < 5e-3, p05 / ps
    assert abs(out[3.0][1] / ks - 1) > abs(k05 / ks - 1)
    assert abs(out[3.0][0] / ps - 1) > abs(p05 / ps - 1)


@pytest.mark.slow
def test_left_hand_pair_is_the_mirrored_right_hand_pair(cache):
    """helical28x45 with a left-hand pinion (left-hand tables of both gears' opposite hands, phases of the
    opposite sign) is the right-hand pair mirrored along the face: STE position by position within
    0.5 % — the left-hand segment is the right-hand one mirrored within 0.32 % (own tooth) / 0.43 %
    (neighbour) on the coarse mesh (tests/validation/test_fe3d_helical.py, its mesh is not mirrored).
    Measured with the 9-position tables 0.05 % (STE), k0 −0.02 %, PPTE −0.46 % (close to the bound: the
    PPTE is a difference of extremes, more sensitive to the mesh's asymmetry; with 3 positions 0.06 %,
    −0.04 %, −0.08 %)."""
    import dataclasses

    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.spec import load_case

    right = load_case(CASE)
    left = dataclasses.replace(right, pinion_hand="left", name=f"{CASE}-left")
    ste = []
    for pair in (right, left):
        m = ContactModel(pair, ContactSettings(samples=M, stiffness="fe3d"))
        a = m.analyze(None)
        assert (a.detail["status"] == 0).all()
        ste.append(np.asarray(a.ste_m))
    np.testing.assert_allclose(ste[1], ste[0], rtol=5e-3)
    assert abs(np.ptp(ste[1]) / np.ptp(ste[0]) - 1) < 5e-3


def test_partial_fine_fe3d_equals_the_whole_grid(cache, monkeypatch, tip_relief_batch):
    """helical28x45 with --stiffness fe3d, converged (the default 10 slices): one design and a batch of four (which
    builds the whole grid in chunks) give bit for bit the results of the fine spring matrices built whole
    (gearmod.engine.PARTIAL_FINE; docs/architecture.md, Partial fine data); one design builds < 1/3 of the grid."""
    from gearmod import engine
    from gearmod.contact import ContactModel, ContactSettings

    for n in (1, 4):
        got = {}
        for partial in (False, True):
            monkeypatch.setattr(engine, "PARTIAL_FINE", partial)
            model = ContactModel(CASE, ContactSettings(stiffness="fe3d"))
            got[partial] = model.evaluate_rows(*tip_relief_batch(model, n))
            if partial:
                p = model._partial_fine()
                assert (p.filled.mean() < 1.0 / 3.0) if n == 1 else p.complete
        for f in ("ppte_m", "k_mean_N_per_m", "ste_max_m", "ste_min_m", "max_pressure_Pa", "status",
                  "ste_harmonics_m"):
            assert np.array_equal(getattr(got[False], f), getattr(got[True], f)), (n, f)
