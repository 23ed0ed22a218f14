"""Named benchmark problems: ``<case>-<objective>-<variables>[-<relief>][-m<samples>]``.

Cases tractor28x43 and kahraman1997 with the spaces 8, 10, reparam, lead and lead-pinion;
helical28x45 with 8, lead and lead-pinion (``helical28x45-ppte-lead-pinion-m15``, ...).

Each entry fixes everything a benchmark study needs to compare optimisers on equal terms:
the case, the objective, the design space, the relief type and the evaluation mode.

Evaluation: a name without ``-m<samples>`` is the converged evaluation (``samples=None``), the
default of the problem classes (:class:`gearmod.problems.PPTEProblem`) and of the CLI, so that
``get_problem("tractor28x43-ppte-8")`` and ``PPTEProblem(load_case("tractor28x43"))`` are the same
problem; ``-m15`` is the method's sampled evaluation (15 samples per mesh cycle), the one study 8
benchmarks the optimisers on. ``<...>-converged`` is kept as an alias of the unsuffixed name.
(In 0.1.0 the unsuffixed names were the M = 15 problems: those are the ``-m15`` names now.) Bounds come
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
    samples: int | None = None  # None: converged (the classes' and the CLI's default); 15: the method's M
    best_known: float | None = None  # objective units (µm); filled by studies
    best_known_source: str = ""
    best_known_x: tuple | None = None  # design vector of best_known (deg, µm)
    reference_front: tuple | None = None  # ((ppte_um, harmonic_um), ...) for two objectives
    reference_front_x: tuple | None = None  # the design vectors of reference_front (deg, µm)
    reference_point: tuple | None = None  # hypervolume reference point of best_known_hv
    best_known_hv: float | None = None

    def problem(self, model=None, **overrides) -> GearDesignProblem:
        """The pymoo problem of this entry; ``overrides`` are :class:`GearDesignProblem` keywords."""
        kw = {"variables": self.variables, "relief": self.relief, "samples": self.samples, "model": model}
        kw.update(overrides)
        return make_problem(load_case(self.case), self.objective, **kw)


# Filled from studies/s08_optimiser_benchmark.py, full mode (20 seeds x 2 500 evaluations of the method's GA,
# DE, CMA-ES, PSO, NSGA-II and random search, plus the sweep), re-run at commit 87b3631 (the kernel's own
# logarithm, the Hertz predictive stop and the warm logarithms of issue 13; their last-bit changes moved the
# optimisers' paths). Each value is the lesser of the run's best and the earlier entry's design re-evaluated on that
# model, and each front the non-dominated union of the runs and the earlier front's designs, so an entry only improves:
# ppte-8-m15 1.230792 -> 1.230374 um, ppte-8 1.357576 -> 1.340772 um, harmonics-8-m15 unchanged (0.120792 um), the
# both-8-m15 front's hypervolume 13.834357 -> 13.834975. The study's two "better than random search" checks of the
# method's GA failed on that run as on the one before (ppte-8-m15: GA median 1.2785 = random search's best 1.2785;
# ppte-8: GA median 1.6455 > random's best 1.6338), reported, not fatal (studies/out/s08_optimiser_benchmark/,
# gitignored). Earlier values: commits e9f452d (after the calibration refit of issue 17 item 6) and c0da95e. The
# study writes the block to paste (s08_registry_known.txt; the converged entry's "-converged" dropped here);
# objective values in µm, design vectors in deg/µm. These are golden values of the current model:
# tests/studies/test_studies_part2.py re-evaluates them and says when they are stale.
KNOWN: dict[str, dict] = {
    "tractor28x43-ppte-8-m15": {
        "best_known": 1.230373533264961,
        "best_known_source": "s08_optimiser_benchmark at 87b3631 (de seed 18)",
        "best_known_x": [
            27.49415535546153,
            1.0532407979264125,
            23.174802126384506,
            21.085060002278823,
            30.42803461969074,
            2.2430549599477594,
            25.383935672576392,
            32.13271308974958,
        ],
    },
    "tractor28x43-harmonics-8-m15": {
        "best_known": 0.12079174658213135,
        "best_known_source": "s08_optimiser_benchmark at 87b3631 (cmaes seed 13)",
        "best_known_x": [
            27.583137172670934,
            0.6180884445939675,
            20.493592019421214,
            39.69301020558484,
            29.480639199990698,
            9.689573127312837,
            25.4430572568761,
            25.793439596855485,
        ],
    },
    "tractor28x43-ppte-8": {
        "best_known": 1.3407724107743766,
        "best_known_source": "s08_optimiser_benchmark at 87b3631 (pso seed 20)",
        "best_known_x": [
            31.20503962470891,
            10.375662200509666,
            24.300176213298137,
            39.878153452363684,
            32.5465195644872,
            8.960691575103743,
            23.021594095653725,
            10.726178383692217,
        ],
    },
    "tractor28x43-both-8-m15": {
        "reference_front": [
            [
                1.230373533,
                0.189069405,
            ],
            [
                1.234672889,
                0.182998574,
            ],
            [
                1.245518797,
                0.133080922,
            ],
            [
                1.278450565,
                0.121014373,
            ],
            [
                1.387944261,
                0.120791747,
            ],
        ],
        "reference_point": [
            11.08961281275361,
            1.524183173860463,
        ],
        "reference_front_x": [
            [
                27.49415535546153,
                1.0532407979264125,
                23.174802126384506,
                21.085060002278823,
                30.42803461969074,
                2.2430549599477594,
                25.383935672576392,
                32.13271308974958,
            ],
            [
                30.81964825939445,
                21.141224355182572,
                22.62447179720811,
                1.9943731420102029,
                30.274578971112373,
                10.860161868634847,
                27.489612851859242,
                1.2085063063477268,
            ],
            [
                31.1242387109,
                13.4749055699,
                20.3478683313,
                39.8520411817,
                29.4779785956,
                15.2573611946,
                27.4768070565,
                0.956342908953,
            ],
            [
                30.75385527293087,
                20.976712829646967,
                20.32630471784126,
                39.7321141518788,
                30.333383041871983,
                10.549563283500307,
                22.91850820999875,
                7.9073197541238684,
            ],
            [
                27.583137172670934,
                0.6180884445939675,
                20.493592019421214,
                39.69301020558484,
                29.480639199990698,
                9.689573127312837,
                25.4430572568761,
                25.793439596855485,
            ],
        ],
        "best_known_hv": 13.834974560687368,
        "best_known": 1.230373533,
        "best_known_source": "s08_optimiser_benchmark at 87b3631 (non-dominated union of all runs)",
    },
}


SAMPLED = 15  # the method's samples per mesh cycle: the ``-m15`` entries
ALIASES = {"-converged": ""}  # suffix kept for older scripts -> the canonical (converged) name


def _entries():
    out = []
    for case in ("tractor28x43", "kahraman1997"):
        base = []
        for obj in ("ppte", "harmonics", "both"):
            for var in ("8", "10", "reparam"):
                base.append(BenchmarkProblem(f"{case}-{obj}-{var}", case, obj, var))
        base.append(BenchmarkProblem(f"{case}-ppte-8-parabolic", case, "ppte", "8", "parabolic"))
        for e in base:
            out += [e, replace(e, name=f"{e.name}-m{SAMPLED}", samples=SAMPLED)]
        out.append(BenchmarkProblem(f"{case}-ppte-8-converged", case, "ppte", "8", "linear", None))
    for case in ("tractor28x43", "kahraman1997", "helical28x45"):  # the lead spaces (issue 16)
        base = [BenchmarkProblem(f"{case}-{obj}-{var}", case, obj, var)
                for obj in ("ppte", "harmonics", "both") for var in ("lead", "lead-pinion")]
        if case == "helical28x45":  # the profile spaces on the helical case
            base += [BenchmarkProblem(f"{case}-{obj}-8", case, obj, "8") for obj in ("ppte", "harmonics", "both")]
        for e in base:
            out += [e, replace(e, name=f"{e.name}-m{SAMPLED}", samples=SAMPLED)]
    out = [replace(e, **_known(e.name)) for e in out]
    return {e.name: e for e in out}


def _canonical(name: str) -> str:
    for suffix, to in ALIASES.items():
        if name.endswith(suffix):
            return name[: -len(suffix)] + to
    return name


def _known(name: str) -> dict:
    k = dict(KNOWN.get(_canonical(name), {}))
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
    """The pymoo problem of a registered name.

    ``"tractor28x43-ppte-8"`` is the converged evaluation (as ``PPTEProblem(pair)`` and the CLI),
    ``"tractor28x43-ppte-8-m15"`` the method's 15 samples per mesh cycle; ``overrides`` are
    :class:`GearDesignProblem` keywords (``samples=``, ``slices=``, pymoo's keywords, ...).
    """
    return get_benchmark(name).problem(model=model, **overrides)
