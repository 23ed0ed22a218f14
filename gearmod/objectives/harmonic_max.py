"""``harmonic-max``: the largest amplitude among harmonics 1..7 of the STE [µm].

A min-max reading of the harmonic objective: where ``harmonics`` averages the seven amplitudes,
this one is the worst single harmonic (the one most likely to excite a resonance). Computed
from the harmonics of the uniformly sampled STE ("uniform samples": "sampled" in every run).
"""

from __future__ import annotations

import numpy as np

from .harmonics import MIN_SAMPLES
from .registry import Objective, register


def harmonic_max_um(result) -> np.ndarray:
    """Largest of a batch result's ``ste_harmonics_m`` (n, 7) [m] per design, in µm."""
    return np.asarray(result.ste_harmonics_m, dtype=float).max(axis=1) * 1e6


HARMONIC_MAX = register(
    Objective(
        name="harmonic-max",
        key="harmonic_max_um",
        unit="um",
        description="largest amplitude of STE harmonics 1..7",
        needs=("ste_harmonics_m",),
        computed_from="uniform samples",
        compute=harmonic_max_um,
        min_samples=MIN_SAMPLES,
        min_samples_reason="harmonics 1..7",
        order=40,
    )
)
