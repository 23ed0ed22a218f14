"""The conformance check every problem class of gearmod.problems must pass (docs/architecture.md#conventions).

:func:`check_problem` verifies, and reports in one :class:`ConformanceError` listing every
failure:

1. bounds: ``xl``/``xu`` of shape (n_var,), finite, ``xl <= xu``; for problems with a design
   space, the variable names in the space's documented order and one name per variable;
2. in-bound samples (seeded uniform samples plus both corners and the baseline): ``F`` of shape
   (n, n_obj) and ``G`` of shape (n, n_ieq_constr), all finite (a flagged design is a finite
   penalty with G > 0, never NaN);
3. determinism: the same samples evaluate to identical ``F``/``G``, and a short seeded run
   (``minimize`` with a small random search: pymoo's GA on real problems, the method's GA on
   bit strings) returns the same X twice with the same seed;
4. designs: for real-coded design problems, a vector -> DESIGN file -> vector round trip gives
   the same design (kernel row within 1e-10 relative: 12 significant digits in the file).
"""

from __future__ import annotations

import tomllib

import numpy as np

from ..spec import parse_modifications
from .gray import GrayBinaryProblem
from .variables import NAMES_8, NAMES_10, NAMES_REPARAM

ORDERS = {"8": NAMES_8, "10": NAMES_10}


class ConformanceError(AssertionError):
    """A problem failed the conformance check; the message lists every failure."""


def _samples(problem, n, seed):
    rng = np.random.default_rng(seed)
    xl, xu = np.asarray(problem.xl, float), np.asarray(problem.xu, float)
    if problem.vtype is bool:
        return rng.random((n, problem.n_var)) < 0.5
    X = xl + (xu - xl) * rng.random((n, problem.n_var))
    extra = [xl, xu]
    space = getattr(problem, "space", None)
    if space is not None:
        extra.append(space.baseline_x())
    return np.vstack([X, *extra])


def _short_run(problem, seed):
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.optimize import minimize

    from .ga import MethodGA

    if problem.vtype is bool and problem.n_obj == 1:
        alg = MethodGA(pop_size=8)
    elif problem.vtype is bool:
        from pymoo.operators.crossover.pntx import SinglePointCrossover
        from pymoo.operators.mutation.bitflip import BitflipMutation
        from pymoo.operators.sampling.rnd import BinaryRandomSampling

        alg = NSGA2(
            pop_size=8,
            sampling=BinaryRandomSampling(),
            crossover=SinglePointCrossover(),
            mutation=BitflipMutation(),
        )
    elif problem.n_obj == 1:
        alg = GA(pop_size=8)
    else:
        alg = NSGA2(pop_size=8)
    res = minimize(problem, alg, ("n_gen", 2), seed=seed)
    return np.asarray(res.algorithm.pop.get("X"), dtype=float)


def check_problem(problem, *, n_samples: int = 12, seed: int = 0, run: bool = True) -> dict:
    """Run the conformance check (module docstring); returns a small report, raises on failure."""
    fails = []
    n = problem.n_var
    xl, xu = np.asarray(problem.xl), np.asarray(problem.xu)
    if xl.shape != (n,) or xu.shape != (n,):
        fails.append(f"bounds shapes {xl.shape}, {xu.shape} != ({n},)")
    elif not (np.all(np.isfinite(xl)) and np.all(np.isfinite(xu)) and np.all(xl <= xu)):
        fails.append("bounds not finite or xl > xu")
    space = getattr(problem, "space", None)
    if space is not None and not isinstance(problem, GrayBinaryProblem):
        if len(space.names) != n:
            fails.append(f"{len(space.names)} names for {n} variables")
        want = ORDERS.get(space.key)
        if want is not None and tuple(space.names) != want:
            fails.append(f"variable order {space.names} != {want}")
        if space.key == "reparam" and not set(space.names) <= set(NAMES_REPARAM):
            fails.append(f"unexpected reparametrised names {space.names}")
    if fails:  # nothing can be sampled within broken bounds
        raise ConformanceError(f"{type(problem).__name__}: " + "; ".join(fails))
    X = _samples(problem, n_samples, seed)
    out1 = problem.evaluate(X, return_values_of=["F", "G"], return_as_dictionary=True)
    out2 = problem.evaluate(X, return_values_of=["F", "G"], return_as_dictionary=True)
    F, G = np.asarray(out1["F"]), out1.get("G")
    if F.shape != (len(X), problem.n_obj):
        fails.append(f"F shape {F.shape} != {(len(X), problem.n_obj)}")
    if not np.all(np.isfinite(F)):
        fails.append("non-finite F for in-bound samples")
    if problem.n_ieq_constr > 0:
        G = np.asarray(G)
        if G.shape != (len(X), problem.n_ieq_constr):
            fails.append(f"G shape {G.shape} != {(len(X), problem.n_ieq_constr)}")
        if not np.all(np.isfinite(G)):
            fails.append("non-finite G for in-bound samples")
    if not (
        np.array_equal(out1["F"], out2["F"])
        and (problem.n_ieq_constr == 0 or np.array_equal(out1["G"], out2["G"]))
    ):
        fails.append("evaluation is not deterministic")
    if run:
        a, b = _short_run(problem, seed + 1), _short_run(problem, seed + 1)
        if not np.array_equal(a, b):
            fails.append("a seeded run is not reproducible")
    if space is not None and not isinstance(problem, GrayBinaryProblem):
        rng = np.random.default_rng(seed + 2)
        x = xl + (xu - xl) * rng.random(n)
        mods = parse_modifications(tomllib.loads(problem.design_toml(x)), "")
        x2 = space.from_modifications(mods)
        r1, r2 = space.decode(x)[0], space.decode(x2)[0]
        # the design (kernel row) must survive; the vector may differ where decoding clamps
        # (a 10-variable root end above its start is the start)
        if not np.allclose(r1, r2, rtol=1e-10, atol=1e-15):
            fails.append(f"DESIGN round trip {x} -> {x2}")
    if fails:
        raise ConformanceError(f"{type(problem).__name__}: " + "; ".join(fails))
    return {
        "problem": type(problem).__name__,
        "n_var": n,
        "n_obj": problem.n_obj,
        "n_ieq_constr": problem.n_ieq_constr,
        "n_samples": len(X),
    }
