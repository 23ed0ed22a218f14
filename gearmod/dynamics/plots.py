"""Amplitude–frequency diagram of the dynamic model (docs/theory.md#dynamics; the method paper's last figure).

Semi-amplitude of x̄ = x/b against Ω = ω_m/ω_n (or pinion rpm) for upward (▲) and downward (▼)
sweeps, continuation branches (solid stable, dashed unstable, ✕ folds), vertical markers at the
superharmonic resonances Ω = 1/i, i = 1..N, and beside it the STE harmonic amplitudes [µm] of each
design as bars. Several designs share the plot, one colour each. Matplotlib with the Agg backend (no
display needed).
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..errors import GearmodInputError  # noqa: E402
from ..units import m_to_um  # noqa: E402
from .model import DynamicModel  # noqa: E402
from .orbits import ContinuationResult  # noqa: E402
from .sweep import SweepResult  # noqa: E402

X_AXES = ("Omega", "rpm")


def _segments(mask):
    """Index runs [i0, i1] where mask is constant, overlapping by one point so the line is continuous."""
    runs, start = [], 0
    for i in range(1, len(mask) + 1):
        if i == len(mask) or mask[i] != mask[start]:
            runs.append((start, min(i, len(mask) - 1), bool(mask[start])))
            start = i
    return runs


def amplitude_frequency_figure(
    models: Sequence[DynamicModel],
    sweeps: Sequence[Sequence[SweepResult]] = (),
    continuations: Sequence[ContinuationResult | None] = (),
    x_axis: str = "Omega",
    n_superharmonics: int | None = None,
    title: str = "",
):
    """Build the figure. ``sweeps[k]`` and ``continuations[k]`` belong to ``models[k]`` (either may be
    empty). N superharmonic markers default to the largest number of stiffness harmonics (≥ 1)."""
    if x_axis not in X_AXES:
        raise GearmodInputError("x_axis", f"must be one of {X_AXES}, got {x_axis!r}")
    models = list(models)
    if not models:
        raise GearmodInputError("models", "at least one design is needed")
    sweeps = list(sweeps) + [()] * (len(models) - len(sweeps))
    continuations = list(continuations) + [None] * (len(models) - len(continuations))
    ste = [np.asarray(m.inputs.ste_harmonics_m, dtype=float) for m in models]
    with_ste = any(s.size for s in ste)
    if with_ste:
        fig, (ax, axs) = plt.subplots(1, 2, figsize=(11, 5), gridspec_kw={"width_ratios": [3, 1]})
    else:
        fig, ax = plt.subplots(figsize=(8, 5))
        axs = None
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]

    def xv(model, om):
        om = np.asarray(om, dtype=float)
        return om if x_axis == "Omega" else model.rpm_from_omega(om)

    xmin, xmax = np.inf, -np.inf
    loss_labelled: set = set()
    for k, model in enumerate(models):
        c = colors[k % len(colors)]
        name = model.label
        for s in sweeps[k]:
            ok = np.array([p.success for p in s.points], dtype=bool)
            if not ok.any():
                continue
            x = xv(model, s.omega[ok])
            marker = "^" if s.direction == "up" else "v"
            ax.plot(x, s.semi_amplitude[ok], marker, color=c, ms=3.5, ls="none",
                    mfc="none" if s.direction == "down" else c, label=f"{name} sweep {s.direction}")
            loss = np.array([(p.contact_loss_fraction or 0) > 0 for p in s.points], dtype=bool) & ok
            if loss.any():  # contact loss (x/b outside the band of contact for part of the period)
                ax.plot(xv(model, s.omega[loss]), s.semi_amplitude[loss], "o", ms=7, mfc="none", mec="k", mew=0.6,
                        ls="none", label=None if "loss" in loss_labelled else "contact loss (ringed)")
                loss_labelled.add("loss")
            xmin, xmax = min(xmin, x.min()), max(xmax, x.max())
        res = continuations[k]
        if res is not None:
            labelled = set()
            for b in res.branches:
                ok = np.array([o.success for o in b.orbits], dtype=bool)
                if ok.sum() < 2:
                    continue
                x = xv(model, b.omega[ok])
                a = b.semi_amplitude[ok]
                st = b.stable[ok]
                for i0, i1, stable in _segments(st):
                    key = "stable" if stable else "unstable"
                    ax.plot(x[i0 : i1 + 1], a[i0 : i1 + 1], "-" if stable else "--", color=c, lw=1.3,
                            label=None if key in labelled else f"{name} {key} (continuation)")
                    labelled.add(key)
                for f in b.folds:
                    ax.plot(xv(model, f.omega), f.semi_amplitude, "x", color=c, ms=7, mew=1.5,
                            label=None if "fold" in labelled else f"{name} folds")
                    labelled.add("fold")
                xmin, xmax = min(xmin, x.min()), max(xmax, x.max())
    n_sup = n_superharmonics if n_superharmonics is not None else max(1, max(m.n_harmonics for m in models))
    ref = models[0]
    span = (xmax - xmin) if np.isfinite(xmin) and xmax > xmin else 1.0
    last_in_row: list[float] = []
    for i in range(1, n_sup + 1):
        xi = float(xv(ref, 1.0 / i))
        if not np.isfinite(xmin) or xmin <= xi <= xmax:
            ax.axvline(xi, color="0.6", lw=0.8, ls=":")
            # labels of close markers (1/7, 1/6, 1/5 ...) are stacked in rows instead of overlapping
            row = next((r for r, xl in enumerate(last_in_row) if abs(xi - xl) > 0.045 * span), len(last_in_row))
            if row == len(last_in_row):
                last_in_row.append(xi)
            last_in_row[row] = xi
            ax.annotate(f"1/{i}" if i > 1 else "1", (xi, 1.0), xycoords=("data", "axes fraction"),
                        xytext=(0, 1 + 9 * row), textcoords="offset points",
                        ha="center", va="bottom", fontsize=8, color="0.4")
    ax.set_xlabel("Ω = ω_m/ω_n [-]" if x_axis == "Omega" else f"pinion speed [rpm] (ω_n of {ref.label})")
    ax.set_ylabel("semi-amplitude of x/b [-]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    if title:
        fig.suptitle(f"{title}: amplitude–frequency diagram", x=0.01, ha="left", fontsize=10)
    if axs is not None:
        n = max(s.size for s in ste)
        width = 0.8 / len(models)
        for k, s in enumerate(ste):
            if s.size:
                axs.bar(np.arange(1, s.size + 1) + (k - (len(models) - 1) / 2) * width, m_to_um(s), width,
                        color=colors[k % len(colors)], label=models[k].label)
        axs.set_xticks(np.arange(1, n + 1))
        axs.set_xlabel("STE harmonic i")
        axs.set_ylabel("amplitude [µm]")
        axs.set_title("STE harmonics", fontsize=10)
        axs.legend(fontsize=7)
        axs.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    return fig


def plot_amplitude_frequency(path, models, sweeps=(), continuations=(), x_axis="Omega", n_superharmonics=None,
                             title="") -> str:
    """Write the amplitude–frequency diagram to ``path`` (format from the extension); returns the path."""
    fig = amplitude_frequency_figure(models, sweeps, continuations, x_axis, n_superharmonics, title)
    try:
        from pathlib import Path

        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=130)
    finally:
        plt.close(fig)
    return str(path)
