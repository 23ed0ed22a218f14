"""``harmonics-k``: the mean amplitude of harmonics 1..7 of the mesh stiffness k(t) [N/µm].

The paper's other reading of the harmonic objective; harmonics of the uniformly sampled k(t)
("uniform samples": "sampled" in every run).
"""

from __future__ import annotations

import numpy as np

from .harmonics import MIN_SAMPLES
from .registry import Objective, register


def k_harmonic_objective_N_per_um(result) -> np.ndarray:
    """Mean of a batch result's ``k_harmonics_N_per_m`` (n, 7) [N/m] over the harmonics, in N/µm."""
    return np.asarray(result.k_harmonics_N_per_m, dtype=float).mean(axis=1) / 1e6


HARMONICS_K = register(
    Objective(
        name="harmonics-k",
        key="k_harmonic_objective_N_per_um",
        unit="N_per_um",
        description="mean amplitude of mesh-stiffness harmonics 1..7",
        needs=("k_harmonics_N_per_m",),
        computed_from="uniform samples",
        compute=k_harmonic_objective_N_per_um,
        min_samples=MIN_SAMPLES,
        min_samples_reason="harmonics 1..7",
        order=30,
    )
)
