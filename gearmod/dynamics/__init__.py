"""Nonlinear dynamics of the spur-gear mesh (docs/theory.md#dynamics): the n-state dynamic-system interface
(:mod:`gearmod.dynamics.system`: one symbolic CasADi right-hand side, CVODES), the normalised
one-degree-of-freedom model with backlash (:mod:`gearmod.dynamics.model`), a four-state torsional
chain (:mod:`gearmod.dynamics.chain`), speed sweeps and periodic orbits (shooting, Floquet multipliers,
pseudo-arclength continuation) for any such system, and the inputs from the contact analysis
(:func:`dynamic_inputs`).

Plots (:mod:`gearmod.dynamics.plots`) and the CLI part (:mod:`gearmod.dynamics.cli`) are imported on
demand to keep matplotlib out of the model's import; pymoo is never imported here (the dynamic design
problem is :mod:`gearmod.problems.dynamic_problem`).
"""

from .chain import TorsionalChainModel
from .inputs import DynamicInputs, dynamic_inputs
from .mesh import GearMeshSystem
from .model import DynamicModel, build_integrator
from .orbits import (
    Branch,
    ContinuationResult,
    ContinuationSettings,
    FoldPoint,
    PeriodicOrbit,
    continuation,
    continue_branch,
    shoot,
)
from .sweep import (
    PointResult,
    SweepResult,
    SweepSettings,
    omega_grid,
    run_sweeps,
    steady_state,
    sweep,
)
from .system import DynamicSystem, IntegratorOptions, Trajectory, integrate, shooting_function

__all__ = [
    "Branch",
    "ContinuationResult",
    "ContinuationSettings",
    "DynamicInputs",
    "DynamicModel",
    "DynamicSystem",
    "FoldPoint",
    "GearMeshSystem",
    "IntegratorOptions",
    "PeriodicOrbit",
    "PointResult",
    "SweepResult",
    "SweepSettings",
    "TorsionalChainModel",
    "Trajectory",
    "build_integrator",
    "continuation",
    "continue_branch",
    "dynamic_inputs",
    "integrate",
    "omega_grid",
    "run_sweeps",
    "shoot",
    "shooting_function",
    "steady_state",
    "sweep",
]
