"""The description of one optimisation run (:class:`RunSpec`) and the problems it builds."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from types import SimpleNamespace

import numpy as np

from ..errors import GearmodInputError
from ..spec import GearPair, builtin_cases, load_case
from ..spec_types import is_finite_number  # a float, an int within the float range, finite
from .algorithms import ALGORITHMS, ENCODINGS, REGISTRY
from .gray import GrayBinaryProblem
from .problems import GearDesignProblem, make_problem
from .variables import make_space


@dataclass(frozen=True)
class RunSpec:
    """One optimisation run (picklable; JSON-ready through :meth:`to_json`)."""

    case: str | GearPair = "tractor28x43"
    objective: str = "ppte"
    algorithm: str = "ga"
    encoding: str | None = None  # None: binary for ga, real otherwise
    variables: str = "8"
    relief: str | None = "linear"
    torques_Nm: tuple | None = None
    robust: str = "mean"
    samples: int | None = None
    stiffness: str = "analytical"
    face_coupling: str = "independent"  # --face-coupling (gearmod.contact.ContactSettings.face_coupling)
    slices: int | None = None  # --slices (None: the contact model's 10; "auto" is resolved before the spec)
    max_pressure_MPa: float | None = None
    seed: int = 1
    pop: int | None = None
    generations: int | None = None
    evals: int | None = None
    start: tuple | None = None  # start design vector (sweep, cmaes); default the baseline
    label: str = field(default="")
    robust_scatter: str | None = None  # --robust-scatter SPEC (gearmod.scatter); None: the nominal objective
    robust_stat: str = "q95"  # --robust-stat mean|q50|q95|max
    draws: int | None = None  # --draws N of the robust objective (default problems.robust.DEFAULT_DRAWS)
    sigma_h: bool = False  # --sigma-h: the nominal-path sigma_H constraint of the case's [rating] (problems/rating.py)

    def __post_init__(self):
        if self.algorithm not in ALGORITHMS:
            raise GearmodInputError(
                "--algorithm", f"must be one of {', '.join(ALGORITHMS)}, got {self.algorithm!r}"
            )
        enc = self.resolved_encoding
        if enc not in ENCODINGS:
            raise GearmodInputError("--encoding", f"must be 'binary' or 'real', got {self.encoding!r}")
        if enc not in REGISTRY[self.algorithm].encodings:
            binary = [n for n, a in REGISTRY.items() if "binary" in a.encodings]
            raise GearmodInputError(
                "--encoding", f"binary encoding is for {' and '.join(binary)}, not {self.algorithm}"
            )
        for name in ("pop", "generations", "evals"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1):
                raise GearmodInputError(f"--{name}", f"must be an integer >= 1, got {v!r}")
        if self.pop is not None and self.pop < 2:
            raise GearmodInputError("--pop", f"must be >= 2, got {self.pop}")
        if self.slices is not None and (isinstance(self.slices, bool) or not isinstance(self.slices, (int, np.integer))
                                        or not 1 <= self.slices <= 200):
            raise GearmodInputError("--slices", f"must be an integer in 1..200, got {self.slices!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise GearmodInputError("--seed", f"must be an integer >= 0, got {self.seed!r}")

    @property
    def resolved_encoding(self) -> str:
        if self.encoding:
            return self.encoding
        entry = REGISTRY.get(self.algorithm)
        return entry.default_encoding if entry is not None else "real"

    @property
    def case_name(self) -> str:
        return self.case.name if isinstance(self.case, GearPair) else str(self.case)

    def to_json(self) -> dict:
        d = (
            asdict(self)
            if not isinstance(self.case, GearPair)
            else {
                **{k: getattr(self, k) for k in self.__dataclass_fields__ if k != "case"},
                "case": self.case.name,
            }
        )
        d["encoding"] = self.resolved_encoding
        if d.get("face_coupling") == "independent":  # the default: the identities of earlier runs stay valid
            del d["face_coupling"]
        if d.get("slices") is None:  # likewise
            d.pop("slices", None)
        if d.get("torques_Nm") is not None:
            d["torques_Nm"] = list(d["torques_Nm"])
        if d.get("start") is not None:
            d["start"] = [float(v) for v in d["start"]]
        return d

    @classmethod
    def from_json(cls, d: dict, case: GearPair | None = None) -> RunSpec:
        d = dict(d)
        if case is not None:
            d["case"] = case
        for k in ("torques_Nm", "start"):
            if d.get(k) is not None and (k != "start" or isinstance(d[k], list)):  # another start: check_stored
                d[k] = tuple(d[k])
        return cls(**d)


#: the flags of gearmod.limits.check_size_flags as the keys of a run's spec.json (and its dynamic options)
_STORED_SIZE_KEYS = {"--samples": "samples", "--pop": "pop", "--generations": "generations", "--evals": "evals",
                     "--torques": "torques_Nm", "--points": "options.points", "--harmonics": "options.harmonics"}


def check_stored(spec: RunSpec, path, options: dict | None = None) -> None:
    """The checks a fresh run's flags get, for a spec read back from a run folder (``--resume DIR``,
    :func:`gearmod.problems.checkpoint.read_spec_options`), so that a crafted spec.json cannot pass them:

    - the size limits (:func:`gearmod.limits.check_size_flags`: ``samples``, ``pop``, ``generations``,
      ``evals``, the number of ``torques_Nm``, the memory estimate samples × pop; the dynamic objective's
      ``options.points`` and ``options.harmonics``);
    - ``start`` (the start design of sweep and cmaes, :func:`gearmod.problems.algorithms.build_algorithm`):
      finite numbers, as many as the design space has variables (checked when the case is known: a GearPair
      or a built-in name). A value outside the bounds is clipped into them by the algorithm, as a fresh
      run's start (``DesignSpace.from_modifications``) is.

    Errors name ``--resume``, the file and the key (GearmodInputError)."""
    from ..limits import check_size_flags

    options = options or {}
    sizes = SimpleNamespace(samples=spec.samples, pop=spec.pop, generations=spec.generations, evals=spec.evals,
                            torques=spec.torques_Nm, dyn_points=options.get("points"),
                            dyn_harmonics=options.get("harmonics"))
    try:
        check_size_flags(sizes, names=_STORED_SIZE_KEYS)
    except GearmodInputError as e:  # "samples 100000 is above ...", "samples × pop needs about ..."
        what = e.reason if e.reason.startswith(e.field) else f"{e.field} {e.reason}"
        raise GearmodInputError("--resume", f"{path}: {what}") from None
    if spec.start is None:
        return
    n = None
    if isinstance(spec.case, GearPair) or spec.case in builtin_cases():
        n = make_space(load_case(spec.case), spec.variables, spec.relief).n_var
    ok = isinstance(spec.start, tuple) and all(map(is_finite_number, spec.start))
    if not ok or (n is not None and len(spec.start) != n):
        what = f"{n} finite numbers (one per variable of --variables {spec.variables})" if n is not None else \
            "finite numbers"
        raise GearmodInputError("--resume", f"{path}: start must be {what}, got {spec.start!r:.80}")


def build_problem(spec: RunSpec, model=None) -> tuple[GearDesignProblem, object]:
    """The real-coded problem and the one the algorithm sees (Gray wrapper for binary)."""
    pair = load_case(spec.case)
    robust_kw, factory = {}, make_problem
    if spec.robust_scatter is not None:  # the robust objective (problems/robust.py): draws seeded by the run's seed
        from .robust import make_robust_problem as factory

        robust_kw = {"scatter": spec.robust_scatter, "stat": spec.robust_stat, "draws": spec.draws,
                     "scatter_seed": spec.seed}
    if spec.sigma_h:
        from functools import partial

        from .rating import make_rated_problem

        factory = partial(make_rated_problem, under_scatter=spec.robust_scatter is not None)
    problem = factory(
        pair,
        spec.objective,
        variables=spec.variables,
        relief=spec.relief,
        torques_Nm=spec.torques_Nm,
        robust=spec.robust,
        samples=spec.samples,
        stiffness=spec.stiffness,
        face_coupling=spec.face_coupling,
        slices=spec.slices,
        max_pressure_MPa=spec.max_pressure_MPa,
        model=model,
        **robust_kw,
    )
    if not REGISTRY[spec.algorithm].multi_objective and problem.n_obj != 1:
        raise GearmodInputError(
            "--algorithm", f"{spec.algorithm} is single-objective: use nsga2 for --objective both"
        )
    algo_problem = GrayBinaryProblem(problem) if spec.resolved_encoding == "binary" else problem
    return problem, algo_problem
