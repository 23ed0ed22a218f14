"""A helical gear on a web under --stiffness fe3d (docs/theory.md#web-and-hub; issue 17 items 1 and 5).

Gear: helical28x45's 45-tooth gear (β = 15°, b = 30 mm, root diameter 133.1 mm, left hand) made a rim of
inner diameter 115 mm (6 m_n below the root diameter, 3 modules below the root as in test_web.py) on a
web ending at a 60 mm hub (the case's own bore); 3 slices, 16 samples, the tables of --stiffness fe3d
(TABLE_GRID) with the webbed segment's pre-2026-12-16 layers (``_ci_web_mesh``: the CI mesh, so the test
stays under 60 s; the default web mesh is the convergence study's, docs/REPRODUCTION.md#3-d-fe-web-and-hub).
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # the helpers of tests/validation (import mode importlib)
from fast_vs_fe import needs_fe  # noqa: E402

pytestmark = [pytest.mark.fe, needs_fe]

RIM_MM, HUB_MM = 115.0, 60.0


@pytest.fixture(autouse=True)
def _ci_web_mesh(tmp_path, monkeypatch):
    from gearmod.compliance import fe3d_mesh

    monkeypatch.setenv("GEARMOD_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(fe3d_mesh, "WEB_MESH", dict.fromkeys(fe3d_mesh.WEB_MESH))


def _pair(tw=None, off=0.0):
    from gearmod.spec import case_to_toml, load_case, parse_case

    d = tomllib.loads(case_to_toml(load_case("helical28x45")))
    if tw is not None:
        d["gear"].update(bore_diameter_mm=RIM_MM, web_thickness_mm=tw, hub_diameter_mm=HUB_MM, web_offset_mm=off)
    return parse_case(d)


def _k0(pair):
    from gearmod.contact import ContactModel, ContactSettings

    m = ContactModel(pair, ContactSettings(slices=3, samples=16, stiffness="fe3d"))
    assert m.helix[2], "the pair is phased (helical)"
    return float(m.evaluate_rows(*m.rows_of(None)).k_mean_N_per_m[0])


def test_helical_web_as_thick_as_the_face_is_the_solid_disc_and_thinner_webs_are_softer():
    """(i) A web as thick as the gear's face (t_w = b = 30 mm) on a 60 mm hub is the solid disc with its
    60 mm bore: fe3d's k0 within 4 %, measured −2.83 % (the spur check of test_web.py: −0.65 %, bound 2 %).
    The bound is the spur one (the coarse mesh's ≈ 1 % discretisation error twice,
    tests/validation/test_fe3d.py::test_mesh_convergence_k0) plus what the two compositions treat
    differently only for a helical gear: the solid disc's segment is clamped 3 modules below the root and
    its body term is the 2-D transverse one, which does not apply the axial load component F_n sin β_b
    to the body (an assumption, docs/theory.md#helical-pairs-with-fe3d, Body term); the webbed segment
    carries the body down to the hub in 3-D, so the axial component bends the rim and web there — the
    webbed composition is the more complete one and softer. That this is the cause is not separately
    measured (stated in docs/theory.md#web-and-hub). (ii) A thinner web (12 mm) lowers k0."""
    k_solid, k_full = _k0(_pair()), _k0(_pair(tw=30.0))
    k12 = _k0(_pair(tw=12.0))
    msg = (k_solid, k_full, k12, k_full / k_solid - 1)
    assert k_full == pytest.approx(k_solid, rel=0.04), msg
    assert k12 < k_full, msg
