"""gearmod: spur-gear profile-modification design.

Loaded static transmission error and mesh stiffness of spur pairs with tip/root relief
and crowning (Cython kernel), design optimisation as pymoo problems, and a nonlinear
one-degree-of-freedom dynamic check on CasADi. After Barbieri, Bonori, Scagliarini and
Pellicano, "Gear vibration reduction using genetic algorithms", 12th IFToMM World
Congress, Besançon, 2007.
"""

__version__ = "0.1.0"

from ._source_tree import install_problems_finder as _install_problems_finder  # noqa: E402

_install_problems_finder()  # a source checkout: problems/ is gearmod.problems (see _source_tree)

from .errors import GearmodInputError, GearmodSolverError  # noqa: E402

__all__ = ["GearmodInputError", "GearmodSolverError", "__version__"]
