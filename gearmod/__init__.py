"""gearmod: spur-gear profile-modification design.

Loaded static transmission error and mesh stiffness of spur pairs with tip/root relief
and crowning (Cython kernel), design optimisation as pymoo problems, and a nonlinear
one-degree-of-freedom dynamic check on CasADi. After Barbieri, Bonori, Scagliarini and
Pellicano, "Gear vibration reduction using genetic algorithms", 12th IFToMM World
Congress, Besançon, 2007.

The public Python API (docs/guide/python.md):

- :func:`load_case`, :func:`load_design`: a built-in case or TOML spec, a DESIGN file;
- :func:`analyze`: the numbers ``gearmod analyze --json`` prints, as a dict;
- :class:`ContactModel`, :class:`ContactSettings`: the loaded-contact model (SI results);
- the pymoo problems :class:`PPTEProblem`, :class:`HarmonicProblem`,
  :class:`StiffnessHarmonicProblem`, :class:`PPTEHarmonicProblem`, :class:`GearDesignProblem`,
  :func:`make_problem`, :class:`DynamicDesignProblem`, and the method's :class:`MethodGA`,
  :class:`HeuristicSweep`, :class:`GrayBinaryProblem`;
- :class:`GearPair`, :class:`Modifications` (the frozen inputs) and the errors
  :class:`GearmodInputError`, :class:`GearmodSolverError`.

Units: the API takes SI inputs (metres, newton metres, radians; a field's unit is in its name,
``torque_Nm``, ``max_pressure_MPa``) and the CLI takes the user units of the TOML specs (mm, µm,
deg). Objectives ``F`` are in µm (or N/µm), the edge units of docs/contract.md; constraint values
``G`` are scaled, signed slacks (``G <= 0`` feasible, pymoo's convention; docs/guide/python.md).

``import gearmod`` stays light: NumPy, pymoo and CasADi are imported only when one of these
names is first used (module ``__getattr__``).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

from ._source_tree import install_problems_finder as _install_problems_finder  # noqa: E402

_install_problems_finder()  # a source checkout: problems/ is gearmod.problems (see _source_tree)

from .errors import GearmodInputError, GearmodSolverError  # noqa: E402

if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only
    from .contact import ContactModel, ContactSettings
    from .problems.dynamic_problem import DynamicDesignProblem
    from .problems.ga import MethodGA
    from .problems.gray import GrayBinaryProblem
    from .problems.problems import (
        GearDesignProblem,
        HarmonicProblem,
        PPTEHarmonicProblem,
        PPTEProblem,
        StiffnessHarmonicProblem,
        make_problem,
    )
    from .problems.sweep import HeuristicSweep
    from .spec_types import GearPair, Modifications

# name -> module that defines it (imported on first access)
_LAZY = {
    "ContactModel": "gearmod.contact",
    "ContactSettings": "gearmod.contact",
    "GearPair": "gearmod.spec_types",
    "Modifications": "gearmod.spec_types",
    "GearDesignProblem": "gearmod.problems.problems",
    "PPTEProblem": "gearmod.problems.problems",
    "HarmonicProblem": "gearmod.problems.problems",
    "StiffnessHarmonicProblem": "gearmod.problems.problems",
    "PPTEHarmonicProblem": "gearmod.problems.problems",
    "make_problem": "gearmod.problems.problems",
    "DynamicDesignProblem": "gearmod.problems.dynamic_problem",
    "MethodGA": "gearmod.problems.ga",
    "GrayBinaryProblem": "gearmod.problems.gray",
    "HeuristicSweep": "gearmod.problems.sweep",
}


def __getattr__(name: str) -> Any:
    """Import a public name's module on first access (``import gearmod`` imports no NumPy)."""
    mod = _LAZY.get(name)
    if mod is None:
        raise AttributeError(f"module 'gearmod' has no attribute {name!r}")
    value = getattr(importlib.import_module(mod), name)
    globals()[name] = value  # later look-ups do not come here again
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


def load_case(case: str | Any) -> GearPair:
    """A built-in case by name, a TOML spec file, or a :class:`GearPair` (passed through).

    Parameters
    ----------
    case : str, path-like or GearPair
        A built-in case name (``gearmod cases`` lists them: ``"tractor28x43"``,
        ``"kahraman1997"``, ...) or the path of a TOML spec (docs/contract.md; lengths in mm,
        angles in deg, torque in N m).

    Returns
    -------
    GearPair
        The frozen, validated pair; its fields are SI (metres, radians, N m).

    Raises
    ------
    GearmodInputError
        ``CASE`` when the name is neither a built-in case nor a file; the spec's field otherwise.

    Examples
    --------
    >>> import gearmod
    >>> pair = gearmod.load_case("tractor28x43")
    >>> pair.name, pair.pinion.teeth, pair.gear.teeth
    ('tractor28x43', 28, 43)
    """
    from .spec import load_case as _load_case

    return _load_case(case)


def load_design(path: str | Any, pair: GearPair | None = None) -> Modifications:
    """Read a DESIGN file (the ``best_design.toml`` an optimisation writes; docs/contract.md).

    Parameters
    ----------
    path : str or path-like
        The DESIGN file (reliefs in µm and roll angles in deg, as the CLI writes them).
    pair : GearPair, optional
        When given, the design is validated against it (its case name and tooth limits).

    Returns
    -------
    Modifications
        The design's reliefs and crowning (SI).
    """
    from .spec import load_design as _load_design

    return _load_design(path, pair)


def analyze(
    pair: GearPair | str,
    mods: Modifications | None = None,
    *,
    torque_Nm: float | None = None,
    settings: ContactSettings | None = None,
    model: ContactModel | None = None,
    slice_check: bool | dict = True,
) -> dict:
    """Analyse a case and a design: the document ``gearmod analyze --json`` prints.

    Geometry, loaded STE over one mesh cycle, mesh stiffness k(t), their harmonics, the
    ISO 6336-1 stiffness beside, contact pressure and the model's validity flags
    (docs/theory.md#loaded-contact, docs/contract.md).

    Parameters
    ----------
    pair : GearPair or str
        The pair, or a case name / spec path (as :func:`load_case`).
    mods : Modifications, optional
        The design (``None``: the unmodified teeth, ``design = "unmodified"``).
    torque_Nm : float, optional
        Pinion torque [N m]; default the case's nominal torque.
    settings : ContactSettings, optional
        Evaluation settings; default ``ContactSettings()``: the converged evaluation
        (``samples=None``), 10 face slices, analytical stiffness.
    model : ContactModel, optional
        A model to reuse (its settings win over ``settings``).
    slice_check : bool or dict, optional
        True (default): the design is evaluated again at twice the slices and the step reported
        (``slice_convergence``; an unconverged PPTE step adds a line to ``numerical_warnings``,
        :mod:`gearmod.slicing`); False skips it; a dict is a check already made of this design and load.

    Returns
    -------
    dict
        JSON-ready, with the keys of docs/contract.md in their edge units (the unit is in the
        key: ``ppte_um``, ``k0_N_per_m``, ``max_contact_pressure_MPa``, ...), the same numbers
        as the CLI. ``evaluation`` says ``"sampled"`` or ``"converged"``.

    Raises
    ------
    GearmodInputError
        A bad case, design or setting, or a load outside the model's range.

    Examples
    --------
    >>> import gearmod
    >>> doc = gearmod.analyze("kahraman1997", settings=gearmod.ContactSettings(samples=15, slices=1))
    >>> doc["evaluation"], doc["samples_per_cycle"], doc["ppte_um"] > 0
    ('sampled', 15, True)
    """
    from .analysis import analyze as _analyze

    return _analyze(pair, mods, torque_Nm=torque_Nm, settings=settings, model=model, slice_check=slice_check)


__all__ = [
    "ContactModel",
    "ContactSettings",
    "DynamicDesignProblem",
    "GearDesignProblem",
    "GearPair",
    "GearmodInputError",
    "GearmodSolverError",
    "GrayBinaryProblem",
    "HarmonicProblem",
    "HeuristicSweep",
    "MethodGA",
    "Modifications",
    "PPTEHarmonicProblem",
    "PPTEProblem",
    "StiffnessHarmonicProblem",
    "__version__",
    "analyze",
    "load_case",
    "load_design",
    "make_problem",
]
