"""ISO 6336-1:2019 method B single-pair and mesh stiffness (docs/theory.md#tooth-compliance), for comparison.

q′ = C1 + C2/z_n1 + C3/z_n2 + C4 x1 + C5 x1/z_n1 + C6 x2 + C7 x2/z_n2 + C8 x1² + C9 x2²
[mm·µm/N]; c′_th = 1/q′; c′ = c′_th C_M C_R C_B cos β with C_M = 0.8, C_R = 1 (solid
blanks), C_B = [1 + 0.5(1.2 − h_fP/m)][1 − 0.02(20° − α_P)]; below 100 N/mm of load
c′ is multiplied by ((F_t K_A/b)/100)^0.25; c_γα = c′(0.75 ε_α + 0.25).
Units: N/(mm·µm). Profile shift x = the stated addendum modification (0 when not given:
thinning for backlash is not a profile shift); h_fP = the rack addendum implied by the
root diameter.
"""

from __future__ import annotations

import math

from ..geometry import PairGeometry

_C = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182)


def iso6336_stiffness(geo: PairGeometry, torque_Nm: float | None = None) -> dict:
    """c′ and c_γα [N/(mm·µm)] of ISO 6336-1 method B for a spur pair (β = 0, K_A = 1)."""
    p, g = geo.pinion, geo.gear_
    z1, z2 = p.z, g.z
    x1 = (p.gear.addendum_modification_m or 0.0) / p.m
    x2 = (g.gear.addendum_modification_m or 0.0) / g.m
    C1, C2, C3, C4, C5, C6, C7, C8, C9 = _C
    q = (C1 + C2 / z1 + C3 / z2 + C4 * x1 + C5 * x1 / z1 + C6 * x2 + C7 * x2 / z2
         + C8 * x1**2 + C9 * x2**2)
    c_th = 1.0 / q
    hfp_m = 0.5 * (p.rack_addendum_m / p.m + g.rack_addendum_m / g.m)
    alpha_deg = math.degrees(p.alpha)
    CB = (1.0 + 0.5 * (1.2 - hfp_m)) * (1.0 - 0.02 * (20.0 - alpha_deg))
    c = c_th * 0.8 * 1.0 * CB
    T = geo.pair.torque_Nm if torque_Nm is None else torque_Nm
    ft_per_mm = T / p.r / (geo.contact_width_m * 1000.0)
    if ft_per_mm < 100.0:
        c *= (ft_per_mm / 100.0) ** 0.25
    return {"c_prime_N_per_mm_um": c, "c_gamma_alpha_N_per_mm_um": c * (0.75 * geo.contact_ratio + 0.25),
            "c_prime_th_N_per_mm_um": c_th, "C_B": CB, "load_N_per_mm": ft_per_mm}
