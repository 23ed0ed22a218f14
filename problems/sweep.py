"""The heuristic sweep (docs/theory.md#optimisers) as a pymoo ``Algorithm``.

From the case's baseline design, four steps, each a full grid over two parameters (pinion ×
gear, end points included) with the others held at the current best:

1. tip start  50 × 50,   2. tip magnitude  41 × 41,   3. root start  50 × 50,   4. root magnitude  41 × 41,

each grid one vectorised evaluation, the best (feasible) grid point of a step carried into the
next, 2·50² + 2·41² = 8 362 evaluations in all (the baseline itself is not evaluated: it is
the start, not a candidate). The grids are kept in ``algorithm.maps`` (design maps: values
rows follow the gear parameter, columns the pinion one). The optimum is the best design
evaluated over all steps. ``termination.force_termination`` is set after the last step.

Speed: each grid is evaluated as whole arrays, ``problem.evaluate(X)`` on the grid's (n², n_var)
design matrix (pymoo's public problem call; ``algorithm.evaluator.n_eval`` counts the n² designs),
and the pymoo Population of a step is built once, from the grid's best point only: building and
reading one pymoo Individual per grid point cost three times the kernel time of the whole sweep.
``algorithm.pop`` therefore holds the step's best design, ``algorithm.maps`` every grid value.

The sweep needs the real-coded problem of the method's parameter names (8 or 10 variables;
extra variables are held at the start design) and one objective.
"""

from __future__ import annotations

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.individual import Individual
from pymoo.core.population import Population
from pymoo.core.termination import NoTermination
from pymoo.util.optimum import filter_optimum

from ..errors import GearmodInputError
from ._pymoo_kwargs import check_keywords

SWEEP_STEPS = (
    ("tip_start_pinion", "tip_start_gear", 50),
    ("tip_mag_pinion", "tip_mag_gear", 41),
    ("root_start_pinion", "root_start_gear", 50),
    ("root_mag_pinion", "root_mag_gear", 41),
)
N_SWEEP_EVALS = sum(n * n for _, _, n in SWEEP_STEPS)  # 8362


def _cv(G: np.ndarray) -> np.ndarray:
    """(n, 1) constraint violation of each row of G as pymoo's Individual computes it (its default
    configuration: the sum of the positive parts), for a whole grid at once."""
    cfg = Individual.default_config()["cv_ieq"]
    c = np.maximum(0.0, G - cfg["eps"])
    if cfg["scale"] is not None:
        c = c / cfg["scale"]
    if cfg["pow"] is not None:
        c = c ** cfg["pow"]
    cv = cfg["func"](c, axis=1) if c.shape[1] else np.zeros(len(G))
    return np.asarray(cv, dtype=float).reshape(-1, 1)


def best_index(F, CV) -> int:
    """Index of the best feasible point (least violation when none is feasible)."""
    F = np.asarray(F, dtype=float).reshape(-1)
    CV = np.asarray(CV, dtype=float).reshape(-1)
    feas = CV <= 0
    if np.any(feas):
        return int(np.flatnonzero(feas)[np.argmin(F[feas])])
    return int(np.argmin(CV))


class HeuristicSweep(Algorithm):
    """The method's four-step grid sweep (module docstring).

    Parameters
    ----------
    steps : sequence of (x_name, y_name, n)
        Grid steps; default :data:`SWEEP_STEPS`.
    start : array or None
        Start design vector; default the problem's baseline (``problem.space.baseline_x()``).
    """

    def __init__(self, steps=SWEEP_STEPS, start=None, **kwargs):
        check_keywords("HeuristicSweep", kwargs)
        kwargs.setdefault("termination", NoTermination())
        super().__init__(**kwargs)
        try:
            self.steps = tuple((str(a), str(b), n) for a, b, n in steps)
        except (TypeError, ValueError):
            raise GearmodInputError("steps", "must be a sequence of (x_name, y_name, n) triples, "
                                             f"got {steps!r:.80}") from None
        for _, _, n in self.steps:
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
                raise GearmodInputError("--grid", f"grid points per axis must be an integer, got {n!r:.40}")
        self.steps = tuple((a, b, int(n)) for a, b, n in self.steps)
        for _, _, n in self.steps:
            if n < 2:
                raise GearmodInputError("--grid", f"a grid needs at least 2 points per axis, got {n}")
        self.start = None if start is None else np.asarray(start, dtype=float)
        self.maps: list[dict] = []
        self.step = 0
        self.current = None

    def _setup(self, problem, **kwargs):
        space = getattr(problem, "space", None)
        if space is None or problem.vtype is bool:
            raise GearmodInputError(
                "--algorithm",
                "the sweep runs on the real-coded problem (use --encoding real or leave the default)",
            )
        if problem.n_obj != 1:
            raise GearmodInputError(
                "--algorithm", "the sweep is single-objective: use nsga2 for --objective both"
            )
        self._idx = []
        for a, b, _ in self.steps:
            for name in (a, b):
                if name not in space.names:
                    raise GearmodInputError(
                        "--variables",
                        f"the sweep needs parameter {name!r}; this space has {', '.join(space.names)}",
                    )
            self._idx.append((space.index(a), space.index(b)))
        start = space.baseline_x() if self.start is None else self.start
        self.current = np.clip(np.asarray(start, dtype=float), problem.xl, problem.xu)

    def grid_values(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        (ia, ib), n = self._idx[k], self.steps[k][2]
        xl, xu = self.problem.xl, self.problem.xu
        return np.linspace(xl[ia], xu[ia], n), np.linspace(xl[ib], xu[ib], n)

    def _grid(self, k: int) -> np.ndarray:
        """The (n², n_var) design matrix of step k (the other parameters at the current best)."""
        ia, ib = self._idx[k]
        xa, xb = self.grid_values(k)
        A, B = np.meshgrid(xa, xb)  # rows follow the gear (y) parameter
        X = np.repeat(self.current[None, :], A.size, axis=0)
        X[:, ia] = A.ravel()
        X[:, ib] = B.ravel()
        return X

    def _initialize_infill(self):
        self.step = 0
        self.maps = []
        return None  # the grids are evaluated as arrays in _advance (module docstring)

    def _initialize_advance(self, infills=None, **kwargs):
        self._take()

    def _infill(self):
        return None

    def _advance(self, infills=None, **kwargs):
        self._take()

    def _take(self):
        k = self.step
        a, b, n = self.steps[k]
        X = self._grid(k)
        out = self.problem.evaluate(X, return_values_of=["F", "G"], return_as_dictionary=True)
        self.evaluator.n_eval += len(X)
        F = np.asarray(out["F"], dtype=float).reshape(len(X), -1)
        G = out.get("G")
        G = np.zeros((len(X), 0)) if G is None else np.asarray(G, dtype=float).reshape(len(X), -1)
        CV = _cv(G)
        i = best_index(F[:, 0], CV[:, 0])
        xa, xb = self.grid_values(k)
        self.maps.append(
            {
                "x": a,
                "y": b,
                "x_values": xa,
                "y_values": xb,
                "values": F[:, 0].reshape(n, n).copy(),
                "feasible": (CV[:, 0] <= 0).reshape(n, n),
                "best": X[i].copy(),
                "best_value": float(F[i, 0]),
            }
        )
        self.current = X[i].copy()
        best = {"X": X[i : i + 1], "F": F[i : i + 1], "G": G[i : i + 1]}
        pop = Population.new(**best)
        pop.set("n_gen", self.n_iter, "n_iter", self.n_iter)
        for ind in pop:
            ind.evaluated.update(k for k in best if k != "X")
        self.pop = pop
        self.off = pop
        self.step += 1
        if self.step >= len(self.steps):
            self.termination.force_termination = True

    def _set_optimum(self):
        pool = self.pop if self.opt is None else Population.merge(self.opt, self.pop)
        self.opt = filter_optimum(pool, least_infeasible=True)


class PerIndividualSweep(HeuristicSweep):
    """The sweep as it was before issue 13, kept as the reference of :class:`HeuristicSweep`: each grid
    a pymoo Population of one Individual per point, evaluated by pymoo's Evaluator. Same grids, same
    best points and optimum (tests/problems/test_sweep.py); slower (studies/benchmarks/bench_optimisers.py
    times the two in the same run)."""

    def _pop(self, k):
        return Population.new("X", self._grid(k))

    def _initialize_infill(self):
        self.step = 0
        self.maps = []
        return self._pop(0)

    def _initialize_advance(self, infills=None, **kwargs):
        self._take_pop(infills)

    def _infill(self):
        return self._pop(self.step)

    def _advance(self, infills=None, **kwargs):
        self._take_pop(infills)

    def _take_pop(self, pop):
        n = self.steps[self.step][2]
        F, CV, X = pop.get("F"), pop.get("CV"), pop.get("X")
        i = best_index(F[:, 0], CV[:, 0])
        self.maps.append({"values": F[:, 0].reshape(n, n).copy(), "best": X[i].copy(), "best_value": float(F[i, 0])})
        self.current = X[i].copy()
        self.pop = pop
        self.step += 1
        if self.step >= len(self.steps):
            self.termination.force_termination = True
