"""Nonlinear dynamics of the spur-gear mesh (MODEL.md §6): the normalised one-degree-of-freedom model
with backlash on CasADi/CVODES, speed sweeps, periodic orbits (shooting, Floquet multipliers,
pseudo-arclength continuation) and a dynamic design objective for pymoo.

Plots (:mod:`gearmod.dynamics.plots`), the CLI part (:mod:`gearmod.dynamics.cli`) and the pymoo problem
(:mod:`gearmod.dynamics.problem`) are imported on demand to keep matplotlib and pymoo out of the
model's import.
"""

from .inputs import DynamicInputs
from .model import DynamicModel, IntegratorOptions, Trajectory, build_integrator, integrate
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

__all__ = [
    "Branch",
    "ContinuationResult",
    "ContinuationSettings",
    "DynamicInputs",
    "DynamicModel",
    "FoldPoint",
    "IntegratorOptions",
    "PeriodicOrbit",
    "PointResult",
    "SweepResult",
    "SweepSettings",
    "Trajectory",
    "build_integrator",
    "continuation",
    "continue_branch",
    "integrate",
    "omega_grid",
    "run_sweeps",
    "shoot",
    "steady_state",
    "sweep",
]
