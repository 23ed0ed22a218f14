"""A dynamic design objective as a pymoo problem (docs/theory.md#dynamic-design-objective, "beyond the method").

(Formerly ``gearmod.dynamics.problem``: the dynamics package no longer imports pymoo.)

F(x) = max over a speed range of a response metric of the normalised model (peak semi-amplitude of
x̄ = x/b, or peak dynamic factor max k̄ f̄ / T̄), from speed sweeps (up, down or both) of the design x.

A failed integration is never a NaN: the design gets the constraint violation G = fraction of failed
points (> 0, ``n_ieq_constr = 1``; pymoo treats G ≤ 0 as feasible), F the peak over the successful
points (or ``penalty`` when none succeeded), and ``out["reason"]`` the first failure message
(ask for it with ``problem.evaluate(X, return_values_of=["F", "G", "reason"])``). A design whose
every point succeeded has G = 0, as a design the kernel evaluated in the static problems
(:class:`gearmod.problems.problems.GearDesignProblem`: G is the scaled, signed slack everywhere, 0 for
an evaluated design, positive for a flagged one).

Parallel evaluation: pass pymoo's ``elementwise_runner`` (``StarmapParallelization(pool.starmap)`` with
a multiprocessing Pool, or ``DaskParallelization(client)``). The problem is picklable as long as
``inputs_for_design`` is (a module-level function or a picklable callable object such as
:class:`SyntheticDesignFamily`); the CasADi integrators are never pickled: each worker process builds
its own once (module-level cache in :mod:`gearmod.dynamics.system`) and reuses it for every design.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pymoo.core.problem import ElementwiseProblem

from .. import limits
from ..dynamics.inputs import DynamicInputs
from ..dynamics.mesh import check_model_settings
from ..dynamics.model import DynamicModel
from ..dynamics.sweep import DIRECTIONS, OMEGA_MIN, SweepSettings, omega_grid, sweep
from ..errors import GearmodInputError
from ..objectives import FourierSeries
from .problems import check_passthrough_keywords

METRICS = ("semi_amplitude", "dynamic_factor")


class DynamicDesignProblem(ElementwiseProblem):
    """Minimise the peak dynamic response over a speed range.

    Parameters
    ----------
    inputs_for_design : callable x -> DynamicInputs
        Builds the dynamic-model inputs of design vector x (from the contact analysis).
    xl, xu : array-like
        Bounds of the design vector.
    omega_range : (float, float) or None
        Range of Ω = ω_m/ω_n [-]. Exactly one of ``omega_range`` and ``rpm_range`` [1/min].
    rpm_range : (float, float) or None
        Pinion speed range [rpm]; converted with each design's own ω_n. A design whose lowest speed falls
        below Ω = :data:`gearmod.dynamics.sweep.OMEGA_MIN` is not swept: it gets F = ``penalty``, G = 1 and
        the reason (its integration time grows as 1/Ω²; an API run is never left hanging on it).
    n_points : int
        Speeds per sweep.
    metric : {"semi_amplitude", "dynamic_factor"}
    directions : tuple of {"up", "down"}
        Sweeps whose points enter the peak (default both: the hysteresis upper branch counts).
    zeta, sigma_per_m, smoothing, n_harmonics : model settings, see :class:`DynamicModel`.
    settings : SweepSettings
    penalty : float
        F when no point of a design succeeded.
    **kwargs
        Passed to :class:`pymoo.core.problem.ElementwiseProblem` (e.g. ``elementwise_runner``).
    """

    def __init__(
        self,
        inputs_for_design: Callable[[np.ndarray], DynamicInputs],
        xl,
        xu,
        omega_range: tuple | None = (0.7, 1.3),
        rpm_range: tuple | None = None,
        n_points: int = 20,
        metric: str = "semi_amplitude",
        directions: tuple = DIRECTIONS,
        zeta: float = 0.01,
        sigma_per_m: float = 1e8,
        smoothing: str = "tanh",
        n_harmonics: int | None = None,
        settings: SweepSettings | None = None,
        penalty: float = 1e3,
        **kwargs,
    ):
        if not callable(inputs_for_design):
            raise GearmodInputError("inputs_for_design", "must be callable x -> DynamicInputs")
        xl = np.atleast_1d(np.asarray(xl, dtype=float))
        xu = np.atleast_1d(np.asarray(xu, dtype=float))
        if xl.shape != xu.shape or xl.ndim != 1 or not np.all(xl <= xu):
            raise GearmodInputError("xl/xu", "bounds must be 1-D of equal length with xl <= xu")
        if metric not in METRICS:
            raise GearmodInputError("metric", f"must be one of {METRICS}, got {metric!r}")
        if (omega_range is None) == (rpm_range is None):
            raise GearmodInputError("omega_range", "give exactly one of omega_range and rpm_range")
        name = "omega_range" if omega_range is not None else "rpm_range"
        rng = omega_range if omega_range is not None else rpm_range
        try:
            lo, hi = (float(v) for v in rng)
        except (TypeError, ValueError):
            raise GearmodInputError(name, f"must be two numbers (low, high), got {rng!r}") from None
        if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) \
                or not 1 <= n_points <= limits.MAX_POINTS:
            raise GearmodInputError("n_points", f"must be an integer in 1..{limits.MAX_POINTS}, got {n_points!r}")
        omega_grid(lo, hi, int(n_points))  # validates the range and the count
        if isinstance(directions, str) or not len(tuple(directions)):
            raise GearmodInputError("directions", f"must be a non-empty sequence of {DIRECTIONS}, got {directions!r}")
        for d in directions:
            if d not in DIRECTIONS:
                raise GearmodInputError("directions", f"must be in {DIRECTIONS}, got {d!r}")
        if not (isinstance(penalty, (int, float, np.integer, np.floating)) and math.isfinite(penalty) and penalty > 0):
            raise GearmodInputError("penalty", f"must be finite and > 0, got {penalty}")
        check_model_settings(zeta, sigma_per_m, smoothing, n_harmonics)
        if n_harmonics == 0:
            raise GearmodInputError("n_harmonics", "must be >= 1 for an optimisation: with no stiffness harmonic "
                                                   "the model has no excitation and every design scores the same")
        if settings is not None and not isinstance(settings, SweepSettings):
            raise GearmodInputError("settings", f"must be SweepSettings, got {type(settings).__name__}")
        check_passthrough_keywords(type(self), kwargs)
        kwargs.setdefault("exclude_from_serialization", ["evaluated"])  # the record stays in this process
        super().__init__(n_var=len(xl), n_obj=1, n_ieq_constr=1, xl=xl, xu=xu, **kwargs)
        self.evaluated = {}  # design bytes -> (F, G, reason) of the designs this problem evaluated
        self.inputs_for_design = inputs_for_design
        self.omega_range = None if omega_range is None else (float(omega_range[0]), float(omega_range[1]))
        self.rpm_range = None if rpm_range is None else (float(rpm_range[0]), float(rpm_range[1]))
        self.n_points = int(n_points)
        self.metric = metric
        self.directions = tuple(directions)
        self.model_kwargs = {"zeta": zeta, "sigma_per_m": sigma_per_m, "smoothing": smoothing,
                             "n_harmonics": n_harmonics}
        self.settings = settings or SweepSettings()
        self.penalty = float(penalty)

    def design_model(self, x) -> DynamicModel:
        """The :class:`DynamicModel` of design x."""
        return DynamicModel(self.inputs_for_design(np.asarray(x, dtype=float)), **self.model_kwargs)

    def omegas(self, model: DynamicModel) -> np.ndarray:
        if self.omega_range is not None:
            return omega_grid(*self.omega_range, self.n_points)
        return model.omega_from_rpm(np.linspace(*self.rpm_range, self.n_points))

    def peak(self, x) -> tuple[float, float, str]:
        """(F, G, reason) of design x: peak metric, failed-point fraction, first failure message. A design outside
        the bounds (or not finite) is not evaluated: the penalty, G = 1 (as the static problems treat it)."""
        x = np.asarray(x, dtype=float)
        tol = 1e-9 * np.maximum(1.0, np.abs(self.xu - self.xl))
        if x.shape != self.xl.shape or not np.isfinite(x).all() or (x < self.xl - tol).any() \
                or (x > self.xu + tol).any():
            return self.penalty, 1.0, "outside the design space's bounds (or not finite): not evaluated"
        try:
            model = self.design_model(x)
        except GearmodInputError as exc:
            return self.penalty, 1.0, f"invalid design: {exc}"
        omegas = self.omegas(model)
        if float(np.min(omegas)) < OMEGA_MIN:  # rpm_range: this design's ω_n puts a speed below the bound
            return self.penalty, 1.0, (f"rpm_range: {self.rpm_range[0]:g} rpm gives Ω = {float(np.min(omegas)):.3g} "
                                       f"for this design, below the lowest frequency ratio a sweep integrates, "
                                       f"Ω = {OMEGA_MIN:g}")
        values, failed, reason = [], 0, ""
        for d in self.directions:
            for p in sweep(model, omegas, d, self.settings).points:
                v = getattr(p, self.metric)
                if p.success and math.isfinite(v):
                    values.append(v)
                else:
                    failed += 1
                    reason = reason or p.message
        total = self.n_points * len(self.directions)
        f = max(values) if values else self.penalty
        return float(f), float(failed / total), reason

    def _evaluate_elementwise(self, X, out, *args, **kwargs):
        """pymoo's elementwise evaluation (serial or through ``elementwise_runner``), then the (F, G, reason)
        of every design recorded in :attr:`evaluated` in the calling process, for :meth:`known_peak`."""
        super()._evaluate_elementwise(X, out, *args, **kwargs)
        F, G, R = out.get("F"), out.get("G"), out.get("reason")
        if F is None or G is None:
            return
        if self.evaluated is None:  # an unpickled copy
            self.evaluated = {}
        for k, x in enumerate(np.atleast_2d(np.asarray(X, dtype=float))):
            g = float(np.ravel(G[k])[0])
            self.evaluated[_design_key(x)] = (float(np.ravel(F[k])[0]), g if g > 0 else 0.0,
                                              "" if R is None else str(R[k]))

    def known_peak(self, x) -> tuple[float, float, str] | None:
        """(F, G, reason) of design x as :meth:`peak` returned it when this problem evaluated x, or None.

        The values come from the evaluations already done (e.g. by the optimiser's workers): asking for
        the best design of a run costs no new sweep.
        """
        return (self.evaluated or {}).get(_design_key(x))

    def peak_of(self, x) -> tuple[float, float, str]:
        """:meth:`known_peak` when x was evaluated already, else :meth:`peak` (a new sweep)."""
        known = self.known_peak(x)
        return known if known is not None else self.peak(x)

    def _evaluate(self, x, out, *args, **kwargs):
        f, g, reason = self.peak(x)
        out["F"] = f
        out["G"] = g  # the failed fraction: 0 when every point succeeded (feasible, pymoo: G ≤ 0)
        out["reason"] = reason


def _design_key(x) -> bytes:
    """The exact design vector as bytes (float64): the key of :attr:`DynamicDesignProblem.evaluated`."""
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64).ravel()).tobytes()


@dataclass(frozen=True)
class SyntheticDesignFamily:
    """A picklable toy ``inputs_for_design`` for tests and demos (not a gear design!).

    One design variable x[0] ∈ [0, 1] scales the first stiffness harmonic: k_1 = k0 (k1_min + x (k1_max −
    k1_min)); the rest follows a kahraman-like pair (k0 [N/m], m_e [kg], b [m], T̄ [-], z1). Larger x
    means a larger parametric excitation, so the peak response grows monotonically with x.
    """

    k0_N_per_m: float = 3.5e8
    k1_min: float = 0.02
    k1_max: float = 0.12
    k2: float = 0.03
    equivalent_mass_kg: float = 0.745
    backlash_half_m: float = 0.068e-3
    static_load_ratio: float = 0.2
    pinion_teeth: int = 50

    def __call__(self, x) -> DynamicInputs:
        x0 = float(np.asarray(x, dtype=float).ravel()[0])
        k1 = self.k1_min + x0 * (self.k1_max - self.k1_min)
        k0 = self.k0_N_per_m
        return DynamicInputs(
            stiffness=FourierSeries(k0, np.array([k1, self.k2]) * k0, np.array([0.3, 1.1])),
            equivalent_mass_kg=self.equivalent_mass_kg, backlash_half_m=self.backlash_half_m,
            force_N=self.static_load_ratio * self.backlash_half_m * k0, pinion_teeth=self.pinion_teeth,
            label=f"x={x0:.4g}",
        )
