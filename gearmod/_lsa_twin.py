"""NumPy twin of the Cython load-sharing kernel (cython_ext/lsa_kernel.pyx).

The same algorithm, vectorised over designs instead of compiled: it is the test oracle
of the kernel (parity to 1e-9 relative) and the baseline of the speed benchmark. It is
never used as a silent fallback. See :mod:`gearmod.contact` for the model.
"""

from __future__ import annotations

import numpy as np

HERTZ_TOL = 1e-13  # Newton stops when max |ΔF| <= HERTZ_TOL * W
HERTZ_MAXIT = 40
HERTZ_QUAD = 1e-6  # predictive stop (kernel's _solve) once the load changes are below this x W
HERTZ_PRED = 1e-3  # ... and the predicted next change Δ³/Δ_prev² is below this x HERTZ_TOL x W
FLOOR = 1e-9  # F floor in the log term, relative to W / S
GOLD = 0.6180339887498949
BIG_HALF = 0.5  # slots with gap0 >= 0.5 m are outside the window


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


def _separations(mesh, idx, rows, kinds, kargs, solved=False):
    """Separations e (n, J, S) at mesh positions idx (n,) for designs rows (n, 12).

    With ``solved`` only the solved slices (weight > 0): (e (n, J, Su), valid, weights).
    """
    tip1, tip2, b1, b2 = kargs
    gap0 = mesh.gap0[idx]  # (n, J)
    r1 = mesh.roll1[idx]
    r2 = mesh.roll2[idx]
    P = [rows[:, 6 * g: 6 * g + 6, None] for g in range(2)]
    rel1 = _relief(r1, P[0][:, 0], P[0][:, 1], tip1, P[0][:, 2], P[0][:, 3], P[0][:, 4], kinds[0], kinds[1])
    rel2 = _relief(r2, P[1][:, 0], P[1][:, 1], tip2, P[1][:, 2], P[1][:, 3], P[1][:, 4], kinds[2], kinds[3])
    if solved:
        zs, wts, _ = _solved_slices(mesh)
    else:
        zs = np.asarray(mesh.crown_z_m, dtype=float)
    z = zs[None, :]
    crown = rows[:, 5:6] * (2.0 * z / b1) ** 2 + rows[:, 11:12] * (2.0 * z / b2) ** 2  # (n, S)
    e = (gap0 + rel1 + rel2)[:, :, None] + crown[:, None, :]
    valid = np.broadcast_to((gap0 < BIG_HALF)[:, :, None], e.shape)
    return (e, valid, wts) if solved else (e, valid)


def _pl_solve(e, lam, wil, valid, W, d0=None):
    """Root of Σ w max(0, d − e)/λ = W per design: Newton on the convex piecewise-linear sum.

    ``wil`` = w/λ (w the slice weight). Cold start (d0 None) at the first-touching spring
    carrying W alone; a warm start may lie on either side of the root (see the kernel's
    _pl_solve). The kernel skips the confirming pass when no separation lies between an
    iterate and its Newton step; that pass would return the same value, so the result is
    the same as here.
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
    for it in range(200):
        act = ef < d[:, None]
        s1 = np.where(act, wf, 0.0).sum(axis=1)
        s2 = np.where(act, ef * wf, 0.0).sum(axis=1)
        restart = (s1 == 0.0) & ~done
        with np.errstate(divide="ignore", invalid="ignore"):
            dn = (W + s2) / s1
        stop = (dn >= d) & ~done & ~restart & (it > 0)
        d = np.where(done, d, np.where(restart, cold, dn))
        done |= stop
        if done.all():
            break
    return d


def solve_positions(mesh, idx, rows, kinds, kargs, W, Fw=None, detail=True):
    """Equilibrium at positions idx (n,) for n designs (see the kernel's _solve).

    Hertz by Newton: each spring law F(λ0 − κ ln F) = d − e is linearised at the current
    load F_n: tangent compliance λ0 − κ(ln F_n + 1), separation shifted by κ F_n. Stops
    per design when the loads change by <= HERTZ_TOL W or, as the kernel, when the observed
    quadratic rate predicts a negligible next change (see the kernel's _solve). ``Fw``
    (n, J, Su) or (n, J, S): warm-start loads (the previous position's), else W/S for every
    spring. Only the solved slices (weight > 0) are carried; each counts ``weight`` times in
    the sums (load balance, slot loads, tangent stiffness). Returns a dict of (n, ...)
    arrays; ``F`` (n, J, S) the loads of every slice, ``F_solved`` (n, J, Su) those of the
    solved slices (the warm start of the next position); ``F`` and ``ktan`` only with
    ``detail``.
    """
    e, valid, wts = _separations(mesh, idx, rows, kinds, kargs, solved=True)
    n, J, Su = e.shape
    S = mesh.crown_z_m.shape[0]
    if Fw is not None and Fw.shape[2] != Su:
        Fw = Fw[:, :, np.flatnonzero(np.asarray(mesh.slice_weight) > 0.0)]
    lam0 = np.broadcast_to(mesh.lam0[idx][:, :, None], e.shape)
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
    active = np.ones(n, dtype=bool)  # designs still iterating
    dprev = np.full(n, np.inf)
    for it in range(HERTZ_MAXIT):
        dn = _pl_solve(es, lam, wil, valid, W, d)
        Fn = np.where(valid & (es < dn[:, None, None]), (dn[:, None, None] - es) * ilam, 0.0)
        d = dn if d is None else np.where(active, dn, d)
        F = np.where(active[:, None, None], Fn, F)
        if kappa == 0.0:
            break
        if F_old is not None:
            diff = np.abs(F - F_old).reshape(n, -1).max(axis=1)
            conv = diff <= HERTZ_TOL * W
            with np.errstate(invalid="ignore"):
                pred = ((it > 1) & (diff < dprev) & (diff <= HERTZ_QUAD * W)
                        & (diff * diff * diff <= HERTZ_PRED * HERTZ_TOL * W * dprev * dprev))
            dprev = np.where(active, diff, dprev)
            active &= ~(conv | pred)
            if not active.any():
                break
        F_old = F.copy()
        f0 = np.maximum(F, floor)
        lam = np.where(active[:, None, None], lam0 - kappa * (np.log(f0) + 1.0), lam)
        es = np.where(active[:, None, None], e + kappa * f0, es)
        ilam = 1.0 / lam
        wil = wts * ilam
    else:
        status[active] |= 1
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
    pmax = (mesh.pfac[idx][:, :, None] * np.sqrt(F)).reshape(n, -1).max(axis=1)
    ext = np.where(mesh.kind[idx] != 0, loads, 0.0).sum(axis=1) / W
    status |= np.where(d > mesh.window_edge_gap_m, 2, 0)
    status |= np.where(np.isfinite(ste), 0, 4)
    if detail:
        out["F"] = F if Su == S else F[:, :, _solved_slices(mesh)[2]]
    out.update({"ste": ste, "loads": loads, "pmax": pmax, "ext": ext, "status": status, "F_solved": F})
    return out


GCACHE = 64  # golden-section evaluations remembered per search (as the kernel)


def _golden(fine, rows, kinds, kargs, W, k_star, stride, sign, F_warm):
    """Golden-section refinement of the STE extremum (sign +1 max, −1 min) per design.

    The bracket is two coarse intervals around the coarse extremum k_star, on the fine
    grid (index = floor(x + 0.5) mod M_fine); all brackets shrink alike, so every design
    takes the same number of steps. An index already evaluated in this search returns its
    first value (the kernel does not solve it again; here the solve of that design is
    discarded: value, pressure, status and warm-start loads are left as they were).
    Returns (extremum [m], max pressure, status, warm-start loads).
    """
    Mf = fine.n_positions
    n = rows.shape[0]
    rr = np.arange(n)
    cidx = np.full((n, GCACHE), -1, dtype=np.int64)
    cval = np.zeros((n, GCACHE))
    nc = np.zeros(n, dtype=np.int64)
    state = {"F": F_warm, "pmax": np.zeros(n), "status": np.zeros(n, dtype=np.int64)}

    def g(x):
        idx = np.mod(np.floor(x + 0.5).astype(np.int64), Mf)
        hit = cidx == idx[:, None]
        dup = hit.any(axis=1)
        cached = cval[rr, np.argmax(hit, axis=1)]
        if dup.all():
            return cached
        r = solve_positions(fine, idx, rows, kinds, kargs, W, state["F"], detail=False)
        new = ~dup
        state["F"] = np.where(new[:, None, None], r["F_solved"], state["F"]) if dup.any() else r["F_solved"]
        state["pmax"] = np.where(new, np.maximum(state["pmax"], r["pmax"]), state["pmax"])
        state["status"] = np.where(new, state["status"] | r["status"], state["status"])
        val = np.where(dup, cached, sign * r["ste"])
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
        # equal grid points are a tie: keep the left part
        left = (g1 >= g2) | (np.floor(x1 + 0.5) == np.floor(x2 + 0.5))
        na = np.where(left, a, x1)
        nb = np.where(left, x2, b)
        nx1 = np.where(left, nb - GOLD * (nb - na), x2)
        nx2 = np.where(left, x1, na + GOLD * (nb - na))
        ge = g(np.where(left, nx1, nx2))
        g1, g2 = np.where(left, ge, g2), np.where(left, g1, ge)
        a, b, x1, x2 = na, nb, nx1, nx2
        best = np.maximum(best, ge)
    return sign * best, state["pmax"], state["status"], state["F"]


NTOP = 3  # coarse local extrema refined in converged mode (kernel: NTOP)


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


def evaluate_batch(coarse, fine, rows, kinds, kargs, W, nh, converged):
    """Objectives of n designs: PPTE, STE/k harmonics, pressure, extended load, status."""
    n = rows.shape[0]
    M = coarse.n_positions
    ste = np.empty((n, M))
    pmax = np.zeros(n)
    ext = np.zeros(n)
    status = np.zeros(n, dtype=np.int64)
    Fw = None
    for k in range(M):
        r = solve_positions(coarse, np.full(n, k), rows, kinds, kargs, W, Fw, detail=False)
        Fw = r["F_solved"]
        ste[:, k] = r["ste"]
        pmax = np.maximum(pmax, r["pmax"])
        ext += r["ext"]
        status |= r["status"]
    hi = ste.max(axis=1)
    lo = ste.min(axis=1)
    if converged:
        stride = fine.n_positions // M
        for sign in (1.0, -1.0):
            tops = _topk(sign * ste)
            for t in range(NTOP):
                has = tops[:, t] >= 0
                if not has.any():
                    continue
                v, p_, s_, Fn = _golden(fine, rows, kinds, kargs, W, np.where(has, tops[:, t], 0), stride, sign, Fw)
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
        "ste_harmonics_m": _harmonics(ste, nh),
        "k_mean_N_per_m": k.mean(axis=1),
        "k_harmonics_N_per_m": _harmonics(k, nh),
        "max_pressure_Pa": pmax,
        "extended_load_fraction": ext / M,
        "status": status,
    }
    return out


def evaluate_positions(mesh, row, kinds, kargs, W):
    """Every position of ``mesh`` for one design: STE, tangent stiffness, loads, pressure."""
    M = mesh.n_positions
    rows = np.asarray(row, dtype=float)[None, :]
    keys = ("ste", "ktan", "loads", "pmax", "ext", "status")
    acc = {k: [] for k in keys}
    Fw = None
    for k in range(M):  # sequential, warm-started like the kernel
        r = solve_positions(mesh, np.array([k]), rows, kinds, kargs, W, Fw)
        Fw = r["F_solved"]
        for key in keys:
            acc[key].append(r[key][0])
    return {"ste_m": np.array(acc["ste"]), "k_tangent_N_per_m": np.array(acc["ktan"]),
            "loads_N": np.array(acc["loads"]), "max_pressure_Pa": np.array(acc["pmax"]),
            "extended_load_fraction": np.array(acc["ext"]), "status": np.array(acc["status"])}
