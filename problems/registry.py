"""Named benchmark problems: ``<case>-<objective>-<variables>[-<relief>][-m<samples>]``.

Each entry fixes everything a benchmark study needs to compare optimisers on equal terms:
the case, the objective, the design space, the relief type and the evaluation mode. Bounds come
from the case's geometry (:mod:`gearmod.problems.variables`); ``best_known`` holds the best
objective value found so far by a study (``None`` until a study fills it, with its source), so
that a study can report the gap to it.

Best known values (``best_known``, with the design vector ``best_known_x`` in the space's edge
units) and, for two-objective problems, reference fronts (``reference_front``: non-dominated
(PPTE, harmonic) pairs in µm, sorted by PPTE; ``reference_point`` and ``best_known_hv``: the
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
    reference_point: tuple | None = None  # hypervolume reference point of best_known_hv
    best_known_hv: float | None = None

    def problem(self, model=None, **overrides) -> GearDesignProblem:
        kw = {"variables": self.variables, "relief": self.relief, "samples": self.samples, "model": model}
        kw.update(overrides)
        return make_problem(load_case(self.case), self.objective, **kw)


# Filled from studies/s08_optimiser_benchmark.py, full mode (20 seeds x 2 500 evaluations of the method's GA,
# DE, CMA-ES, PSO, NSGA-II, random search, and the sweep; 2026-12-13, on the kernel of commit fc0b5c8). The
# study prints the block to paste (s08_registry_known.txt); objective values in µm, vectors in deg/µm.
KNOWN: dict[str, dict] = {
    "tractor28x43-ppte-8": {
        "best_known": 1.0998167506,
        "best_known_source": "s08_optimiser_benchmark (cmaes seed 2)",
        "best_known_x": [
            31.1896751261,
            17.7205275344,
            24.4486533916,
            19.0757359651,
            29.4780132554,
            19.9735588606,
            23.1101954256,
            13.6942017451,
        ],
    },
    "tractor28x43-harmonics-8": {
        "best_known": 0.124091310971,
        "best_known_source": "s08_optimiser_benchmark (pso seed 16)",
        "best_known_x": [
            31.0914000089,
            23.2292465354,
            20.9881552788,
            0.0774808925339,
            30.8904201715,
            28.5715944952,
            23.6471421128,
            32.636211509,
        ],
    },
    "tractor28x43-ppte-8-converged": {
        "best_known": 1.37100729753,
        "best_known_source": "s08_optimiser_benchmark (cmaes seed 9)",
        "best_known_x": [
            30.999984478,
            12.6418861004,
            24.1956064098,
            15.8803252295,
            29.5077930527,
            17.4083283167,
            25.2379478049,
            17.2913221105,
        ],
    },
    "tractor28x43-both-8": {
        "reference_front": [
            [1.099816751, 0.204346058],
            [1.148926531, 0.204328867],
            [1.182915514, 0.199075981],
            [1.214011156, 0.197592573],
            [1.214536768, 0.19142327],
            [1.215205184, 0.184144679],
            [1.215653459, 0.182761969],
            [1.215886657, 0.182473108],
            [1.243179866, 0.18233911],
            [1.254214278, 0.181838281],
            [1.265778712, 0.180533722],
            [1.288113113, 0.180480141],
            [1.296861066, 0.17960506],
            [1.321707014, 0.17901392],
            [1.326144794, 0.124091311],
        ],
        "reference_point": [16.6725009449, 2.17757224781],
        "best_known_hv": 31.9628048153,
        "best_known": 1.0998167506,
        "best_known_source": "s08_optimiser_benchmark (non-dominated union of all runs)",
    },
}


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
