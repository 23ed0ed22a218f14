"""``ppte``: the peak-to-peak static transmission error over one mesh cycle [µm] (docs/theory.md#objectives).

In the converged evaluation the kernel refines the STE extrema on its fine grid, so the value is
as converged as the run ("refined extrema"); at M samples it is the peak-to-peak of the samples.
"""

from __future__ import annotations

import numpy as np

from .registry import Objective, register


def ppte_um(result) -> np.ndarray:
    """PPTE [µm] of a batch result's ``ppte_m`` [m]."""
    return np.asarray(result.ppte_m, dtype=float) * 1e6


PPTE = register(
    Objective(
        name="ppte",
        key="ppte_um",
        unit="um",
        description="peak-to-peak STE over one mesh cycle",
        needs=("ppte_m",),
        computed_from="refined extrema",
        compute=ppte_um,
        order=10,
    )
)
