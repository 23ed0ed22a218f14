"""``harmonics``: the mean amplitude of harmonics 1..7 of the STE [µm] (docs/theory.md#objectives, the default).

The harmonics are those of the uniformly sampled STE (the converged evaluation's 64-position
coarse grid, or the method's M samples): "uniform samples", i.e. "sampled" in every run.
"""

from __future__ import annotations

import numpy as np

from .registry import Objective, register

N_HARMONICS = 7  # harmonics 1..7 (docs/theory.md#objectives)
MIN_SAMPLES = 2 * N_HARMONICS + 1  # M samples resolve harmonics up to (M - 1) // 2


def harmonic_objective_um(result) -> np.ndarray:
    """Mean of a batch result's ``ste_harmonics_m`` (n, 7) [m] over the harmonics, in µm."""
    return np.asarray(result.ste_harmonics_m, dtype=float).mean(axis=1) * 1e6


HARMONICS = register(
    Objective(
        name="harmonics",
        key="harmonic_objective_um",
        unit="um",
        description="mean amplitude of STE harmonics 1..7",
        needs=("ste_harmonics_m",),
        computed_from="uniform samples",
        compute=harmonic_objective_um,
        min_samples=MIN_SAMPLES,
        min_samples_reason="harmonics 1..7",
        order=20,
    )
)
