"""What the dynamic model needs from the contact analysis (MODEL.md §6).

Filled by :func:`gearmod.analysis.dynamic_inputs` from a case and a design; the dynamic
model itself only sees these numbers, so it can be built and tested from a given k(t).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..objectives import FourierSeries


@dataclass(frozen=True)
class DynamicInputs:
    """Parameters of the one-degree-of-freedom model m_e x'' + c x' + k(t) f(x) = T_g.

    Attributes
    ----------
    stiffness : FourierSeries
        Mesh stiffness k(θ) [N/m] over one mesh cycle, θ the mesh phase (θ = ω_m t).
    equivalent_mass_kg : float
        m_e = 1 / (r_b1²/I1 + r_b2²/I2) [kg].
    backlash_half_m : float
        b, half the total clearance along the line of action [m].
    force_N : float
        T_g = T1 / r_b1, static mesh force along the line of action [N].
    pinion_teeth : int
        z1, to convert pinion speed to mesh frequency ω_m = z1 Ω1.
    ste_harmonics_m : numpy.ndarray
        Amplitudes of STE harmonics 1..n [m], for the plot beside the response (may be empty).
    label : str
        Name of the design, for plots and JSON (``"baseline"``, a file name, ...).
    """

    stiffness: FourierSeries
    equivalent_mass_kg: float
    backlash_half_m: float
    force_N: float
    pinion_teeth: int
    ste_harmonics_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    label: str = "design"

    @property
    def omega_n_rad_per_s(self) -> float:
        """ω_n = sqrt(k0 / m_e) [rad/s]."""
        return float(np.sqrt(self.stiffness.mean / self.equivalent_mass_kg))

    @property
    def static_load_ratio(self) -> float:
        """T̄ = T_g / (b k0) [-]."""
        return float(self.force_N / (self.backlash_half_m * self.stiffness.mean))
