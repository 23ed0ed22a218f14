"""The spur-gear mesh law shared by every gear system: k̄(θ) f̄(x̄), written once, symbolically.

Physics (docs/theory.md#dynamics; Kahraman & Blankenship, J. Appl. Mech. 64 (1997) 217–226; the method paper
Barbieri, Bonori, Scagliarini & Pellicano, 12th IFToMM World Congress, Besançon, 2007). The elastic
mesh force along the line of action is k(t) f(x) [N], x the mesh deflection [m] (dynamic transmission
error), b the half backlash [m], k0 the mean stiffness [N/m]. Normalised (x̄ = x/b, force over b k0):

    k̄(θ) = 1 + Σ_i k̄_i cos(i θ − φ_i),          k̄_i = k_i/k0, θ the mesh phase [rad],

    f̄(x̄) = ½(x̄ − 1)[1 + tanh(σ̄(x̄ − 1))] + ½(x̄ + 1)[1 − tanh(σ̄(x̄ + 1))],   σ̄ = σ·b  [-]

(smoothed dead zone of half-width 1; σ [1/m], method value 1e8 1/m, i.e. a 10 nm transition), or the
exact piecewise dead zone f̄ = x̄ − 1 (x̄ > 1), 0 (|x̄| ≤ 1), x̄ + 1 (x̄ < −1) as a reference.

:class:`GearMeshSystem` holds what every gear system built on this law shares: the inputs from the
contact analysis (:class:`~gearmod.dynamics.inputs.DynamicInputs`), the mesh damping ratio ζ, the
smoothing, the kept harmonics, the normalisation and the leading block of the parameter vector

    p = [Ω, ζ, T̄, σ̄, k̄_1..k̄_N, φ_1..φ_N, <system-specific parameters>].

Exact piecewise option: CVODES integrates the piecewise-linear right-hand side directly (no event
location). f̄ is continuous and only its slope jumps at x̄ = ±1, so the solution is C¹ across the kinks
and CVODES' local error test shrinks the step there; with the tight default tolerances (rtol 1e-8)
this is accurate to well below the σ̄-smoothing error (checked by the σ̄-convergence test). The
fixed-step RK4 of the sweeps (``method="rk"``) steps over the kinks (and over the tanh transition,
1/σ̄ wide, far shorter than a step) at about second order: docs/theory.md#numerical-integration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..errors import GearmodInputError
from ..units import rad_per_s_to_rpm, rpm_to_rad_per_s
from .inputs import DynamicInputs
from .system import DynamicSystem, _cached, evaluate_elementwise, finite_positive

SMOOTHING_KINDS = ("tanh", "exact")
ZETA_MAX = 1.0  # an assumption: the model is for lightly damped meshes (mesh damping ratios are a few
# percent); above critical damping the fixed-step integration subdivides more and more (measured, tractor28x43,
# 3 speeds: ζ = 1 1.1 s, 30 8 s, 100 23 s and 0.9 GB, 1e9 exhausted the machine's memory)
N_FIXED_PARAMETERS = 4  # Ω, ζ, T̄, σ̄ precede the k̄_i, φ_i in p


def backlash_expr(x, sigma_bar, smoothing: str):
    """f̄(x̄) as a CasADi expression: the tanh-smoothed (σ̄) or the exact dead zone of half-width 1 [-]."""
    if smoothing == "exact":
        return ca.if_else(x > 1, x - 1, ca.if_else(x < -1, x + 1, 0))
    if smoothing == "tanh":
        return 0.5 * (x - 1) * (1 + ca.tanh(sigma_bar * (x - 1))) + 0.5 * (x + 1) * (1 - ca.tanh(sigma_bar * (x + 1)))
    raise GearmodInputError("smoothing", f"must be one of {SMOOTHING_KINDS}, got {smoothing!r}")


def stiffness_ratio_expr(theta, p, n_harmonics: int):
    """k̄(θ) = 1 + Σ k̄_i cos(iθ − φ_i) from the mesh block of p (k̄_i at p[4 + i − 1], φ_i N entries later).

    Written as k̄ = 1 + Σ k̄_i (cos iθ cos φ_i + sin iθ sin φ_i) with cos iθ, sin iθ from cos θ, sin θ by
    the angle-addition recurrence (cos (i+1)θ = cos iθ cos θ − sin iθ sin θ, sin (i+1)θ = sin iθ cos θ +
    cos iθ sin θ): two trigonometric functions of θ per evaluation instead of one cosine per harmonic
    (the same function; rounding differs by a few ulps per harmonic).
    """
    k = 1
    if n_harmonics == 0:
        return k
    c1, s1 = ca.cos(theta), ca.sin(theta)
    c, s = c1, s1
    for i in range(n_harmonics):
        if i > 0:
            c, s = c * c1 - s * s1, s * c1 + c * s1
        phi = p[N_FIXED_PARAMETERS + n_harmonics + i]
        k = k + p[N_FIXED_PARAMETERS + i] * (c * ca.cos(phi) + s * ca.sin(phi))
    return k


def mesh_parameter_names(n_harmonics: int) -> tuple:
    return ("Omega", "zeta", "T_bar", "sigma_bar", *(f"k_bar_{i}" for i in range(1, n_harmonics + 1)),
            *(f"phi_{i}" for i in range(1, n_harmonics + 1)))


def check_model_settings(zeta, sigma_per_m, smoothing, n_harmonics=None) -> None:
    """The checks of :class:`GearMeshSystem`'s settings that do not need its inputs (a problem makes them once, at
    construction): 0 <= ζ <= ZETA_MAX, σ finite > 0, a known smoothing, ``n_harmonics`` None or an integer in
    0..MAX_HARMONICS (whether the series holds that many is the model's check)."""
    from ..limits import MAX_HARMONICS

    if finite_positive(zeta, "zeta", allow_zero=True) > ZETA_MAX:
        raise GearmodInputError("zeta", f"must be within 0 .. {ZETA_MAX:g} (critical damping), got {zeta:g}: "
                                        "a gear mesh is lightly damped, and the integration's cost grows with "
                                        "the damping (ζ = 100: 20× the time and 0.9 GB for 3 speeds)")
    finite_positive(sigma_per_m, "sigma_per_m")
    if smoothing not in SMOOTHING_KINDS:
        raise GearmodInputError("smoothing", f"must be one of {SMOOTHING_KINDS}, got {smoothing!r}")
    if n_harmonics is not None and (isinstance(n_harmonics, bool) or not isinstance(n_harmonics, (int, np.integer))
                                    or not 0 <= n_harmonics <= MAX_HARMONICS):
        raise GearmodInputError("n_harmonics", f"must be None or an integer in 0..{MAX_HARMONICS}, got {n_harmonics!r}")


@dataclass(frozen=True)
class GearMeshSystem(DynamicSystem):
    """Base of the gear systems built on the mesh law k̄(θ) f̄(x̄) (see the module); abstract.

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
        ζ < 0 or ζ > ZETA_MAX, b ≤ 0, k0 ≤ 0, m_e ≤ 0, T_g ≤ 0, σ ≤ 0, z1 < 1, non-finite values, an unknown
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
        check_model_settings(self.zeta, self.sigma_per_m, self.smoothing)
        k0 = finite_positive(inp.stiffness.mean, "stiffness.mean (k0)")
        finite_positive(inp.equivalent_mass_kg, "equivalent_mass_kg")
        finite_positive(inp.backlash_half_m, "backlash_half_m")
        finite_positive(inp.force_N, "force_N")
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

    # --- the interface (mesh part) ----------------------------------------------------------------
    @property
    def structure(self) -> tuple:
        return (self.n_harmonics, self.smoothing)

    @property
    def parameter_names(self) -> tuple:
        return mesh_parameter_names(self.n_harmonics) + self.extra_parameter_names

    @property
    def extra_parameter_names(self) -> tuple:
        """Names of the system-specific parameters after the mesh block (none by default)."""
        return ()

    def extra_parameters(self) -> np.ndarray:
        """Values of the system-specific parameters after the mesh block."""
        return np.zeros(0)

    def parameters(self, omega: float) -> np.ndarray:
        """The CasADi parameter vector p = [Ω, ζ, T̄, σ̄, k̄_1..k̄_N, φ_1..φ_N, extras]."""
        om = float(omega)
        if not (math.isfinite(om) and om > 0.0):
            raise GearmodInputError("Omega", f"must be finite and > 0, got {omega}")
        return np.concatenate(
            [[om, self.zeta, self.static_load_ratio, self.sigma_bar], self._k_bar, self._phases,
             self.extra_parameters()]
        )

    def symbolic_stiffness_ratio(self, theta, p):
        return stiffness_ratio_expr(theta, p, self.n_harmonics)

    def symbolic_backlash(self, xbar, p):
        return backlash_expr(xbar, p[3], self.smoothing)

    def symbolic_mesh_force(self, theta, xbar, p):
        return self.symbolic_stiffness_ratio(theta, p) * self.symbolic_backlash(xbar, p)

    @property
    def static_mesh_force(self) -> float:
        return self.static_load_ratio

    @property
    def label(self) -> str:
        return self.inputs.label

    # --- derived normalised quantities -------------------------------------------------------------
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

    # --- numeric evaluation of the symbolic mesh law ----------------------------------------------
    def _mesh_functions(self) -> dict:
        def build():
            theta, x = ca.SX.sym("theta"), ca.SX.sym("xbar")
            p = ca.SX.sym("p", self.n_parameters)
            return {
                "k": ca.Function(f"k_{self.tag}", [theta, p], [ca.SX(self.symbolic_stiffness_ratio(theta, p))]),
                "f": ca.Function(f"f_{self.tag}", [x, p], [ca.SX(self.symbolic_backlash(x, p))]),
            }

        return _cached(("mesh", self.cache_key), build)

    def stiffness_ratio(self, theta_rad):
        """k̄(θ) = 1 + Σ k̄_i cos(iθ − φ_i) [-], θ the mesh phase [rad] (the CasADi expression, evaluated)."""
        return evaluate_elementwise(self._mesh_functions()["k"], np.asarray(theta_rad, dtype=float),
                                    self.parameters(1.0))

    def backlash_function(self, xbar):
        """f̄(x̄) [-]: smoothed (σ̄) or exact dead zone of half-width 1 (the CasADi expression, evaluated)."""
        return evaluate_elementwise(self._mesh_functions()["f"], np.asarray(xbar, dtype=float),
                                    self.parameters(1.0))
