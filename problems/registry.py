"""Named benchmark problems: ``<case>-<objective>-<variables>[-<relief>][-m<samples>]``.

Each entry fixes everything a benchmark study needs to compare optimisers on equal terms:
the case, the objective, the design space, the relief type and the evaluation mode. Bounds come
from the case's geometry (:mod:`gearmod.problems.variables`); ``best_known`` holds the best
objective value found so far by a study (``None`` until a study fills it, with its source), so
that a study can report the gap to it.
"""

from __future__ import annotations

from dataclasses import dataclass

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

    def problem(self, model=None, **overrides) -> GearDesignProblem:
        kw = {"variables": self.variables, "relief": self.relief, "samples": self.samples, "model": model}
        kw.update(overrides)
        return make_problem(load_case(self.case), self.objective, **kw)


def _entries():
    out = []
    for case in ("tractor28x43", "kahraman1997"):
        for obj in ("ppte", "harmonics", "both"):
            for var in ("8", "10", "reparam"):
                out.append(BenchmarkProblem(f"{case}-{obj}-{var}", case, obj, var))
        out.append(BenchmarkProblem(f"{case}-ppte-8-parabolic", case, "ppte", "8", "parabolic"))
        out.append(BenchmarkProblem(f"{case}-ppte-8-converged", case, "ppte", "8", "linear", None))
    return {e.name: e for e in out}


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
