"""An FE table whose load or reference point lies outside the meshed body is one clear input error.

Found by the population study (docs/REPRODUCTION.md, Study 14): five β = 30° helical gears with a
1.2-module rim raised ``RuntimeError: FE point ... could not be moved inside the mesh`` from
``--stiffness fe3d`` (the contact points' reference depth reached below the rim). The error is now
:class:`gearmod.compliance.fe.FEPointOutside`, turned into a GearmodInputError naming ``--stiffness``,
the gear and its bore key wherever a model-level caller builds FE tables.
"""

from __future__ import annotations

import numpy as np
import pytest

from gearmod.errors import GearmodInputError

pytest.importorskip("skfem")


def _outside(*_a, **_k):
    from gearmod.compliance.fe import FEPointOutside

    raise FEPointOutside([0.0021267, 0.07853186, 0.00265418])  # the point of the population's gear g34


def test_inside_raises_the_named_error_for_a_point_no_element_can_reach():
    from skfem import MeshTri

    from gearmod.compliance.fe import FEPointOutside, _inside

    mesh = MeshTri()  # the unit square
    ok = _inside(mesh, np.array([[0.5, 0.5]]), np.array([[0.0, 1.0]]))
    assert np.allclose(ok, [[0.5, 0.5]])
    with pytest.raises(FEPointOutside) as err:  # moving "inwards" away from the square never lands
        _inside(mesh, np.array([[0.5, -1.0]]), np.array([[0.0, -1.0]]))
    assert np.allclose(err.value.point, [0.5, -1.0])
    assert isinstance(err.value, RuntimeError)  # callers that caught RuntimeError still do


def test_fe3d_tables_refuse_naming_the_flag_gear_and_bore(monkeypatch):
    from gearmod.compliance import fe3d, fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    monkeypatch.setattr(fe3d, "influence", _outside)
    model = ContactModel("kahraman1997", ContactSettings(stiffness="fe3d", slices=2))
    with pytest.raises(GearmodInputError) as err:
        fe3d_pair.fe3d_tables(model)
    msg = str(err.value)
    assert err.value.field == "--stiffness"
    assert "fe3d" in msg and "pinion" in msg and "pinion.bore_diameter_mm" in msg
    assert "78.56 mm from the axis" in msg  # the point's radius, beside the gear's bore and root radii
    g = model.geo.pinion
    assert f"bore radius {g.ri * 1e3:.2f} mm" in msg and f"root radius {g.rf * 1e3:.2f} mm" in msg


def test_fe_tables_refuse_and_the_cli_exits_2_without_a_traceback(monkeypatch, capsys):
    from gearmod.cli import main
    from gearmod.compliance import fe

    monkeypatch.setattr(fe, "gear_table", _outside)
    code = main(["analyze", "kahraman1997", "--stiffness", "fe", "--samples", "15", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2
    assert "--stiffness" in err and "outside its meshed body" in err and "pinion.bore_diameter_mm" in err
    assert "Traceback" not in err
