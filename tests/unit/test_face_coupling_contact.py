"""The elastic face coupling in the contact model (``ContactSettings.face_coupling = "elastic"``,
``--face-coupling elastic``; gearmod.compliance.face_coupling.elastic_mesh_data, issue 17 item 4).

The elastic mesh data carry a full (slot × slice) spring matrix solved by the compiled kernel's
full-matrix solver (SOLVER_FULL, the one of ``--stiffness fe3d``; its parity with the NumPy twin is in
tests/unit/test_full_solver.py); the comparison against the 3-D FE reference is in
tests/validation/test_face_coupling_fe3d.py.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gearmod.compliance import face_coupling as fc
from gearmod.contact import ContactModel, ContactSettings
from gearmod.errors import GearmodInputError
from gearmod.spec import load_case

M = 16  # sampled positions: every test compares two models at the same positions


def _pair(name="kahraman1997", *, fma_um=0.0, face_mm=None):
    p = load_case(name)
    if face_mm is not None:
        p = dataclasses.replace(p, pinion=dataclasses.replace(p.pinion, face_width_m=face_mm * 1e-3),
                                gear=dataclasses.replace(p.gear, face_width_m=face_mm * 1e-3))
    return dataclasses.replace(p, misalignment_m=fma_um * 1e-6)


def _uncoupled(model):
    """The elastic mesh data of ``model`` built with A = diag(1/L_s) for both gears (uncoupled slices)."""
    S = model.settings.n_slices
    L = model.geo.contact_width_m / S
    P = len(fc.data()["fit"]["profile_fraction"])
    eye = np.broadcast_to(np.eye(S) / L, (P, S, S))
    model.cache[("elastic_mesh", M)] = fc.elastic_mesh_data(model, M, gear_matrices=(eye, eye))
    return model


def _rows(model, crowning_m=0.0):
    """The unmodified row with a pinion crowning (m) set directly in the design row."""
    from gearmod.design_batch import gear_column

    rows, kinds = model.rows_of(None)
    rows = rows.copy()
    rows[0, gear_column(0, "crowning_m")] = crowning_m
    return rows, kinds


@pytest.mark.parametrize("case,fma_um,crown_um", [("kahraman1997", 20.0, 0.0), ("kahraman1997", 0.0, 15.0),
                                                   ("helical28x45", 10.0, 5.0)])
@pytest.mark.parametrize("backend", ["cython", "numpy"])  # the kernel's full solver and its twin
def test_uncoupled_matrices_reproduce_independent(case, fma_um, crown_um, backend, monkeypatch):
    """Elastic coupling with A = diag(1/L_s) (the uncoupled kernel) is the independent model: same
    PPTE, STE and k0 to 1e-9 relative against the compiled kernel's springs solver (the full-matrix
    LCP and the springs' piecewise-linear Newton are exact solves of the same problem; the residual is
    the Hertz iteration's stop rule, |ΔF| ≤ 1e-13 W). Non-uniform loads along the face (misalignment,
    crowning; helical: each slice at its own profile position) so that every slice differs. Both models
    take the elastic coupling's helical axial factor (each coupling has its own shipped one,
    face_coupling.axial_coefficients), its tooth (the normal section, face_coupling.normal_section_enabled) and its
    narrow-face factor (face_coupling.narrow_coefficients) and its split-beam calibration
    (calibration_data.split_enabled), so only the coupling differs."""
    from gearmod.compliance import calibration_data, face_coupling

    monkeypatch.setattr(face_coupling, "AXIAL_OVERRIDE", face_coupling.axial_coefficients("elastic"))
    monkeypatch.setattr(face_coupling, "SECTION_OVERRIDE", face_coupling.normal_section_enabled("elastic"))
    monkeypatch.setattr(face_coupling, "NARROW_OVERRIDE", face_coupling.narrow_coefficients("elastic"))
    monkeypatch.setattr(calibration_data, "SPLIT_OVERRIDE", calibration_data.split_enabled("elastic"))
    pair = _pair(case, fma_um=fma_um)
    ind = ContactModel(pair, ContactSettings(samples=M))
    ela = _uncoupled(ContactModel(pair, ContactSettings(samples=M, face_coupling="elastic")))
    rows, kinds = _rows(ind, crown_um * 1e-6)
    a = ind.evaluate_rows(rows, kinds, backend="cython")
    b = ela.evaluate_rows(rows, kinds, backend=backend)
    assert b.status[0] == 0 and a.status[0] == 0
    for f in ("ppte_m", "ste_max_m", "ste_min_m", "k_mean_N_per_m", "max_pressure_Pa"):
        np.testing.assert_allclose(getattr(b, f), getattr(a, f), rtol=1e-9, err_msg=f)
    # and the loads slice by slice at every position
    da = ind.analyze(None)
    db = ela.analyze(None)
    np.testing.assert_allclose(db.detail["slice_loads_N"], da.detail["slice_loads_N"], rtol=0, atol=1e-9 * ind.load_N())


def test_wide_face_uniform_load_k0_equals_independent(monkeypatch):
    """b/m = 20 (kahraman1997's gears with a 60 mm face), unmodified and aligned: every slice of a slot
    has the same separation, so the load is uniform along the face and, the kernel being reflected at
    the free end faces, Σ_j A_ij L_j = 1: a uniform load deflects every slice by c q exactly as the
    independent slices do (module docstring of gearmod.compliance.face_coupling). So k0 and PPTE agree
    to the image truncation of the reflected kernel (< 1e-5 per row, tests/unit/test_face_coupling.py;
    bound 1e-5). What the model leaves out is the 3-D end/mid-face ratio under a uniform load, 0.95–1.03
    in the fit's data (face_coupling.json ``end_over_mid_uniform``). With a crowned pinion the load is not
    uniform and the coupled k0 differs (> 0.5 %: the switch is a real one). Both models take the elastic coupling's
    narrow-face factor (face_coupling.narrow_coefficients; 1 + φ₀ = 1.006 at this b/m) and split-beam calibration
    (calibration_data.split_enabled), so only the coupling differs."""
    from gearmod.compliance import calibration_data, face_coupling

    monkeypatch.setattr(face_coupling, "NARROW_OVERRIDE", face_coupling.narrow_coefficients("elastic"))
    monkeypatch.setattr(calibration_data, "SPLIT_OVERRIDE", calibration_data.split_enabled("elastic"))
    pair = _pair(face_mm=60.0)
    ind = ContactModel(pair, ContactSettings(samples=M, slices=20))
    ela = ContactModel(pair, ContactSettings(samples=M, slices=20, face_coupling="elastic"))
    assert ind.geo.contact_width_m / ind.geo.pinion.normal_module_m == pytest.approx(20.0)
    rows, kinds = _rows(ind)
    a, b = ind.evaluate_rows(rows, kinds), ela.evaluate_rows(rows, kinds)
    assert float(b.k_mean_N_per_m[0]) == pytest.approx(float(a.k_mean_N_per_m[0]), rel=1e-5)
    assert float(b.ppte_m[0]) == pytest.approx(float(a.ppte_m[0]), rel=1e-5)
    rows, kinds = _rows(ind, 20e-6)
    a, b = ind.evaluate_rows(rows, kinds), ela.evaluate_rows(rows, kinds)
    assert abs(float(b.k_mean_N_per_m[0]) / float(a.k_mean_N_per_m[0]) - 1.0) > 5e-3


def test_misalignment_concentrates_the_load_more_than_independent_slices():
    """kahraman1997, f_ma = 20 µm, unmodified: the coupled face carries the load over a shorter length,
    K_Hβ(elastic) > K_Hβ(independent). The direction follows from the model: a slice's deflection
    spreads to its unloaded neighbours and moves them away from the mate. Two slices, the second with
    gap e, A = [[a, b], [b, a]], a + b = 1/L (a uniform load deflects both by c q): the second slice is
    touched once e < c (a − b) W (coupled) against e < c (a + b) W (independent), so a coupled face
    engages fewer slices. (The 3-D FE reference gives the same direction, and K_Hβ close to the
    coupled value: tests/validation/test_face_coupling_fe3d.py.) Numbers (S = 10, M = 16): independent
    2.009, elastic 2.552."""
    from gearmod.analysis import face_load

    pair = _pair(fma_um=20.0)
    out = {}
    for c in ("independent", "elastic"):
        m = ContactModel(pair, ContactSettings(samples=M, face_coupling=c))
        out[c] = face_load(m.analyze(None))["khbeta"]
    assert out["elastic"] > out["independent"] * 1.05, out


def test_settings_errors_and_json():
    """Bad values and combinations name --face-coupling; analyze's JSON records the setting."""
    from gearmod.analysis import analyze

    with pytest.raises(GearmodInputError, match="--face-coupling"):
        ContactSettings(face_coupling="plate")
    with pytest.raises(GearmodInputError, match="--face-coupling.*analytical"):
        ContactSettings(face_coupling="elastic", stiffness="fe")
    with pytest.raises(GearmodInputError, match="--face-coupling.*oracle"):
        ContactSettings(face_coupling="elastic", oracle_stiffness_N_per_m=3e8)
    d = analyze("kahraman1997", None, settings=ContactSettings(samples=M, face_coupling="elastic"))
    assert d["face_coupling"] == "elastic" and d["status"] == 0


def test_gear_face_matrices_overhang_and_blend():
    """A gear face wider than the slices: the unloaded overhang is part of the face (the block of the
    loaded slices of the whole face's matrix), so the loaded slices are stiffer to a uniform load than a
    face ending at the slices (Σ_j A_ij L_j < 1 near the overhang); a face equal to the slices keeps
    Σ_j A_ij L_j = 1. The blend at the fitted fractions reproduces coupling_matrix there."""
    m, L, S = 0.003, 0.002, 5
    zc = (np.arange(S) + 0.5) * L - S * L / 2
    same = fc.gear_face_matrices(zc, L, S * L, m)
    wide = fc.gear_face_matrices(zc, L, S * L + 0.01, m)
    np.testing.assert_allclose(same @ np.full(S, L), 1.0, rtol=1e-5)
    assert (wide @ np.full(S, L) < 1.0 - 1e-3).all()
    fit = fc.data()["fit"]
    for p, f in enumerate(fit["profile_fraction"]):
        np.testing.assert_allclose(fc.blend(same, np.full(S, f)), same[p], rtol=1e-12)
        np.testing.assert_allclose(same[p], fc.coupling_matrix(zc[0] - L / 2 + np.arange(S + 1) * L, m, f),
                                   rtol=1e-12)
    with pytest.raises(GearmodInputError, match="face_coupling"):
        fc.gear_face_matrices(zc, L, S * L - 0.004, m)


def _cli(capsys, *argv):
    from gearmod.cli import main

    capsys.readouterr()
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_flag_on_every_command_and_recorded(capsys, tmp_path):
    """--face-coupling on analyze, map, optimize and dynamics: the JSON records the setting, the elastic
    run differs from the independent one where the load is not uniform along the face (misalignment),
    and a bad value or combination exits 2 with one line naming the flag."""
    import json

    quick = ("--samples", "15", "--no-progress", "--json")
    docs = {}
    for c in ("independent", "elastic"):
        code, out, _ = _cli(capsys, "analyze", "kahraman1997", "--misalignment-um", "20", "--face-coupling", c, *quick)
        assert code == 0
        docs[c] = json.loads(out)
        assert docs[c]["face_coupling"] == c
    assert docs["elastic"]["face_load_factor_KHbeta"] > docs["independent"]["face_load_factor_KHbeta"]
    code, out, _ = _cli(capsys, "map", "kahraman1997", "--grid", "2", "--face-coupling", "elastic", *quick)
    assert code == 0 and json.loads(out)["face_coupling"] == "elastic"
    code, out, _ = _cli(capsys, "optimize", "kahraman1997", "--pop", "4", "--generations", "1", "--face-coupling",
                        "elastic", "--out", tmp_path / "run", *quick)
    assert code == 0 and json.loads(out)["settings"]["face_coupling"] == "elastic"
    code, out, _ = _cli(capsys, "dynamics", "kahraman1997", "--points", "3", "--face-coupling", "elastic",
                        "--no-progress", "--json")
    assert code == 0 and json.loads(out)["face_coupling"] == "elastic"
    for bad in (("--face-coupling", "plate"), ("--face-coupling", "elastic", "--stiffness", "fe")):
        code, out, err = _cli(capsys, "analyze", "kahraman1997", *bad, "--samples", "15")
        assert code == 2 and err.startswith("gearmod: error: --face-coupling: ") and len(err.strip().splitlines()) == 1


def test_optimize_resume_keeps_the_face_coupling(capsys, tmp_path):
    """spec.json carries face_coupling only when elastic (the default left out: the spec.json and identity
    of runs made before the flag stay valid); an elastic run resumes as elastic; resuming an independent run
    with --face-coupling elastic is refused naming the flag, and resuming the elastic run with the parser's
    default written out (--face-coupling independent) is refused too (gearmod.cli.given_dests)."""
    import json

    run, other = tmp_path / "run", tmp_path / "other"
    base = ("optimize", "kahraman1997", "--samples", "15", "--pop", "4", "--generations", "1", "--no-progress",
            "--json", "--out")
    code, _, _ = _cli(capsys, *base, run, "--face-coupling", "elastic")
    assert code == 0 and json.loads((run / "spec.json").read_text())["face_coupling"] == "elastic"
    code, out, _ = _cli(capsys, *base, run, "--resume", run)
    assert code == 0 and json.loads(out)["settings"]["face_coupling"] == "elastic"
    code, _, err = _cli(capsys, *base, run, "--resume", run, "--face-coupling", "independent")
    assert code == 2 and err.startswith("gearmod: error: --face-coupling: differs from the run being resumed")
    code, _, err = _cli(capsys, *base, run, "--resume", run, "--face-coup=independent")  # a prefix, as argparse
    assert code == 2 and err.startswith("gearmod: error: --face-coupling: differs from the run being resumed")
    code, _, _ = _cli(capsys, *base, other)
    assert code == 0 and "face_coupling" not in json.loads((other / "spec.json").read_text())
    code, _, err = _cli(capsys, *base, other, "--resume", other, "--face-coupling", "elastic")
    assert code == 2 and err.startswith("gearmod: error: --face-coupling: differs from the run being resumed")


def test_elastic_refuses_a_spring_matrix_beyond_the_memory_limit(capsys, monkeypatch):
    """The dense (M, J·S, J·S) matrix grows as slices²: at the 200 slices the CLI allows it would need
    tens of GiB. It is refused before it is allocated, naming --face-coupling, with the size; the limit
    is gearmod.limits.MAX_ESTIMATE_BYTES (lowered here so that a 16-position analysis trips it:
    16 × (J·S)² × 8 B with J = 7 slots, S = 10 slices is 0.60 MiB)."""
    from gearmod import limits

    monkeypatch.setattr(limits, "MAX_ESTIMATE_BYTES", 256 * 1024)
    code, out, err = _cli(capsys, "analyze", "kahraman1997", "--face-coupling", "elastic", "--samples", "16",
                          "--no-progress")
    assert code == 2 and out == ""
    assert err.startswith("gearmod: error: --face-coupling: 'elastic' at 10 slices and 16 positions needs")
    assert "needs a 0.60 MiB spring matrix" in err and "limit 0.25 MiB" in err
    assert "use fewer --slices or --samples" in err and len(err.strip().splitlines()) == 1
    monkeypatch.setattr(limits, "MAX_ESTIMATE_BYTES", 2 * 1024**3)  # the shipped limit: the same run passes
    code, _, _ = _cli(capsys, "analyze", "kahraman1997", "--face-coupling", "elastic", "--samples", "16",
                      "--no-progress")
    assert code == 0


def test_line_face_matrices_reflect_at_the_ends_inside_the_face():
    """Every contiguous range lo..hi of the slices (face_coupling.line_face_matrices): symmetric, positive
    definite, and a uniform load deflects every loaded slice as an uncoupled one (Σ_j A_ij L_j = 1, the kernel
    reflected at the range's ends inside the face as at the free end faces; to the image truncation, 1e-5 as in
    tests/unit/test_face_coupling.py); the whole range is gear_face_matrices. With an overhang the range that
    reaches the end slice keeps the overhang's unloaded face (Σ < 1 there), one ending inside does not."""
    m, L, S = 0.003, 0.004, 5
    zc = (np.arange(S) + 0.5) * L - S * L / 2
    for b in (S * L, S * L + 0.01):
        mats = fc.line_face_matrices(zc, L, b, m)
        assert set(mats) == {(lo, hi) for lo in range(S) for hi in range(lo, S)}
        np.testing.assert_array_equal(mats[(0, S - 1)], fc.gear_face_matrices(zc, L, b, m))
        for (lo, hi), A in mats.items():
            n = hi - lo + 1
            assert A.shape == (len(fc.data()["fit"]["profile_fraction"]), n, n)
            np.testing.assert_allclose(A, A.transpose(0, 2, 1), rtol=1e-12)
            assert np.linalg.eigvalsh(A).min() > 0
            row = A @ np.full(n, L)
            if b == S * L or 0 < lo and hi < S - 1:
                np.testing.assert_allclose(row, 1.0, rtol=1e-5, err_msg=str((lo, hi)))
        if b > S * L:
            assert (mats[(0, 2)] @ np.full(3, L))[:, 0].max() < 1.0 - 1e-3  # the overhang at the face end
        np.testing.assert_allclose(mats[(1, 3)] @ np.full(3, L), 1.0, rtol=1e-5)


def _path_of_contact(model, M):
    mesh = model.unmirrored(model.mesh_data(M))
    return (mesh.gap0 < 0.5) & (mesh.kind == 0)


def test_helical_slots_couple_only_their_contact_line_on_the_path(monkeypatch):
    """helical28x45 (8 slices), the kernel fully reflected at the contact line's ends (r = 1,
    face_coupling.LINE_ENDS_OVERRIDE): in every slot's block the slices on the path of contact (kind 0, in the
    window) are coupled among themselves only; every other slice of the slot is uncoupled with the independent
    model's λ₀ on the diagonal. Over the whole face (r = 0, the model before) the off-path slices were coupled to
    the on-path ones: the test's first part fails there."""
    monkeypatch.setattr(fc, "LINE_ENDS_OVERRIDE", 1.0)
    M, S = 12, 8
    model = ContactModel("helical28x45", ContactSettings(samples=M, slices=S, face_coupling="elastic"))
    on = _path_of_contact(model, M)
    Cf = model.elastic_mesh_data(M).C_full.reshape(M, -1, S, on.shape[1], S)
    lam0 = model.unmirrored(model.mesh_data(M)).lam0
    n_checked = 0
    for k in range(M):
        for j in range(on.shape[1]):
            blk = Cf[k, j, :, j, :]
            off = ~on[k, j]
            np.testing.assert_array_equal(blk[off][:, ~off], 0.0)
            np.testing.assert_array_equal(blk[np.ix_(off, off)], np.diag(np.diag(blk)[off]))
            np.testing.assert_allclose(np.diag(blk)[off], lam0[k, j][off], rtol=1e-12)
            if on[k, j].sum() >= 3:
                assert (blk[np.ix_(on[k, j], on[k, j])] > 0).all()  # coupled along the line
                n_checked += 1
    assert n_checked > 0
    monkeypatch.setattr(fc, "LINE_ENDS_OVERRIDE", 0.0)
    old = ContactModel("helical28x45", ContactSettings(samples=M, slices=S, face_coupling="elastic"))
    Co = old.elastic_mesh_data(M).C_full.reshape(Cf.shape)
    k, j = next((k, j) for k in range(M) for j in range(on.shape[1]) if 0 < on[k, j].sum() < S)
    assert np.abs(Co[k, j, :, j, :][on[k, j]][:, ~on[k, j]]).max() > 0  # the whole face coupled before


def test_helical_on_path_block_is_the_documented_formula(monkeypatch):
    """One slot of helical28x45 with slices lo..hi on the path, r = 1: the block's tooth part (the elastic matrix
    minus the Hertz part H = λ₀ − (q₁ + q₂)/(L cos²β_b) on the diagonal) equals Σ_g √(q_s q_t) blend(A_g(lo, hi))
    / cos²β_b, with the normal sections' skew_correction of those slices added to the blend, to 1e-12
    (face_coupling.helical_line_blocks, docs/theory.md#in-the-contact-model)."""
    import math

    monkeypatch.setattr(fc, "LINE_ENDS_OVERRIDE", 1.0)
    M, S = 12, 8
    model = ContactModel("helical28x45", ContactSettings(samples=M, slices=S, face_coupling="elastic"))
    on = _path_of_contact(model, M)
    k, j = next((k, j) for k in range(M) for j in range(on.shape[1]) if 3 <= on[k, j].sum() < S)
    ix = np.flatnonzero(on[k, j])
    lo, hi = int(ix[0]), int(ix[-1])
    mesh = model.unmirrored(model.mesh_data(M))
    geo = model.geo
    t1, t2 = model.tooth_tables
    f1, f2 = model.axial_factors
    Ls = geo.contact_width_m / S
    cb2 = math.cos(model.helix[0]) ** 2
    want = np.zeros((ix.size, ix.size))
    qsum = 0.0
    for g, (t, f, gg, roll) in enumerate(((t1, f1, geo.pinion, mesh.roll1), (t2, f2, geo.gear_, mesh.roll2))):
        r = np.clip(roll[k, j, ix], t.roll_rad[0], t.roll_rad[-1])
        q = f * t.at(r)
        qsum = qsum + q
        A = fc.line_face_matrices(mesh.face_pos_m[g], Ls, gg.gear.face_width_m, fc.kernel_module_m(gg),
                                  ends=fc.face_end_weights(gg, int(mesh.hand_sign), g))[(lo, hi)]
        fr = fc.profile_fraction(gg, r)
        xl, xh = fc._face_cells(mesh.face_pos_m[g], Ls, gg.gear.face_width_m)
        sk = fc.skew_correction(fr, fc.skew_offsets_m(gg, r, int(mesh.hand_sign), g), xl[ix], xh[ix],
                                fc.kernel_module_m(gg))  # the normal sections (zero when switched off)
        want += np.sqrt(np.outer(q, q)) * (fc.blend(A, fr) + sk)
    want /= cb2
    H = mesh.lam0[k, j, ix] - qsum / (Ls * cb2)
    got = model.elastic_mesh_data(M).C_full.reshape(M, -1, S, on.shape[1], S)[k, j, ix][:, j, ix] - np.diag(H)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())


@pytest.mark.parametrize("fma_um,face_mm", [(0.0, None), (20.0, None), (0.0, 60.0)])
def test_spur_elastic_matrices_unchanged_by_the_line_ends(fma_um, face_mm, monkeypatch):
    """Spur pairs (every slice of a slot at one profile position): the contact-line end reflection is not used —
    the elastic spring matrix with the shipped r, with r = 1 and with r = 0 (the model before) are the same bit
    for bit (kahraman1997, aligned, misaligned, a 60 mm face). So the spur rows of Study 14 and every spur fixture
    stay as they were."""
    pair = _pair(fma_um=fma_um, face_mm=face_mm)
    st = ContactSettings(samples=M, slices=6, face_coupling="elastic")
    new = ContactModel(pair, st).elastic_mesh_data(M).C_full
    for r in (0.0, 1.0):
        monkeypatch.setattr(fc, "LINE_ENDS_OVERRIDE", r)
        np.testing.assert_array_equal(ContactModel(pair, st).elastic_mesh_data(M).C_full, new)


def test_helical_shipped_reflection_blends_whole_face_and_line_ends(monkeypatch):
    """The shipped r (face_coupling.json helical_line_ends, fitted on Study 14's fit half, 0 < r < 1): the helical
    elastic matrix is (1 − r) of the whole-face one plus r of the fully reflected one (the Hertz diagonal common),
    to rounding (1e-12 of the largest entry); an r outside 0 .. 1 is refused naming face_coupling."""
    r = fc.line_end_reflection()
    assert 0.0 < r < 1.0 and r == fc.data()["helical_line_ends"]["values"]["reflection"]
    st = ContactSettings(samples=M, slices=8, face_coupling="elastic")
    got = ContactModel("helical28x45", st).elastic_mesh_data(M).C_full
    parts = []
    for rr in (0.0, 1.0):
        monkeypatch.setattr(fc, "LINE_ENDS_OVERRIDE", rr)
        parts.append(ContactModel("helical28x45", st).elastic_mesh_data(M).C_full)
    np.testing.assert_allclose(got, (1 - r) * parts[0] + r * parts[1], rtol=0, atol=1e-12 * np.abs(got).max())
    assert np.abs(parts[0] - parts[1]).max() > 1e-3 * np.abs(got).max()  # the two differ: the blend is a real one
    monkeypatch.setattr(fc, "LINE_ENDS_OVERRIDE", 1.5)
    with pytest.raises(GearmodInputError, match="face_coupling"):
        ContactModel("helical28x45", st).elastic_mesh_data(M)
