"""pymoo problems of profile-modification design (docs/theory.md#objectives), vectorised through the contact kernel.

A problem only decodes the population's design vectors into kernel rows
(:mod:`gearmod.problems.variables`), calls ``ContactModel.evaluate_rows`` once per torque of
the load list, aggregates, and fills ``out["F"]``/``out["G"]``.

Objectives (``F``, minimised), in edge units so that pymoo's default tolerances make sense, come
from the objective registry (:mod:`gearmod.objectives`, one file per objective); today:

- ``ppte``        peak-to-peak STE over one mesh cycle [µm];
- ``harmonics``   mean amplitude of harmonics 1..7 of the STE [µm] (docs/theory.md#objectives, default);
- ``harmonics-k`` mean amplitude of harmonics 1..7 of k(t) [N/µm] (the paper's other reading);
- ``both``        (ppte, harmonics): the two-objective problem (``gearmod.objectives.COMBINATIONS``).

Any other registered objective is a problem of the same class, built by :func:`make_problem`.

Load list (robust design): with ``torques_Nm=(T1, T2, ...)`` each objective is the mean
(``robust="mean"``) or the worst case (``robust="max"``) over the loads; ``None`` is the case's
nominal torque.

Constraints (``G <= 0`` feasible), always in this order:

1. kernel status: 0 for a design the kernel evaluated, 1 for one it flagged (status != 0 at any
   load, or a non-finite output). Its objectives are then the finite penalty
   :data:`PENALTY` (never NaN) and the kernel's reason is counted in ``problem.status_counts``;
2. with ``max_pressure_MPa``: p_max / limit − 1, p_max the largest contact pressure over the
   mesh cycle and the loads (tip-corner contact included, as the kernel reports it).

Evaluation: ``samples=M`` is the method's M-samples-per-mesh-cycle evaluation, ``samples=None``
the kernel's converged evaluation (the default); ``stiffness`` is passed to the kernel.
The kernel model is built once per (pair, samples, stiffness, slices) and cached in the process;
it is not pickled with the problem (it is rebuilt on first use after unpickling), so problems and
algorithm checkpoints stay small.
"""

from __future__ import annotations

import functools
import math
import os
from collections import Counter
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from pymoo.core.problem import Problem

from .. import objectives as registry
from ..errors import GearmodInputError
from ..io import atomic_write_text
from ..spec import GearPair, Modifications, load_case, load_design
from ..units import m_to_um
from .variables import DesignSpace, make_space

OBJECTIVES = registry.problem_names()  # the registry's objectives, then "both"
ROBUST = ("mean", "max")
STIFFNESS = ("analytical", "fe", "fe3d")
PENALTY = 1.0e3  # objective of a design the kernel cannot evaluate [µm or N/µm]: finite, far above any design

_MODEL_CACHE: dict = {}
# pymoo Problem keywords a gearmod problem sets itself (the others pass through **kwargs)
_FIXED_PROBLEM_KEYWORDS = frozenset({"n_var", "n_obj", "n_ieq_constr", "n_eq_constr", "n_constr", "xl", "xu",
                                     "vtype", "vars", "elementwise"})

# kernel result fields computed only with evaluate_rows(harmonics=True)
HARMONIC_FIELDS = ("ste_harmonics_m", "k_harmonics_N_per_m")


def _default_slices() -> int:
    from ..contact import ContactSettings

    return ContactSettings().slices


def contact_model(
    pair: GearPair, samples: int | None = None, stiffness: str = "analytical", slices: int | None = None,
    face_coupling: str = "independent",
):
    """The (cached) :class:`gearmod.contact.ContactModel` of a pair and evaluation settings."""
    key = (pair, samples, stiffness, slices, face_coupling)
    if key not in _MODEL_CACHE:
        from ..contact import ContactModel, ContactSettings

        kw = {"samples": samples, "stiffness": stiffness, "face_coupling": face_coupling}
        if slices is not None:
            kw["slices"] = slices
        if len(_MODEL_CACHE) >= 8:
            _MODEL_CACHE.pop(next(iter(_MODEL_CACHE)))
        _MODEL_CACHE[key] = ContactModel(pair, ContactSettings(**kw))
    return _MODEL_CACHE[key]


_DOMAIN_CHECKS: tuple = ()


def _domain_checks() -> tuple:
    """``(row_domain_errors, rows_outside_domain, ContactModel, as_batch, ROW_LENGTH)`` of
    :mod:`gearmod.contact`, imported on first use (an import statement inside
    :meth:`GearDesignProblem.metrics` costs ≈ 3 µs per call)."""
    global _DOMAIN_CHECKS
    if not _DOMAIN_CHECKS:
        from ..contact import ContactModel, row_domain_errors, rows_outside_domain
        from ..design_batch import ROW_LENGTH
        from ..engine import as_batch

        _DOMAIN_CHECKS = (row_domain_errors, rows_outside_domain, ContactModel, as_batch, ROW_LENGTH)
    return _DOMAIN_CHECKS


def _linear_decoder(space: DesignSpace, lo: np.ndarray, hi: np.ndarray):
    """The compiled decode-and-check (``gearmod._ext.problem_path.LinearDecode``) of a space whose
    decode is linear (:meth:`DesignSpace.linear_decode`), with the tolerant bounds ``lo``/``hi`` and the
    per-column domain bounds of :func:`gearmod.contact.rows_outside_domain`; None for another space."""
    lin = space.linear_decode()
    if lin is None:
        return None
    from .._ext import load
    from ..contact import _DOMAIN_HI, _DOMAIN_LO

    template, cols, mul, div = lin
    return load("problem_path").LinearDecode(template, cols, mul, div, lo, hi, _DOMAIN_LO, _DOMAIN_HI)


def _reason(code: int, messages: dict) -> str:
    """The kernel's reason for a status code: its own entry, else the messages of its bit flags."""
    if code in messages:
        return str(messages[code])
    bits = [str(m) for b, m in sorted(messages.items()) if isinstance(b, int) and b > 0 and code & b]
    return "; ".join(bits) if bits else f"kernel status {code}"


def pymoo_keywords(base=None) -> frozenset:
    """The keyword parameters of pymoo's ``Problem.__init__`` (or ``base``'s): what a gearmod problem passes
    through to pymoo."""
    import inspect

    from pymoo.core.problem import Problem

    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return frozenset(n for n, p in inspect.signature((base or Problem).__init__).parameters.items()
                     if p.kind in kinds and n != "self")


def check_passthrough_keywords(cls, kwargs) -> None:
    """Refuse a keyword that is neither ``cls``'s own parameter nor pymoo's (pymoo's ``Problem`` takes and drops
    unknown keywords, so a misspelt ``sample=15`` would run converged, unseen), naming it and the closest name."""
    import difflib
    import inspect

    unknown = sorted(set(kwargs) - pymoo_keywords())
    if not unknown:
        return
    own = [n for n in inspect.signature(cls.__init__).parameters if n not in ("self", "kwargs")]
    close = difflib.get_close_matches(unknown[0], own + sorted(pymoo_keywords()), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise GearmodInputError(unknown[0], f"is not a parameter of {cls.__name__} nor of pymoo's Problem{hint}")


def _check_options(objective, robust, samples, stiffness, max_pressure_MPa, torques_Nm):
    objs = registry.resolve(objective)  # GearmodInputError("--objective", ...) for an unknown name
    if robust not in ROBUST:
        raise GearmodInputError("--robust", f"must be 'mean' or 'max', got {robust!r}")
    if stiffness not in STIFFNESS:
        raise GearmodInputError("--stiffness", f"must be one of {STIFFNESS}, got {stiffness!r}")
    if samples is not None:
        from ..limits import MAX_SAMPLES

        if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 3:
            # 2 samples resolve no harmonic: the harmonic columns every record and map hold were the mean
            # (NaN, a RuntimeWarning) and the max (ValueError) of an empty array; analyze refuses them too
            raise GearmodInputError("--samples", f"must be an integer >= 3 (3 samples per mesh cycle resolve one "
                                                 f"STE harmonic), got {samples!r}")
        if samples > MAX_SAMPLES:
            raise GearmodInputError("--samples", f"must be at most {MAX_SAMPLES}, got {samples!r}")
        for obj in objs:
            if samples < obj.min_samples:
                raise GearmodInputError(
                    "--samples",
                    f"the {obj.name} objective needs {obj.min_samples_reason}, i.e. at "
                    f"least {obj.min_samples} samples per mesh cycle, got {samples}",
                )
    if max_pressure_MPa is not None and not (
        isinstance(max_pressure_MPa, (int, float))
        and math.isfinite(max_pressure_MPa)
        and max_pressure_MPa > 0
    ):
        raise GearmodInputError("--max-pressure", f"must be a number > 0 [MPa], got {max_pressure_MPa!r}")
    for t in torques_Nm:
        if t is not None and not (isinstance(t, (int, float)) and math.isfinite(t) and t > 0):
            raise GearmodInputError("--torques", f"each torque must be a number > 0 [N m], got {t!r}")


class GearDesignProblem(Problem):
    """Profile-modification design of a spur pair as a vectorised pymoo problem.

    ``F`` (minimised) holds the objectives in edge units (µm, or N/µm for ``harmonics-k``), in the
    order of :attr:`objective_names`; ``G`` (``G <= 0`` feasible, pymoo's convention) holds scaled,
    signed slacks: column 0 is the kernel status (0 for an evaluated design, 1 for one the
    kernel flagged, whose objectives are then :data:`PENALTY`), column 1 (with
    ``max_pressure_MPa``) is ``p_max / limit - 1``, negative by the design's margin.

    Parameters
    ----------
    pair : GearPair or str
        The case, or a built-in case name / TOML spec path (as :func:`gearmod.load_case`); its
        baseline supplies the fixed root end rolls and crowning.
    variables : {"8", "10", "reparam", "lead", "lead-pinion"} or DesignSpace, default "8"
        The design-vector space (:mod:`gearmod.problems.variables`): the method's 8 variables
        (start roll [deg] and magnitude [µm] of the four reliefs), 10 with free root ends, the
        reparametrised space, or the 8 plus lead modifications (``lead``: crowning, end relief
        and helix slope of both gears, 16; ``lead-pinion``: the pinion's, 14).
    relief : {"linear", "parabolic"} or None, default "linear"
        Relief type of all four reliefs (None: the baseline's types).
    objective : str, optional
        A registered objective (``ppte``, ``harmonics``, ``harmonics-k``, ...) or ``both``;
        fixed by the subclasses (:class:`PPTEProblem`: ``ppte``).
    torques_Nm : sequence of float or None, optional
        Load list [N m] (robust design); ``None`` entries (or ``None``) mean the case's
        nominal torque.
    robust : {"mean", "max"}, default "mean"
        Aggregation of each objective over the load list.
    samples : int or None, default None
        The method's M samples per mesh cycle (``evaluation = "sampled"``; the paper uses 15),
        or None for the kernel's converged evaluation (the default, as the CLI).
    stiffness : {"analytical", "fe", "fe3d"}, default "analytical"
        Tooth-pair compliance model (``fe`` needs the finite-element extra).
    max_pressure_MPa : float or None, optional
        Maximum contact pressure constraint [MPa] (adds the second column of ``G``).
    slices : int or None, optional
        Face slices of the contact model (None: the model's default, 10); 1 is quicker and
        ignores crowning.
    model : object with ``evaluate_rows``, optional
        A contact model to use instead of the cached :func:`contact_model` (tests, studies).
    face_coupling : {"independent", "elastic"}, default "independent"
        Elastic coupling of the face slices (``--face-coupling``, gearmod.contact.ContactSettings).
    **kwargs
        Passed to :class:`pymoo.core.problem.Problem` (``callback``, ``elementwise_runner``,
        ``replace_nan_values_by``, ``exclude_from_serialization``, ``strict``, ...). The
        problem's own dimensions (``n_var``, ``n_obj``, ``n_ieq_constr``, ``xl``, ``xu``,
        ``vtype``, ``elementwise``) are fixed by the options above and refused here.

    Examples
    --------
    >>> import gearmod
    >>> pr = gearmod.PPTEProblem(gearmod.load_case("tractor28x43"), samples=15, slices=1)
    >>> pr.n_var, pr.n_obj, pr.n_ieq_constr, pr.evaluation
    (8, 1, 1, 'sampled')
    """

    objective = "ppte"

    def __init__(
        self,
        pair: GearPair | str | Path,
        *,
        variables: str | int | DesignSpace = "8",
        relief: str | None = "linear",
        objective: str | None = None,
        torques_Nm: Sequence[float | None] | None = None,
        robust: str = "mean",
        samples: int | None = None,
        stiffness: str = "analytical",
        max_pressure_MPa: float | None = None,
        slices: int | None = None,
        model=None,
        face_coupling: str = "independent",
        **kwargs,
    ):
        """Build the problem; the parameters are those of the class docstring."""
        fixed = sorted(set(kwargs) & _FIXED_PROBLEM_KEYWORDS)
        if fixed:
            raise GearmodInputError(fixed[0], "is fixed by the design space and the objective; it cannot be "
                                              "passed to a gearmod problem")
        check_passthrough_keywords(type(self), kwargs)
        objective = objective or type(self).objective
        if torques_Nm is not None and (isinstance(torques_Nm, (str, bytes)) or not hasattr(torques_Nm, "__len__")):
            raise GearmodInputError("--torques", f"must be a sequence of torques [N m] (e.g. [400.0]), got "
                                                 f"{torques_Nm!r}")
        torques = (None,) if torques_Nm is None or len(torques_Nm) == 0 else tuple(torques_Nm)
        _check_options(objective, robust, samples, stiffness, max_pressure_MPa, torques)
        if face_coupling != "independent":  # its errors name --face-coupling (gearmod.contact)
            from ..contact import ContactSettings

            ContactSettings(stiffness=stiffness, face_coupling=face_coupling)
        if isinstance(pair, (str, os.PathLike)):  # a built-in case name or a TOML spec path, as for gearmod.analyze
            pair = load_case(pair)
        elif not isinstance(pair, GearPair):
            raise GearmodInputError("pair", f"must be a GearPair, a built-in case name or a TOML spec path, got "
                                            f"{type(pair).__name__}")
        self.pair = pair
        self.space = variables if isinstance(variables, DesignSpace) else make_space(pair, variables, relief)
        self.objective = objective
        self.torques_Nm = tuple(None if t is None else float(t) for t in torques)
        self.robust = robust
        self.samples = None if samples is None else int(samples)
        self.stiffness = stiffness
        self.face_coupling = face_coupling
        self.slices = slices
        self.max_pressure_MPa = None if max_pressure_MPa is None else float(max_pressure_MPa)
        self._model = model
        self._model_given = model is not None
        self.status_counts: Counter = Counter()
        self.n_designs_evaluated = 0
        n_obj = len(self.objectives)
        n_ieq = 1 + (self.max_pressure_MPa is not None)
        super().__init__(
            n_var=self.space.n_var,
            n_obj=n_obj,
            n_ieq_constr=n_ieq,
            xl=self.space.xl,
            xu=self.space.xu,
            vtype=float,
            **kwargs,
        )

    # ---- the kernel
    @property
    def model(self):
        if self._model is None:
            self._model = contact_model(self.pair, self.samples, self.stiffness, self.slices, self.face_coupling)
        return self._model

    def __getstate__(self):
        state = super().__getstate__().copy()
        # per process (model ids, the registry, the compiled decode, which does not pickle)
        for k in ("_takes_cache", "_requests_cache", "_objectives_cache", "_kinds_cache", "_names_cache",
                  "_inside_cache", "_decoder_cache", "_plan_cache", "_evaluator_cache"):
            state.pop(k, None)
        if not self._model_given:
            state["_model"] = None  # rebuilt (from the per-process cache) on first use
        return state

    @property
    def evaluation(self) -> str:
        """``"sampled"`` or ``"converged"`` (docs/contract.md ``evaluation``)."""
        return "converged" if self.samples is None else "sampled"

    @property
    def objectives(self) -> tuple[registry.Objective, ...]:
        """The registry's objectives of this problem, in the order of ``F``'s columns."""
        got = self.__dict__.get("_objectives_cache")
        if got is None or got[0] != self.objective:
            got = (self.objective, registry.resolve(self.objective))
            self._objectives_cache = got
        return got[1]

    @property
    def objective_names(self) -> tuple[str, ...]:
        """The JSON keys of the problem's objectives (``ppte_um``, ...), in ``F``'s order."""
        got = self.__dict__.get("_names_cache")
        if got is None or got[0] is not self.objectives:
            got = (self.objectives, tuple(o.key for o in self.objectives))
            self._names_cache = got
        return got[1]

    def objective_evaluation(self) -> dict[str, str]:
        """Evaluation label of every registered objective's value in this problem's evaluation.

        A value computed from refined extrema (PPTE) is as converged as the run; one computed
        from uniform samples (a harmonic of the coarse grid) is ``"sampled"`` in every run.
        """
        return {o.key: o.evaluation(self.evaluation) for o in registry.objectives()}

    def _requests(self) -> dict:
        """The ``evaluate_rows`` keywords asking for the optional result fields the objectives need."""
        kw = {k: True for o in self.objectives for k in o.requests()}
        if kw:
            import inspect

            try:
                params = inspect.signature(self.model.evaluate_rows).parameters
            except (TypeError, ValueError):
                params = {}
            takes_any = any(p.kind is p.VAR_KEYWORD for p in params.values())
            for k in kw:
                if k not in params and not takes_any:
                    need = [o.name for o in self.objectives if k in o.requests()]
                    raise registry.ObjectiveUnavailable(
                        "--objective", f"{', '.join(need)} needs the kernel option {k}=True, which this "
                                       "contact model's evaluate_rows does not take")
        return kw

    def _requests_cached(self, complete: bool) -> dict:
        """The ``evaluate_rows`` keywords of :meth:`metrics`: :meth:`_requests`, plus ``harmonics=False``
        when not ``complete`` and no objective of the problem needs them (a model taking
        ``harmonics=``); computed once per contact model, objective and ``complete`` (do not modify)."""
        key = (id(self.model), self.objective, bool(complete))
        cache = self.__dict__.setdefault("_requests_cache", {})
        got = cache.get(key)
        if got is None:
            got = self._requests()
            if not complete and not self.needs_harmonics() and self._takes("harmonics"):
                got["harmonics"] = False
            cache[key] = got
        return got

    def _tolerant_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """xl − tol and xu + tol, tol = 1e-9 · max(1, xu − xl): a vector outside is beyond the space
        (rounding on a bound is inside); computed once per bounds."""
        xl, xu = self.xl, self.xu
        got = self.__dict__.get("_bounds_cache")
        if got is None or got[0] is not xl or got[1] is not xu:
            tol = 1e-9 * np.maximum(1.0, np.abs(xu - xl))
            got = (xl, xu, xl - tol, xu + tol)
            self._bounds_cache = got
        return got[2], got[3]

    def _takes(self, keyword: str) -> bool:
        """Whether the contact model's ``evaluate_rows`` accepts ``keyword`` (cached per model)."""
        model = self.model
        cache = self.__dict__.setdefault("_takes_cache", {})
        key = (id(model), keyword)
        if key not in cache:
            import inspect

            try:
                params = inspect.signature(model.evaluate_rows).parameters
            except (TypeError, ValueError):
                params = {}
            cache[key] = keyword in params or any(p.kind is p.VAR_KEYWORD for p in params.values())
        return cache[key]

    def needs_harmonics(self) -> bool:
        """Whether an objective of this problem needs the kernel's harmonics (:data:`HARMONIC_FIELDS`)."""
        return any(f in HARMONIC_FIELDS for o in self.objectives for f in o.needs)

    def _evaluator(self, rows: np.ndarray, kinds) -> tuple:
        """``(evaluate, kinds)`` for :meth:`metrics`' checked rows: the contact model's internal
        ``_evaluate_inside`` (no second validation of rows the problem decoded and checked itself) with
        the kinds validated once per kinds value and, for a space that never decodes lead variables,
        its fixed lead row (``DesignSpace.fixed_lead_row``: lengths and lead symmetry known), when the model is a
        :class:`gearmod.contact.ContactModel` that does not override ``evaluate_rows`` and the rows are
        C-contiguous float64 of the current layout; else the model's public ``evaluate_rows``. The answer
        is kept for the last (model, space, kinds object and value) with rows of the current layout."""
        model = self.model
        last = self.__dict__.get("_evaluator_cache")
        if (last is not None and last[0] is model and last[1] is self.space and last[2] is kinds
                and rows.ndim == 2 and rows.shape[1] == last[4] and rows.dtype == np.float64
                and last[3] == kinds.tobytes()):
            return last[5]
        _, _, contact_model_cls, _, row_length = _domain_checks()
        if (type(model).evaluate_rows is not contact_model_cls.evaluate_rows or rows.ndim != 2
                or rows.shape[1] != row_length or rows.dtype != np.float64):
            return model.evaluate_rows, kinds
        got = self._evaluator_inside(rows, kinds, model)
        if isinstance(kinds, np.ndarray):
            self._evaluator_cache = (model, self.space, kinds, kinds.tobytes(), row_length, got)
        return got

    def _evaluator_inside(self, rows: np.ndarray, kinds, model) -> tuple:
        """:meth:`_evaluator` for a :class:`gearmod.contact.ContactModel` and rows of the current layout."""
        as_batch = _domain_checks()[3]
        k = np.asarray(kinds)
        key = (k.dtype.str, k.shape, k.tobytes())
        got = self.__dict__.get("_kinds_cache")
        if got is None or got[0] != key:
            got = (key, as_batch(rows[:0], k).kinds)  # GearmodInputError("relief type") as evaluate_rows
            self._kinds_cache = got
        lead_row = self.space.fixed_lead_row() if hasattr(self.space, "fixed_lead_row") else None
        if lead_row is None:
            return model._evaluate_inside, got[1]
        fn = self.__dict__.get("_inside_cache")
        if fn is None or fn.func.__self__ is not model or fn.keywords["lead_row"] is not lead_row:
            fn = self._inside_cache = functools.partial(model._evaluate_inside, lead_row=lead_row)
        return fn, got[1]

    def _checked_rows(self, X) -> tuple:
        """``(rows, kinds, status, reasons, outside)`` of design vectors X for :meth:`metrics`: the kernel
        rows (C-contiguous float64), the kinds, the status (−2 for a vector beyond the bounds or a row
        outside the modelled domain, else 0), the reasons ('' when ok), and the (n,) bool mask of the
        rows replaced by the baseline's (None when none is).

        When the space's decode is linear (:meth:`DesignSpace.linear_decode`: the method's 8 variables),
        a compiled pass (``gearmod._ext.problem_path``) decodes and checks a population that is wholly
        inside in one go; anything else (a vector beyond the bounds, NaN, a row outside the domain, an
        array that is not C-contiguous float64) takes the general NumPy path, which names what is wrong.
        Both give the same rows bit for bit."""
        lo, hi = self._tolerant_bounds()
        got = self.__dict__.get("_decoder_cache")
        if got is None or got[0] is not self.space or got[1] is not lo:
            got = (self.space, lo, _linear_decoder(self.space, lo, hi))
            self._decoder_cache = got
        if got[2] is not None:
            rows = got[2].decode(X)
            if rows is not None:
                n = rows.shape[0]
                return rows, self.space.kinds, np.zeros(n, dtype=np.int64), [""] * n, None
        rows, kinds = self.space.decode(X)
        rows = np.asarray(rows, dtype=float)  # decode returns new rows: copied below only if changed
        n = len(rows)
        status = np.zeros(n, dtype=np.int64)
        reasons = [""] * n
        # designs outside the kernel's domain (beyond the bounds: negative or huge reliefs) are
        # flagged, not sent to the kernel: the rest of the population is still evaluated
        row_domain_errors, rows_outside_domain, _, _, _ = _domain_checks()

        # vectors beyond the design space's bounds (a tip-relief start above the tip, ...) are
        # constraint violations with a reason (issue 12), never scored as feasible designs
        X2 = np.atleast_2d(np.asarray(X, dtype=float))
        inside = X2 >= lo
        inside &= X2 <= hi  # NaN compares False (quietly): beyond
        beyond = None if np.count_nonzero(inside) == inside.size else ~inside.all(axis=1)
        if beyond is not None:
            for i, err in enumerate(self.space.bound_errors(X2)):
                if err is not None:
                    status[i] = -2
                    reasons[i] = f"design outside the design space: {err}"
        outside = rows_outside_domain(rows)
        if beyond is not None:
            outside |= beyond
        if np.count_nonzero(outside) == 0:
            return np.ascontiguousarray(rows), kinds, status, reasons, None
        for i, err in enumerate(row_domain_errors(rows)):
            if err is not None and not (beyond is not None and beyond[i]):
                status[i] = -2
                reasons[i] = f"design outside the modelled domain: {err}"
        safe, _ = self.space.decode(np.atleast_2d(self.space.baseline_x()))
        rows = np.array(rows, dtype=float)
        rows[outside] = safe[0]
        return np.ascontiguousarray(rows), kinds, status, reasons, outside

    # ---- evaluation
    def metrics(self, X, *, complete: bool = True) -> dict[str, np.ndarray]:
        """Kernel results of design vectors X (n, n_var), aggregated over the load list.

        Returns arrays (n,): one per registered objective its kernel result can provide, under the
        objective's key (``ppte_um``, ``harmonic_objective_um``, ``k_harmonic_objective_N_per_um``,
        ...; mean or max over the loads as ``robust``), ``max_pressure_MPa`` (max over loads),
        ``extended_load_fraction`` (max over loads), ``status`` (0 ok, else the first nonzero
        kernel code, −1 for a non-finite output, −2 outside the modelled domain), and ``reasons``
        (list of str, '' when ok). Flagged designs carry NaN here; :meth:`_evaluate` turns them
        into penalties. The problem's own objectives must be provided (else
        :class:`gearmod.objectives.ObjectiveUnavailable`); another registered objective whose need
        the result does not meet (an optional kernel field not asked for) is left out.

        ``complete`` True (the default: run records, maps) asks the kernel for every result
        every registered objective needs; False (the optimiser's ``_evaluate``) returns only the
        problem's own objectives (with the pressure, extended-load fraction and status) and skips
        the harmonics when none of them needs them (a model whose ``evaluate_rows`` takes
        ``harmonics=``).
        """
        return self._metrics(X, complete, True)

    def _call_plan(self, complete: bool) -> tuple:
        """``(objectives computed, their keys, the problem's own keys, evaluate_rows keywords)`` of a
        :meth:`metrics` call; with ``complete`` False kept per contact model and objective (the
        registry's objectives are looked up afresh for ``complete``, the records' path)."""
        model = self.model
        if not complete:
            got = self.__dict__.get("_plan_cache")
            if got is not None and got[0] is model and got[1] == self.objective:
                return got[2]
        own = self.objectives
        every = registry.objectives() if complete else own
        plan = (every, tuple(o.key for o in every), frozenset(o.key for o in own), self._requests_cached(complete))
        if not complete:
            self._plan_cache = (model, self.objective, plan)
        return plan

    def _metrics(self, X, complete: bool, extras: bool) -> dict:
        """:meth:`metrics`; ``extras`` False (:meth:`_evaluate`, which does not read them) leaves out
        ``max_pressure_MPa`` (unless the problem constrains it) and ``extended_load_fraction``."""
        rows, kinds, status, reasons, outside = self._checked_rows(X)
        n = len(rows)
        every, keys, mine, requests = self._call_plan(complete)
        pressure = extras or self.max_pressure_MPa is not None
        evaluate, kinds = self._evaluator(rows, kinds)
        if len(self.torques_Nm) == 1:  # one load: the mean or max over one value is the value (a copy)
            res = evaluate(rows, kinds, torque_Nm=self.torques_Nm[0], **requests)
            out = {}
            for o, k in zip(every, keys, strict=True):
                if k in mine or o.available(res):
                    out[k] = np.array(o(res), dtype=float)
            if pressure:
                out["max_pressure_MPa"] = np.asarray(res.max_pressure_Pa, dtype=float) / 1e6  # a new array
            if extras:
                out["extended_load_fraction"] = np.array(res.extended_load_fraction, dtype=float)
            self._take_status(res, status, reasons)
        else:
            per = {k: [] for k in keys}
            per["max_pressure_MPa"], per["extended_load_fraction"] = [], []
            for torque in self.torques_Nm:
                res = evaluate(rows, kinds, torque_Nm=torque, **requests)
                for o, k in zip(every, keys, strict=True):
                    if k in mine or o.available(res):
                        per[k].append(o(res))
                per["max_pressure_MPa"].append(np.asarray(res.max_pressure_Pa, dtype=float) / 1e6)  # a new array
                per["extended_load_fraction"].append(np.asarray(res.extended_load_fraction, dtype=float))
                self._take_status(res, status, reasons)
            agg = np.mean if self.robust == "mean" else np.max
            out = {k: agg(np.vstack(per[k]), axis=0) for k in keys if len(per[k]) == len(self.torques_Nm)}
            if pressure:
                out["max_pressure_MPa"] = np.max(np.vstack(per["max_pressure_MPa"]), axis=0)
            if extras:
                out["extended_load_fraction"] = np.max(np.vstack(per["extended_load_fraction"]), axis=0)
        if outside is not None:
            for v in out.values():
                v[outside] = np.nan
        if len(mine) == 1 and self.max_pressure_MPa is None:
            finite = np.isfinite(out[next(iter(mine))])
        else:
            needed = [out[k] for k in keys if k in mine]
            if self.max_pressure_MPa is not None:
                needed.append(out["max_pressure_MPa"])
            finite = np.all(np.isfinite(np.vstack(needed)), axis=0)
        if np.count_nonzero(finite) < finite.size:
            for i in np.flatnonzero(~finite & (status == 0)):
                status[i] = -1
                reasons[i] = "non-finite kernel output"
        out["status"] = status
        out["reasons"] = reasons
        self.n_designs_evaluated += n
        return out

    @staticmethod
    def _take_status(res, status: np.ndarray, reasons: list) -> None:
        """Record the kernel's status of ``res`` (and its reason) for the designs not flagged yet."""
        st = np.asarray(res.status)
        if np.count_nonzero(st):
            st = st.astype(np.int64)
            messages = getattr(res, "messages", {}) or {}
            for i in np.flatnonzero((st != 0) & (status == 0)):
                status[i] = st[i]
                reasons[i] = _reason(int(st[i]), messages)

    def _evaluate(self, X, out, *args, **kwargs):
        own = type(self).metrics is GearDesignProblem.metrics
        if own:
            m = self._metrics(X, False, False)  # the same numbers without the metrics _evaluate does not read
        else:
            m = self.metrics(X, complete=False)  # a subclass's metrics (e.g. the σ_H mixin's) runs
        status = m["status"]
        names = self.objective_names
        if len(names) == 1 and own:
            F = m[names[0]][:, None]  # the new array _metrics made (n, 1): no copy needed
        else:
            F = np.empty((len(status), len(names)))
            for j, k in enumerate(names):
                F[:, j] = m[k]
        # this class's constraint columns (a mixin may append more): the status flag, the pressure slack
        G = np.zeros((len(F), 1 + (self.max_pressure_MPa is not None)))
        if self.max_pressure_MPa is not None:
            with np.errstate(invalid="ignore"):
                np.divide(m["max_pressure_MPa"], self.max_pressure_MPa, out=G[:, 1])
            G[:, 1] -= 1.0
        if np.count_nonzero(status):
            bad = status != 0
            F[bad] = PENALTY
            G[bad] = 1.0
            for r in np.asarray(m["reasons"], dtype=object)[bad]:
                self.status_counts[r] += 1
        out["F"] = F
        out["G"] = G

    # ---- designs
    def to_modifications(self, x, label: str = "design") -> Modifications:
        return self.space.to_modifications(x, label)

    def design_toml(self, x, label: str = "design") -> str:
        """A DESIGN file (docs/contract.md) for the design vector x."""
        return self.space.design_toml(x, label)

    def write_design(self, x, path: str | Path, label: str = "design") -> Path:
        """Write the DESIGN file of x (one design vector) atomically; returns the path."""
        if np.ndim(x) != 1:
            raise GearmodInputError("x", f"must be one design vector (1-D), got an array of shape {np.shape(x)}")
        if not isinstance(path, (str, os.PathLike)) or Path(path).is_dir():
            raise GearmodInputError("path", f"must be the path of a file to write, got {path!r}")
        return atomic_write_text(Path(path), self.design_toml(x, label))

    def x_from_design(self, design: Modifications | str | Path) -> np.ndarray:
        """Design vector of a Modifications or a DESIGN file (validated against the case)."""
        mods = design if isinstance(design, Modifications) else load_design(design, self.pair)
        return self.space.from_modifications(mods)

    def params(self, x) -> dict[str, float]:
        return self.space.params(x)

    def settings(self) -> dict:
        """The problem's settings, JSON-ready (for run records)."""
        return {
            "objective": self.objective,
            "variables": self.space.key,
            "relief": self.space.relief,
            "torques_Nm": [self.pair.torque_Nm if t is None else t for t in self.torques_Nm],
            "robust": self.robust,
            "evaluation": self.evaluation,
            "samples_per_cycle": self.samples,
            "stiffness": self.stiffness,
            "face_coupling": self.face_coupling,
            "slices": self.slices if self.slices is not None else _default_slices(),
            "max_pressure_MPa": self.max_pressure_MPa,
            "misalignment_um": m_to_um(float(self.pair.misalignment_m)),
            "objective_units": list(self.objective_names),
            "bounds": self.space.describe(),
        }


class PPTEProblem(GearDesignProblem):
    """Minimise the peak-to-peak STE [µm] (docs/theory.md#objectives): one objective.

    The parameters are those of :class:`GearDesignProblem` (``objective`` is ``"ppte"``).

    Examples
    --------
    >>> import gearmod
    >>> pr = gearmod.PPTEProblem(gearmod.load_case("tractor28x43"), samples=15, slices=1)
    >>> F = pr.evaluate(pr.space.baseline_x()[None, :], return_as_dictionary=True)["F"]
    >>> F.shape, bool(F[0, 0] > 0)
    ((1, 1), True)
    """

    objective = "ppte"


class HarmonicProblem(GearDesignProblem):
    """Minimise the mean amplitude of STE harmonics 1..7 [µm] (docs/theory.md#objectives).

    The parameters are those of :class:`GearDesignProblem` (``objective`` is ``"harmonics"``).
    """

    objective = "harmonics"


class StiffnessHarmonicProblem(GearDesignProblem):
    """Minimise the mean amplitude of mesh-stiffness harmonics 1..7 [N/µm] (the paper's other reading).

    The parameters are those of :class:`GearDesignProblem` (``objective`` is ``"harmonics-k"``).
    """

    objective = "harmonics-k"


class PPTEHarmonicProblem(GearDesignProblem):
    """Two objectives: PPTE and the STE harmonic objective [µm, µm] (a Pareto front with NSGA-II).

    The parameters are those of :class:`GearDesignProblem` (``objective`` is ``"both"``).
    """

    objective = "both"


PROBLEM_CLASSES = {
    "ppte": PPTEProblem,
    "harmonics": HarmonicProblem,
    "harmonics-k": StiffnessHarmonicProblem,
    "both": PPTEHarmonicProblem,
}
"""The named problem classes; every other registered objective is a :class:`GearDesignProblem`."""


def make_problem(pair: GearPair | str | Path, objective: str = "ppte", **kw) -> GearDesignProblem:
    """The problem of an objective name (a registered objective, or ``both``); ``pair`` a GearPair, a
    built-in case name or a TOML spec path (:func:`gearmod.load_case`)."""
    if objective == "dynamic":
        raise GearmodInputError(
            "--objective", "'dynamic' is an elementwise problem: use gearmod.problems.dynamic.make_dynamic_problem"
        )
    registry.resolve(objective)  # GearmodInputError("--objective", ...) for an unknown name
    if objective in PROBLEM_CLASSES:
        return PROBLEM_CLASSES[objective](pair, **kw)
    return GearDesignProblem(pair, objective=objective, **kw)
