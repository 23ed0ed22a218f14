"""Normalised one-degree-of-freedom spur-gear model with backlash, integrated with CasADi (CVODES).

Physics (MODEL.md §6; Kahraman & Blankenship, J. Appl. Mech. 64 (1997) 217–226; the method paper
Barbieri, Bonori, Scagliarini & Pellicano, 12th IFToMM World Congress, Besançon, 2007).
Rigid disks coupled along the line of action by the mesh stiffness k(t) [N/m] and a constant mesh
damping c [N·s/m]:

    m_e x'' + c x' + k(t) f(x) = T_g,          x = r_b1 θ1 − r_b2 θ2   [m]   (dynamic transmission error)

with the normalisation ω_n = sqrt(k0/m_e) [rad/s], τ = ω_n t, x̄ = x/b, T̄ = T_g/(b k0), k̄_i = k_i/k0,
ζ = c/(2 m_e ω_n), Ω = ω_m/ω_n (ω_m = z1 Ω1 the mesh frequency [rad/s]):

    x̄'' + 2ζ x̄' + [1 + Σ_i k̄_i cos(i Ω τ − φ_i)] f̄(x̄) = T̄,

    f̄(x̄) = ½(x̄ − 1)[1 + tanh(σ̄(x̄ − 1))] + ½(x̄ + 1)[1 − tanh(σ̄(x̄ + 1))],   σ̄ = σ·b  [-]

(smoothed dead zone of half-width 1; σ [1/m], method value 1e8 1/m, i.e. a 10 nm transition), or the
exact piecewise dead zone f̄ = x̄ − 1 (x̄ > 1), 0 (|x̄| ≤ 1), x̄ + 1 (x̄ < −1) as a reference.

The equation is integrated in mesh phase θ = Ω τ (d/dτ = Ω d/dθ), with the state z = (x̄, v̄), v̄ = dx̄/dτ:

    dx̄/dθ = v̄ / Ω,     dv̄/dθ = (T̄ − 2ζ v̄ − k̄(θ) f̄(x̄)) / Ω.

The forcing period is then 2π at every speed, so ONE CasADi ``integrator`` (CVODES, BDF with Newton)
per model *structure* (number of harmonics, smoothing kind, output grid, tolerances) serves every speed,
with all varying quantities in the parameter vector

    p = [Ω, ζ, T̄, σ̄, k̄_1..k̄_N, φ_1..φ_N].

The integrators are cached per process (:func:`functools.lru_cache`); CasADi Functions must never be
called from several threads at once — parallelism in gearmod uses processes (NOTES.md §E).

Exact piecewise option: CVODES integrates the piecewise-linear right-hand side directly (no event
location). f̄ is continuous and only its slope jumps at x̄ = ±1, so the solution is C¹ across the kinks
and CVODES' local error test shrinks the step there; with the tight default tolerances (rtol 1e-8)
this is accurate to well below the σ̄-smoothing error (checked by the σ̄-convergence test).
"""

from __future__ import annotations

import functools
import math
import threading
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..errors import GearmodInputError
from ..units import rad_per_s_to_rpm, rpm_to_rad_per_s
from .inputs import DynamicInputs

SMOOTHING_KINDS = ("tanh", "exact")
TWO_PI = 2.0 * math.pi
N_FIXED_PARAMETERS = 4  # Ω, ζ, T̄, σ̄ precede the k̄_i, φ_i in p


def _finite_positive(value, field_name: str, *, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise GearmodInputError(field_name, f"must be a number, got {value!r}") from exc
    if not math.isfinite(v):
        raise GearmodInputError(field_name, f"must be finite, got {v}")
    if v < 0.0 or (v == 0.0 and not allow_zero):
        raise GearmodInputError(field_name, f"must be {'>= 0' if allow_zero else '> 0'}, got {v}")
    return v


@dataclass(frozen=True)
class IntegratorOptions:
    """CVODES tolerances and step limit (relative, absolute on the normalised state, steps per output).

    ``max_num_steps`` applies per output interval in CasADi (NOTES.md §E).
    """

    rtol: float = 1e-8
    atol: float = 1e-10
    max_num_steps: int = 100_000

    def __post_init__(self):
        _finite_positive(self.rtol, "rtol")
        _finite_positive(self.atol, "atol")
        if int(self.max_num_steps) < 1:
            raise GearmodInputError("max_num_steps", f"must be >= 1, got {self.max_num_steps}")


@dataclass(frozen=True)
class DynamicModel:
    """The normalised model x̄'' + 2ζx̄' + k̄(Ωτ) f̄(x̄) = T̄ of MODEL.md §6, built from :class:`DynamicInputs`.

    Parameters
    ----------
    inputs : DynamicInputs
        k(θ) [N/m], m_e [kg], b [m], T_g [N], z1, STE harmonics [m], label.
    zeta : float
        Mesh damping ratio ζ = c/(2 m_e ω_n) [-], default 0.01 (the method's value).
    sigma_per_m : float
        Backlash smoothing sharpness σ [1/m], default 1e8 (the method); the model uses σ̄ = σ·b [-].
    n_harmonics : int or None
        Number of stiffness harmonics kept (the first ones of ``inputs.stiffness``); None keeps all.
    smoothing : {"tanh", "exact"}
        Smoothed tanh dead zone (default) or the exact piecewise one (reference).

    Raises
    ------
    GearmodInputError
        ζ < 0, b ≤ 0, k0 ≤ 0, m_e ≤ 0, T_g ≤ 0, σ ≤ 0, z1 < 1, non-finite values, an unknown
        smoothing, more harmonics than the series holds, or a stiffness ripple that makes k(θ) ≤ 0.
    """

    inputs: DynamicInputs
    zeta: float = 0.01
    sigma_per_m: float = 1e8
    n_harmonics: int | None = None
    smoothing: str = "tanh"
    _k_bar: np.ndarray = field(init=False, repr=False, compare=False)
    _phases: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        inp = self.inputs
        if not isinstance(inp, DynamicInputs):
            raise GearmodInputError("inputs", f"must be DynamicInputs, got {type(inp).__name__}")
        _finite_positive(self.zeta, "zeta", allow_zero=True)
        _finite_positive(self.sigma_per_m, "sigma_per_m")
        if self.smoothing not in SMOOTHING_KINDS:
            raise GearmodInputError("smoothing", f"must be one of {SMOOTHING_KINDS}, got {self.smoothing!r}")
        k0 = _finite_positive(inp.stiffness.mean, "stiffness.mean (k0)")
        _finite_positive(inp.equivalent_mass_kg, "equivalent_mass_kg")
        _finite_positive(inp.backlash_half_m, "backlash_half_m")
        _finite_positive(inp.force_N, "force_N")
        if int(inp.pinion_teeth) != inp.pinion_teeth or inp.pinion_teeth < 1:
            raise GearmodInputError("pinion_teeth", f"must be a positive integer, got {inp.pinion_teeth}")
        amps = np.asarray(inp.stiffness.amplitudes, dtype=float).ravel()
        phases = np.asarray(inp.stiffness.phases_rad, dtype=float).ravel()
        if amps.shape != phases.shape:
            raise GearmodInputError("stiffness", "amplitudes and phases_rad must have the same length")
        if not (np.all(np.isfinite(amps)) and np.all(np.isfinite(phases))):
            raise GearmodInputError("stiffness", "amplitudes and phases must be finite")
        n = len(amps) if self.n_harmonics is None else self.n_harmonics
        if int(n) != n or n < 0:
            raise GearmodInputError("n_harmonics", f"must be a non-negative integer, got {n}")
        n = int(n)
        if n > len(amps):
            raise GearmodInputError(
                "n_harmonics", f"the stiffness series has {len(amps)} harmonics, {n} were asked for"
            )
        k_bar = amps[:n] / k0
        if np.sum(np.abs(k_bar)) >= 1.0:
            raise GearmodInputError(
                "stiffness", f"ripple Σ|k_i|/k0 = {np.sum(np.abs(k_bar)):.3g} >= 1 allows k(θ) <= 0"
            )
        object.__setattr__(self, "n_harmonics", n)
        object.__setattr__(self, "_k_bar", k_bar)
        object.__setattr__(self, "_phases", phases[:n].copy())

    # --- derived normalised quantities -------------------------------------------------------------
    @property
    def label(self) -> str:
        return self.inputs.label

    @property
    def omega_n_rad_per_s(self) -> float:
        """ω_n = sqrt(k0/m_e) [rad/s]."""
        return self.inputs.omega_n_rad_per_s

    @property
    def static_load_ratio(self) -> float:
        """T̄ = T_g/(b k0) [-]."""
        return self.inputs.static_load_ratio

    @property
    def sigma_bar(self) -> float:
        """σ̄ = σ·b [-] (never the dimensional σ in the normalised equation)."""
        return float(self.sigma_per_m * self.inputs.backlash_half_m)

    @property
    def k_bar(self) -> np.ndarray:
        """k̄_i = k_i/k0, i = 1..N [-]."""
        return self._k_bar.copy()

    @property
    def phases_rad(self) -> np.ndarray:
        """φ_i [rad]."""
        return self._phases.copy()

    @property
    def static_deflection(self) -> float:
        """x̄_s = 1 + T̄, the static normalised DTE with k = k0 [-]."""
        return 1.0 + self.static_load_ratio

    # --- conversions ------------------------------------------------------------------------------
    def omega_from_rpm(self, rpm):
        """Ω = z1 Ω1 / ω_n, Ω1 the pinion speed [rad/s] from ``rpm`` [1/min]."""
        return np.asarray(rpm, dtype=float) * rpm_to_rad_per_s(1.0) * self.inputs.pinion_teeth / (
            self.omega_n_rad_per_s
        )

    def rpm_from_omega(self, omega):
        """Pinion speed [rpm] for the frequency ratio Ω = ω_m/ω_n."""
        return np.asarray(omega, dtype=float) * self.omega_n_rad_per_s / self.inputs.pinion_teeth * (
            rad_per_s_to_rpm(1.0)
        )

    def parameters(self, omega: float) -> np.ndarray:
        """The CasADi parameter vector p = [Ω, ζ, T̄, σ̄, k̄_1..k̄_N, φ_1..φ_N]."""
        om = float(omega)
        if not (math.isfinite(om) and om > 0.0):
            raise GearmodInputError("Omega", f"must be finite and > 0, got {omega}")
        return np.concatenate(
            [[om, self.zeta, self.static_load_ratio, self.sigma_bar], self._k_bar, self._phases]
        )

    # --- NumPy twins (for scipy references, post-processing and tests) ----------------------------
    def stiffness_ratio(self, theta_rad):
        """k̄(θ) = 1 + Σ k̄_i cos(iθ − φ_i) [-], θ the mesh phase [rad]."""
        th = np.asarray(theta_rad, dtype=float)
        out = np.ones_like(th)
        for i, (a, p) in enumerate(zip(self._k_bar, self._phases, strict=True), start=1):
            out = out + a * np.cos(i * th - p)
        return out

    def backlash_function(self, xbar):
        """f̄(x̄) [-]: smoothed (σ̄) or exact dead zone of half-width 1."""
        x = np.asarray(xbar, dtype=float)
        if self.smoothing == "exact":
            return np.where(x > 1.0, x - 1.0, np.where(x < -1.0, x + 1.0, 0.0))
        s = self.sigma_bar
        return 0.5 * (x - 1.0) * (1.0 + np.tanh(s * (x - 1.0))) + 0.5 * (x + 1.0) * (
            1.0 - np.tanh(s * (x + 1.0))
        )

    def rhs_phase(self, theta, z, omega):
        """dz/dθ of the phase-domain ODE (NumPy twin of the CasADi expression), z = (x̄, v̄)."""
        x, v = z[0], z[1]
        kf = self.stiffness_ratio(theta) * self.backlash_function(x)
        a = self.static_load_ratio - 2.0 * self.zeta * v - kf
        return np.array([v / omega, a / omega])

    # --- CasADi -----------------------------------------------------------------------------------
    def integrator(self, n_periods: int, samples_per_period: int, options: IntegratorOptions | None = None):
        """The cached CVODES integrator over ``n_periods`` forcing periods with ``samples_per_period``
        outputs per period (θ_j = 2π j / samples_per_period, j = 1..n_periods·samples_per_period)."""
        o = options or IntegratorOptions()
        return build_integrator(
            self.n_harmonics, self.smoothing, int(n_periods), int(samples_per_period),
            float(o.rtol), float(o.atol), int(o.max_num_steps),
        )


def _casadi_rhs(n_harmonics: int, smoothing: str):
    """Symbolic state, phase, parameters and phase-domain right-hand side."""
    z = ca.SX.sym("z", 2)
    theta = ca.SX.sym("theta")
    p = ca.SX.sym("p", N_FIXED_PARAMETERS + 2 * n_harmonics)
    omega, zeta, tbar, sbar = p[0], p[1], p[2], p[3]
    k = 1
    for i in range(n_harmonics):
        k = k + p[N_FIXED_PARAMETERS + i] * ca.cos((i + 1) * theta - p[N_FIXED_PARAMETERS + n_harmonics + i])
    x, v = z[0], z[1]
    if smoothing == "exact":
        f = ca.if_else(x > 1, x - 1, ca.if_else(x < -1, x + 1, 0))
    else:
        f = 0.5 * (x - 1) * (1 + ca.tanh(sbar * (x - 1))) + 0.5 * (x + 1) * (1 - ca.tanh(sbar * (x + 1)))
    ode = ca.vertcat(v / omega, (tbar - 2 * zeta * v - k * f) / omega)
    return z, theta, p, ode


def _cvodes_options(rtol, atol, max_num_steps) -> dict:
    return {
        "reltol": rtol,
        "abstol": atol,
        "max_num_steps": max_num_steps,
        "disable_internal_warnings": True,
        "verbose": False,
        "print_stats": False,
        "show_eval_warnings": False,
    }


def build_integrator(
    n_harmonics: int,
    smoothing: str,
    n_periods: int,
    samples_per_period: int,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    max_num_steps: int = 100_000,
):
    """CVODES integrator of the phase-domain model, cached per structure, process and thread.

    Call as ``F(x0=z0, p=p)["xf"]`` → array 2 × (n_periods·samples_per_period), column j the state at
    θ = 2π (j+1)/samples_per_period. The cache key includes the calling thread, so that a threaded
    runner (e.g. a Dask worker with several threads) never shares one CasADi Function between threads.
    """
    return _build_integrator(threading.get_ident(), n_harmonics, smoothing, n_periods, samples_per_period,
                             rtol, atol, max_num_steps)


@functools.lru_cache(maxsize=64)
def _build_integrator(_thread, n_harmonics, smoothing, n_periods, samples_per_period, rtol, atol,
                      max_num_steps):
    if smoothing not in SMOOTHING_KINDS:
        raise GearmodInputError("smoothing", f"must be one of {SMOOTHING_KINDS}, got {smoothing!r}")
    z, theta, p, ode = _casadi_rhs(n_harmonics, smoothing)
    n_out = n_periods * samples_per_period
    tout = [TWO_PI * (j + 1) / samples_per_period for j in range(n_out)]
    dae = {"x": z, "t": theta, "p": p, "ode": ode}
    return ca.integrator(
        f"gear_{smoothing}_{n_harmonics}_{n_periods}x{samples_per_period}",
        "cvodes", dae, 0.0, tout, _cvodes_options(rtol, atol, max_num_steps),
    )


def build_shooting_function(
    n_harmonics: int,
    smoothing: str,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_num_steps: int = 100_000,
):
    """Period map and its derivatives: (z0, Ω, q) ↦ (Φ, ∂Φ/∂z0, ∂Φ/∂Ω), q = p without Ω.

    Φ(z0) = z(θ = 2π) is the stroboscopic (Poincaré) map; ∂Φ/∂z0 is the monodromy matrix M, from
    CVODES forward sensitivities (CasADi differentiates the integrator by generating the forward
    sensitivity system). Cached per structure, process and thread like :func:`build_integrator`.
    """
    return _build_shooting_function(threading.get_ident(), n_harmonics, smoothing, rtol, atol, max_num_steps)


@functools.lru_cache(maxsize=16)
def _build_shooting_function(_thread, n_harmonics, smoothing, rtol, atol, max_num_steps):
    z, theta, p, ode = _casadi_rhs(n_harmonics, smoothing)
    dae = {"x": z, "t": theta, "p": p, "ode": ode}
    opts = _cvodes_options(rtol, atol, max_num_steps)
    opts["fsens_err_con"] = True
    integ = ca.integrator(f"period_{smoothing}_{n_harmonics}", "cvodes", dae, 0.0, [TWO_PI], opts)
    z0 = ca.MX.sym("z0", 2)
    om = ca.MX.sym("Omega")
    q = ca.MX.sym("q", N_FIXED_PARAMETERS - 1 + 2 * n_harmonics)
    zf = integ(x0=z0, p=ca.vertcat(om, q))["xf"]
    return ca.Function(
        f"shoot_{smoothing}_{n_harmonics}", [z0, om, q],
        [zf, ca.jacobian(zf, z0), ca.jacobian(zf, om)],
        ["z0", "Omega", "q"], ["zf", "M", "dzf_dOmega"],
    )


@dataclass(frozen=True)
class Trajectory:
    """Samples of one integration: θ_j [rad] and states z_j = (x̄_j, v̄_j); success flag and message."""

    theta_rad: np.ndarray
    state: np.ndarray
    success: bool
    message: str = ""


def integrate(
    model: DynamicModel,
    omega: float,
    z0,
    n_periods: int,
    samples_per_period: int = 64,
    options: IntegratorOptions | None = None,
) -> Trajectory:
    """Integrate ``n_periods`` forcing periods from z0 at phase 0; never raises on a solver failure.

    Returns the states at θ_j = 2πj/samples_per_period, j = 1..n_periods·samples_per_period
    (shape 2 × n). A CVODES failure gives ``success=False`` with the solver's message.
    """
    p = model.parameters(omega)
    theta = TWO_PI * np.arange(1, n_periods * samples_per_period + 1) / samples_per_period
    z0 = np.asarray(z0, dtype=float).reshape(2)
    if not np.all(np.isfinite(z0)):
        return Trajectory(theta, np.full((2, theta.size), np.nan), False, "non-finite initial state")
    F = model.integrator(n_periods, samples_per_period, options)
    try:
        xf = np.asarray(F(x0=z0, p=p)["xf"], dtype=float).reshape(2, -1)
    except RuntimeError as exc:  # CVODES failure (too many steps, convergence, ...)
        msg = str(exc).strip().splitlines()
        return Trajectory(theta, np.full((2, theta.size), np.nan), False,
                          "integration failed: " + (msg[-1] if msg else "CVODES error"))
    if not np.all(np.isfinite(xf)):
        return Trajectory(theta, xf, False, "integration produced non-finite states")
    return Trajectory(theta, xf, True, "")
