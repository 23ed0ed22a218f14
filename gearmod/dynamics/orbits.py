"""Period-one orbits by shooting, Floquet stability and pseudo-arclength continuation in Ω.

Beyond the method (docs/theory.md#dynamics): a periodic orbit of a phase-domain system with n states (any
:class:`~gearmod.dynamics.system.DynamicSystem`, e.g. the 1-DOF model of :mod:`.model` with z = (x̄, v̄))
is a fixed point of the period map Φ(z0; Ω) = z(θ = 2π), z the state at phase 0. Shooting solves
H(z0) = Φ(z0) − z0 = 0 by Newton with the monodromy matrix M = ∂Φ/∂z0 from the variational
equations, integrated by CVODES with the state (:func:`.system.shooting_from_symbols`). The Floquet
multipliers μ are the eigenvalues
of M; the orbit is asymptotically stable when all |μ| < 1. Liouville's formula gives the check
det M = exp(∫ tr J dθ); for the 1-DOF model

    det M = exp(−2ζ·2π/Ω) = exp(−2ζ T),     T = 2π/Ω the period in τ

(docs/theory.md#closed-form-checks), independent of the orbit. In 2-D the multipliers are a
complex pair on |μ| = sqrt(det M)
or two reals; a fold (saddle-node, the jump point of a sweep) is where a real multiplier crosses +1,
a period doubling where one crosses −1.

Continuation (Keller's pseudo-arclength; e.g. Seydel, *Practical Bifurcation and Stability Analysis*,
3rd ed., Springer 2010, §4.5): unknowns u = (z0, Ω) ∈ R^(n+1), tangent t spanning the null space of the
n × (n+1) matrix [M − I | ∂Φ/∂Ω] (for n = 2 the cross product of its two rows; else the last right
singular vector), oriented along the previous tangent, predictor u_p = u + h t, corrector
Newton on {H(u) = 0, t·(u − u_p) = 0}. Folds are detected where the Ω-component of the tangent changes
sign and located by linear interpolation of t_Ω along the arc. Steps adapt to the Newton count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import GearmodInputError
from .sweep import SweepSettings, response_metrics, steady_state
from .system import TWO_PI, DynamicSystem, IntegratorOptions, integrate, shooting_function


@dataclass(frozen=True)
class ContinuationSettings:
    """Settings of shooting and continuation (normalised units).

    h_initial, h_min, h_max : arclength steps in (z0, Ω) space [-].
    newton_tol : ‖H‖∞ accepted as converged [-] (10–100× the integrator tolerance,
        docs/theory.md#numerical-integration).
    newton_max_iter : corrector iterations before the step is halved.
    max_steps : continuation steps at most per branch.
    samples_per_period : outputs per period to evaluate amplitude and fractions of each orbit.
    rtol, atol : CVODES tolerances of the period map (state and variational equations).
    """

    h_initial: float = 0.01
    h_min: float = 1e-6
    h_max: float = 0.05
    newton_tol: float = 1e-8
    newton_max_iter: int = 8
    max_steps: int = 2000
    samples_per_period: int = 128
    rtol: float = 1e-10
    atol: float = 1e-12

    def __post_init__(self):
        for name in ("h_initial", "h_min", "h_max", "newton_tol", "rtol", "atol"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise GearmodInputError(name, f"must be finite and > 0, got {v}")
        if not self.h_min <= self.h_initial <= self.h_max:
            raise GearmodInputError("h_initial", "needs h_min <= h_initial <= h_max")
        for name in ("newton_max_iter", "max_steps", "samples_per_period"):
            v = getattr(self, name)
            if int(v) != v or v < 1:
                raise GearmodInputError(name, f"must be a positive integer, got {v}")


@dataclass(frozen=True)
class PeriodicOrbit:
    """A period-one orbit at Ω: initial state at phase 0, monodromy matrix and Floquet multipliers.

    Response metrics as :class:`gearmod.dynamics.sweep.PointResult` (amplitudes of x̄ = x/b).
    """

    omega: float
    state0: tuple
    monodromy: np.ndarray
    multipliers: tuple
    stable: bool
    semi_amplitude: float
    rms: float
    contact_loss_fraction: float
    backside_fraction: float
    dynamic_factor: float
    residual: float
    newton_iterations: int
    success: bool
    message: str = ""

    @property
    def period_tau(self) -> float:
        """T = 2π/Ω, the forcing period in τ = ω_n t [-]."""
        return TWO_PI / self.omega

    def to_dict(self, model: DynamicSystem, design: str, direction: str = "continuation") -> dict:
        """The docs/contract.md ``dynamics --json`` point dict (period 1, ``stable`` from the multipliers)."""

        def f(v):
            v = float(v)
            return v if math.isfinite(v) else None

        return {
            "design": design, "direction": direction, "rpm": f(model.rpm_from_omega(self.omega)),
            "Omega": f(self.omega), "semi_amplitude": f(self.semi_amplitude), "rms": f(self.rms),
            "contact_loss_fraction": f(self.contact_loss_fraction),
            "backside_fraction": f(self.backside_fraction), "dynamic_factor": f(self.dynamic_factor),
            "period": 1 if self.success else None, "stable": bool(self.stable) if self.success else None,
            "success": bool(self.success), "message": self.message,
        }


@dataclass(frozen=True)
class FoldPoint:
    """A turning point of the branch (dΩ/ds = 0): a real Floquet multiplier crosses +1 there."""

    omega: float
    semi_amplitude: float
    index: int  # the fold lies between orbits[index] and orbits[index + 1] of its branch


@dataclass(frozen=True)
class Branch:
    """A continued branch: orbits in arclength order, fold points, and how it ended."""

    orbits: tuple
    folds: tuple
    success: bool
    message: str = ""

    @property
    def omega(self) -> np.ndarray:
        return np.array([o.omega for o in self.orbits])

    @property
    def semi_amplitude(self) -> np.ndarray:
        return np.array([o.semi_amplitude for o in self.orbits])

    @property
    def stable(self) -> np.ndarray:
        return np.array([o.stable for o in self.orbits], dtype=bool)


@dataclass(frozen=True)
class ContinuationResult:
    """Branches followed from the ends of an Ω range (one branch when the first one crosses the range)."""

    label: str
    branches: tuple
    seconds: float = float("nan")

    @property
    def folds(self) -> tuple:
        return tuple(f for b in self.branches for f in b.folds)

    def to_dicts(self, model: DynamicSystem) -> list:
        return [o.to_dict(model, self.label) for b in self.branches for o in b.orbits]


class _PeriodMap:
    """Φ, ∂Φ/∂z0 and ∂Φ/∂Ω for one model (the CasADi Function is cached per structure and process)."""

    def __init__(self, model: DynamicSystem, settings: ContinuationSettings):
        self.model = model
        self.F = shooting_function(model, settings.rtol, settings.atol)
        self.q = model.parameters(1.0)[1:]

    def __call__(self, z, omega):
        """(Φ − z, M, ∂Φ/∂Ω) or raises RuntimeError on a solver failure."""
        zf, M, dO = self.F(np.asarray(z, dtype=float), float(omega), self.q)
        zf = np.asarray(zf, dtype=float).ravel()
        M = np.asarray(M, dtype=float)
        dO = np.asarray(dO, dtype=float).ravel()
        if not (np.all(np.isfinite(zf)) and np.all(np.isfinite(M))):
            raise RuntimeError("non-finite period map")
        return zf - np.asarray(z, dtype=float), M, dO


def _orbit_from(model, omega, z, M, res, iters, settings, message="") -> PeriodicOrbit:
    mult = np.linalg.eigvals(M)
    tr = integrate(model, omega, z, 1, settings.samples_per_period,
                   IntegratorOptions(rtol=settings.rtol, atol=settings.atol))
    if tr.success:
        met = response_metrics(model, tr.theta_rad, model.deflection(tr.state), 0)
    else:
        met = dict.fromkeys(("semi_amplitude", "rms", "contact_loss_fraction", "backside_fraction",
                             "dynamic_factor"), float("nan"))
    return PeriodicOrbit(
        omega=float(omega), state0=tuple(float(v) for v in z), monodromy=M,
        multipliers=tuple(complex(m) for m in mult), stable=bool(np.all(np.abs(mult) < 1.0)),
        semi_amplitude=met["semi_amplitude"], rms=met["rms"],
        contact_loss_fraction=met["contact_loss_fraction"], backside_fraction=met["backside_fraction"],
        dynamic_factor=met["dynamic_factor"], residual=float(res), newton_iterations=int(iters),
        success=bool(tr.success), message=message or tr.message,
    )


def shoot(
    model: DynamicSystem,
    omega: float,
    z_guess=None,
    settings: ContinuationSettings | None = None,
    max_iter: int = 30,
) -> PeriodicOrbit:
    """Period-one orbit at Ω by Newton shooting from ``z_guess`` (default: the simulated steady state).

    Newton on H(z) = Φ(z) − z with J = M − I; steps longer than 0.5 (normalised) are shortened.
    Never raises on a solver failure: returns ``success=False`` with the reason.
    """
    s = settings or ContinuationSettings()
    if z_guess is None:
        pt = steady_state(model, omega, None, SweepSettings())
        z_guess = pt.end_state if pt.success else model.static_state()
    n = model.n_states
    pm = _PeriodMap(model, s)
    z = np.asarray(z_guess, dtype=float).reshape(n).copy()
    nan2 = np.full((n, n), np.nan)
    res = float("inf")
    for it in range(1, max_iter + 1):
        try:
            H, M, _ = pm(z, omega)
        except RuntimeError as exc:
            return _fail_orbit(omega, z, nan2, it, f"shooting failed at Omega={omega:.6g}: {exc}")
        res = float(np.max(np.abs(H)))
        if res <= s.newton_tol:
            return _orbit_from(model, omega, z, M, res, it, s)
        try:
            dz = np.linalg.solve(M - np.eye(n), -H)
        except np.linalg.LinAlgError:
            return _fail_orbit(omega, z, M, it, "singular shooting Jacobian (fold point?)")
        step = np.max(np.abs(dz))
        if step > 0.5:
            dz *= 0.5 / step
        z = z + dz
    return _fail_orbit(omega, z, nan2, max_iter, f"Newton did not converge (residual {res:.3g})")


def _fail_orbit(omega, z, M, iters, message) -> PeriodicOrbit:
    nan = float("nan")
    return PeriodicOrbit(float(omega), tuple(float(v) for v in z), M, (), False, nan, nan, nan, nan, nan,
                         nan, int(iters), False, message)


def _tangent(M, dO, t_prev):
    """Unit null vector of [M − I | ∂Φ/∂Ω] (n × (n+1)) oriented along ``t_prev``."""
    k = M.shape[0]
    A = np.hstack([M - np.eye(k), dO.reshape(k, 1)])
    if k == 2:  # the cross product of the two rows (exact in 3-D)
        t = np.cross(A[0], A[1])
        n = np.linalg.norm(t)
    else:
        n = float("nan")
    if not (math.isfinite(n) and n > 0):
        _, _, vt = np.linalg.svd(A)
        t = vt[-1]
        n = np.linalg.norm(t)
    t = t / n
    if np.dot(t, t_prev) < 0:
        t = -t
    return t


def continue_branch(
    model: DynamicSystem,
    orbit: PeriodicOrbit,
    omega_min: float,
    omega_max: float,
    direction: int,
    settings: ContinuationSettings | None = None,
) -> Branch:
    """Follow the period-one branch through ``orbit`` in the sense ``direction`` (+1: Ω increasing at the
    start) until Ω leaves [omega_min, omega_max], through folds. Never raises on a solver failure."""
    s = settings or ContinuationSettings()
    if not orbit.success:
        return Branch((orbit,), (), False, orbit.message)
    pm = _PeriodMap(model, s)
    n = model.n_states
    u = np.array([*orbit.state0, orbit.omega])
    H, M, dO = pm(u[:n], u[n])
    e = np.zeros(n + 1)
    e[n] = float(np.sign(direction) or 1.0)
    t = _tangent(M, dO, e)
    orbits = [orbit]
    tO = [t[n]]
    h = s.h_initial
    message, ok = "left the range", True
    for _ in range(s.max_steps):
        if not (omega_min <= u[n] <= omega_max):
            break
        accepted = False
        while h >= s.h_min:
            up = u + h * t
            v = up.copy()
            conv = False
            it = 0
            try:
                for it in range(1, s.newton_max_iter + 1):
                    H, M, dO = pm(v[:n], v[n])
                    r = np.concatenate([H, [np.dot(t, v - up)]])
                    if np.max(np.abs(r)) <= s.newton_tol and it > 1:
                        conv = True
                        break
                    J = np.vstack([np.hstack([M - np.eye(n), dO.reshape(n, 1)]), t])
                    dv = np.linalg.solve(J, -r)
                    v = v + dv
                    if np.max(np.abs(dv)) > 4 * h + 1e-3 or v[n] <= 0:
                        break
                    if np.max(np.abs(dv)) < 1e-3 * s.newton_tol:
                        H, M, dO = pm(v[:n], v[n])
                        conv = np.max(np.abs(H)) <= s.newton_tol
                        break
            except (RuntimeError, np.linalg.LinAlgError):
                conv = False
            if conv:
                t_new = _tangent(M, dO, t)
                if np.dot(t_new, t) < 0.8:  # the tangent turned too much: smaller step
                    conv = False
            if conv:
                accepted = True
                break
            h *= 0.5
        if not accepted:
            ok, message = False, f"step size below {s.h_min:g} at Omega={u[n]:.6g}"
            break
        u, t = v, t_new
        orbits.append(_orbit_from(model, u[n], u[:n], M, float(np.max(np.abs(H))), it, s))
        tO.append(t[n])
        if it <= 3:
            h = min(1.5 * h, s.h_max)
    else:
        ok, message = False, f"max_steps={s.max_steps} reached at Omega={u[n]:.6g}"
    folds = []
    for i in range(len(tO) - 1):
        if tO[i] * tO[i + 1] < 0:
            w = tO[i] / (tO[i] - tO[i + 1])  # t_Ω linear along the arc between the two orbits
            a, b = orbits[i], orbits[i + 1]
            # Ω(σ) along the arc with dΩ/ds linear: extremum at σ = w, Ω_a + Δs·t_Ω,a·w/2
            ds = math.hypot(*(sb - sa for sa, sb in zip(a.state0, b.state0, strict=True)), b.omega - a.omega)
            om = a.omega + ds * tO[i] * w / 2.0
            amp = a.semi_amplitude + w * (b.semi_amplitude - a.semi_amplitude)
            folds.append(FoldPoint(float(om), float(amp), i))
    return Branch(tuple(orbits), tuple(folds), ok, message)


def continuation(
    model: DynamicSystem,
    omega_min: float,
    omega_max: float,
    settings: ContinuationSettings | None = None,
) -> ContinuationResult:
    """Period-one branches over [omega_min, omega_max] by pseudo-arclength continuation in Ω.

    Starts from the simulated steady state at omega_min (continuing upward) and, unless that branch
    reaches omega_max, also from omega_max (continuing downward), so that both stable ends of a
    hysteresis loop and the unstable branch between the folds are covered.
    """
    import time

    if not (math.isfinite(omega_min) and math.isfinite(omega_max) and 0 < omega_min < omega_max):
        raise GearmodInputError("--omega", f"needs 0 < A < B, got {omega_min}:{omega_max}")
    s = settings or ContinuationSettings()
    t0 = time.perf_counter()
    branches = []
    first = continue_branch(model, shoot(model, omega_min, None, s), omega_min, omega_max, +1, s)
    branches.append(first)
    if not (first.orbits and first.orbits[-1].omega > omega_max):
        second = continue_branch(model, shoot(model, omega_max, None, s), omega_min, omega_max, -1, s)
        branches.append(second)
    return ContinuationResult(model.label, tuple(branches), time.perf_counter() - t0)
