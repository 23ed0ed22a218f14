"""Objectives over one mesh cycle: PPTE, harmonic amplitudes, Fourier expansions.

Conventions (docs/theory.md#fourier-convention): a periodic signal y sampled at M equally spaced mesh
positions over one mesh cycle is expanded as

    y(θ) = c0 + Σ_{i=1..N} c_i cos(i θ − φ_i),      θ = mesh phase ∈ [0, 2π),

with one-sided amplitudes c_i = 2|X_i|/M and phases φ_i = arg X_i... taken so that the
expression above holds (X_i the DFT coefficient with the numpy sign convention). M samples
resolve harmonics up to ⌊(M−1)/2⌋.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import GearmodInputError


@dataclass(frozen=True)
class FourierSeries:
    """y(θ) = mean + Σ amplitudes[i-1]·cos(i θ − phases_rad[i-1]), θ the mesh phase [rad].

    The unit of ``mean`` and ``amplitudes`` is the unit of the expanded quantity
    (N/m for the mesh stiffness, m for the STE).
    """

    mean: float
    amplitudes: np.ndarray
    phases_rad: np.ndarray

    @property
    def n_harmonics(self) -> int:
        return int(len(self.amplitudes))

    def __call__(self, theta_rad):
        theta = np.asarray(theta_rad, dtype=float)
        out = np.full(theta.shape, self.mean, dtype=float)
        for i, (a, p) in enumerate(zip(self.amplitudes, self.phases_rad, strict=True), start=1):
            out = out + a * np.cos(i * theta - p)
        return out


def fourier_series(samples, n_harmonics: int, *, field: str = "samples") -> FourierSeries:
    """Fourier expansion of M equally spaced samples of one period (sample j at θ = 2πj/M).

    Refuses ``n_harmonics > ⌊(M−1)/2⌋`` (the harmonic is not resolved by M samples).
    """
    y = np.asarray(samples, dtype=float)
    m = y.shape[-1]
    if n_harmonics < 0:
        raise GearmodInputError(field, f"number of harmonics must be >= 0, got {n_harmonics}")
    if n_harmonics > (m - 1) // 2:
        raise GearmodInputError(
            field,
            f"{m} samples per mesh cycle resolve harmonics up to {(m - 1) // 2}, "
            f"{n_harmonics} were asked for",
        )
    x = np.fft.rfft(y)
    amps = 2.0 * np.abs(x[1 : n_harmonics + 1]) / m
    # X_i = (M/2) c_i exp(-j φ_i)  for y = c_i cos(iθ - φ_i)
    phases = -np.angle(x[1 : n_harmonics + 1])
    return FourierSeries(float(x[0].real / m), amps, phases)


def harmonic_amplitudes(samples, n_harmonics: int = 7) -> np.ndarray:
    """One-sided amplitudes |c_i|, i = 1..n, of periodic samples along the last axis."""
    y = np.asarray(samples, dtype=float)
    m = y.shape[-1]
    if n_harmonics > (m - 1) // 2:
        raise GearmodInputError(
            "samples",
            f"{m} samples per mesh cycle resolve harmonics up to {(m - 1) // 2}, "
            f"the harmonic objective needs {n_harmonics} (use at least {2 * n_harmonics + 1} samples)",
        )
    x = np.fft.rfft(y, axis=-1)
    return 2.0 * np.abs(x[..., 1 : n_harmonics + 1]) / m


def peak_to_peak(samples) -> np.ndarray:
    """Peak-to-peak value along the last axis (PPTE when applied to the STE)."""
    y = np.asarray(samples, dtype=float)
    return y.max(axis=-1) - y.min(axis=-1)
