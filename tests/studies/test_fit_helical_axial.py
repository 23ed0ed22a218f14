"""studies/fit_helical_axial.py's argument checks (no fit run): ``--axial C,N`` (the factor the contact-line end
reflection is fitted with) takes two non-negative numbers, only with ``--line-ends``, and never writes a reflection
fitted with a factor other than the shipped one; ``--exponent N`` (C fitted with n fixed) takes 0 < N ≤ 4 and not
with ``--line-ends`` alone; ``--targets`` only with the joint fit (``--coupling elastic --line-ends``), which takes no
``--axial``."""

from __future__ import annotations

import pytest


@pytest.mark.parametrize(("argv", "says"), [
    (["--line-ends", "--axial", "1.0"], "--axial: two non-negative numbers"),
    (["--line-ends", "--axial", "a,b"], "--axial: two non-negative numbers"),
    (["--line-ends", "--axial=-1,1"], "--axial: two non-negative numbers"),
    (["--line-ends", "--axial", "nan,1"], "--axial: two non-negative numbers"),
    (["--axial", "1,1"], "--axial applies to --line-ends only"),
    (["--line-ends", "--axial", "9,0.5", "--write"], "--axial with --write"),
    (["--exponent", "0"], "--exponent must be in (0, 4]"),
    (["--exponent", "nan"], "--exponent must be in (0, 4]"),
    (["--exponent", "5"], "--exponent must be in (0, 4]"),
    (["--exponent", "2", "--line-ends"], "--exponent applies to the axial fit"),
    (["--targets"], "--targets applies to the joint fit"),
    (["--targets", "--line-ends"], "--targets applies to the joint fit"),
    (["--coupling", "elastic", "--line-ends", "--axial", "1,1"], "the joint fit fits the axial factor itself"),
    (["--normal-section", "on", "--coupling", "elastic", "--line-ends", "--axial", "1,1"],
     "the joint fit fits the axial factor itself"),
    (["--neighbour-kernel", "on"], "--neighbour-kernel applies to --coupling elastic only"),
    (["--face-ends", "on", "--line-ends"], "--face-ends applies to --coupling elastic only"),
    (["--coupling", "elastic", "--line-ends", "--neighbour-kernel", "on", "--write"],
     "--neighbour-kernel with --write would store a fit of another model"),
    (["--coupling", "elastic", "--line-ends", "--face-ends", "off", "--write"],
     "--face-ends with --write would store a fit of another model"),
])
def test_fit_helical_axial_refuses_bad_axial(load_study, capsys, argv, says):
    """Each refused command exits 2 naming its flag, and leaves the face_coupling switches as they were (the checks
    run before any is set: a study or test in the same process would otherwise run another model)."""
    from gearmod.compliance import face_coupling

    fit = load_study("fit_helical_axial")
    def switches():
        return (face_coupling.SECTION_OVERRIDE, face_coupling.LINE_ENDS_OVERRIDE, face_coupling.AXIAL_OVERRIDE,
                face_coupling.NEIGHBOUR_KERNEL_OVERRIDE, face_coupling.FACE_ENDS_OVERRIDE)

    before = switches()
    with pytest.raises(SystemExit) as exc:
        fit.main(argv)
    assert exc.value.code == 2
    assert says in capsys.readouterr().err
    assert switches() == before
