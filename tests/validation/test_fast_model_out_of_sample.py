"""The fast compliance model against gearmod's FE on gears OUTSIDE the calibration's fit set (issue 20).

The fast model's FE calibration (gearmod/compliance/data/calibration.json) was fitted on 19 bore
variants of the built-in gears (z = 28, 43, 50, m = 3 mm). The three pairs of
tests/validation/oos_gears.py have other teeth numbers (30–47), modules (3, 3.5, 4 mm), profile
shifts (0–0.8) and rims (h_f 1.5–3.5), all inside the fit's checked validity range: this compares the
fit's generalisation with gearmod's own whole-gear plane-strain FE (shipped tables,
tests/data/fe_oos/, default coarse mesh), not an extrapolation. The FE is gearmod's own model, so this
is a test of the calibration out of sample, not a validation against measurement.

Measured (``python tests/validation/test_fast_model_out_of_sample.py`` prints the table; converged
evaluation, nominal torque, 10 slices; relieved design = oos_gears.relief, 15 µm linear tip relief on
the last 35 % of each tip's roll range):

    pair           single-pair |  k_mean fast/FE−1  | k_pp   | PPTE fast/FE − 1 (FE PPTE; fast − FE)
                   max |fast/FE−1| unmod / relieved  | unmod  | unmodified            / relieved
    oos_32x40_m4   4.8 %       | +1.6 % / +1.2 %    | +2.6 % | −0.6 % (7.90; −0.05 µm) / −7.2 % (2.11; −0.15 µm)
    oos_36x47_m3   4.1 %       | +1.2 % / +0.9 %    | +2.6 % | +0.1 % (7.49; +0.01 µm) / −7.3 % (1.90; −0.14 µm)
    oos_30x40_m4   4.6 %       | +1.3 % / +1.0 %    | +2.3 % | −0.5 % (8.15; −0.04 µm) / −9.7 % (1.83; −0.18 µm)

Honest reading: out of sample the single-pair compliance error is 2.5–3 × the in-sample one (1.6–1.8 %
on the fit gears) and close to its 5 % band; the relieved design's PPTE is 7–10 % low (0.14–0.18 µm),
inside the PPTE target only through its "5 % of the unmodified PPTE" part (0.37–0.41 µm), not its
0.1 µm part.

Tolerances. k_mean (k0) within 3 % and |ΔPPTE| ≤ max(5 % of the unmodified PPTE, 0.1 µm) are the
targets the project's 3-D FE issue sets for the fast model against the FE (as quoted in issue 20's
resolution: the project's own targets, not a published bound). The single-pair compliance band
5 % is issue 4's target (the ``BANDS`` of studies/fe_calibration.py). The peak-to-peak stiffness
has no stated target: its tolerance is a REGRESSION VALUE (measured worst case + margin, not a validation).
"""

from __future__ import annotations

import importlib.util
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import oos_gears  # noqa: E402

from gearmod.compliance import calibration as cal  # noqa: E402
from gearmod.compliance import fe  # noqa: E402
from gearmod.contact import ContactModel  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
NAMES = tuple(oos_gears.PAIRS)
N_POS = 64

# tolerances (module docstring)
TOL_PAIR = 0.05  # issue 4 target: single-pair compliance, max over the path
TOL_K_MEAN = 0.03  # 3-D FE issue target: k0 within 3 %
TOL_PPTE_REL, TOL_PPTE_ABS_M = 0.05, 0.1e-6  # 3-D FE issue target: |ΔPPTE| ≤ 5 % of unmodified PPTE or 0.1 µm
TOL_K_PP = 0.04  # REGRESSION VALUE: measured worst case 2.6 % (docstring) + 1.4 points margin; not a validation


def _study(name):
    spec = importlib.util.spec_from_file_location(name, ROOT / "studies" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def oos_cache(tmp_path_factory):
    """GEARMOD_CACHE pointing at a copy of the shipped out-of-sample tables (no gmsh, no home cache)."""
    d = tmp_path_factory.mktemp("fe_oos_cache")
    for f in oos_gears.DATA.glob("fe_*.npz"):
        shutil.copy(f, d / f.name)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GEARMOD_CACHE", str(d))
        yield d


def measure(name: str) -> dict:
    """Fast vs FE on one out-of-sample pair (FE tables from the cache only: ``build=False``)."""
    fc = _study("fe_calibration")
    model = ContactModel(oos_gears.pair(name))
    fe.fe_tables(model, build=False)  # a missing table is an error, never a gmsh run
    sp = fc.single_pair(model)
    out = {"pair_max": float(np.max(np.abs(sp["q_fast"] / sp["q_fe"] - 1)))}
    for label, mods in (("unmod", None), ("relieved", oos_gears.relief(model))):
        cy = fc.cycle(model, mods, N_POS)
        for key in ("k_mean_N_per_m", "k_pp_N_per_m", "ppte_m"):
            out[f"{label}:{key}"] = (cy["fast"][key], cy["fe"][key])
    return out


@pytest.fixture(scope="module")
def measured(oos_cache):
    return {n: measure(n) for n in NAMES}


def test_pairs_are_outside_the_fit_set_and_inside_its_range():
    doc = cal.document()
    fitted = {(e["z"], e["module_mm"], round(e["h_f"], 3), round(e["x_generating_shift"], 3)) for e in doc["fit_set"]}
    for name in NAMES:
        vs = cal.validity(oos_gears.pair(name))
        assert len(vs) == 2
        for v in vs:
            q = v.quantities
            assert q["teeth"] not in {e["z"] for e in doc["fit_set"]}, (name, q)
            key = (q["teeth"], oos_gears.PAIRS[name][0], round(q["rim_ratio_h_f"], 3),
                   round(q["generating_shift_x"], 3))
            assert key not in fitted
            assert v.inside_fit and v.inside_sainsot, (name, v.reasons)


def test_fixture_keys_match_the_geometry():
    """Every pair's two tables are shipped under the key of its current geometry (a changed gear, mesh
    setting or FE_VERSION changes the key, and the comparison would fail to find its table)."""
    shipped = {f.name for f in oos_gears.DATA.glob("fe_*.npz")}
    want = {f for n in NAMES for f in oos_gears.fixture_names(n)}
    assert want == shipped
    total = sum(f.stat().st_size for f in oos_gears.DATA.glob("fe_*.npz"))
    assert total < 300_000  # small fixtures (issue 20 brief: < 300 kB); measured 270 187 bytes


def _have_fe() -> bool:
    try:
        import gmsh  # noqa: F401
        import skfem  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.fe
@pytest.mark.skipif(not _have_fe() and not __import__("os").environ.get("CI"),
                    reason="needs the fe extra (gmsh, scikit-fem); in CI a missing extra fails")
def test_shipped_oos_fixture_is_current(oos_cache):
    """A fresh FE build of one out-of-sample gear equals its shipped table (tolerance 1e-6: same mesh
    and solve, BLAS rounding only)."""
    geo = ContactModel(oos_gears.pair(NAMES[0])).geo
    shipped = fe.gear_table(geo.pinion, build=False)
    fresh = fe.build_gear_table(geo.pinion)
    assert np.allclose(fresh.self_q, shipped.self_q, rtol=1e-6, atol=0)
    assert np.allclose(fresh.cross_q[fresh.T + 1], shipped.cross_q[shipped.T + 1], rtol=1e-6, atol=0)


@pytest.mark.parametrize("name", NAMES)
def test_single_pair_compliance_out_of_sample(measured, name):
    assert measured[name]["pair_max"] < TOL_PAIR, measured[name]


@pytest.mark.parametrize("name", NAMES)
def test_mean_stiffness_out_of_sample(measured, name):
    for label in ("unmod", "relieved"):
        fast, ref = measured[name][f"{label}:k_mean_N_per_m"]
        assert abs(fast / ref - 1) < TOL_K_MEAN, (name, label, fast, ref)


@pytest.mark.parametrize("name", NAMES)
def test_ppte_out_of_sample(measured, name):
    _, ppte_unmod_fe = measured[name]["unmod:ppte_m"]
    tol = max(TOL_PPTE_REL * ppte_unmod_fe, TOL_PPTE_ABS_M)
    for label in ("unmod", "relieved"):
        fast, ref = measured[name][f"{label}:ppte_m"]
        assert abs(fast - ref) <= tol, (name, label, fast, ref, tol)


@pytest.mark.parametrize("name", NAMES)
def test_stiffness_peak_to_peak_regression(measured, name):
    """REGRESSION VALUE, not a validation (no source states a bound on k_pp): see TOL_K_PP."""
    fast, ref = measured[name]["unmod:k_pp_N_per_m"]
    assert abs(fast / ref - 1) < TOL_K_PP, (name, fast, ref)


if __name__ == "__main__":
    import os
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        for f in oos_gears.DATA.glob("fe_*.npz"):
            shutil.copy(f, Path(d) / f.name)
        os.environ["GEARMOD_CACHE"] = d
        for n in NAMES:
            r = measure(n)

            def rel(k, r=r):
                return r[k][0] / r[k][1] - 1

            print(f"{n:16s} {r['pair_max']:.1%} | {rel('unmod:k_mean_N_per_m'):+.1%} / "
                  f"{rel('relieved:k_mean_N_per_m'):+.1%} | {rel('unmod:k_pp_N_per_m'):+.1%} | "
                  f"{rel('unmod:ppte_m'):+.1%} / {rel('relieved:ppte_m'):+.1%} "
                  f"(FE {r['unmod:ppte_m'][1] * 1e6:.3f} / {r['relieved:ppte_m'][1] * 1e6:.3f} µm, "
                  f"Δ {(r['unmod:ppte_m'][0] - r['unmod:ppte_m'][1]) * 1e6:+.3f} / "
                  f"{(r['relieved:ppte_m'][0] - r['relieved:ppte_m'][1]) * 1e6:+.3f} µm)")
