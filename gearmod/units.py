"""The one place where edge units (mm, µm, deg, N·m, MPa, rpm) become SI and back.

Inside gearmod every dimensional quantity is SI and carries its unit in its name
(``face_width_m``, ``tip_relief_m``, ``k_N_per_m``).
"""

from __future__ import annotations

import math

MM = 1e-3  # m per mm
UM = 1e-6  # m per µm
MPA = 1e6  # Pa per MPa
NMM = 1e-3  # N·m per N·mm
KG_PER_MM3 = 1e9  # kg/m³ per kg/mm³
DEG = math.pi / 180.0  # rad per degree


# Conversions divide/multiply by exact integers (1000, 1e6) so that a value written to a
# spec file with 12 significant digits reads back to the same double.
def mm_to_m(x: float) -> float:
    return x / 1000.0


def m_to_mm(x: float) -> float:
    return x * 1000.0


def um_to_m(x: float) -> float:
    return x / 1e6


def m_to_um(x: float) -> float:
    return x * 1e6


def deg_to_rad(x: float) -> float:
    return math.radians(x)


def rad_to_deg(x: float) -> float:
    return math.degrees(x)


def mpa_to_pa(x: float) -> float:
    return x * 1e6


def pa_to_mpa(x: float) -> float:
    return x / 1e6


def rpm_to_rad_per_s(x: float) -> float:
    return x * 2.0 * math.pi / 60.0


def rad_per_s_to_rpm(x: float) -> float:
    return x * 60.0 / (2.0 * math.pi)
