"""The fast compliance model against gearmod's FE on gears OUTSIDE the calibration's fit set (issue 20).

The fast model's FE calibration (gearmod/compliance/data/calibration.json) was fitted on 19 bore
variants of the built-in gears (z = 28, 43, 50, m = 3 mm) and, since issue 17, the fit half of the spur
population of studies/s14_fe3d_population.py (the kahraman1997 tooth, m = 3 mm, z = 18–70). The three pairs of
tests/validation/oos_gears.py have other teeth numbers (30–47), modules (3, 3.5, 4 mm), profile
shifts (0–0.8) and rims (h_f 1.5–3.5), all inside the fit's checked validity range: this compares the
fit's generalisation with gearmod's own whole-gear plane-strain FE (shipped tables,
tests/data/fe_oos/, default coarse mesh), not an extrapolation. The FE is gearmod's own model, so this
is a test of the calibration out of sample, not a validation against measurement.

Measured (``python tests/validation/test_fast_model_out_of_sample.py`` prints the table; converged
evaluation, nominal torque, 10 slices; relieved design = oos_gears.relief, 15 µm linear tip relief on
the last 35 % of each tip's roll range), after the joint refit of β(h_f) and b (issue 17, 2026-12-16):

    pair           single-pair |  k_mean fast/FE−1  | k_pp   | PPTE fast/FE − 1 (FE PPTE; fast − FE)
                   max |fast/FE−1| unmod / relieved  | unmod  | unmodified            / relieved
    oos_32x40_m4   3.3 %       | +1.2 % / +1.0 %    | +1.5 % | −1.0 % (7.90; −0.08 µm) / −6.7 % (2.11; −0.14 µm)
    oos_36x47_m3   2.6 %       | +1.1 % / +0.8 %    | +2.2 % | +0.0 % (7.49; +0.00 µm) / −4.5 % (1.90; −0.09 µm)
    oos_30x40_m4   2.8 %       | +0.8 % / +0.6 %    | +1.4 % | −0.4 % (8.15; −0.03 µm) / −6.6 % (1.83; −0.12 µm)

(before the refit: single-pair 4.1–4.8 %, relieved PPTE 7–10 % low.) Honest reading: the relieved design's
PPTE is 4.5–6.7 % low (0.09–0.14 µm), inside the PPTE target through its "5 % of the unmodified PPTE" part
(0.37–0.41 µm), and its 0.1 µm part on one pair of three.

Tolerances. k_mean (k0) within 3 % and |ΔPPTE| ≤ max(5 % of the unmodified PPTE, 0.1 µm) are the
targets the project's 3-D FE issue sets for the fast model against the FE (as quoted in issue 20's
resolution: the project's own targets, not a published bound). The single-pair compliance band
5 % is issue 4's target (the ``BANDS`` of studies/fe_calibration.py). The peak-to-peak stiffness
has no stated target: its tolerance is a REGRESSION VALUE (measured worst case + margin, not a validation).
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import fast_vs_fe  # noqa: E402
import oos_gears  # noqa: E402
from fast_vs_fe import failures  # noqa: E402

from gearmod.compliance import calibration as cal  # noqa: E402
from gearmod.compliance import fe  # noqa: E402
from gearmod.contact import ContactModel  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
NAMES = tuple(oos_gears.PAIRS)
N_POS = 64

# tolerances (module docstring): the pair-level targets are tests/validation/fast_vs_fe.py's
TOL_K_PP = 0.04  # REGRESSION VALUE: measured worst case 2.6 % (docstring) + 1.4 points margin; not a validation


@pytest.fixture(scope="module")
def oos_cache(tmp_path_factory):
    """GEARMOD_CACHE pointing at a copy of the shipped out-of-sample tables (no gmsh, no home cache)."""
    yield from fast_vs_fe.shipped_cache(tmp_path_factory, oos_gears.DATA, "fe_oos_cache")


def measure(name: str) -> dict:
    """Fast vs FE on one out-of-sample pair (tests/validation/fast_vs_fe.py)."""
    model = ContactModel(oos_gears.pair(name))
    return fast_vs_fe.measure_pair(model, oos_gears.relief(model), N_POS)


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


@pytest.mark.fe
@pytest.mark.skipif(not fast_vs_fe.have_fe() and not __import__("os").environ.get("CI"),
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
def test_pair_level_targets_out_of_sample(measured, name):
    """Single-pair compliance, k_mean and PPTE of the unmodified and the relieved design within the
    targets of tests/validation/fast_vs_fe.py (module docstring)."""
    assert failures(measured[name]) == [], (name, measured[name])


@pytest.mark.parametrize("name", NAMES)
def test_stiffness_peak_to_peak_regression(measured, name):
    """REGRESSION VALUE, not a validation (no source states a bound on k_pp): see TOL_K_PP."""
    assert fast_vs_fe.k_pp_error(measured[name]) < TOL_K_PP, (name, measured[name]["unmod:k_pp_N_per_m"])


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
