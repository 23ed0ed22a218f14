"""NumPy twin of the coupled load-sharing kernel (cython_ext/lsa_coupled.pyx).

Same algorithm step for step, written per design in plain Python/NumPy: the test oracle of
the compiled kernel (parity to 1e-9) and never a production fallback.

Model (MODEL.md §3, gearmod/compliance/fe.py). At a mesh position, springs i = (slot j,
face slice s) with separations e (the uncoupled kernel's: kinematic gap + reliefs +
crowning), the slot compliance matrix per slice C[k]/L_s off the diagonal, the diagonal
λ0 (FE self term / L_s + Hertz constant part) and Weber's load-dependent Hertz term. Slices
are independent plane-strain slabs; they share only the approach δ. The equilibrium is
the LCP

    gap = e + M F − δ ≥ 0,   F ≥ 0,   Fᵀ gap = 0,   Σ_s w_s Σ_j F_js = W,

M = block-diag over slices of (C/L_s off the diagonal, Hertz-linearised λ_t on it),
w_s the slice multiplicities (mirror slices folded, MeshData.slice_weight, 1 if absent).
With M symmetric positive definite it is the KKT system of the strictly convex QP
min Σ_s w_s (½ F_sᵀ M_s F_s + e_sᵀ F_s) s.t. F ≥ 0, Σ w F = W (δ its multiplier), solved
exactly by a primal active-set method (Lawson–Hanson pivoting, one index in or out per
step, warm-started from the previous solve's support): for a free set A, per slice
F_s = δ M_s⁻¹1 − M_s⁻¹ e_s and δ = (W + Σ w 1ᵀM⁻¹e)/(Σ w 1ᵀM⁻¹1). Hertz by the same
Newton linearisation as the uncoupled kernel: λ_t = λ0 − κ(ln F_n + 1), e shifted by κF_n,
until max |ΔF| ≤ 1e-13 W. STE = δ + c_w W (c_w = 0 for FE data: the wind-up is in C).
With C = 0 off the diagonal this is exactly the uncoupled kernel's problem.
"""

from __future__ import annotations

import math

import numpy as np

HERTZ_TOL = 1e-13
HERTZ_MAXIT = 40
FLOOR = 1e-9
GOLD = 0.6180339887498949
BIG_HALF = 0.5
LCP_MAXIT = 200
GAP_TOL = 1e-12  # relative to |δ|: a gap above −GAP_TOL |δ| counts as open


def _relief(eps, ts, ta, tip, rs, rm, re, tk, rk):
    out = 0.0
    tl = tip - ts
    rl = rs - re
    if tl > 0.0:
        u = min(max((eps - ts) / tl, 0.0), 1.0)
        out += ta * (u if tk == 1 else u * u)
    if rl > 0.0:
        u = min(max((rs - eps) / rl, 0.0), 1.0)
        out += rm * (u if rk == 1 else u * u)
    return out


def _weights(mesh):
    S = mesh.crown_z_m.shape[0]
    w = getattr(mesh, "slice_weight", None)
    return np.ones(S) if w is None else np.asarray(w, dtype=float)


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
        sa = 0.0
        sb = 0.0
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


class _Design:
    def __init__(self, row, kinds, kargs):
        r = [float(v) for v in row]
        self.p1 = r[0:6]
        self.p2 = r[6:12]
        self.k = [int(v) for v in kinds]
        self.tip1, self.tip2, self.b1, self.b2 = (float(v) for v in kargs)


def _solve(mesh, k, ds, W, Fw, warm):
    """Equilibrium at position k; Fw (J, S_total) warm-start loads (updated in place)."""
    J = mesh.gap0.shape[1]
    zc = mesh.crown_z_m
    S = zc.shape[0]
    wts = _weights(mesh)
    su = np.flatnonzero(wts > 0.0)
    w = wts[su]
    kappa = mesh.kappa
    cw = mesh.windup_m_per_N
    floor_ = FLOOR * W / S
    Fref = W / S
    C = mesh.C[k]
    Ls = mesh.slice_width_m
    vs = [j for j in range(J) if mesh.gap0[k, j] < BIG_HALF]
    nv = len(vs)
    crown = np.array([ds.p1[5] * (2.0 * zc[s] / ds.b1) ** 2 + ds.p2[5] * (2.0 * zc[s] / ds.b2) ** 2 for s in su])
    e = np.empty((nv, len(su)))
    lam0 = np.empty(nv)
    for a, j in enumerate(vs):
        base = (mesh.gap0[k, j]
                + _relief(mesh.roll1[k, j], ds.p1[0], ds.p1[1], ds.tip1, ds.p1[2], ds.p1[3], ds.p1[4],
                          ds.k[0], ds.k[1])
                + _relief(mesh.roll2[k, j], ds.p2[0], ds.p2[1], ds.tip2, ds.p2[2], ds.p2[3], ds.p2[4],
                          ds.k[2], ds.k[3]))
        e[a] = base + crown
        lam0[a] = mesh.lam0[k, j]
    Cs = np.array([[C[j, l] / Ls if j != l else 0.0 for l in vs] for j in vs]).reshape(nv, nv)
    lam0b = np.repeat(lam0[:, None], len(su), axis=1)
    if kappa == 0.0:
        lam, es = lam0b.copy(), e.copy()
    else:
        f0 = np.array([[Fw[j, s] if warm else Fref for s in su] for j in vs]).reshape(nv, len(su))
        f0 = np.maximum(f0, floor_)
        lam = lam0b - kappa * (np.log(f0) + 1.0)
        es = e + kappa * f0
    # feasible warm start of the active set: the previous loads rescaled to W
    Fst = None
    if warm:
        F0 = np.array([[max(Fw[j, s], 0.0) for s in su] for j in vs]).reshape(nv, len(su))
        tot = float((F0 * w[None, :]).sum())
        if tot > 0.0:
            Fst = F0 * (W / tot)
    status = 0
    converged = False
    F = None
    Fold = None
    d = 0.0
    for it in range(HERTZ_MAXIT):
        F, d, _, ok = lcp_solve(es, lam, Cs, w, W, Fst)
        if not ok:
            status |= 8
        Fst = F
        if kappa == 0.0:
            converged = True
            break
        if it > 0:
            if np.abs(F - Fold).max() <= HERTZ_TOL * W:
                converged = True
                break
        Fold = F.copy()
        f0 = np.maximum(F, floor_)
        lam = lam0b - kappa * (np.log(f0) + 1.0)
        es = e + kappa * f0
    if not converged:
        status |= 1
    # outputs
    loads = np.zeros(J)
    s1 = 0.0
    pm = 0.0
    for b in range(len(su)):
        act = np.flatnonzero(F[:, b] > 0.0)
        if act.size:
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
    Fw[:, :] = 0.0
    ex = 0.0
    for a_, j in enumerate(vs):
        for b, s in enumerate(su):
            Fw[j, s] = F[a_, b]
        if mesh.kind[k, j] != 0:
            ex += loads[j]
    ste = d + cw * W
    ktan = 1.0 / (cw + 1.0 / s1) if s1 > 0 else float("nan")
    if d > mesh.window_edge_gap_m:
        status |= 2
    if not math.isfinite(ste):
        status |= 4
    return ste, ktan, pm, ex / W, status, loads


def _topk(y, sign):
    """The kernel's scan: the 3 best cyclic local maxima of sign*y, best first (-1 if absent)."""
    from ._lsa_twin import _topk as topk

    return tuple(int(k) for k in topk((sign * np.asarray(y))[None, :])[0])


def _golden(fine, k_star, stride, sign, ds, W, Fw, acc):
    """Golden-section refinement of the STE extremum on the fine grid (the kernel's _golden)."""
    Mf = fine.gap0.shape[0]

    def g(x):
        idx = int(math.floor(x + 0.5)) % Mf
        ste, _, pm, _, st, _ = _solve(fine, idx, ds, W, Fw, True)
        acc[0] = max(acc[0], pm)
        acc[1] |= st
        return sign * ste

    a = (k_star - 1.0) * stride
    b = (k_star + 1.0) * stride
    x1 = b - GOLD * (b - a)
    x2 = a + GOLD * (b - a)
    g1 = g(x1)
    g2 = g(x2)
    best = max(g1, g2)
    while b - a > 2.0:
        left = g1 >= g2 or math.floor(x1 + 0.5) == math.floor(x2 + 0.5)
        if left:
            na, nb = a, x2
            nx1, nx2 = nb - GOLD * (nb - na), x1
            ge = g(nx1)
            g2, g1 = g1, ge
        else:
            na, nb = x1, b
            nx1, nx2 = x2, na + GOLD * (nb - na)
            ge = g(nx2)
            g1, g2 = g2, ge
        a, b, x1, x2 = na, nb, nx1, nx2
        best = max(best, ge)
    return sign * best


def evaluate_batch(coarse, fine, rows, kinds, kargs, W, nh, converged):
    """Objectives of n designs (same contract as gearmod._lsa_twin.evaluate_batch)."""
    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    n = rows.shape[0]
    M = coarse.gap0.shape[0]
    J = coarse.gap0.shape[1]
    S = coarse.crown_z_m.shape[0]
    stride = fine.gap0.shape[0] // M
    out = {k: np.zeros(n) for k in ("ppte_m", "ste_max_m", "ste_min_m", "ste_mean_m", "k_mean_N_per_m",
                                     "max_pressure_Pa", "extended_load_fraction")}
    out["ste_harmonics_m"] = np.zeros((n, nh))
    out["k_harmonics_N_per_m"] = np.zeros((n, nh))
    out["status"] = np.zeros(n, dtype=np.int64)
    kk = np.arange(M)
    for r in range(n):
        ds = _Design(rows[r], kinds, kargs)
        Fw = np.zeros((J, S))
        ste = np.empty(M)
        pm = 0.0
        ex = 0.0
        st = 0
        for k in range(M):
            s_, _, p_, e_, t_, _ = _solve(coarse, k, ds, W, Fw, k > 0)
            ste[k] = s_
            pm = max(pm, p_)
            ex += e_
            st |= t_
        hi, lo = ste.max(), ste.min()
        out["ste_mean_m"][r] = ste.sum() / M
        out["k_mean_N_per_m"][r] = (W / ste).sum() / M
        out["extended_load_fraction"][r] = ex / M
        if converged:
            acc = [pm, st]
            for i, sign in enumerate((1.0, -1.0)):
                for kx in _topk(ste, sign):
                    if kx >= 0:
                        v = _golden(fine, kx, stride, sign, ds, W, Fw, acc)
                        if i == 0 and v > hi:
                            hi = v
                        if i == 1 and v < lo:
                            lo = v
            pm, st = acc
        out["ppte_m"][r] = hi - lo
        out["ste_max_m"][r] = hi
        out["ste_min_m"][r] = lo
        out["max_pressure_Pa"][r] = pm
        out["status"][r] = st
        for i in range(nh):
            c = np.cos(2.0 * np.pi * (i + 1) * kk / M)
            s = np.sin(2.0 * np.pi * (i + 1) * kk / M)
            out["ste_harmonics_m"][r, i] = 2.0 * math.hypot(ste @ c, ste @ s) / M
            kv = W / ste
            out["k_harmonics_N_per_m"][r, i] = 2.0 * math.hypot(kv @ c, kv @ s) / M
    return out


def evaluate_positions(mesh, row, kinds, kargs, W):
    """Every position of ``mesh`` for one design: STE, tangent stiffness, loads, pressure."""
    M, J = mesh.gap0.shape
    S = mesh.crown_z_m.shape[0]
    ds = _Design(row, kinds, kargs)
    Fw = np.zeros((J, S))
    res = {"ste_m": np.empty(M), "k_tangent_N_per_m": np.empty(M), "loads_N": np.zeros((M, J)),
           "max_pressure_Pa": np.empty(M), "extended_load_fraction": np.empty(M),
           "status": np.zeros(M, dtype=np.int64)}
    for k in range(M):
        s_, kt, p_, e_, t_, ld = _solve(mesh, k, ds, W, Fw, k > 0)
        res["ste_m"][k], res["k_tangent_N_per_m"][k], res["max_pressure_Pa"][k] = s_, kt, p_
        res["extended_load_fraction"][k], res["status"][k] = e_, t_
        res["loads_N"][k] = ld
    return res


def gaps_and_loads(mesh, k, row, kinds, kargs, W):
    """Loads F (nv, Su), gaps, δ and the valid slots at position k (cold start): for tests."""
    J = mesh.gap0.shape[1]
    S = mesh.crown_z_m.shape[0]
    ds = _Design(row, kinds, kargs)
    Fw = np.zeros((J, S))
    ste, *_ = _solve(mesh, k, ds, W, Fw, False)
    d = ste - mesh.windup_m_per_N * W
    wts = _weights(mesh)
    su = np.flatnonzero(wts > 0.0)
    vs = [j for j in range(J) if mesh.gap0[k, j] < BIG_HALF]
    F = Fw[np.ix_(vs, su)]
    return F, d, vs, su
