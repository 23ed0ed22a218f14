"""Speed sweeps of the normalised gear model: amplitude–frequency diagrams (docs/theory.md#dynamics).

The method (Barbieri et al., IFToMM 2007; after Kahraman & Blankenship 1997) sweeps the pinion speed up
and down, each speed starting from the previous end state, discards the transient and records the
steady state. Here, at each Ω:

1. integrate chunks of ``record_periods`` forcing periods (2π in mesh phase each) from the previous end
   state at phase θ = 0, with ``samples_per_period`` outputs per period;
2. the chunk is *settled* when its stroboscopic samples z_k = z(2πk) (once per mesh period, k = 0..R)
   repeat with some period P ≤ ``max_detect_period``: max_k |z_k − z_{k−P}|∞ ≤ ``settle_tol`` (normalised
   state units). The smallest such P is the response period (1 = period-one, 2 = period doubling, …).
   A slow transient with per-period contraction ρ = exp(−2πζ/Ω) leaves an error ≈ settle_tol/(1−ρ);
3. a settled chunk is the record; after ``max_periods`` without settling the last chunk is recorded with
   ``period=None`` (non-periodic or not settled) and a message.

Recorded per point (x̄ = x/b the normalised dynamic transmission error, samples uniform in θ):
semi_amplitude (max − min)/2 of x̄; rms of x̄ − mean(x̄); harmonic amplitudes of x̄ at the mesh
frequency multiples i = 1..n (one-sided, as gearmod.objectives); contact_loss_fraction (time fraction
with −1 < x̄ < 1); backside_fraction (x̄ < −1); dynamic_factor max(k̄(θ) f̄(x̄))/T̄ (peak dynamic mesh
force over the static one). Any :class:`~gearmod.dynamics.system.DynamicSystem` can be swept (n states;
x̄ is its ``deflection`` output, the force its ``mesh_force``).

Up and down sweeps run in separate processes ('spawn' context: CasADi is not fork- or thread-safe to
share; each worker builds its integrators once, module-level cache in :mod:`gearmod.dynamics.system`;
the compiled fixed-step chunks are compiled into the disk cache by the parent before the workers
start, so that a cold cache compiles them once).
A sweep is sequential in Ω (each point starts from the previous end state: the hysteresis), so the
unit of parallel work is one design × direction; the sweeps are handed to the workers longest first.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import multiprocessing as mp
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..errors import GearmodInputError
from .system import FIXED_STEP_METHODS, DynamicSystem, IntegratorOptions, ensure_compiled, integrate, rk_refinement

DIRECTIONS = ("up", "down")


@dataclass(frozen=True)
class SweepSettings:
    """Numerical settings of a steady-state evaluation (all normalised, dimensionless).

    samples_per_period : outputs per forcing period (uniform in θ) used for max/min, rms, fractions.
    record_periods : length R of one integration chunk and of the recorded window [periods].
    settle_tol : tolerance on stroboscopic samples for settling and period detection [-].
    max_periods : transient periods integrated at most before recording an unsettled response.
    max_detect_period : largest response period P looked for (needs 2P ≤ R).
    n_output_harmonics : harmonics of x̄ reported (multiples of the mesh frequency).
    integrator : the integrator; default CasADi's fixed-step RK4, 4 steps per sample, compiled to C
        (``IntegratorOptions(method="rk")``: semi-amplitudes within ≈ 2e-5 of CVODES on kahraman1997,
        a tenth of the settle accuracy, docs/theory.md#numerical-integration); CVODES with
        ``method="adams"`` or ``"bdf"`` and its tolerances.
    """

    samples_per_period: int = 64
    record_periods: int = 8
    settle_tol: float = 1e-5
    max_periods: int = 1200
    max_detect_period: int = 4
    n_output_harmonics: int = 7
    integrator: IntegratorOptions = IntegratorOptions(method="rk")

    def __post_init__(self):
        for name in ("samples_per_period", "record_periods", "max_periods", "max_detect_period"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise GearmodInputError(name, f"must be a positive integer, got {v}")
        if self.samples_per_period < 8:
            raise GearmodInputError("samples_per_period", f"must be >= 8, got {self.samples_per_period}")
        if 2 * self.max_detect_period > self.record_periods:
            raise GearmodInputError("max_detect_period", "needs 2·max_detect_period <= record_periods")
        if not (math.isfinite(self.settle_tol) and self.settle_tol > 0):
            raise GearmodInputError("settle_tol", f"must be finite and > 0, got {self.settle_tol}")
        nh = self.n_output_harmonics
        if int(nh) != nh or nh < 0 or nh > (self.samples_per_period - 1) // 2:
            top = (self.samples_per_period - 1) // 2
            raise GearmodInputError("n_output_harmonics", f"must be in 0..{top}")


@dataclass(frozen=True)
class PointResult:
    """Steady response at one speed (amplitudes of x̄ = x/b, dimensionless).

    period is 1, 2, … (in forcing periods) or None when no period ≤ max_detect_period was found.
    ``end_state`` (the n states, e.g. (x̄, v̄)) at phase 0 starts the next point of a sweep.
    """

    omega: float
    rpm: float
    semi_amplitude: float
    rms: float
    mean: float
    harmonics: tuple
    contact_loss_fraction: float
    backside_fraction: float
    dynamic_factor: float
    period: int | None
    periods_integrated: int
    end_state: tuple
    success: bool
    message: str = ""
    stable: bool | None = None

    def to_dict(self, design: str, direction: str) -> dict:
        """The docs/contract.md ``dynamics --json`` point dict (non-finite numbers become null)."""
        return {
            "design": design,
            "direction": direction,
            "rpm": _json_float(self.rpm),
            "Omega": _json_float(self.omega),
            "semi_amplitude": _json_float(self.semi_amplitude),
            "rms": _json_float(self.rms),
            "contact_loss_fraction": _json_float(self.contact_loss_fraction),
            "backside_fraction": _json_float(self.backside_fraction),
            "dynamic_factor": _json_float(self.dynamic_factor),
            "period": self.period,
            "stable": self.stable,
            "success": bool(self.success),
            "message": self.message,
        }


def _json_float(v):
    v = float(v)
    return v if math.isfinite(v) else None


@dataclass(frozen=True)
class SweepResult:
    """One sweep of one design: points in the order they were computed."""

    label: str
    direction: str
    points: tuple

    @property
    def omega(self) -> np.ndarray:
        return np.array([p.omega for p in self.points])

    @property
    def semi_amplitude(self) -> np.ndarray:
        return np.array([p.semi_amplitude for p in self.points])

    def to_dicts(self) -> list:
        return [p.to_dict(self.label, self.direction) for p in self.points]


def _failed_point(model: DynamicSystem, omega: float, z0, n: int, message: str) -> PointResult:
    nan = float("nan")
    return PointResult(omega, float(model.rpm_from_omega(omega)), nan, nan, nan, (), nan, nan, nan,
                       None, n, tuple(float(v) for v in np.asarray(z0).ravel()), False, message)


def response_metrics(model: DynamicSystem, theta: np.ndarray, x: np.ndarray, n_harmonics: int) -> dict:
    """Steady-state metrics from samples x̄(θ_j) uniform over whole forcing periods.

    ``x`` is the system's response coordinate (:meth:`DynamicSystem.deflection` of the states).

    Harmonic i of the mesh frequency sits at DFT bin i·R for a window of R periods.
    """
    n_periods = int(round((theta[-1] - theta[0] + (theta[1] - theta[0])) / (2 * math.pi)))
    xm = float(np.mean(x))
    spec = np.fft.rfft(x)
    amps = []
    for i in range(1, n_harmonics + 1):
        b = i * n_periods
        amps.append(float(2.0 * abs(spec[b]) / x.size) if b < spec.size else float("nan"))
    force = model.mesh_force(theta, x)
    return {
        "semi_amplitude": float(0.5 * (np.max(x) - np.min(x))),
        "rms": float(np.sqrt(np.mean((x - xm) ** 2))),
        "mean": xm,
        "harmonics": tuple(amps),
        "contact_loss_fraction": float(np.mean((x > -1.0) & (x < 1.0))),
        "backside_fraction": float(np.mean(x < -1.0)),
        "dynamic_factor": float(np.max(force) / model.static_mesh_force),
    }


SUBHARMONIC_FACTOR = 1000.0


def detect_period(strobes: np.ndarray, tol: float, max_period: int) -> int | None:
    """Smallest P ≤ max_period with max_k |z_k − z_{k−P}|∞ ≤ tol over stroboscopic samples (n × K).

    P > 1 is accepted only when the lag-1 differences exceed ``SUBHARMONIC_FACTOR``·tol: a decaying free
    oscillation (frequency 1 in τ) seen once per forcing period 2π/Ω nearly repeats after P strobes when
    P/Ω is close to an integer, which must not be mistaken for a period-P response.
    """
    lag1 = None
    for p in range(1, max_period + 1):
        if strobes.shape[1] <= p:
            break
        d = np.max(np.abs(strobes[:, p:] - strobes[:, :-p]))
        if p == 1:
            lag1 = d
            if not lag1 > SUBHARMONIC_FACTOR * tol:  # no P > 1 can be accepted (NaN: none either)
                return 1 if d <= tol else None
        if d <= tol:
            return p
    return None


def steady_state(
    model: DynamicSystem,
    omega: float,
    z0=None,
    settings: SweepSettings | None = None,
) -> PointResult:
    """Steady response at Ω from the state z0 at phase 0 (default: the static state, e.g. x̄_s = 1 + T̄ at rest).

    Never raises on a solver failure: returns ``success=False`` with the message.
    """
    s = settings or SweepSettings()
    z = model.static_state() if z0 is None else np.asarray(z0, dtype=float).reshape(model.n_states)
    M, R = s.samples_per_period, s.record_periods
    done = 0
    while True:
        tr = integrate(model, omega, z, R, M, s.integrator)
        done += R
        if not tr.success:
            return _failed_point(model, omega, z, done, f"Omega={omega:.6g}: {tr.message}")
        strobes = np.column_stack([z, tr.state[:, M - 1 :: M]])
        period = detect_period(strobes, s.settle_tol, s.max_detect_period)
        z = tr.state[:, -1].copy()
        if period is not None or done >= s.max_periods:
            break
    metrics = response_metrics(model, tr.theta_rad, model.deflection(tr.state), s.n_output_harmonics)
    msg = "" if period is not None else f"not settled within {done} periods (non-periodic or slow transient)"
    return PointResult(
        omega=float(omega), rpm=float(model.rpm_from_omega(omega)), period=period, periods_integrated=done,
        end_state=tuple(float(v) for v in z), success=True, message=msg, **metrics,
    )


def sweep(
    model: DynamicSystem,
    omegas: Sequence[float],
    direction: str = "up",
    settings: SweepSettings | None = None,
    z0=None,
    progress: bool = False,
    position: int = 0,
) -> SweepResult:
    """One sweep over ``omegas`` (sorted ascending for "up", descending for "down").

    Each point starts from the previous end state at phase 0; after a failed point the next one
    restarts from the static state. Never raises on a solver failure.
    """
    if direction not in DIRECTIONS:
        raise GearmodInputError("--sweep", f"direction must be one of {DIRECTIONS}, got {direction!r}")
    om = np.sort(np.asarray(omegas, dtype=float))
    if om.size == 0 or not np.all(np.isfinite(om)) or om[0] <= 0:
        raise GearmodInputError("--omega", "speeds must be a non-empty list of finite values > 0")
    if direction == "down":
        om = om[::-1]
    s = settings or SweepSettings()
    points = []
    z = z0
    bar = _progress_bar(len(om), f"{model.label} {direction}", progress, position)
    for w in om:
        pt = steady_state(model, float(w), z, s)
        points.append(pt)
        z = pt.end_state if pt.success else None
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return SweepResult(model.label, direction, tuple(points))


def _progress_bar(total: int, desc: str, enabled: bool, position: int):
    if not enabled:
        return None
    from ..progress import progress_bar  # tqdm on a terminal, plain lines otherwise

    return progress_bar(total=total, desc=desc, file=sys.stderr, position=position, leave=True)


def _sweep_task(args):
    model, omegas, direction, settings, progress, position = args
    return sweep(model, omegas, direction, settings, progress=progress, position=position)


#: the lowest frequency ratio Ω = ω_m/ω_n a sweep integrates. Not from a source: a bound of cost. A speed's
#: integration covers 1/Ω natural periods per mesh cycle and its transient decays over ~1/(ζΩ) cycles; measured
#: (``dynamics tractor28x43 --omega A:1.1A --points 2 --sweep up --serial``, one core) 1.0 s at Ω = 0.05, 1.4 s at
#: 0.01, 9.6 s at 0.001, 65 s at 0.0003 and more than 100 s at 0.0001 (cost ~ 1/Ω²). Below it the response is
#: quasi-static (the static analysis, ``analyze``, is the answer). Ω = 0.001 is 7.6 rpm on tractor28x43, 3.5 rpm on
#: kahraman1997 and 10 rpm on helical28x45.
OMEGA_MIN = 1e-3


def check_speeds(omegas, flag: str, rpm=None) -> None:
    """Refuse a sweep whose lowest frequency ratio is below :data:`OMEGA_MIN` (naming ``flag``; ``rpm`` the
    speeds [1/min] the user gave, for the message)."""
    lo = float(np.min(omegas))
    if lo < OMEGA_MIN:
        at = f"{float(np.min(rpm)):g} rpm gives Ω = {lo:.3g}" if rpm is not None else f"Ω = {lo:.3g}"
        raise GearmodInputError(flag, f"{at}, below the lowest frequency ratio a sweep integrates, Ω = {OMEGA_MIN:g} "
                                      "(a speed's integration time grows as 1/Ω²; the response is quasi-static "
                                      "there: use analyze)")


def omega_grid(start: float, stop: float, n_points: int) -> np.ndarray:
    """n_points equally spaced frequency ratios from start to stop (ends included; start >= :data:`OMEGA_MIN`)."""
    if int(n_points) != n_points or n_points < 1:
        raise GearmodInputError("--points", f"must be a positive integer, got {n_points}")
    if not (math.isfinite(start) and math.isfinite(stop) and start > 0 and stop > start):
        raise GearmodInputError("--omega", f"needs 0 < A < B, got {start}:{stop}")
    check_speeds([start], "--omega")
    return np.linspace(start, stop, int(n_points))


def run_sweeps(
    models: Sequence[DynamicSystem],
    omegas: Sequence[float] | Sequence[Sequence[float]],
    directions: Sequence[str] = DIRECTIONS,
    settings: SweepSettings | None = None,
    parallel: bool = True,
    progress: bool = True,
    max_workers: int | None = None,
) -> list:
    """Sweeps of several designs in several directions, in parallel processes unless ``parallel=False``.

    ``omegas`` is one Ω grid for all models or one grid per model (e.g. the same rpm range converted
    with each design's ω_n). Returns a list of :class:`SweepResult`, ordered model by model, then
    direction. Worker processes use the 'spawn' start method; each builds its integrator once.
    """
    models = list(models)
    om = list(omegas)
    if len(om) and np.ndim(om[0]) == 0:
        grids = [np.asarray(om, dtype=float)] * len(models)
    else:
        grids = [np.asarray(g, dtype=float) for g in om]
    if len(grids) != len(models):
        raise GearmodInputError("omegas", "needs one grid or one grid per model")
    for d in directions:
        if d not in DIRECTIONS:
            raise GearmodInputError("--sweep", f"direction must be one of {DIRECTIONS}, got {d!r}")
    s = settings or SweepSettings()
    pairs = [(m, g, d) for m, g in zip(models, grids, strict=True) for d in directions]
    tasks = [(m, g, d, s, progress, k) for k, (m, g, d) in enumerate(pairs)]
    n_workers = max_workers or min(len(tasks), os.cpu_count() or 1)
    if not parallel or n_workers <= 1 or len(tasks) <= 1:
        return [_sweep_task(t) for t in tasks]
    _compile_once(models, grids, s)
    ctx = mp.get_context("spawn")
    with cf.ProcessPoolExecutor(max_workers=n_workers, mp_context=ctx) as pool:
        # longest first (the number of speeds estimates a sweep's cost): a free worker takes the next
        # largest sweep, so short sweeps fill in at the end instead of one long sweep starting last
        order = sorted(range(len(tasks)), key=lambda k: -len(tasks[k][1]))
        futures = {k: pool.submit(_sweep_task, tasks[k]) for k in order}
        return [futures[k].result() for k in range(len(tasks))]


def _compile_once(models, grids, s: SweepSettings) -> None:
    """Build (and so compile into the disk cache) every fixed-step chunk the workers will need, here,
    before they start: on a cold cache the library is compiled once instead of once per worker, and
    the workers only load it. Nothing to do for CVODES or ``compile=False``."""
    o = s.integrator
    if o.method not in FIXED_STEP_METHODS or not o.compile:
        return
    done = set()
    for m, g in zip(models, grids, strict=True):
        for w in g:
            L = rk_refinement(m, m.parameters(float(w)), s.samples_per_period, o.steps_per_sample)
            if (m.cache_key, L) not in done:
                done.add((m.cache_key, L))
                ensure_compiled(m, s.record_periods, s.samples_per_period, o, L)


def with_stability(result: SweepResult, stable: bool | None) -> SweepResult:
    """A copy of a sweep whose points carry the given ``stable`` flag."""
    pts = tuple(replace(p, stable=stable) for p in result.points)
    return SweepResult(result.label, result.direction, pts)
