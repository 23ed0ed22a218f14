"""Named benchmark problems: ``<case>-<objective>-<variables>[-<relief>][-m<samples>]``.

Each entry fixes everything a benchmark study needs to compare optimisers on equal terms:
the case, the objective, the design space, the relief type and the evaluation mode. Bounds come
from the case's geometry (:mod:`gearmod.problems.variables`); ``best_known`` holds the best
objective value found so far by a study (``None`` until a study fills it, with its source), so
that a study can report the gap to it.

Best known values (``best_known``, with the design vector ``best_known_x`` in the space's edge
units) and, for two-objective problems, reference fronts (``reference_front``: non-dominated
(PPTE, harmonic) pairs in µm, sorted by PPTE, with their designs ``reference_front_x``;
``reference_point`` and ``best_known_hv``: the
hypervolume of that front, ``pymoo.indicators.hv.HV``, with that reference point) come from
``studies/s08_optimiser_benchmark.py`` (:data:`KNOWN`; the study prints how it found them).
For a two-objective problem ``best_known`` is the least PPTE on the reference front. Values are
in the problem's own evaluation (``samples``: 15 = the method's sampled evaluation).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..errors import GearmodInputError
from ..spec import load_case
from .problems import GearDesignProblem, make_problem


@dataclass(frozen=True)
class BenchmarkProblem:
    """A named problem (see the module docstring)."""

    name: str
    case: str
    objective: str
    variables: str = "8"
    relief: str = "linear"
    samples: int | None = 15
    best_known: float | None = None  # objective units (µm); filled by studies
    best_known_source: str = ""
    best_known_x: tuple | None = None  # design vector of best_known (deg, µm)
    reference_front: tuple | None = None  # ((ppte_um, harmonic_um), ...) for two objectives
    reference_front_x: tuple | None = None  # the design vectors of reference_front (deg, µm)
    reference_point: tuple | None = None  # hypervolume reference point of best_known_hv
    best_known_hv: float | None = None

    def problem(self, model=None, **overrides) -> GearDesignProblem:
        kw = {"variables": self.variables, "relief": self.relief, "samples": self.samples, "model": model}
        kw.update(overrides)
        return make_problem(load_case(self.case), self.objective, **kw)


# Filled from studies/s08_optimiser_benchmark.py, full mode (20 seeds x 2 500 evaluations of the method's GA,
# DE, CMA-ES, PSO, NSGA-II and random search, plus the sweep), run on a clean snapshot of commit f487a37 (and,
# for the converged PPTE, of fc0b5c8: the same model, kernel results within 4e-14). The study writes the block
# to paste (s08_registry_known.txt); objective values in µm, design vectors in deg/µm. These are golden values
# of the current model: tests/studies/test_studies_part2.py re-evaluates them and says when they are stale.
KNOWN: dict[str, dict] = {}  # being re-blessed after the FE calibration of the fast model (d0d7474)


def _entries():
    out = []
    for case in ("tractor28x43", "kahraman1997"):
        for obj in ("ppte", "harmonics", "both"):
            for var in ("8", "10", "reparam"):
                out.append(BenchmarkProblem(f"{case}-{obj}-{var}", case, obj, var))
        out.append(BenchmarkProblem(f"{case}-ppte-8-parabolic", case, "ppte", "8", "parabolic"))
        out.append(BenchmarkProblem(f"{case}-ppte-8-converged", case, "ppte", "8", "linear", None))
    out = [replace(e, **_known(e.name)) for e in out]
    return {e.name: e for e in out}


def _known(name: str) -> dict:
    k = dict(KNOWN.get(name, {}))
    for key in ("best_known_x", "reference_point"):
        if k.get(key) is not None:
            k[key] = tuple(float(v) for v in k[key])
    if k.get("reference_front") is not None:
        k["reference_front"] = tuple((float(a), float(b)) for a, b in k["reference_front"])
    if k.get("reference_front_x") is not None:
        k["reference_front_x"] = tuple(tuple(float(v) for v in x) for x in k["reference_front_x"])
    return k


REGISTRY: dict[str, BenchmarkProblem] = _entries()


def list_problems() -> list[str]:
    return sorted(REGISTRY)


def get_benchmark(name: str) -> BenchmarkProblem:
    if name not in REGISTRY:
        raise GearmodInputError(
            "problem", f"unknown benchmark problem {name!r} (known: {', '.join(list_problems())})"
        )
    return REGISTRY[name]


def get_problem(name: str, model=None, **overrides) -> GearDesignProblem:
    """The pymoo problem of a registered name (e.g. ``"tractor28x43-ppte-8"``)."""
    return get_benchmark(name).problem(model=model, **overrides)
