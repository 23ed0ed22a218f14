"""The optimisers a run can name, and how each is built (the algorithm registry).

Each entry of :data:`REGISTRY` says whether the algorithm handles two objectives, which
encodings it takes (``binary``: Gray-coded bit strings, :class:`~gearmod.problems.gray.GrayBinaryProblem`;
``real``), its default budget, whether a resumed run re-runs it from its seed, and builds it:

- ``ga``: the method's GA (:class:`~gearmod.problems.ga.MethodGA`, its settings — population 50,
  single-point crossover 0.6, bit-flip 0.033 per bit, 50 generations — are the constants of
  :mod:`gearmod.problems.ga`, named there once and used here);
- ``nsga2``: pymoo's NSGA-II; binary-coded with the method's operators and population;
- ``sweep``: the method's four-step grid sweep (:class:`~gearmod.problems.sweep.HeuristicSweep`,
  a fixed budget of 8 362 evaluations);
- ``de`` (population 20), ``cmaes`` (started at the start design), ``pso`` (swarm 25): 2 500
  evaluations by default (:data:`DEFAULT_EVALS`).

CMA-ES (pymoo's vendored ``cma``) does not continue correctly from an unpickled state, so a
``cmaes`` run is resumed by re-running it from its seed (same result, the time is spent again).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import GearmodInputError
from . import ga
from .sweep import SWEEP_STEPS, HeuristicSweep

ENCODINGS = ("binary", "real")
DEFAULT_EVALS = 2500  # evaluation budget of de, cmaes and pso without --evals/--generations
DE_POP = 20
PSO_SWARM = 25


@dataclass(frozen=True)
class Algorithm:
    """One optimiser of the registry (module docstring)."""

    name: str
    build: Callable  # (spec, problem, start) -> pymoo algorithm
    multi_objective: bool = False
    encodings: tuple[str, ...] = ("real",)
    default_encoding: str = "real"
    default_budget: tuple | None = ("n_eval", DEFAULT_EVALS)  # None: a fixed budget (no termination)
    rerun_on_resume: bool = False


def _build_ga(spec, problem, start):
    return ga.MethodGA(spec.pop or ga.POP_SIZE, encoding=spec.resolved_encoding)


def _build_nsga2(spec, problem, start):
    from pymoo.algorithms.moo.nsga2 import NSGA2

    pop = spec.pop or ga.POP_SIZE
    if spec.resolved_encoding != "binary":
        return NSGA2(pop_size=pop)
    from pymoo.operators.crossover.pntx import SinglePointCrossover
    from pymoo.operators.mutation.bitflip import BitflipMutation
    from pymoo.operators.sampling.rnd import BinaryRandomSampling

    return NSGA2(
        pop_size=pop,
        sampling=BinaryRandomSampling(),
        crossover=SinglePointCrossover(prob=ga.P_CROSSOVER),
        mutation=BitflipMutation(prob=1.0, prob_var=ga.P_MUTATION_PER_BIT),
        eliminate_duplicates=True,
    )


def _build_sweep(spec, problem, start):
    missing = [n for s in SWEEP_STEPS for n in s[:2] if n not in problem.space.names]
    if missing:
        raise GearmodInputError("--variables", f"the sweep needs the method's parameters "
                                               f"({', '.join(missing)} missing): use --variables 8 or 10")
    if spec.generations is not None or spec.evals is not None or spec.pop is not None:
        raise GearmodInputError(
            "--algorithm",
            "the sweep has a fixed budget (8362 evaluations): --generations/--evals/--pop do not apply",
        )
    return HeuristicSweep(start=start)


def _build_de(spec, problem, start):
    from pymoo.algorithms.soo.nonconvex.de import DE

    return DE(pop_size=spec.pop or DE_POP)


def _build_cmaes(spec, problem, start):
    from pymoo.algorithms.soo.nonconvex.cmaes import CMAES

    kw = {"popsize": spec.pop} if spec.pop is not None else {}
    return CMAES(x0=np.clip(start, problem.xl, problem.xu), **kw)


def _build_pso(spec, problem, start):
    from .algorithm_fixes import PSO  # pymoo's PSO without its overflow warning on tiny swarms

    return PSO(pop_size=spec.pop or PSO_SWARM)


REGISTRY: dict[str, Algorithm] = {
    a.name: a
    for a in (
        Algorithm("ga", _build_ga, encodings=ENCODINGS, default_encoding="binary",
                  default_budget=("n_gen", ga.N_GENERATIONS)),
        Algorithm("nsga2", _build_nsga2, multi_objective=True, encodings=ENCODINGS,
                  default_budget=("n_gen", ga.N_GENERATIONS)),
        Algorithm("sweep", _build_sweep, default_budget=None),
        Algorithm("de", _build_de),
        Algorithm("cmaes", _build_cmaes, rerun_on_resume=True),
        Algorithm("pso", _build_pso),
    )
}
ALGORITHMS = tuple(REGISTRY)
RERUN_ON_RESUME = tuple(n for n, a in REGISTRY.items() if a.rerun_on_resume)


def algorithm(name: str) -> Algorithm:
    """The registry entry of ``name``; ``GearmodInputError('--algorithm', ...)`` for another name."""
    if name not in REGISTRY:
        raise GearmodInputError("--algorithm", f"must be one of {', '.join(ALGORITHMS)}, got {name!r}")
    return REGISTRY[name]


def build_algorithm(spec, problem):
    """(algorithm, termination) of a :class:`~gearmod.problems.runspec.RunSpec`; termination None: fixed budget."""
    entry = algorithm(spec.algorithm)
    start = np.asarray(spec.start, dtype=float) if spec.start is not None else problem.space.baseline_x()
    alg = entry.build(spec, problem, start)
    if entry.default_budget is None:
        return alg, None
    if spec.evals is not None:
        return alg, ("n_eval", int(spec.evals))
    if spec.generations is not None:
        return alg, ("n_gen", int(spec.generations))
    return alg, entry.default_budget
