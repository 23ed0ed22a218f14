"""Figures of gearmod (matplotlib, Agg backend): the meshing pair and the mesh cycle."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .errors import GearmodInputError


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _check_path(path) -> Path:
    p = Path(path)
    if p.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise GearmodInputError("--plot", f"{path}: use a .png, .pdf or .svg file name")
    if p.parent and not p.parent.exists():
        raise GearmodInputError("--plot", f"{p.parent} does not exist")
    return p


def _rot(pts: np.ndarray, ang: float, centre=(0.0, 0.0)) -> np.ndarray:
    c, s = math.cos(ang), math.sin(ang)
    return pts @ np.array([[c, s], [-s, c]]) + np.asarray(centre)


def plot_mesh(geo, path, *, position_m: float = 0.0) -> Path:
    """The meshing teeth at a mesh position with the contact landmarks on the line of action.

    World frame: pinion centre at the origin, gear centre at (a, 0); each gear is drawn from
    its generated outline, rotated so that its flank of slot 0 passes through the line of
    action at pinion roll distance ρ_SAP1 + position (contact.py's conventions).
    """
    p = _check_path(path)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 7))
    aw, L = geo.alpha_w, geo.loa_length_m
    rho1 = geo.rho_sap1 + position_m
    for g, centre, gam, colour in (
        (geo.pinion, (0.0, 0.0), aw - rho1 / geo.pinion.rb, "tab:blue"),
        (geo.gear_, (geo.a, 0.0), math.pi + aw - (L - rho1) / geo.gear_.rb, "tab:orange"),
    ):
        ang = gam - (math.pi / 2 - g.psi_base)
        out = _rot(g.gear_outline(n_fillet=20, n_involute=30, n_round=6), ang, centre)
        ax.fill(out[:, 0] * 1e3, out[:, 1] * 1e3, color=colour, alpha=0.2, lw=0)
        ax.plot(out[:, 0] * 1e3, out[:, 1] * 1e3, color=colour, lw=0.8)
        for rr, ls in ((g.rb, ":"), (g.ra, "-"), (g.rf, "--")):
            t = np.linspace(0, 2 * math.pi, 400)
            ax.plot((centre[0] + rr * np.cos(t)) * 1e3, (centre[1] + rr * np.sin(t)) * 1e3, ls, color=colour, lw=0.5)
    t1 = np.array([geo.pinion.rb * math.cos(aw), geo.pinion.rb * math.sin(aw)])
    uu = np.array([math.sin(aw), -math.cos(aw)])
    line = np.array([t1, t1 + L * uu]) * 1e3
    ax.plot(line[:, 0], line[:, 1], "k-", lw=0.8, label="line of action")
    marks = {"SAP": geo.rho_sap1, "EAP": geo.rho_tip1,
             "pitch": geo.rw1 * math.sin(aw)}
    if geo.contact_ratio < 2:
        marks["LPSTC"] = geo.rho_tip1 - geo.base_pitch_m
        marks["HPSTC"] = geo.rho_sap1 + geo.base_pitch_m
    for name, rho in marks.items():
        q = (t1 + rho * uu) * 1e3
        ax.plot(q[0], q[1], "ko", ms=4)
        ax.annotate(name, q, textcoords="offset points", xytext=(6, 4), fontsize=8)
    pitch = (t1 + marks["pitch"] * uu) * 1e3
    span = 1e3 * max(1.3 * geo.path_of_contact_m, 3.0 * geo.pinion.m)
    ax.set_xlim(pitch[0] - span, pitch[0] + span)
    ax.set_ylim(pitch[1] - span, pitch[1] + span)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(f"{geo.pair.name}: ε_α = {geo.contact_ratio:.3f}, α_w = {math.degrees(aw):.2f}°")
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(p, dpi=130)
    plt.close(fig)
    return p


def plot_analysis(doc: dict, path, *, n_harmonics: int = 7) -> Path:
    """STE, k(t) with its Fourier fit, and load sharing over one mesh cycle (analyze --plot)."""
    from .objectives import fourier_series

    p = _check_path(path)
    plt = _plt()
    pos = doc["positions"]
    x = np.array([q["position_mm"] for q in pos])
    ste = np.array([q["ste_um"] for q in pos])
    k = np.array([q["k_N_per_m"] for q in pos])
    fig, axs = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    axs[0].plot(x, ste, ".-" if len(x) <= 40 else "-", lw=1)
    axs[0].set_ylabel("STE along LOA [µm]")
    axs[0].set_title(f"{doc['case']} — {doc['design']}, T1 = {doc['torque_Nm']:.1f} N m, "
                     f"PPTE = {doc['ppte_um']:.3f} µm ({doc['evaluation']})")
    nh = min(n_harmonics, (len(k) - 1) // 2)
    fs = fourier_series(k, nh)
    xf = np.linspace(0, x[-1] + (x[1] - x[0]), 400)
    pb = x[-1] + (x[1] - x[0])
    axs[1].plot(x, k / 1e6, ".", ms=4, label="k = W/STE")
    axs[1].plot(xf, fs(2 * np.pi * xf / pb) / 1e6, "-", lw=1, label=f"Fourier fit, {nh} harmonics")
    axs[1].set_ylabel("mesh stiffness [N/µm]")
    axs[1].legend(fontsize=8)
    slots = sorted({pr["slot"] for q in pos for pr in q["pairs"]})
    for s in slots:
        share = [next((pr["share"] for pr in q["pairs"] if pr["slot"] == s), 0.0) for q in pos]
        axs[2].plot(x, share, lw=1, label=f"pair {s}")
    axs[2].set_ylabel("load share [-]")
    axs[2].set_xlabel("mesh position from SAP along the LOA [mm]")
    axs[2].legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig(p, dpi=130)
    plt.close(fig)
    return p


__all__ = ["plot_mesh", "plot_analysis"]
