"""The fast model's plane-stress option against the 2-D FE in plane stress (issue 17 item 6: "make the fast
model's plane-stress option consistent with the FE, or remove it").

The plane-strain FE tables are shipped; the plane-stress ones are built here (gmsh + scikit-fem, a few
seconds per gear) into a temporary ``GEARMOD_CACHE``. Converged evaluation, 10 slices; unmodified and the
case's own (relieved) design. Measured (2026-12; the fast column after the calibration refit of issue 17,
docs/theory.md#plane-strain-or-plane-stress), strain → stress:

=============================  ===================  ===================  ==================
pair, design                   FE k0 / PPTE         fast k0 / PPTE       before (beam only)
=============================  ===================  ===================  ==================
kahraman1997 unmodified        −4.15 % / +7.02 %    −5.34 % / +7.74 %    −0.76 % / +0.41 %
tractor28x43 unmodified        −4.52 % / +5.92 %    −5.04 % / +4.90 %    −0.71 % / −0.08 %
tractor28x43 baseline          −3.45 % / −6.12 %    −3.79 % / −5.39 %    −0.49 % / +0.65 %
=============================  ===================  ===================  ==================
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # the helpers of tests/validation (import mode importlib)
from fast_vs_fe import TOL_K_MEAN, TOL_PPTE_ABS_M, TOL_PPTE_REL, needs_fe  # noqa: E402


@pytest.fixture(autouse=True)
def _no_home_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GEARMOD_CACHE", str(tmp_path / "cache"))


def _run(case, design, stiffness, plane):
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.spec import load_case

    pair = load_case(case)
    m = ContactModel(pair, ContactSettings(stiffness=stiffness, plane=plane))
    r = m.evaluate_rows(*m.rows_of(None if design == "unmodified" else pair.baseline))
    assert int(r.status[0]) == 0
    return float(r.k_mean_N_per_m[0]), float(r.ppte_m[0])


@pytest.mark.fe
@needs_fe
@pytest.mark.parametrize("case,design", [("kahraman1997", "unmodified"), ("tractor28x43", "unmodified"),
                                         ("tractor28x43", "baseline")])
def test_plane_stress_change_follows_the_fe(case, design):
    """The change strain → stress of k0 and PPTE of the fast model follows the FE's: within 1.5 percentage
    points in k0 and 2.5 in PPTE (half the fast model's targets against the FE, k0 3 % and PPTE 5 % of the
    unmodified PPTE: tests/validation/fast_vs_fe.py; the plane option may use at most half of that budget),
    and in plane stress the fast model meets those targets against the plane-stress FE as in plane strain.
    (The option as it was, the beam terms only, misses the k0 bound by 3.4–3.8 points and PPTE by up to 6.6.)"""
    fast = {p: _run(case, design, "analytical", p) for p in ("strain", "stress")}
    fe = {p: _run(case, design, "fe", p) for p in ("strain", "stress")}
    ppte_unmod_fe = _run(case, "unmodified", "fe", "stress")[1]
    for i, (bound, name) in enumerate(((0.015, "k0"), (0.025, "PPTE"))):
        d_fast = fast["stress"][i] / fast["strain"][i] - 1
        d_fe = fe["stress"][i] / fe["strain"][i] - 1
        assert abs(d_fast - d_fe) <= bound, (name, d_fast, d_fe)
    k_fast, p_fast = fast["stress"]
    k_fe, p_fe = fe["stress"]
    assert abs(k_fast / k_fe - 1) < TOL_K_MEAN
    assert abs(p_fast - p_fe) <= max(TOL_PPTE_REL * ppte_unmod_fe, TOL_PPTE_ABS_M)
