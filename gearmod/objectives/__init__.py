"""Objectives over one mesh cycle: the Fourier tools and the objective registry.

- :mod:`.fourier`   PPTE of samples, harmonic amplitudes, Fourier expansions (FourierSeries);
- :mod:`.registry`  the design objectives (``ppte``, ``harmonics``, ``harmonics-k``, ...), one
  file of this package each: name, JSON key, unit, what each needs from the kernel's result and
  what it is computed from (uniform samples or refined extrema).
"""

from .fourier import FourierSeries, fourier_series, harmonic_amplitudes, peak_to_peak
from .registry import (
    COMBINATIONS,
    Objective,
    ObjectiveUnavailable,
    by_key,
    get,
    keys,
    names,
    objectives,
    problem_names,
    register,
    resolve,
)

__all__ = [
    "FourierSeries",
    "fourier_series",
    "harmonic_amplitudes",
    "peak_to_peak",
    "COMBINATIONS",
    "Objective",
    "ObjectiveUnavailable",
    "by_key",
    "get",
    "keys",
    "names",
    "objectives",
    "problem_names",
    "register",
    "resolve",
]
