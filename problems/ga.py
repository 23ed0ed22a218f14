"""The method's genetic algorithm (docs/theory.md#optimisers) as a pymoo ``GeneticAlgorithm``.

Binary strings (on a :class:`~gearmod.problems.gray.GrayBinaryProblem`), population 50,
fitness-proportional (roulette-wheel) selection on windowed fitness, single-point crossover with
probability 0.6, bit-flip mutation with probability 0.033 per bit, generational replacement
(the children replace the parents: no elitism in the population; the best design ever seen is
tracked as the optimum), 50 generations (pymoo counts the initial population as generation 1,
so 50 generations = 50 populations = 2 500 evaluations). Every random draw comes from the
algorithm's ``random_state`` (seeded by ``minimize(..., seed=)``).

Windowed fitness (minimisation), over the current population:

    fit_i = (F_worst − F_i) + floor,     floor = floor_fraction · (F_worst − F_best)

with F_worst/F_best over the feasible individuals (floor = 1 when they are all equal), so the
worst feasible individual keeps a chance floor/Σ fit. Infeasible individuals (a design the
kernel flagged, or a violated pressure limit) get fit = floor/2: below every feasible one.
When no individual is feasible the window is taken on the constraint violation CV instead.

``encoding="real"`` runs the same scheme on the real-coded problem (single-point crossover on
the variable vector, polynomial mutation with probability 1/n_var per variable, η = 20): not the
method, offered for comparison.
"""

from __future__ import annotations

import numpy as np
from pymoo.algorithms.base.genetic import GeneticAlgorithm
from pymoo.core.duplicate import NoDuplicateElimination
from pymoo.core.population import Population
from pymoo.core.selection import Selection
from pymoo.operators.crossover.pntx import SinglePointCrossover
from pymoo.operators.mutation.bitflip import BitflipMutation
from pymoo.operators.mutation.pm import PolynomialMutation
from pymoo.operators.sampling.rnd import BinaryRandomSampling, FloatRandomSampling
from pymoo.util.optimum import filter_optimum

from ..errors import GearmodInputError
from ._pymoo_kwargs import check_keywords

POP_SIZE = 50
P_CROSSOVER = 0.6
P_MUTATION_PER_BIT = 0.033
N_GENERATIONS = 50
FLOOR_FRACTION = 0.05


def windowed_fitness(F, CV, floor_fraction: float = FLOOR_FRACTION) -> np.ndarray:
    """Windowed fitness (module docstring) of objectives F (n,) and violations CV (n,)."""
    F = np.asarray(F, dtype=float).reshape(-1)
    CV = np.asarray(CV, dtype=float).reshape(-1)
    feas = CV <= 0.0
    fit = np.empty_like(F)
    if np.any(feas):
        worst, best = F[feas].max(), F[feas].min()
        span = worst - best
        floor = floor_fraction * span if span > 0 else 1.0
        fit[feas] = worst - F[feas] + floor
        fit[~feas] = 0.5 * floor
    else:
        worst, best = CV.max(), CV.min()
        span = worst - best
        floor = floor_fraction * span if span > 0 else 1.0
        fit[:] = worst - CV + floor
    return fit


class RouletteWheelSelection(Selection):
    """Fitness-proportional selection with replacement: P(i) = fit_i / Σ fit (windowed fitness)."""

    def __init__(self, floor_fraction: float = FLOOR_FRACTION, **kwargs):
        super().__init__(**kwargs)
        if not 0.0 < floor_fraction <= 1.0:
            raise GearmodInputError("floor_fraction", f"must be in (0, 1], got {floor_fraction}")
        self.floor_fraction = floor_fraction

    def probabilities(self, pop) -> np.ndarray:
        F = pop.get("F")
        if F.ndim == 2 and F.shape[1] != 1:
            raise GearmodInputError("--algorithm", "roulette-wheel selection is single-objective")
        fit = windowed_fitness(F[:, 0], pop.get("CV")[:, 0], self.floor_fraction)
        return fit / fit.sum()

    def _do(self, problem, pop, n_select, n_parents, *args, random_state=None, **kwargs):
        p = self.probabilities(pop)
        idx = random_state.choice(len(pop), size=n_select * n_parents, replace=True, p=p)
        return idx.reshape(n_select, n_parents)


class MethodGA(GeneticAlgorithm):
    """The method's generational GA (module docstring).

    Parameters
    ----------
    pop_size, p_crossover, p_mutation : the method's 50, 0.6, 0.033 (per bit) by default.
    encoding : "binary" (the method; the problem must be bit-coded) or "real".
    floor_fraction : fitness floor as a fraction of the population's objective window.
    """

    def __init__(
        self,
        pop_size: int = POP_SIZE,
        *,
        encoding: str = "binary",
        p_crossover: float = P_CROSSOVER,
        p_mutation: float = P_MUTATION_PER_BIT,
        floor_fraction: float = FLOOR_FRACTION,
        termination=None,
        **kwargs,
    ):
        check_keywords("MethodGA", kwargs, ("repair", "advance_after_initial_infill"))
        if encoding not in ("binary", "real"):
            raise GearmodInputError("--encoding", f"must be 'binary' or 'real', got {encoding!r}")
        if isinstance(pop_size, bool) or not isinstance(pop_size, (int, np.integer)) or pop_size < 2:
            raise GearmodInputError("--pop", f"must be an integer >= 2, got {pop_size!r}")
        self.encoding = encoding
        if encoding == "binary":
            sampling, mutation = BinaryRandomSampling(), BitflipMutation(prob=1.0, prob_var=p_mutation)
        else:
            sampling, mutation = FloatRandomSampling(), PolynomialMutation(prob=1.0, eta=20)
        super().__init__(
            pop_size=int(pop_size),
            sampling=sampling,
            selection=RouletteWheelSelection(floor_fraction),
            crossover=SinglePointCrossover(prob=p_crossover),
            mutation=mutation,
            survival=None,
            n_offsprings=int(pop_size),
            eliminate_duplicates=NoDuplicateElimination(),
            termination=termination if termination is not None else ("n_gen", N_GENERATIONS),
            **kwargs,
        )

    def _setup(self, problem, **kwargs):
        if problem.n_obj != 1:
            raise GearmodInputError(
                "--algorithm", "the method's GA is single-objective: use nsga2 for --objective both"
            )
        is_bool = problem.vtype is bool
        if (self.encoding == "binary") != is_bool:
            raise GearmodInputError(
                "--encoding",
                f"a {self.encoding} GA needs a "
                f"{'bit-string' if self.encoding == 'binary' else 'real'} "
                "problem",
            )

    def _advance(self, infills=None, **kwargs):
        # generational replacement: the children replace the parents
        if infills is not None and len(infills) > 0:
            self.pop = infills

    def _set_optimum(self):
        # best ever seen (the population itself keeps no elite)
        pool = self.pop if self.opt is None else Population.merge(self.opt, self.pop)
        self.opt = filter_optimum(pool, least_infeasible=True)
