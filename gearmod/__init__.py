"""gearmod: spur-gear profile-modification design.

Loaded static transmission error and mesh stiffness of spur pairs with tip/root relief
and crowning (Cython kernel), design optimisation as pymoo problems, and a nonlinear
one-degree-of-freedom dynamic check on CasADi. After Barbieri, Bonori, Scagliarini and
Pellicano, "Gear vibration reduction using genetic algorithms", 12th IFToMM World
Congress, Besançon, 2007.
"""

__version__ = "0.1.0"

from .errors import GearmodInputError, GearmodSolverError  # noqa: E402

__all__ = ["GearmodInputError", "GearmodSolverError", "__version__"]
