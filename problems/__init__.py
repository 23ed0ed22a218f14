"""gearmod.problems: profile-modification design as pymoo problems, and the optimisers.

- :mod:`.variables`  design-vector spaces (the method's 8, 10 with free root ends, reparametrised)
- :mod:`.problems`   vectorised pymoo problems of the objectives of :mod:`gearmod.objectives`
  (PPTE, STE/k harmonics, ..., both) with options
- :mod:`.gray`       Gray-coded bit-string wrapper (68 bits for the method's 8 variables)
- :mod:`.ga`         the method's generational GA (roulette on windowed fitness)
- :mod:`.sweep`      the method's four-step grid sweep as a pymoo Algorithm
- :mod:`.runner`     runs by name (re-exports): :mod:`.runspec` (RunSpec), :mod:`.algorithms` (the
  algorithm registry), :mod:`.optimise` (run, resume), :mod:`.records` (JSON + CSV),
  :mod:`.checkpoint` (monitor, checkpoint files), :mod:`.distributed` (Dask dispatch)
- :mod:`.registry`   named benchmark problems
- :mod:`.conformance` the check every problem class passes
- :mod:`.cli`        ``gearmod optimize`` / ``gearmod map`` (argument builders and runners)

Only :func:`gearmod.problems.problems.contact_model` imports the contact kernel, on first use.
"""

from .ga import MethodGA, RouletteWheelSelection, windowed_fitness
from .gray import GrayBinaryProblem, gray_to_int, int_to_gray
from .problems import (
    PROBLEM_CLASSES,
    GearDesignProblem,
    HarmonicProblem,
    PPTEHarmonicProblem,
    PPTEProblem,
    StiffnessHarmonicProblem,
    contact_model,
    make_problem,
)
from .sweep import N_SWEEP_EVALS, SWEEP_STEPS, HeuristicSweep
from .variables import MethodSpace, MethodSpace10, ReparamSpace, make_space

__all__ = [
    "MethodGA",
    "RouletteWheelSelection",
    "windowed_fitness",
    "GrayBinaryProblem",
    "gray_to_int",
    "int_to_gray",
    "PROBLEM_CLASSES",
    "GearDesignProblem",
    "HarmonicProblem",
    "PPTEHarmonicProblem",
    "PPTEProblem",
    "StiffnessHarmonicProblem",
    "contact_model",
    "make_problem",
    "N_SWEEP_EVALS",
    "SWEEP_STEPS",
    "HeuristicSweep",
    "MethodSpace",
    "MethodSpace10",
    "ReparamSpace",
    "make_space",
]
