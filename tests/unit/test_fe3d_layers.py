"""The layers along the face of the ``--stiffness fe3d`` tables (gearmod.compliance.fe3d_pair.table_layers).

The rule: the helix advance per layer at the reference circle, (b/n) tan β, at most MAX_LAYER_SHIFT loaded-flank
element sizes (h_load·m_t/refine); spur faces keep TABLE_MESH's 4 layers. The measurements behind it are in
docs/REPRODUCTION.md, Study 14, *Layers of the wide helical tables*.
"""
from __future__ import annotations

import math

import pytest

from gearmod.compliance import fe3d_pair
from gearmod.helical_variant import helical_variant
from gearmod.spec import builtin_cases, load_case


def _gears(pair):
    return pair.pinion, pair.gear_


@pytest.mark.parametrize("case", builtin_cases())
def test_builtin_cases_keep_the_four_layers(case):
    """Every built-in case's tables keep TABLE_MESH's 4 layers, so their cache keys and the shipped fixture are
    those of before the rule (helical28x45: 30 mm at β 15°, advance 2.0 mm = 0.65 m_t per layer)."""
    from gearmod.contact import ContactModel, ContactSettings

    geo = ContactModel(load_case(case), ContactSettings()).geo
    for g in _gears(geo):
        assert fe3d_pair.table_layers(g, geo.contact_width_m) == fe3d_pair.TABLE_MESH["n_layers"] == 4


def _helical(beta_deg: float, face_mm: float):
    from gearmod.contact import ContactModel, ContactSettings

    pair = helical_variant(load_case("kahraman1997"), math.radians(beta_deg), "right", name=f"h{beta_deg:g}")
    geo = ContactModel(pair, ContactSettings()).geo
    return geo.pinion, face_mm * 1e-3


def test_wide_helical_face_gets_layers_by_its_helix_advance():
    """b = 60 mm at β 30° (population gear g41's face): the advance per layer ℓ tan β must stay at or below
    1.25 × 0.6 m_t, so n = ⌈60 tan 30° / (0.75 m_t)⌉; with 4 layers it would be 8.7 mm, 2.9 m_t."""
    g, b = _helical(30.0, 60.0)
    n = fe3d_pair.table_layers(g, b)
    h = fe3d_pair.MAX_LAYER_SHIFT * fe3d_pair.TABLE_MESH["h_load"] * g.m
    assert n == math.ceil(b * math.tan(g.helix_angle_rad) / h - 1e-9)
    assert n > 4
    assert (b / n) * math.tan(g.helix_angle_rad) <= h * (1 + 1e-9)
    assert (b / (n - 1)) * math.tan(g.helix_angle_rad) > h  # the fewest layers that meet it


def test_layers_grow_with_face_helix_and_refinement():
    g30, b60 = _helical(30.0, 60.0)
    g15, _ = _helical(15.0, 60.0)
    assert fe3d_pair.table_layers(g15, b60) < fe3d_pair.table_layers(g30, b60)
    assert fe3d_pair.table_layers(g30, 0.5 * b60) < fe3d_pair.table_layers(g30, b60)
    fine = dict(fe3d_pair.TABLE_MESH, refine=2.0)
    assert fe3d_pair.table_layers(g30, b60, fine) >= 2 * fe3d_pair.table_layers(g30, b60) - 1
    many = dict(fe3d_pair.TABLE_MESH, n_layers=40)  # a --mesh REFINE:LAYERS override above the rule is kept
    assert fe3d_pair.table_layers(g30, b60, many) == 40


def test_spur_faces_keep_n_layers_at_any_width():
    from gearmod.contact import ContactModel, ContactSettings

    g = ContactModel(load_case("kahraman1997"), ContactSettings()).geo.pinion
    assert fe3d_pair.table_layers(g, 1.0) == 4


def test_fe3d_tables_build_with_the_ruled_layers(monkeypatch):
    """fe3d_tables passes each gear's ruled layers to the table builder (the settings reach influence)."""
    from gearmod.compliance import fe3d
    from gearmod.contact import ContactModel, ContactSettings

    pair = helical_variant(load_case("kahraman1997"), math.radians(30.0), "right", name="h30")
    model = ContactModel(pair, ContactSettings(slices=4))
    seen = []

    class Stop(Exception):
        pass

    def fake(g, b, st, **kw):
        seen.append((st.n_layers, fe3d_pair.table_layers(g, b)))
        raise Stop

    monkeypatch.setattr(fe3d, "influence", fake)
    with pytest.raises(Stop):
        fe3d_pair.fe3d_tables(model)
    assert seen and seen[0][1] > 4  # kahraman1997's 20 mm face at β 30°: 5 layers by the rule
    assert seen[0][0] == seen[0][1]
