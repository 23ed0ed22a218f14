"""NumPy twin of the compiled contact engine (cython_ext/lsa_kernel.pyx).

The same algorithm, written in NumPy: it is the test oracle of the kernel (parity to 1e-9
relative) and the baseline of the speed benchmark. It is never used as a silent fallback.
See :mod:`gearmod.contact` (springs) and :mod:`gearmod.compliance.fe` (coupled) for the model.

The same split as the kernel:

- ONE driver (:func:`evaluate_batch`): coarse scan warm-started position by position,
  statistics, golden-section refinement with its evaluation cache (converged mode),
  harmonics (on request, default on), the coarse STE samples (on request). Vectorised over
  designs: every design of the batch advances in lockstep (the brackets shrink alike).
- per-position solvers behind one block interface (:func:`solve_block`: B designs, design b
  at mesh position idx[b], warm-start loads (B, J, Su)):
  ``"springs"`` (:func:`solve_springs`, vectorised over the block) local slice springs in
  series with the shared body term; ``"coupled"`` (:func:`solve_coupled`, one design at a
  time) the full influence-matrix complementarity problem (:func:`lcp_solve`).

The kernel's choices (one rule for both solvers, see its docstring) hold here: the golden
cache, the Hertz stop rule :func:`_hertz_done` (with the predictive stop), a load ``<=``
FLOOR W/S is at the floor, ``slice_weight`` is required, every iteration cap sets its status
bit (gearmod.status).
"""

from __future__ import annotations

import math

import numpy as np

from .design_batch import gear_column
from .status import STATUS_HERTZ, STATUS_LCP, STATUS_NONFINITE, STATUS_PL_MAXIT, STATUS_WINDOW

HERTZ_TOL = 1e-13  # Newton stops when max |ΔF| <= HERTZ_TOL * W
HERTZ_MAXIT = 40
HERTZ_QUAD = 1e-6  # predictive stop once the load changes are below this x W
HERTZ_PRED = 1e-2  # ... and the predicted next change Δ³/Δ_prev² is below this x HERTZ_TOL x W
FLOOR = 1e-9  # F floor in the log term, relative to W / S
GOLD = 0.6180339887498949
BIG_HALF = 0.5  # slots with gap0 >= 0.5 m are outside the window
PL_MAXIT = 200  # piecewise-linear Newton cap (STATUS_PL_MAXIT)
LCP_MAXIT = 200  # active-set pivoting cap (STATUS_LCP)
GAP_TOL = 1e-12  # relative to |δ|: a gap above −GAP_TOL |δ| counts as open
SOLVERS = ("springs", "coupled")

# design-row columns (gearmod.design_batch layout), per gear
_TS, _TA, _RS, _RM, _RE, _CB = (gear_column(0, f) for f in ("tip_start_roll_rad", "tip_mag_m", "root_start_roll_rad",
                                                               "root_mag_m", "root_end_roll_rad", "crowning_m"))
_EIM, _EIL, _EIIM, _EIIL, _HS = (gear_column(0, f) for f in ("end_I_mag_m", "end_I_len_m", "end_II_mag_m",
                                                                "end_II_len_m", "helix_slope_m"))
_G2 = gear_column(1, "tip_start_roll_rad")  # offset of the gear's fields


def _solver_of(mesh, solver=None) -> str:
    if solver is None:
        solver = "coupled" if getattr(mesh, "C", None) is not None else "springs"
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    if solver == "coupled" and getattr(mesh, "C", None) is None:
        raise ValueError("the coupled solver needs mesh data with a coupling matrix C (compliance.fe.FEMeshData)")
    return solver


def _hertz_done(it, diff, dprev, W):
    """The Hertz Newton's stop rule (the kernel's _hertz_done; arrays or scalars)."""
    conv = (it > 0) & (diff <= HERTZ_TOL * W)
    with np.errstate(invalid="ignore"):
        pred = ((it > 1) & (diff < dprev) & (diff <= HERTZ_QUAD * W)
                & (diff * diff * diff <= HERTZ_PRED * HERTZ_TOL * W * dprev * dprev))
    return conv | pred


def _relief(eps, ts, ta, tip, rs, rm, re, tk, rk):
    """Tip + root relief [m] at roll angles eps (n, ...) for per-design parameters (n, 1...)."""
    tl = tip - ts
    with np.errstate(divide="ignore", invalid="ignore"):
        ut = np.clip((eps - ts) / np.where(tl > 0, tl, 1.0), 0.0, 1.0)
        rl = rs - re
        ur = np.clip((rs - eps) / np.where(rl > 0, rl, 1.0), 0.0, 1.0)
    out = np.where(tl > 0, ta * ut**tk, 0.0) + np.where(rl > 0, rm * ur**rk, 0.0)
    return out


def _solved_slices(mesh):
    """Solved slices: (positions, weights, full_to_solved) — weight > 0 (MeshData.slice_weight).

    ``full_to_solved`` (S,) maps every slice to the solved one it copies (a weight-0 slice
    s is the mirror of slice S−1−s, see gearmod.contact._slice_weights).
    """
    w = np.asarray(mesh.slice_weight, dtype=float)
    S = w.shape[0]
    sel = np.flatnonzero(w > 0.0)
    pos = np.full(S, -1, dtype=np.int64)
    pos[sel] = np.arange(sel.shape[0])
    full = np.array([pos[s] if w[s] > 0.0 else pos[S - 1 - s] for s in range(S)], dtype=np.int64)
    return np.asarray(mesh.crown_z_m, dtype=float)[sel], w[sel], full


def _phased(mesh) -> bool:
    return bool(getattr(mesh, "phased", False))


def _slice_sel(mesh, solved):
    """Indices of the slices carried: the solved ones (weight > 0) or all."""
    w = np.asarray(mesh.slice_weight, dtype=float)
    return np.flatnonzero(w > 0.0) if solved else np.arange(w.shape[0])


def _at(mesh, name, idx, sel):
    """Mesh array ``name`` at positions idx (n,): (n, J, len(sel)) for a phased mesh (per slice),
    (n, J, 1) otherwise (every slice alike)."""
    a = getattr(mesh, name)[idx]
    return a[:, :, sel] if _phased(mesh) else a[:, :, None]


def _lead_gear(z, P, b, kind, h):
    """Lead removal (n, Su) of one gear at its own face positions z (Su,) (gearmod.modifications.lead_removal)."""
    zz = z[None, :]
    out = P[:, _CB: _CB + 1] * (2.0 * zz / b) ** 2
    for mag, ln, pos in ((_EIM, _EIL, zz + 0.5 * b), (_EIIM, _EIIL, 0.5 * b - zz)):
        m_, l_ = P[:, mag: mag + 1], P[:, ln: ln + 1]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # denormal l_: -inf, clipped to 0
            uu = np.clip((l_ - pos) / np.where(l_ > 0, l_, 1.0), 0.0, 1.0)
        out = out + np.where((l_ > 0) & (m_ != 0), m_ * uu**kind, 0.0)
    hs = P[:, _HS: _HS + 1]
    return out + np.where(hs != 0, hs * h * zz / b + 0.5 * np.abs(hs), 0.0)


def lead_separation(mesh, rows, kinds, kargs, solved=False):
    """(n, S or Su) lead separation per slice: both gears' lead modifications, each on its own face
    (MeshData.face_pos_m; the contact-width positions when absent), plus MeshData.lead_gap_m."""
    b1, b2 = kargs[2], kargs[3]
    sel = _slice_sel(mesh, solved)
    z = np.asarray(mesh.crown_z_m, dtype=float)
    fp = getattr(mesh, "face_pos_m", None)
    fp = np.vstack([z, z]) if fp is None else np.asarray(fp, dtype=float)
    h = float(mesh.hand_sign)
    lg = getattr(mesh, "lead_gap_m", None)
    lg = np.zeros(z.shape[0]) if lg is None else np.asarray(lg, dtype=float)
    P1, P2 = rows[:, :_G2], rows[:, _G2:]
    k = np.asarray(kinds)
    out = (_lead_gear(fp[0, sel], P1, b1, int(k[4]), h) + _lead_gear(fp[1, sel], P2, b2, int(k[5]), -h)
           + lg[sel][None, :])
    lf = getattr(mesh, "lead_frame_m", None)
    return out if lf is None else out - lead_min(lf, rows, kinds, kargs, h)[:, None]


def lead_min(lf, rows, kinds, kargs, h):
    """(n,) the minimum over the common face of both gears' lead removal plus the lead gap line (the kernel's
    _lead_min, step for step): ``lf`` MeshData.lead_frame_m (z_lo, z_hi, off1, off2, slope, intercept)."""
    lo, hi, o1, o2, a_, c_ = (float(v) for v in lf)
    b1, b2 = float(kargs[2]), float(kargs[3])
    k = np.asarray(kinds)
    out = np.empty(rows.shape[0])
    for i, r in enumerate(np.asarray(rows, dtype=float)):
        P1, P2 = r[None, :_G2], r[None, _G2:]

        def at(z, P1=P1, P2=P2):
            zz = np.array([z])
            return float((_lead_gear(zz - o1, P1, b1, int(k[4]), h) + _lead_gear(zz - o2, P2, b2, int(k[5]), -h))[0, 0]
                         + (a_ * z + c_))

        br = []
        for P, o, b in ((P1[0], o1, b1), (P2[0], o2, b2)):
            if P[_EIL] > 0.0 and P[_EIM] != 0.0:
                br.append(o - 0.5 * b + P[_EIL])
            if P[_EIIL] > 0.0 and P[_EIIM] != 0.0:
                br.append(o + 0.5 * b - P[_EIIL])
        pts = [lo, *sorted(v for v in br if lo < v < hi), hi]
        best = math.inf
        La = at(lo)
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            Lb = at(b)
            cand = La if La < Lb else Lb
            if b > a:
                Lm = at(0.5 * (a + b))
                A = 0.5 * (La + Lb) - Lm
                B = 0.5 * (Lb - La)
                if A > 0.0:
                    u = -B / (2.0 * A)
                    if -1.0 < u < 1.0 and Lm - B * B / (4.0 * A) < cand:
                        cand = Lm - B * B / (4.0 * A)
            best = min(best, cand)
            La = Lb
        out[i] = best
    return out


def _separations(mesh, idx, rows, kinds, kargs, solved=False):
    """Separations e (n, J, S) at mesh positions idx (n,) for designs rows (n, 22).

    With ``solved`` only the solved slices (weight > 0): (e (n, J, Su), valid, weights).
    A phased mesh (helical) has gaps and roll angles per slice.
    """
    tip1, tip2, b1, b2 = kargs
    sel = _slice_sel(mesh, solved)
    gap0 = _at(mesh, "gap0", idx, sel)  # (n, J, Su or 1)
    r1 = _at(mesh, "roll1", idx, sel)
    r2 = _at(mesh, "roll2", idx, sel)
    P = [rows[:, g * _G2: g * _G2 + _G2, None, None] for g in range(2)]
    rel1 = _relief(r1, P[0][:, _TS], P[0][:, _TA], tip1, P[0][:, _RS], P[0][:, _RM], P[0][:, _RE],
                   kinds[0], kinds[1])
    rel2 = _relief(r2, P[1][:, _TS], P[1][:, _TA], tip2, P[1][:, _RS], P[1][:, _RM], P[1][:, _RE],
                   kinds[2], kinds[3])
    lead = lead_separation(mesh, rows, kinds, kargs, solved)
    e = (gap0 + rel1 + rel2) + lead[:, None, :]
    valid = np.broadcast_to(gap0 < BIG_HALF, e.shape)
    if solved:
        return e, valid, np.asarray(mesh.slice_weight, dtype=float)[sel]
    return e, valid


# --------------------------------------------------------------------------- solver (a): springs
def _pl_solve(e, lam, wil, valid, W, d0=None, maxit=PL_MAXIT):
    """Root of Σ w max(0, d − e)/λ = W per design: Newton on the convex piecewise-linear sum.

    ``wil`` = w/λ (w the slice weight). Cold start (d0 None) at the first-touching spring
    carrying W alone; a warm start may lie on either side of the root (see the kernel's
    _pl_solve). Stops when the step does not decrease, or (as the kernel) when no separation
    lies between an iterate and its Newton step (the next pass would return the same value).
    Returns (d, capped): ``capped`` the designs that ran out of ``maxit`` passes.
    """
    n = e.shape[0]
    ef = np.where(valid, e, np.inf).reshape(n, -1)
    lf = lam.reshape(n, -1)
    wf = wil.reshape(n, -1)
    rr = np.arange(n)
    i0 = np.argmin(ef, axis=1)
    cold = ef[rr, i0] + W * lf[rr, i0]
    d = cold.copy() if d0 is None else d0.copy()
    done = np.zeros(n, dtype=bool)
    for it in range(maxit):
        act = ef < d[:, None]
        s1 = np.where(act, wf, 0.0).sum(axis=1)
        s2 = np.where(act, ef * wf, 0.0).sum(axis=1)
        elo = np.where(act, ef, -np.inf).max(axis=1)  # largest active separation
        ehi = np.where(act, np.inf, ef).min(axis=1)  # smallest inactive separation
        restart = (s1 == 0.0) & ~done
        with np.errstate(divide="ignore", invalid="ignore"):
            dn = (W + s2) / s1
        stop = (((dn >= d) & (it > 0)) | ((elo < dn) & (ehi >= dn))) & ~done & ~restart
        d = np.where(done, d, np.where(restart, cold, dn))
        done |= stop
        if done.all():
            break
    return d, ~done


def solve_springs(mesh, idx, rows, kinds, kargs, W, Fw=None, detail=True, pl_maxit=PL_MAXIT, hertz_maxit=HERTZ_MAXIT):
    """Equilibrium at positions idx (n,) for n designs, local springs (the kernel's _solve_springs).

    Hertz by Newton: each spring law F(λ0 − κ ln F) = d − e is linearised at the current
    load F_n: tangent compliance λ0 − κ(ln F_n + 1), separation shifted by κ F_n; stop rule
    :func:`_hertz_done` per design. ``Fw`` (n, J, Su) or (n, J, S): warm-start loads (the
    previous position's), else W/S for every spring. Only the solved slices (weight > 0) are
    carried; each counts ``weight`` times in the sums (load balance, slot loads, tangent
    stiffness). Returns a dict of (n, ...) arrays; ``F`` (n, J, S) the loads of every slice,
    ``F_solved`` (n, J, Su) those of the solved slices; ``F_warm`` (n, J, Su) the warm start of
    the design's next solve in a batch (:func:`evaluate_batch`, :func:`_golden`): spur, with Hertz,
    each design's last linearisation point (the kernel's Fold at its Newton's exit, whose
    logarithms its lockstep solver keeps for the next position), else ``F_solved``;
    ``F`` and ``ktan`` only with ``detail``.
    """
    e, valid, wts = _separations(mesh, idx, rows, kinds, kargs, solved=True)
    n, J, Su = e.shape
    S = mesh.crown_z_m.shape[0]
    if Fw is not None and Fw.shape[2] != Su:
        Fw = Fw[:, :, np.flatnonzero(np.asarray(mesh.slice_weight) > 0.0)]
    sel = _slice_sel(mesh, True)
    lam0 = np.broadcast_to(_at(mesh, "lam0", idx, sel), e.shape)
    kappa = mesh.kappa
    floor = FLOOR * W / S
    status = np.zeros(n, dtype=np.int64)
    if kappa == 0.0:
        lam, es = lam0, e
    else:
        f0 = np.full(e.shape, W / S) if Fw is None else np.maximum(Fw, floor)
        f0 = np.maximum(f0, floor)
        lam = lam0 - kappa * (np.log(f0) + 1.0)
        es = e + kappa * f0
    ilam = 1.0 / lam
    wil = wts * ilam
    F_old = None
    d = None
    F = np.zeros(e.shape)
    F_warm = np.zeros(e.shape)  # each design's last linearisation point
    active = np.ones(n, dtype=bool)  # designs still iterating
    dprev = np.full(n, np.inf)
    for it in range(hertz_maxit):
        dn, capped = _pl_solve(es, lam, wil, valid, W, d, pl_maxit)
        status[active & capped] |= STATUS_PL_MAXIT
        Fn = np.where(valid & (es < dn[:, None, None]), (dn[:, None, None] - es) * ilam, 0.0)
        d = dn if d is None else np.where(active, dn, d)
        F = np.where(active[:, None, None], Fn, F)
        if kappa == 0.0:
            break
        if F_old is not None:
            diff = np.abs(F - F_old).reshape(n, -1).max(axis=1)
            stop = _hertz_done(it, diff, dprev, W)
            dprev = np.where(active, diff, dprev)
            F_warm = np.where((active & stop)[:, None, None], F_old, F_warm)
            active &= ~stop
            if not active.any():
                break
        F_old = F.copy()
        f0 = np.maximum(F, floor)
        lam = np.where(active[:, None, None], lam0 - kappa * (np.log(f0) + 1.0), lam)
        es = np.where(active[:, None, None], e + kappa * f0, es)
        ilam = 1.0 / lam
        wil = wts * ilam
    else:
        status[active] |= STATUS_HERTZ
        F_warm = np.where(active[:, None, None], F, F_warm)  # last linearised at their final loads
    if kappa == 0.0 or _phased(mesh):
        F_warm = F
    cw = mesh.windup_m_per_N
    ste = d + cw * W
    act = F > 0.0
    out = {}
    if detail:
        with np.errstate(divide="ignore"):
            lam_t = lam0 - kappa * (np.log(np.where(act, F, 1.0)) + 1.0) if kappa else lam0
        s1 = np.where(act, wts / lam_t, 0.0).reshape(n, -1).sum(axis=1)
        out["ktan"] = 1.0 / (cw + 1.0 / s1)
    loads = (F * wts).sum(axis=2)
    pmax = (_at(mesh, "pfac", idx, sel) * np.sqrt(F)).reshape(n, -1).max(axis=1)
    if _phased(mesh):
        ext = np.where(_at(mesh, "kind", idx, sel) != 0, F * wts, 0.0).reshape(n, -1).sum(axis=1) / W
    else:
        ext = np.where(mesh.kind[idx] != 0, loads, 0.0).sum(axis=1) / W
    status |= np.where(d > mesh.window_edge_gap_m, STATUS_WINDOW, 0)
    status |= np.where(np.isfinite(ste), 0, STATUS_NONFINITE)
    if detail:
        out["F"] = F if Su == S else F[:, :, _solved_slices(mesh)[2]]
    out.update({"ste": ste, "loads": loads, "pmax": pmax, "ext": ext, "status": status, "F_solved": F,
                "F_warm": F_warm})
    return out


solve_positions = solve_springs  # former name (tests/unit/test_contact.py)


# --------------------------------------------------------------------------- solver (b): coupled
def _block_solve(Ms, rhs1, rhs2):
    """Solve Ms x = rhs for two right-hand sides (Gaussian elimination, partial pivoting)."""
    n = Ms.shape[0]
    A = Ms.copy()
    b = np.column_stack([rhs1, rhs2]).astype(float)
    for c in range(n):
        p = c + int(np.argmax(np.abs(A[c:, c])))
        if p != c:
            A[[c, p]] = A[[p, c]]
            b[[c, p]] = b[[p, c]]
        for r in range(c + 1, n):
            f = A[r, c] / A[c, c]
            A[r, c:] -= f * A[c, c:]
            b[r] -= f * b[c]
    x = np.zeros_like(b)
    for r in range(n - 1, -1, -1):
        x[r] = (b[r] - A[r, r + 1:] @ x[r + 1:]) / A[r, r]
    return x[:, 0], x[:, 1]


def lcp_solve(es, lam, Cs, w, W, F0):
    """Primal active-set solve of the coupled LCP at one position.

    Model: springs i = (slot j, face slice s) with separations e, the slot compliance matrix
    per slice C[k]/L_s off the diagonal and the Hertz-linearised λ_t on it. The LCP

        gap = e + M F − δ ≥ 0,   F ≥ 0,   Fᵀ gap = 0,   Σ_s w_s Σ_j F_js = W

    (M block-diagonal over slices, w_s the slice multiplicities) is, with M symmetric
    positive definite, the KKT system of the strictly convex QP min Σ_s w_s (½ F_sᵀ M_s F_s
    + e_sᵀ F_s) s.t. F ≥ 0, Σ w F = W (δ its multiplier), solved exactly by a primal
    active-set method (Lawson–Hanson pivoting, one index in or out per step): for a free set
    A, per slice F_s = δ M_s⁻¹1 − M_s⁻¹ e_s and δ = (W + Σ w 1ᵀM⁻¹e)/(Σ w 1ᵀM⁻¹1).

    es (nv, Su) shifted separations, lam (nv, Su) diagonal compliances, Cs (nv, nv)
    off-diagonal slot coupling per slice (zero diagonal), w (Su,) slice weights, F0
    (nv, Su) feasible start (F ≥ 0, Σ w F = W) or None (cold: the first-touching spring
    carries W). Returns (F, δ, iterations, converged).
    """
    nv, Su = es.shape
    if F0 is None:
        i0 = int(np.argmin(es.T.reshape(-1)))  # slice-major flat index, first minimum
        s0, j0 = divmod(i0, nv)
        F = np.zeros((nv, Su))
        F[j0, s0] = W / w[s0]
    else:
        F = F0.copy()
    A = F > 0.0
    d = 0.0
    for it in range(LCP_MAXIT):
        # equality-constrained solve on the free set
        Fs = np.zeros((nv, Su))
        a_list, b_list = [], []
        sa = np.float64(0.0)  # an empty free set (non-finite loads) divides as the kernel: inf/NaN, flagged
        sb = np.float64(0.0)
        for s in range(Su):
            idx = np.flatnonzero(A[:, s])
            if idx.size == 0:
                a_list.append(None)
                b_list.append(None)
                continue
            Ms = Cs[np.ix_(idx, idx)].copy()
            Ms[np.arange(idx.size), np.arange(idx.size)] = lam[idx, s]
            a, b = _block_solve(Ms, np.ones(idx.size), es[idx, s])
            a_list.append(a)
            b_list.append(b)
            sa += w[s] * a.sum()
            sb += w[s] * b.sum()
        with np.errstate(divide="ignore", invalid="ignore"):
            d = (W + sb) / sa
        for s in range(Su):
            if a_list[s] is not None:
                idx = np.flatnonzero(A[:, s])
                Fs[idx, s] = d * a_list[s] - b_list[s]
        neg = A & (Fs < 0.0)
        if not neg.any():
            F = Fs
            # gaps of the fixed springs
            gmin = 0.0
            jm, sm = -1, -1
            tol = -GAP_TOL * abs(d)
            for s in range(Su):
                for j in range(nv):
                    if A[j, s]:
                        continue
                    g = es[j, s] + Cs[j] @ F[:, s] - d
                    if g < tol and g < gmin:
                        gmin, jm, sm = g, j, s
            if jm < 0:
                return F, d, it + 1, True
            A[jm, sm] = True
            continue
        # step towards Fs until the first free load reaches zero; drop it
        alpha = 1.0
        jm, sm = -1, -1
        for s in range(Su):
            for j in range(nv):
                if neg[j, s]:
                    t = F[j, s] / (F[j, s] - Fs[j, s])
                    if t < alpha:
                        alpha, jm, sm = t, j, s
        F = np.where(A, F + alpha * (Fs - F), 0.0)
        if jm < 0:  # cannot happen (some Fs < 0 ≤ F); guard
            jm, sm = np.argwhere(neg)[0]
        F[jm, sm] = 0.0
        A[jm, sm] = False
        F[~A] = 0.0
    return F, d, LCP_MAXIT, False


def _hertz_lcp(e, es, lam, lam0b, Cs, w, W, Fst, kappa, floor_, hertz_maxit=HERTZ_MAXIT):
    """The load-dependent Hertz iteration around the complementarity solve (both coupled solves:
    per-slice blocks and the full flank-grid matrix; kernel: _solve_coupled).

    Each pass solves the LCP with the compliance linearised at the current loads (``lam``, shifted
    separations ``es``), then relinearises at the new loads (λ0 − κ(ln F + 1), e + κF, loads floored
    at ``floor_``); stop rule ``_hertz_done``. Returns (F, d, status) with STATUS_LCP / STATUS_HERTZ.
    """
    status = 0
    converged = False
    Fold = None
    d = 0.0
    dprev = math.inf
    for it in range(hertz_maxit):
        F, d, _, ok = lcp_solve(es, lam, Cs, w, W, Fst)
        if not ok:
            status |= STATUS_LCP
        Fst = F
        diff = float(np.abs(F - Fold).max()) if it > 0 and F.size else 0.0
        if kappa == 0.0 or _hertz_done(it, diff, dprev, W):
            converged = True
            break
        dprev = diff
        Fold = F.copy()
        f0 = np.maximum(F, floor_)
        lam = lam0b - kappa * (np.log(f0) + 1.0)
        es = e + kappa * f0
    if not converged:
        status |= STATUS_HERTZ
    return F, d, status


def _solve_coupled_one(mesh, k, row, kinds, kargs, W, Fw, detail=True, hertz_maxit=HERTZ_MAXIT):
    """Equilibrium of one design at position k (the kernel's _solve_coupled).

    ``Fw`` (J, Su) warm-start loads of the solved slices or None (cold). Returns (ste, ktan,
    pmax, ext, status, loads (J,), F_solved (J, Su), F (nv, Su), δ, valid slots).
    """
    if getattr(mesh, "C_full", None) is not None:
        return _solve_full_one(mesh, k, row, kinds, kargs, W, Fw, detail, hertz_maxit)
    J = mesh.gap0.shape[1]
    S = mesh.crown_z_m.shape[0]
    zs, w, _ = _solved_slices(mesh)
    Su = w.shape[0]
    kappa = mesh.kappa
    cw = mesh.windup_m_per_N
    floor_ = FLOOR * W / S
    Fref = W / S
    warm = Fw is not None
    vs = np.flatnonzero(mesh.gap0[k] < BIG_HALF)
    nv = vs.size
    e3, _ = _separations(mesh, np.array([k]), np.asarray(row, dtype=float)[None, :], kinds, kargs)
    e = e3[0][np.ix_(vs, np.flatnonzero(np.asarray(mesh.slice_weight) > 0.0))]
    lam0 = mesh.lam0[k, vs]
    Cs = mesh.C[k][np.ix_(vs, vs)] / mesh.slice_width_m
    np.fill_diagonal(Cs, 0.0)
    lam0b = np.repeat(lam0[:, None], Su, axis=1)
    if kappa == 0.0:
        lam, es = lam0b.copy(), e.copy()
    else:
        f0 = np.maximum(Fw[vs] if warm else np.full((nv, Su), Fref), floor_)
        lam = lam0b - kappa * (np.log(f0) + 1.0)
        es = e + kappa * f0
    # feasible warm start of the active set: the previous loads rescaled to W
    Fst = None
    if warm:
        F0 = np.maximum(Fw[vs], 0.0)
        tot = float((F0 * w[None, :]).sum())
        if tot > 0.0:
            Fst = F0 * (W / tot)
    F, d, status = _hertz_lcp(e, es, lam, lam0b, Cs, w, W, Fst, kappa, floor_, hertz_maxit)
    loads = np.zeros(J)
    s1 = 0.0
    pm = 0.0
    for b in range(Su):
        act = np.flatnonzero(F[:, b] > 0.0)
        if detail and act.size:
            Mt = Cs[np.ix_(act, act)].copy()
            lt = lam0[act] - (kappa * (np.log(F[act, b]) + 1.0) if kappa != 0.0 else 0.0)
            Mt[np.arange(act.size), np.arange(act.size)] = lt
            a, _ = _block_solve(Mt, np.ones(act.size), np.zeros(act.size))
            s1 += w[b] * a.sum()
        for a_, j in enumerate(vs):
            f = F[a_, b]
            if f > 0.0:
                loads[j] += w[b] * f
                p = mesh.pfac[k, j] * math.sqrt(f)
                if p > pm:
                    pm = p
    Fsol = np.zeros((J, Su))
    Fsol[vs] = F
    ex = float(sum(loads[j] for j in vs if mesh.kind[k, j] != 0))
    ste = d + cw * W
    ktan = (1.0 / (cw + 1.0 / s1) if s1 > 0 else float("nan")) if detail else float("nan")
    if d > mesh.window_edge_gap_m:
        status |= STATUS_WINDOW
    if not math.isfinite(ste):
        status |= STATUS_NONFINITE
    return ste, ktan, pm, ex / W, status, loads, Fsol, F, d, vs


def _solve_full_one(mesh, k, row, kinds, kargs, W, Fw, detail=True, hertz_maxit=HERTZ_MAXIT):
    """:func:`_solve_coupled_one` for mesh data with a full spring matrix ``C_full`` (M, J·S, J·S)
    [m/N], flat index j·S + s, Hertz constant part on its diagonal (gearmod.compliance.fe3d_pair):
    the springs (slot, slice) flattened into one slice of :func:`lcp_solve`, so the face and
    neighbour-tooth coupling enter one complementarity problem. Every slice is solved (weights 1).
    The kernel's SOLVER_FULL (cython_ext/_full_solver.pxi) is this step for step. Phased
    (helical) mesh data: a slot is solved when any of its slices is in the window (its other slices
    keep their BIG_GAP_M separations and stay unloaded); pressure and extended load per slice."""
    J = mesh.gap0.shape[1]
    S = mesh.crown_z_m.shape[0]
    if not (np.asarray(mesh.slice_weight) == 1.0).all():
        raise ValueError("full-matrix mesh data solve every slice (slice weights 1)")
    kappa = mesh.kappa
    floor_ = FLOOR * W / S
    ph = _phased(mesh)
    vs = np.flatnonzero((mesh.gap0[k] < BIG_HALF).any(axis=1) if ph else mesh.gap0[k] < BIG_HALF)
    nv = vs.size
    fl = (vs[:, None] * S + np.arange(S)[None, :]).reshape(-1)
    e3, _ = _separations(mesh, np.array([k]), np.asarray(row, dtype=float)[None, :], kinds, kargs)
    e = e3[0][vs].reshape(-1, 1)
    Ck = mesh.C_full[k][np.ix_(fl, fl)]
    lam0 = np.diag(Ck).copy()
    Cs = Ck.copy()
    np.fill_diagonal(Cs, 0.0)
    w = np.ones(1)
    warm = Fw is not None
    if kappa == 0.0:
        lam, es = lam0[:, None].copy(), e.copy()
    else:
        f0 = np.maximum(Fw[vs].reshape(-1, 1) if warm else np.full((nv * S, 1), W / S), floor_)
        lam = lam0[:, None] - kappa * (np.log(f0) + 1.0)
        es = e + kappa * f0
    Fst = None
    if warm:
        F0 = np.maximum(Fw[vs].reshape(-1, 1), 0.0)
        tot = float(F0.sum())
        if tot > 0.0:
            Fst = F0 * (W / tot)
    F, d, status = _hertz_lcp(e, es, lam, lam0[:, None], Cs, w, W, Fst, kappa, floor_, hertz_maxit)
    Ff = F[:, 0]
    s1 = float("nan")
    act = np.flatnonzero(Ff > 0.0)
    if detail and act.size:
        Mt = Cs[np.ix_(act, act)].copy()
        lt = lam0[act] - (kappa * (np.log(Ff[act]) + 1.0) if kappa != 0.0 else 0.0)
        Mt[np.arange(act.size), np.arange(act.size)] = lt
        a, _ = _block_solve(Mt, np.ones(act.size), np.zeros(act.size))
        s1 = float(a.sum())
    Fm = Ff.reshape(nv, S)
    loads = np.zeros(J)
    loads[vs] = Fm.sum(axis=1)
    pm = 0.0
    for a_, j in enumerate(vs):
        for b in range(S):
            if Fm[a_, b] > 0.0:
                pm = max(pm, (mesh.pfac[k, j, b] if ph else mesh.pfac[k, j]) * math.sqrt(Fm[a_, b]))
    Fsol = np.zeros((J, S))
    Fsol[vs] = Fm
    if ph:
        ex = float(Fm[mesh.kind[k, vs] != 0].sum())
    else:
        ex = float(sum(loads[j] for j in vs if mesh.kind[k, j] != 0))
    ste = d + mesh.windup_m_per_N * W
    ktan = (1.0 / (mesh.windup_m_per_N + 1.0 / s1) if s1 > 0 else float("nan")) if detail else float("nan")
    if d > mesh.window_edge_gap_m:
        status |= STATUS_WINDOW
    if not math.isfinite(ste):
        status |= STATUS_NONFINITE
    return ste, ktan, pm, ex / W, status, loads, Fsol, Fm, d, vs


def solve_coupled(mesh, idx, rows, kinds, kargs, W, Fw=None, detail=True, hertz_maxit=HERTZ_MAXIT):
    """Equilibrium at positions idx (n,) for n designs with the full influence matrix (same
    dict as :func:`solve_springs`; ``F`` the loads of every slice only with ``detail``)."""
    if _phased(mesh) and getattr(mesh, "C_full", None) is None:
        raise ValueError("the coupled (FE) solver has no phased (helical) mesh data: use the springs solver")
    n = rows.shape[0]
    J = mesh.gap0.shape[1]
    _, _, full = _solved_slices(mesh)
    Su = int(full.max()) + 1
    out = {"ste": np.empty(n), "ktan": np.empty(n), "pmax": np.empty(n), "ext": np.empty(n),
           "status": np.zeros(n, dtype=np.int64), "loads": np.zeros((n, J)), "F_solved": np.zeros((n, J, Su))}
    for r in range(n):
        ste, kt, pm, ex, st, ld, Fs, *_ = _solve_coupled_one(mesh, int(idx[r]), rows[r], kinds, kargs, W,
                                                            None if Fw is None else Fw[r], detail, hertz_maxit)
        out["ste"][r], out["ktan"][r], out["pmax"][r], out["ext"][r], out["status"][r] = ste, kt, pm, ex, st
        out["loads"][r], out["F_solved"][r] = ld, Fs
    out["F_warm"] = out["F_solved"]
    if detail:
        out["F"] = out["F_solved"][:, :, full]
    else:
        del out["ktan"]
    return out


def solve_block(mesh, idx, rows, kinds, kargs, W, Fw=None, detail=True, *, solver=None, pl_maxit=PL_MAXIT,
                hertz_maxit=HERTZ_MAXIT):
    """The block interface of the solvers: B designs rows (B, 22), design b at position idx[b],
    warm-start loads Fw (B, J, Su) or None (cold). ``solver`` 'springs' or 'coupled' (default:
    'coupled' when the mesh data carry C)."""
    if _solver_of(mesh, solver) == "coupled":
        return solve_coupled(mesh, idx, rows, kinds, kargs, W, Fw, detail, hertz_maxit)
    return solve_springs(mesh, idx, rows, kinds, kargs, W, Fw, detail, pl_maxit, hertz_maxit)


def gaps_and_loads(mesh, k, row, kinds, kargs, W):
    """Coupled solver, cold start at position k: loads F (nv, Su), δ, the valid slots and the
    solved slices (tests of the complementarity conditions)."""
    *_, F, d, vs = _solve_coupled_one(mesh, k, row, kinds, kargs, W, None)
    return F, d, list(vs), np.flatnonzero(np.asarray(mesh.slice_weight) > 0.0)


# --------------------------------------------------------------------------- driver
GCACHE = 64  # golden-section evaluations remembered per search (as the kernel)


def _golden(fine, rows, kinds, kargs, W, k_star, stride, sign, F_warm, solve, top=None, dstep=None, active=None,
            trace=None):
    """Golden-section refinement of the STE extremum (sign +1 max, −1 min) per design.

    The bracket is two coarse intervals around the coarse extremum k_star, on the fine
    grid (index = floor(x + 0.5) mod M_fine); all brackets shrink alike, so every design
    takes the same number of steps. An index already evaluated in this search returns its
    first value (the kernel does not solve it again; here only the other designs are
    solved: value, pressure, status and warm-start loads of a cached design stay as they were).
    With ``top`` (sign x the best extremum so far [m], per design) and ``dstep`` (_coarse_step
    [m]), a design's search stops before a step once its bracket cannot beat ``top`` (``_beaten``;
    kernel: the same test at the same point of the loop); a stopped design is not solved again.
    Designs not ``active`` (default: all are) are not solved. ``trace`` (benchmarks only): called as
    trace(best, width, running) before every step.
    Returns (extremum [m], max pressure, status, warm-start loads).
    """
    Mf = fine.n_positions
    n = rows.shape[0]
    rr = np.arange(n)
    cidx = np.full((n, GCACHE), -1, dtype=np.int64)
    cval = np.zeros((n, GCACHE))
    nc = np.zeros(n, dtype=np.int64)
    state = {"F": F_warm, "pmax": np.zeros(n), "status": np.zeros(n, dtype=np.int64)}

    # designs whose search goes on (_beaten stops the others)
    run = np.ones(n, dtype=bool) if active is None else np.asarray(active, dtype=bool).copy()

    def g(x):
        idx = np.mod(np.floor(x + 0.5).astype(np.int64), Mf)
        hit = cidx == idx[:, None]
        dup = hit.any(axis=1) | ~run  # a stopped design: nothing solved, its state kept
        cached = cval[rr, np.argmax(hit, axis=1)]
        if dup.all():
            return cached
        new = ~dup
        if dup.any():
            sel = np.flatnonzero(new)
            r = solve(fine, idx[sel], rows[sel], kinds, kargs, W, state["F"][sel], detail=False)
            F = state["F"].copy()
            F[sel] = r["F_warm"]
            state["F"] = F
            ste, pm, st = np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.int64)
            ste[sel], pm[sel], st[sel] = r["ste"], r["pmax"], r["status"]
        else:
            r = solve(fine, idx, rows, kinds, kargs, W, state["F"], detail=False)
            state["F"] = r["F_warm"]
            ste, pm, st = r["ste"], r["pmax"], r["status"]
        state["pmax"] = np.where(new, np.maximum(state["pmax"], pm), state["pmax"])
        state["status"] = np.where(new, state["status"] | st, state["status"])
        val = np.where(dup, cached, sign * ste)
        put = new & (nc < GCACHE)
        cidx[rr[put], nc[put]] = idx[put]
        cval[rr[put], nc[put]] = val[put]
        nc[put] += 1
        return val

    a = (k_star - 1.0) * stride
    b = (k_star + 1.0) * stride
    x1 = b - GOLD * (b - a)
    x2 = a + GOLD * (b - a)
    g1 = g(x1)
    g2 = g(x2)
    best = np.maximum(g1, g2)
    while (b - a > 2.0).any():
        if trace is not None:
            trace(best, b - a, run.copy())
        if top is not None:
            run &= ~_beaten(best, top, dstep, b - a, stride)
            if not run.any():
                break
        # equal grid points are a tie: keep the left part
        left = (g1 >= g2) | (np.floor(x1 + 0.5) == np.floor(x2 + 0.5))
        na = np.where(left, a, x1)
        nb = np.where(left, x2, b)
        nx1 = np.where(left, nb - GOLD * (nb - na), x2)
        nx2 = np.where(left, x1, na + GOLD * (nb - na))
        ge = g(np.where(left, nx1, nx2))
        g1, g2 = np.where(left, ge, g2), np.where(left, g1, ge)
        a, b, x1, x2 = na, nb, nx1, nx2
        best = np.where(run, np.maximum(best, ge), best)
    return sign * best, state["pmax"], state["status"], state["F"]


NTOP = 3  # coarse local extrema refined in converged mode (kernel: NTOP)
DOMINANCE = 1.5  # kernel: DOMINANCE (a search whose coarse extremum trails the best so far by more
# than DOMINANCE x the largest adjacent coarse change is skipped; an assumption, measured by
# studies/benchmarks/bench_golden_skip.py)


def _dominated(c, best, sign, dstep):
    """Whether a search around coarse extrema of values c [m] cannot beat ``best`` [m] (sign +1
    maxima, -1 minima; dstep: the largest adjacent coarse change [m]); kernel: _dominated."""
    return sign * c < sign * best - DOMINANCE * dstep


def _beaten(best, top, dstep, width, stride):
    """Whether a running golden-section search, its best value so far ``best`` (sign x STE [m])
    and its bracket ``width`` fine indices wide, cannot beat ``top`` (sign x the best extremum so
    far [m]): best < top - DOMINANCE dstep width / (2 stride). At the first step (width 2 stride)
    that is _dominated's margin; it shrinks with the bracket, an assumption measured by
    studies/benchmarks/bench_golden_skip.py (kernel: _beaten, the same expression)."""
    return best < top - DOMINANCE * dstep * width / (2.0 * stride)


def _topk(y):
    """Indices (n, NTOP) of the best cyclic local maxima of y (n, M), best first; -1 if absent.

    The kernel's scan: local maxima in index order, each inserted before the first kept value it
    strictly exceeds.
    """
    n, M = y.shape
    loc = (y >= np.roll(y, 1, axis=1)) & (y >= np.roll(y, -1, axis=1))
    out = np.full((n, NTOP), -1, dtype=np.int64)
    for r in range(n):
        vals = [-np.inf] * NTOP
        idx = [-1] * NTOP
        for k in np.flatnonzero(loc[r]):
            v = y[r, k]
            for i in range(NTOP):
                if v > vals[i]:
                    vals.insert(i, v)
                    idx.insert(i, int(k))
                    vals.pop()
                    idx.pop()
                    break
        out[r] = idx
    return out


def _harmonics(y, nh):
    """One-sided amplitudes 2|X_i|/M of harmonics 1..nh along the last axis."""
    M = y.shape[-1]
    X = np.fft.rfft(y, axis=-1)
    return 2.0 * np.abs(X[..., 1: nh + 1]) / M


def evaluate_batch(coarse, fine, rows, kinds, kargs, W, nh, converged, *, solver=None, harmonics=True,
                   ste_samples=False, _pl_maxit=PL_MAXIT, _hertz_maxit=0):
    """Objectives of n designs: PPTE, STE/k harmonics, pressure, extended load, status.

    Same contract as the kernel's evaluate_batch (``solver``, ``harmonics``, ``ste_samples``,
    the test-only ``_pl_maxit`` and ``_hertz_maxit``, 0 = HERTZ_MAXIT).
    """
    solver = _solver_of(coarse, solver)
    _solver_of(fine, solver)

    def solve(mesh, idx, rows_, kinds_, kargs_, W_, Fw, detail):
        return solve_block(mesh, idx, rows_, kinds_, kargs_, W_, Fw, detail, solver=solver, pl_maxit=_pl_maxit,
                           hertz_maxit=_hertz_maxit or HERTZ_MAXIT)

    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    n = rows.shape[0]
    M = coarse.n_positions
    ste = np.empty((n, M))
    pmax = np.zeros(n)
    ext = np.zeros(n)
    status = np.zeros(n, dtype=np.int64)
    Fw = None
    for k in range(M):
        r = solve(coarse, np.full(n, k), rows, kinds, kargs, W, Fw, False)
        Fw = r["F_warm"]
        ste[:, k] = r["ste"]
        pmax = np.maximum(pmax, r["pmax"])
        ext += r["ext"]
        status |= r["status"]
    hi = ste.max(axis=1)
    lo = ste.min(axis=1)
    if converged:
        stride = fine.n_positions // M
        dstep = np.abs(np.roll(ste, -1, axis=1) - ste).max(axis=1)  # kernel: _coarse_step
        rr = np.arange(n)
        for sign in (1.0, -1.0):
            tops = _topk(sign * ste)
            for t in range(NTOP):
                has = tops[:, t] >= 0
                c = ste[rr, np.maximum(tops[:, t], 0)]
                best = hi if sign > 0 else lo
                has &= ~_dominated(c, best, sign, dstep)
                if not has.any():
                    continue
                v, p_, s_, Fn = _golden(fine, rows, kinds, kargs, W, np.where(has, tops[:, t], 0), stride, sign, Fw,
                                        solve, sign * best, dstep, has)
                Fw = np.where(has[:, None, None], Fn, Fw)
                if sign > 0:
                    hi = np.where(has, np.maximum(hi, v), hi)
                else:
                    lo = np.where(has, np.minimum(lo, v), lo)
                pmax = np.where(has, np.maximum(pmax, p_), pmax)
                status |= np.where(has, s_, 0)
    k = W / ste
    out = {
        "ppte_m": hi - lo,
        "ste_max_m": hi,
        "ste_min_m": lo,
        "ste_mean_m": ste.mean(axis=1),
        "ste_harmonics_m": _harmonics(ste, nh) if harmonics else None,
        "k_mean_N_per_m": k.mean(axis=1),
        "k_harmonics_N_per_m": _harmonics(k, nh) if harmonics else None,
        "max_pressure_Pa": pmax,
        "extended_load_fraction": ext / M,
        "status": status,
    }
    if ste_samples:
        out["ste_samples_m"] = ste
    return out


def evaluate_positions(mesh, row, kinds, kargs, W, *, solver=None, _pl_maxit=PL_MAXIT, _hertz_maxit=0):
    """Every position of ``mesh`` for one design: STE, tangent stiffness, loads, pressure."""
    M = mesh.n_positions
    rows = np.asarray(row, dtype=float)[None, :]
    keys = ("ste", "ktan", "loads", "pmax", "ext", "status", "F")
    acc = {k: [] for k in keys}
    Fw = None
    for k in range(M):  # sequential, warm-started like the kernel
        r = solve_block(mesh, np.array([k]), rows, kinds, kargs, W, Fw, solver=solver, pl_maxit=_pl_maxit,
                        hertz_maxit=_hertz_maxit or HERTZ_MAXIT)
        Fw = r["F_solved"]
        for key in keys:
            acc[key].append(r[key][0])
    return {"ste_m": np.array(acc["ste"]), "k_tangent_N_per_m": np.array(acc["ktan"]),
            "loads_N": np.array(acc["loads"]), "slice_loads_N": np.array(acc["F"]),
            "max_pressure_Pa": np.array(acc["pmax"]),
            "extended_load_fraction": np.array(acc["ext"]), "status": np.array(acc["status"])}
