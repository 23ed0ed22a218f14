"""A torsional chain pinion–mesh–gear–shaft–load: a four-state gear system on the same interface.

Beyond the method (which uses the one-degree-of-freedom model of :mod:`gearmod.dynamics.model`): the
gear drives a load inertia through a torsional shaft spring. Three rigid inertias (pinion I1, gear I2,
load I3 [kg·m²]), rotations θ1, θ2, θ3 [rad]; the driving torque T1 on the pinion and the load torque
T3 = T1 r_b2/r_b1 on the load [N·m], both constant; the mesh law k(t) f(x) + c x' along the line of
action (:mod:`gearmod.dynamics.mesh`), a linear shaft spring k_t [N·m/rad] with viscous damping c_t
[N·m·s/rad] between gear and load. In linear coordinates u1 = r_b1 θ1, u2 = r_b2 θ2, u3 = r_b2 θ3 [m]
(the load referred to the gear's base radius: m1 = I1/r_b1², m2 = I2/r_b2², m3 = I3/r_b2² [kg],
k_s = k_t/r_b2² [N/m], c_s = c_t/r_b2² [N·s/m], T_g = T1/r_b1 [N]):

    m1 u1'' = T_g − F,      m2 u2'' = F − S,      m3 u3'' = S − T_g,
    F = k(t) f(x) + c x',   S = k_s y + c_s y',   x = u1 − u2 (mesh deflection),  y = u2 − u3 (shaft twist).

The rigid-body rotation drops out in the relative coordinates (x, y); with 1/m_e = 1/m1 + 1/m2 and
the normalisation of the 1-DOF model (ω_n = sqrt(k0/m_e), τ = ω_n t, x̄ = x/b, ȳ = y/b, F̄ = F/(b k0),
T̄ = T_g/(b k0)), dividing by b ω_n² = b k0/m_e:

    x̄'' = μ1 T̄ − F̄ + μ2 S̄,                 F̄ = k̄(θ) f̄(x̄) + 2ζ x̄',
    ȳ'' = μ3 T̄ + μ2 F̄ − (μ2 + μ3) S̄,         S̄ = κ ȳ + c̄_s ȳ',

with μ1 = m_e/m1, μ2 = m_e/m2 = 1 − μ1, μ3 = m_e/m3, κ = k_s/k0 and c̄_s = c_s/(m_e ω_n) =
2 ζ_s sqrt(κ/(μ2 + μ3)), ζ_s = c_s/(2 sqrt(k_s m23)) the shaft damping ratio of the gear–load pair
(m23 = m2 m3/(m2 + m3)). State z = (x̄, ȳ, x̄', ȳ'); parameters p = [mesh block, μ1, μ3, κ, c̄_s].
Static equilibrium (k = k0): F̄ = S̄ = T̄, i.e. x̄_s = 1 + T̄, ȳ_s = T̄/κ.

Liouville: tr ∂(dz/dτ)/∂z = −2ζ − (μ2 + μ3) c̄_s, so the monodromy matrix of any periodic orbit has
det M = exp(−(2ζ + (μ2 + μ3) c̄_s) T), T = 2π/Ω.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import GearmodInputError
from .mesh import GearMeshSystem
from .system import finite_positive


@dataclass(frozen=True)
class TorsionalChainModel(GearMeshSystem):
    """Pinion–mesh–gear–shaft–load torsional chain (four states, see the module), normalised.

    Parameters
    ----------
    inputs, zeta, sigma_per_m, n_harmonics, smoothing
        The mesh, as :class:`~gearmod.dynamics.model.DynamicModel` (``inputs.equivalent_mass_kg`` = m_e).
    pinion_mass_fraction : float
        μ1 = m_e/m1 ∈ (0, 1) [-] (μ2 = 1 − μ1 = m_e/m2).
    load_mass_ratio : float
        μ3 = m_e/m3 > 0 [-].
    shaft_stiffness_ratio : float
        κ = k_s/k0 > 0 [-].
    shaft_damping_ratio : float
        ζ_s = c_s/(2 sqrt(k_s m23)) ≥ 0 [-].
    """

    pinion_mass_fraction: float = 0.5
    load_mass_ratio: float = 0.5
    shaft_stiffness_ratio: float = 0.3
    shaft_damping_ratio: float = 0.01

    def __post_init__(self):
        super().__post_init__()
        mu1 = finite_positive(self.pinion_mass_fraction, "pinion_mass_fraction")
        if mu1 >= 1.0:
            raise GearmodInputError("pinion_mass_fraction", f"must be < 1 (μ1 = m_e/m1), got {mu1}")
        finite_positive(self.load_mass_ratio, "load_mass_ratio")
        finite_positive(self.shaft_stiffness_ratio, "shaft_stiffness_ratio")
        finite_positive(self.shaft_damping_ratio, "shaft_damping_ratio", allow_zero=True)

    @classmethod
    def from_masses(cls, inputs, pinion_mass_kg: float, gear_mass_kg: float, load_mass_kg: float,
                    shaft_stiffness_N_per_m: float, shaft_damping_ratio: float = 0.01, **mesh):
        """The chain from the equivalent masses m1, m2, m3 [kg] and k_s [N/m] on the line of action.

        ``inputs.equivalent_mass_kg`` must equal m1 m2/(m1 + m2) (relative 1e-9).
        """
        m1 = finite_positive(pinion_mass_kg, "pinion_mass_kg")
        m2 = finite_positive(gear_mass_kg, "gear_mass_kg")
        m3 = finite_positive(load_mass_kg, "load_mass_kg")
        ks = finite_positive(shaft_stiffness_N_per_m, "shaft_stiffness_N_per_m")
        me = m1 * m2 / (m1 + m2)
        if not math.isclose(me, float(inputs.equivalent_mass_kg), rel_tol=1e-9):
            raise GearmodInputError("equivalent_mass_kg", f"must equal m1 m2/(m1 + m2) = {me:.6g} kg, got "
                                                          f"{inputs.equivalent_mass_kg}")
        return cls(inputs, pinion_mass_fraction=me / m1, load_mass_ratio=me / m3,
                   shaft_stiffness_ratio=ks / float(inputs.stiffness.mean),
                   shaft_damping_ratio=shaft_damping_ratio, **mesh)

    # --- the interface ----------------------------------------------------------------------------
    @property
    def state_names(self) -> tuple:
        return ("x_bar", "y_bar", "v_bar", "w_bar")

    @property
    def extra_parameter_names(self) -> tuple:
        return ("mu1", "mu3", "kappa", "c_bar_s")

    @property
    def shaft_damping_bar(self) -> float:
        """c̄_s = 2 ζ_s sqrt(κ/(μ2 + μ3)) [-]."""
        mu2 = 1.0 - self.pinion_mass_fraction
        return 2.0 * self.shaft_damping_ratio * math.sqrt(self.shaft_stiffness_ratio / (mu2 + self.load_mass_ratio))

    def extra_parameters(self) -> np.ndarray:
        return np.array([self.pinion_mass_fraction, self.load_mass_ratio, self.shaft_stiffness_ratio,
                         self.shaft_damping_bar])

    def symbolic_rhs(self, theta, z, p):
        m = p.shape[0] - 4  # the chain parameters follow the mesh block
        mu1, mu3, kappa, cs = p[m], p[m + 1], p[m + 2], p[m + 3]
        mu2 = 1 - mu1
        x, y, v, w = z[0], z[1], z[2], z[3]
        F = self.symbolic_mesh_force(theta, x, p) + 2 * p[1] * v
        S = kappa * y + cs * w
        tbar = p[2]
        return ca.vertcat(v, w, mu1 * tbar - F + mu2 * S, mu3 * tbar + mu2 * F - (mu2 + mu3) * S)

    def symbolic_deflection(self, z):
        return z[0]

    def static_state(self) -> np.ndarray:
        """(1 + T̄, T̄/κ, 0, 0)."""
        t = self.static_load_ratio
        return np.array([1.0 + t, t / self.shaft_stiffness_ratio, 0.0, 0.0])

    def liouville_rate(self) -> float:
        """tr ∂(dz/dτ)/∂z = −2ζ − (μ2 + μ3) c̄_s (constant): det M = exp(rate · 2π/Ω)."""
        mu2 = 1.0 - self.pinion_mass_fraction
        return -2.0 * self.zeta - (mu2 + self.load_mass_ratio) * self.shaft_damping_bar
