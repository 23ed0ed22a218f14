"""The objective registry: every design objective is defined once, in its own file of this package.

An :class:`Objective` is a named function of a kernel batch result
(:class:`gearmod.contact.BatchResult`, one value per design) with

- ``name``: its ``--objective`` value (``gearmod optimize``/``gearmod map``);
- ``key``: the JSON key and CSV column of its value in run records, maps and problem metrics,
  ending in its ``unit`` (``ppte_um``: µm);
- ``needs``: the result fields it is computed from (:data:`NEEDS` says what each is). A field the
  kernel adds only on request (:data:`REQUESTS`, e.g. the coarse-grid STE samples) is asked for
  when an objective of the problem needs it; an objective whose need the result does not meet
  raises :class:`ObjectiveUnavailable` (a :class:`~gearmod.errors.GearmodInputError` naming
  ``--objective``) instead of returning a wrong number;
- ``computed_from``: ``"refined extrema"`` (the converged evaluation refines the STE extrema on
  the fine grid: its value is as converged as the run) or ``"uniform samples"`` (a value of the
  uniformly sampled STE, e.g. a harmonic from the coarse grid: ``"sampled"`` even in a converged
  run). :meth:`Objective.evaluation` is the label run records report per objective;
- ``min_samples``: the samples per mesh cycle a sampled evaluation needs (15 for harmonics 1..7).

The registry imports every module of this package (other than ``registry``, ``fourier`` and
private ``_*`` modules) on first use; a module registers its objective with :func:`register`.
Adding an objective is adding one file. :data:`COMBINATIONS` holds the named multi-objective
problems (``both`` = PPTE and the STE harmonic objective).
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import GearmodInputError

SOURCES = ("uniform samples", "refined extrema")

#: what the fields of a batch result an objective may need are
NEEDS = {
    "ppte_m": "the peak-to-peak STE [m]",
    "ste_max_m": "the largest STE over the mesh cycle [m]",
    "ste_min_m": "the smallest STE over the mesh cycle [m]",
    "ste_mean_m": "the mean STE [m]",
    "ste_harmonics_m": "the STE harmonic amplitudes 1..n [m]",
    "k_mean_N_per_m": "the mean mesh stiffness [N/m]",
    "k_harmonics_N_per_m": "the mesh-stiffness harmonic amplitudes 1..n [N/m]",
    "max_pressure_Pa": "the largest contact pressure [Pa]",
    "extended_load_fraction": "the load fraction carried in extended contact [-]",
    "ste_samples_m": "the STE at the coarse grid's uniform samples (n, M) [m]",
}

#: optional result fields and the ``ContactModel.evaluate_rows`` keyword (``=True``) that adds them
REQUESTS = {"ste_samples_m": "ste_samples"}

#: named multi-objective problems: name -> objective names (in the order of ``F``'s columns)
COMBINATIONS = {"both": ("ppte", "harmonics")}

_SKIP = ("registry", "fourier")


class ObjectiveUnavailable(GearmodInputError):
    """An objective's need is not met by the kernel's result (a field absent)."""


@dataclass(frozen=True)
class Objective:
    """One design objective (module docstring). ``compute(result)`` -> values (n,) in ``unit``."""

    name: str
    key: str
    unit: str
    description: str
    needs: tuple[str, ...]
    computed_from: str
    compute: Callable[[object], np.ndarray]
    min_samples: int = 2
    min_samples_reason: str = ""
    order: int = 100

    def evaluation(self, run_evaluation: str) -> str:
        """The evaluation label of this objective's value in a run whose evaluation is ``run_evaluation``."""
        if run_evaluation not in ("sampled", "converged"):
            raise ValueError(f"run evaluation must be 'sampled' or 'converged', got {run_evaluation!r}")
        return run_evaluation if self.computed_from == "refined extrema" else "sampled"

    def missing(self, result) -> tuple[str, ...]:
        """The needed fields ``result`` lacks (absent or None)."""
        return tuple(f for f in self.needs if getattr(result, f, None) is None)

    def available(self, result) -> bool:
        return not self.missing(result)

    def requests(self) -> tuple[str, ...]:
        """The ``evaluate_rows`` keywords that add the optional fields this objective needs."""
        return tuple(REQUESTS[f] for f in self.needs if f in REQUESTS)

    def __call__(self, result) -> np.ndarray:
        miss = self.missing(result)
        if miss:
            what = "; ".join(f"{NEEDS.get(f, f)} ({f})" for f in miss)
            raise ObjectiveUnavailable("--objective", f"{self.name} needs {what} from the contact kernel, "
                                                      "which its result does not provide")
        return np.asarray(self.compute(result), dtype=float)


_REGISTRY: dict[str, Objective] = {}
_DISCOVERED = False


def register(obj: Objective) -> Objective:
    """Add an objective (each objective module calls this once at import); returns it."""
    if not isinstance(obj, Objective):
        raise TypeError(f"register() takes an Objective, got {type(obj).__name__}")
    if not obj.name or obj.name in COMBINATIONS or obj.name == "dynamic":
        raise ValueError(f"objective name {obj.name!r} is empty or reserved")
    if obj.computed_from not in SOURCES:
        raise ValueError(f"{obj.name}: computed_from must be one of {SOURCES}, got {obj.computed_from!r}")
    if not obj.key.endswith("_" + obj.unit):
        raise ValueError(f"{obj.name}: key {obj.key!r} must end with its unit '_{obj.unit}'")
    if not obj.needs:
        raise ValueError(f"{obj.name}: an objective needs at least one result field")
    for other in _REGISTRY.values():
        if other.name != obj.name and other.key == obj.key:
            raise ValueError(f"{obj.name}: key {obj.key!r} is already the key of {other.name}")
    old = _REGISTRY.get(obj.name)
    if old is not None and old != obj:
        raise ValueError(f"objective {obj.name!r} is registered twice")
    _REGISTRY[obj.name] = obj
    return obj


def _discover() -> None:
    global _DISCOVERED
    if _DISCOVERED:
        return
    _DISCOVERED = True
    pkg = importlib.import_module(__package__)
    for mod in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda m: m.name):
        if mod.name not in _SKIP and not mod.name.startswith("_"):
            importlib.import_module(f"{__package__}.{mod.name}")


def objectives() -> tuple[Objective, ...]:
    """Every registered objective, in their listing order (``order``, then name)."""
    _discover()
    return tuple(sorted(_REGISTRY.values(), key=lambda o: (o.order, o.name)))


def names() -> tuple[str, ...]:
    """The ``--objective`` names of the single objectives."""
    return tuple(o.name for o in objectives())


def keys() -> tuple[str, ...]:
    """The JSON keys (and CSV columns) of the objectives' values."""
    return tuple(o.key for o in objectives())


def problem_names() -> tuple[str, ...]:
    """Every ``--objective`` value of a problem: the objectives, then the combinations (``both``)."""
    return names() + tuple(COMBINATIONS)


def get(name: str) -> Objective:
    """The objective called ``name``; ``GearmodInputError('--objective', ...)`` for another name."""
    _discover()
    if name not in _REGISTRY:
        raise GearmodInputError("--objective", f"must be one of {', '.join(names())}, got {name!r}")
    return _REGISTRY[name]


def resolve(name: str) -> tuple[Objective, ...]:
    """The objectives of a problem's ``--objective`` value (one, or a combination's)."""
    _discover()
    if name in COMBINATIONS:
        return tuple(get(n) for n in COMBINATIONS[name])
    if name not in _REGISTRY:
        raise GearmodInputError("--objective", f"must be one of {', '.join(problem_names())}, got {name!r}")
    return (_REGISTRY[name],)


def by_key(key: str) -> Objective:
    """The objective whose value is stored under ``key``."""
    for o in objectives():
        if o.key == key:
            return o
    raise KeyError(key)
