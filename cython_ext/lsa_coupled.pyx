# cython: language_level=3
"""Compiled coupled load-sharing kernel of gearmod (issue 4; model: gearmod/_lsa_coupled_twin.py).

Per mesh position, the LCP over slots x face slices with the full FE slot-coupling matrix
(per slice C/L_s, slices independent slabs sharing the approach), load-dependent Weber
Hertz by Newton linearisation, solved exactly by a primal active-set method warm-started
from the previous position. Its NumPy twin, gearmod/_lsa_coupled_twin.py, implements the
same algorithm step for step and is the test oracle (parity to 1e-9).
"""

import numpy as np

cimport cython
from cython.parallel cimport parallel, prange
from libc.math cimport fabs, floor, log, sqrt, cos, sin, M_PI, INFINITY
from libc.stdlib cimport malloc, free

include "_lsa_common.pxi"

cdef int LCP_MAXIT = 200
cdef double GAP_TOL = 1e-12


cdef struct Mesh:
    int M
    int J
    int S   # all slices (floor and cold-start loads per slice of W/S)
    int Su  # solved slices (weight > 0)
    const double* gap0
    const double* roll1
    const double* roll2
    const double* lam0
    const double* pfac
    const long* kind
    const double* C   # (M, J, J) per unit width
    const double* zs  # (Su,) face positions of the solved slices
    const double* ws  # (Su,) their weights
    double Ls
    double kappa
    double cw
    double edge


cdef struct Work:
    int* vs       # valid slots (nv)
    double* e     # (nv*Su) index a*Su + b
    double* es
    double* lam
    double* lam0  # (nv,)
    double* Cs    # (J*J) off-diagonal coupling per slice among valid slots, a*J + c
    double* F
    double* Fs
    double* Fold
    double* Fst
    double* Fw    # (J*Su) warm-start loads by slot
    int* A        # free-set flags (nv*Su)
    double* crown # (Su,)
    double* Mat   # (J*J) block matrix
    double* r1    # (J,)
    double* r2    # (J,)
    double* av    # (J*Su) M^-1 1 of each block
    double* bv    # (J*Su) M^-1 e of each block
    int* idx      # (J,)


cdef void _gauss2(int n, double* A, double* b1, double* b2) noexcept nogil:
    """Solve A x = b for two right-hand sides in place (partial pivoting; as the twin)."""
    cdef int c, r, p, q
    cdef double mx, f, tmp
    for c in range(n):
        p = c
        mx = fabs(A[c * n + c])
        for r in range(c + 1, n):
            if fabs(A[r * n + c]) > mx:
                mx = fabs(A[r * n + c])
                p = r
        if p != c:
            for q in range(n):
                tmp = A[c * n + q]
                A[c * n + q] = A[p * n + q]
                A[p * n + q] = tmp
            tmp = b1[c]; b1[c] = b1[p]; b1[p] = tmp
            tmp = b2[c]; b2[c] = b2[p]; b2[p] = tmp
        for r in range(c + 1, n):
            f = A[r * n + c] / A[c * n + c]
            for q in range(c, n):
                A[r * n + q] = A[r * n + q] - f * A[c * n + q]
            b1[r] = b1[r] - f * b1[c]
            b2[r] = b2[r] - f * b2[c]
    for r in range(n - 1, -1, -1):
        f = 0.0
        tmp = 0.0
        for q in range(r + 1, n):
            f = f + A[r * n + q] * b1[q]
            tmp = tmp + A[r * n + q] * b2[q]
        b1[r] = (b1[r] - f) / A[r * n + r]
        b2[r] = (b2[r] - tmp) / A[r * n + r]


cdef bint _lcp(int nv, int Su, int J, const double* ws, double W, bint warm, Work* w,
               double* d_out) noexcept nogil:
    """Primal active-set solve (see _lsa_coupled_twin.lcp_solve); loads in w.F."""
    cdef int a, b, c, n, i, it, jm, sm, i0
    cdef double sa, sb, d = 0.0, g, gmin, tol, alpha, t, emin, sumA, sumB
    cdef bint neg
    if not warm:
        emin = INFINITY
        i0 = 0
        for b in range(Su):
            for a in range(nv):
                if w.es[a * Su + b] < emin:
                    emin = w.es[a * Su + b]
                    i0 = b * nv + a
        for i in range(nv * Su):
            w.F[i] = 0.0
        b = i0 // nv
        a = i0 - b * nv
        w.F[a * Su + b] = W / ws[b]
    else:
        for i in range(nv * Su):
            w.F[i] = w.Fst[i]
    for i in range(nv * Su):
        w.A[i] = 1 if w.F[i] > 0.0 else 0
    for it in range(LCP_MAXIT):
        sa = 0.0
        sb = 0.0
        for b in range(Su):
            n = 0
            for a in range(nv):
                if w.A[a * Su + b]:
                    w.idx[n] = a
                    n = n + 1
            if n == 0:
                continue
            for a in range(n):
                for c in range(n):
                    w.Mat[a * n + c] = w.Cs[w.idx[a] * J + w.idx[c]] if a != c else w.lam[w.idx[a] * Su + b]
                w.r1[a] = 1.0
                w.r2[a] = w.es[w.idx[a] * Su + b]
            _gauss2(n, w.Mat, w.r1, w.r2)
            sumA = 0.0
            sumB = 0.0
            for a in range(n):
                w.av[w.idx[a] * Su + b] = w.r1[a]
                w.bv[w.idx[a] * Su + b] = w.r2[a]
                sumA = sumA + w.r1[a]
                sumB = sumB + w.r2[a]
            sa = sa + ws[b] * sumA
            sb = sb + ws[b] * sumB
        d = (W + sb) / sa
        neg = False
        for i in range(nv * Su):
            if w.A[i]:
                w.Fs[i] = d * w.av[i] - w.bv[i]
                if w.Fs[i] < 0.0:
                    neg = True
            else:
                w.Fs[i] = 0.0
        if not neg:
            for i in range(nv * Su):
                w.F[i] = w.Fs[i]
            gmin = 0.0
            jm = -1
            sm = -1
            tol = -GAP_TOL * fabs(d)
            for b in range(Su):
                for a in range(nv):
                    if w.A[a * Su + b]:
                        continue
                    g = w.es[a * Su + b]
                    for c in range(nv):
                        if c != a:
                            g = g + w.Cs[a * J + c] * w.F[c * Su + b]
                    g = g - d
                    if g < tol and g < gmin:
                        gmin = g
                        jm = a
                        sm = b
            if jm < 0:
                d_out[0] = d
                return True
            w.A[jm * Su + sm] = 1
            continue
        alpha = 1.0
        jm = -1
        sm = -1
        for b in range(Su):
            for a in range(nv):
                i = a * Su + b
                if w.A[i] and w.Fs[i] < 0.0:
                    t = w.F[i] / (w.F[i] - w.Fs[i])
                    if t < alpha:
                        alpha = t
                        jm = a
                        sm = b
        for i in range(nv * Su):
            w.F[i] = w.F[i] + alpha * (w.Fs[i] - w.F[i]) if w.A[i] else 0.0
        if jm < 0:
            for b in range(Su):
                for a in range(nv):
                    if jm < 0 and w.A[a * Su + b] and w.Fs[a * Su + b] < 0.0:
                        jm = a
                        sm = b
        w.F[jm * Su + sm] = 0.0
        w.A[jm * Su + sm] = 0
    d_out[0] = d
    return False


cdef void _solve(const Mesh* m, int k, const Design* ds, double W, Work* w, bint warm,
                 double* ste, double* ktan, double* pmax, double* ext, long* status,
                 double* loads) noexcept nogil:
    """Equilibrium at mesh position k (see _lsa_coupled_twin._solve)."""
    cdef int J = m.J, Su = m.Su
    cdef int j, b, a, c, i, it, nv = 0, n
    cdef double base, d = 0.0, floor_ = FLOOR * W / m.S, Fref = W / m.S, f0, f, tot, diff
    cdef double s1 = 0.0, pm = 0.0, ex = 0.0, p, sumA
    cdef bint converged = False, ok, wstart
    cdef long st = 0
    for j in range(J):
        if m.gap0[k * J + j] < BIG_HALF:
            w.vs[nv] = j
            nv = nv + 1
    for a in range(nv):
        j = w.vs[a]
        base = m.gap0[k * J + j] \
            + _relief(m.roll1[k * J + j], ds.ts1, ds.ta1, ds.tip1, ds.rs1, ds.rm1, ds.re1, ds.tk1, ds.rk1) \
            + _relief(m.roll2[k * J + j], ds.ts2, ds.ta2, ds.tip2, ds.rs2, ds.rm2, ds.re2, ds.tk2, ds.rk2)
        w.lam0[a] = m.lam0[k * J + j]
        for b in range(Su):
            w.e[a * Su + b] = base + w.crown[b]
            if m.kappa == 0.0:
                w.lam[a * Su + b] = w.lam0[a]
                w.es[a * Su + b] = w.e[a * Su + b]
            else:
                f0 = w.Fw[j * Su + b] if warm else Fref
                if f0 < floor_:
                    f0 = floor_
                w.lam[a * Su + b] = w.lam0[a] - m.kappa * (log(f0) + 1.0)
                w.es[a * Su + b] = w.e[a * Su + b] + m.kappa * f0
        for c in range(nv):
            w.Cs[a * J + c] = m.C[(k * J + j) * J + w.vs[c]] / m.Ls if c != a else 0.0
    wstart = False
    if warm:
        tot = 0.0
        for a in range(nv):
            for b in range(Su):
                f = w.Fw[w.vs[a] * Su + b]
                w.Fst[a * Su + b] = f if f > 0.0 else 0.0
                tot = tot + w.Fst[a * Su + b] * m.ws[b]
        if tot > 0.0:
            wstart = True
            for i in range(nv * Su):
                w.Fst[i] = w.Fst[i] * (W / tot)
    for it in range(HERTZ_MAXIT):
        ok = _lcp(nv, Su, J, m.ws, W, wstart, w, &d)
        if not ok:
            st = st | 8
        for i in range(nv * Su):
            w.Fst[i] = w.F[i]
        wstart = True
        if m.kappa == 0.0:
            converged = True
            break
        if it > 0:
            diff = 0.0
            for i in range(nv * Su):
                f = fabs(w.F[i] - w.Fold[i])
                if f > diff:
                    diff = f
            if diff <= HERTZ_TOL * W:
                converged = True
                break
        for i in range(nv * Su):
            w.Fold[i] = w.F[i]
            f0 = w.F[i] if w.F[i] > floor_ else floor_
            w.lam[i] = w.lam0[i // Su] - m.kappa * (log(f0) + 1.0)
            w.es[i] = w.e[i] + m.kappa * f0
    if not converged:
        st = st | 1
    for j in range(J):
        loads[j] = 0.0
    for b in range(Su):
        n = 0
        for a in range(nv):
            if w.F[a * Su + b] > 0.0:
                w.idx[n] = a
                n = n + 1
        if n > 0:
            for a in range(n):
                for c in range(n):
                    if a != c:
                        w.Mat[a * n + c] = w.Cs[w.idx[a] * J + w.idx[c]]
                    elif m.kappa != 0.0:
                        w.Mat[a * n + c] = w.lam0[w.idx[a]] - m.kappa * (log(w.F[w.idx[a] * Su + b]) + 1.0)
                    else:
                        w.Mat[a * n + c] = w.lam0[w.idx[a]]
                w.r1[a] = 1.0
                w.r2[a] = 0.0
            _gauss2(n, w.Mat, w.r1, w.r2)
            sumA = 0.0
            for a in range(n):
                sumA = sumA + w.r1[a]
            s1 = s1 + m.ws[b] * sumA
        for a in range(nv):
            f = w.F[a * Su + b]
            if f > 0.0:
                j = w.vs[a]
                loads[j] = loads[j] + m.ws[b] * f
                p = m.pfac[k * J + j] * sqrt(f)
                if p > pm:
                    pm = p
    for i in range(J * Su):
        w.Fw[i] = 0.0
    for a in range(nv):
        j = w.vs[a]
        for b in range(Su):
            w.Fw[j * Su + b] = w.F[a * Su + b]
        if m.kind[k * J + j] != 0:
            ex = ex + loads[j]
    ste[0] = d + m.cw * W
    ktan[0] = 1.0 / (m.cw + 1.0 / s1)
    pmax[0] = pm
    ext[0] = ex / W
    if d > m.edge:
        st = st | 2
    if not (ste[0] == ste[0]) or ste[0] == INFINITY or ste[0] == -INFINITY:
        st = st | 4
    status[0] = st


cdef class _MeshHold:
    """Keeps the arrays a Mesh struct points into alive (and contiguous)."""
    cdef public object gap0, roll1, roll2, lam0, pfac, kind, C, zs, ws


cdef Mesh _mesh(object md, _MeshHold h):
    cdef Mesh m
    cdef const double[:, ::1] gap0
    cdef const double[:, ::1] roll1
    cdef const double[:, ::1] roll2
    cdef const double[:, ::1] lam0
    cdef const double[:, ::1] pfac
    cdef const long[:, ::1] kind
    cdef const double[:, :, ::1] C
    cdef const double[::1] zs
    cdef const double[::1] ws
    S = md.crown_z_m.shape[0]
    wt = getattr(md, "slice_weight", None)
    wt = np.ones(S) if wt is None else np.asarray(wt, dtype=float)
    sel = np.flatnonzero(wt > 0.0)
    h.gap0 = np.ascontiguousarray(md.gap0, dtype=float)
    h.roll1 = np.ascontiguousarray(md.roll1, dtype=float)
    h.roll2 = np.ascontiguousarray(md.roll2, dtype=float)
    h.lam0 = np.ascontiguousarray(md.lam0, dtype=float)
    h.pfac = np.ascontiguousarray(md.pfac, dtype=float)
    h.kind = np.ascontiguousarray(md.kind, dtype=np.int64)
    h.C = np.ascontiguousarray(md.C, dtype=float)
    h.zs = np.ascontiguousarray(np.asarray(md.crown_z_m, dtype=float)[sel])
    h.ws = np.ascontiguousarray(wt[sel])
    gap0 = h.gap0
    roll1 = h.roll1
    roll2 = h.roll2
    lam0 = h.lam0
    pfac = h.pfac
    kind = h.kind
    C = h.C
    zs = h.zs
    ws = h.ws
    m.M = gap0.shape[0]
    m.J = gap0.shape[1]
    m.S = S
    m.Su = zs.shape[0]
    m.gap0 = &gap0[0, 0]
    m.roll1 = &roll1[0, 0]
    m.roll2 = &roll2[0, 0]
    m.lam0 = &lam0[0, 0]
    m.pfac = &pfac[0, 0]
    m.kind = &kind[0, 0]
    m.C = &C[0, 0, 0]
    m.zs = &zs[0]
    m.ws = &ws[0]
    m.Ls = md.slice_width_m
    m.kappa = md.kappa
    m.cw = md.windup_m_per_N
    m.edge = md.window_edge_gap_m
    return m


cdef Work _alloc(int J, int Su) noexcept nogil:
    cdef Work w
    cdef int n = J * Su
    w.vs = <int*>malloc(J * sizeof(int))
    w.e = <double*>malloc(n * sizeof(double))
    w.es = <double*>malloc(n * sizeof(double))
    w.lam = <double*>malloc(n * sizeof(double))
    w.lam0 = <double*>malloc(J * sizeof(double))
    w.Cs = <double*>malloc(J * J * sizeof(double))
    w.F = <double*>malloc(n * sizeof(double))
    w.Fs = <double*>malloc(n * sizeof(double))
    w.Fold = <double*>malloc(n * sizeof(double))
    w.Fst = <double*>malloc(n * sizeof(double))
    w.Fw = <double*>malloc(n * sizeof(double))
    w.A = <int*>malloc(n * sizeof(int))
    w.crown = <double*>malloc(Su * sizeof(double))
    w.Mat = <double*>malloc(J * J * sizeof(double))
    w.r1 = <double*>malloc(J * sizeof(double))
    w.r2 = <double*>malloc(J * sizeof(double))
    w.av = <double*>malloc(n * sizeof(double))
    w.bv = <double*>malloc(n * sizeof(double))
    w.idx = <int*>malloc(J * sizeof(int))
    cdef int i
    for i in range(n):
        w.Fw[i] = 0.0
    return w


cdef void _free(Work* w) noexcept nogil:
    free(w.vs); free(w.e); free(w.es); free(w.lam); free(w.lam0); free(w.Cs); free(w.F); free(w.Fs)
    free(w.Fold); free(w.Fst); free(w.Fw); free(w.A); free(w.crown); free(w.Mat); free(w.r1); free(w.r2)
    free(w.av); free(w.bv); free(w.idx)


cdef inline void _crown(const Mesh* m, const Design* d, Work* w) noexcept nogil:
    cdef int s
    cdef double z
    for s in range(m.Su):
        z = m.zs[s]
        w.crown[s] = d.cb1 * (2.0 * z / d.b1) * (2.0 * z / d.b1) + d.cb2 * (2.0 * z / d.b2) * (2.0 * z / d.b2)




cdef double _golden(const Mesh* fm, int k_star, int stride, double sign, const Design* ds,
                    double W, Work* w, double* loads, double* pmax, long* status) noexcept nogil:
    """Golden-section refinement on the fine grid (see _lsa_coupled_twin._golden)."""
    cdef double a = (k_star - 1.0) * stride, b = (k_star + 1.0) * stride
    cdef double x1 = b - GOLD * (b - a), x2 = a + GOLD * (b - a)
    cdef double g1, g2, ge, best, na, nb, nx1, nx2, ste, ktan, pm, ex
    cdef long st
    cdef int idx
    cdef bint left
    idx = (<int>floor(x1 + 0.5)) % fm.M
    if idx < 0:
        idx = idx + fm.M
    _solve(fm, idx, ds, W, w, True, &ste, &ktan, &pm, &ex, &st, loads)
    g1 = sign * ste
    if pm > pmax[0]:
        pmax[0] = pm
    status[0] = status[0] | st
    idx = (<int>floor(x2 + 0.5)) % fm.M
    if idx < 0:
        idx = idx + fm.M
    _solve(fm, idx, ds, W, w, True, &ste, &ktan, &pm, &ex, &st, loads)
    g2 = sign * ste
    if pm > pmax[0]:
        pmax[0] = pm
    status[0] = status[0] | st
    best = g1 if g1 > g2 else g2
    while b - a > 2.0:
        left = g1 >= g2 or floor(x1 + 0.5) == floor(x2 + 0.5)
        if left:
            na = a
            nb = x2
            nx1 = nb - GOLD * (nb - na)
            nx2 = x1
            idx = <int>floor(nx1 + 0.5)
        else:
            na = x1
            nb = b
            nx1 = x2
            nx2 = na + GOLD * (nb - na)
            idx = <int>floor(nx2 + 0.5)
        idx = idx % fm.M
        if idx < 0:
            idx = idx + fm.M
        _solve(fm, idx, ds, W, w, True, &ste, &ktan, &pm, &ex, &st, loads)
        ge = sign * ste
        if pm > pmax[0]:
            pmax[0] = pm
        status[0] = status[0] | st
        if left:
            g2 = g1
            g1 = ge
        else:
            g1 = g2
            g2 = ge
        a = na
        b = nb
        x1 = nx1
        x2 = nx2
        if ge > best:
            best = ge
    return sign * best


def evaluate_batch(coarse, fine, double[:, ::1] rows, long[::1] kinds, double[::1] kargs,
                   double W, int nh, bint converged, int threads=1):
    """Objectives of n designs (same contract as gearmod._lsa_coupled_twin.evaluate_batch)."""
    cdef _MeshHold hc = _MeshHold(), hf = _MeshHold()
    cdef Mesh cm = _mesh(coarse, hc)
    cdef Mesh fm = _mesh(fine, hf)
    cdef Py_ssize_t n = rows.shape[0], r
    cdef int M = cm.M, k, i, stride = fm.M // cm.M
    cdef double[:, ::1] ste = np.empty((n, M))
    cdef double[::1] ppte = np.empty(n), smean = np.empty(n), kmean = np.empty(n)
    cdef double[::1] smax = np.empty(n), smin = np.empty(n)
    cdef double[::1] pmax = np.zeros(n), ext = np.zeros(n)
    cdef double[:, ::1] sh = np.zeros((n, nh)), kh = np.zeros((n, nh))
    cdef long[::1] status = np.zeros(n, dtype=np.int64)
    cdef double[:, ::1] ctab = np.cos(2.0 * np.pi * np.outer(np.arange(1, nh + 1), np.arange(M)) / M)
    cdef double[:, ::1] stab = np.sin(2.0 * np.pi * np.outer(np.arange(1, nh + 1), np.arange(M)) / M)
    cdef Work w
    cdef Design* ds
    cdef double* loads
    cdef double* sc
    cdef long* sl
    cdef int* kx
    cdef double hi, lo, re_, im_, re2, im2, kv, acc, v
    if kinds.shape[0] != 4 or kargs.shape[0] != 4:
        raise ValueError("kinds and kargs must have 4 entries")
    if cm.J != fm.J or cm.Su != fm.Su:
        raise ValueError("coarse and fine mesh data must have the same slots and slices")
    with nogil, parallel(num_threads=threads if threads > 0 else 1):
        w = _alloc(cm.J, cm.Su)
        loads = <double*>malloc(cm.J * sizeof(double))
        ds = <Design*>malloc(sizeof(Design))
        sc = <double*>malloc(4 * sizeof(double))
        sl = <long*>malloc(sizeof(long))
        kx = <int*>malloc(4 * sizeof(int))
        for r in prange(n, schedule="static"):
            _design(rows, r, kinds, kargs, ds)
            _crown(&cm, ds, &w)
            pmax[r] = 0.0
            ext[r] = 0.0
            status[r] = 0
            for k in range(M):
                _solve(&cm, k, ds, W, &w, k > 0, &sc[0], &sc[1], &sc[2], &sc[3], sl, loads)
                ste[r, k] = sc[0]
                if sc[2] > pmax[r]:
                    pmax[r] = sc[2]
                ext[r] = ext[r] + sc[3]
                status[r] = status[r] | sl[0]
            hi = ste[r, 0]
            lo = ste[r, 0]
            acc = 0.0
            kv = 0.0
            for k in range(M):
                acc = acc + ste[r, k]
                kv = kv + W / ste[r, k]
                if ste[r, k] > hi:
                    hi = ste[r, k]
                if ste[r, k] < lo:
                    lo = ste[r, k]
            smean[r] = acc / M
            kmean[r] = kv / M
            ext[r] = ext[r] / M
            if converged:
                sc[2] = pmax[r]
                sl[0] = status[r]
                for i in range(2):
                    _topk(&ste[r, 0], M, 1.0 if i == 0 else -1.0, kx)
                    for k in range(NTOP):
                        if kx[k] >= 0:
                            v = _golden(&fm, kx[k], stride, 1.0 if i == 0 else -1.0, ds, W, &w, loads,
                                        &sc[2], sl)
                            if i == 0 and v > hi:
                                hi = v
                            if i == 1 and v < lo:
                                lo = v
                pmax[r] = sc[2]
                status[r] = sl[0]
            ppte[r] = hi - lo
            smax[r] = hi
            smin[r] = lo
            for i in range(nh):
                re_ = 0.0
                im_ = 0.0
                re2 = 0.0
                im2 = 0.0
                for k in range(M):
                    re_ = re_ + ste[r, k] * ctab[i, k]
                    im_ = im_ + ste[r, k] * stab[i, k]
                    re2 = re2 + (W / ste[r, k]) * ctab[i, k]
                    im2 = im2 + (W / ste[r, k]) * stab[i, k]
                sh[r, i] = 2.0 * sqrt(re_ * re_ + im_ * im_) / M
                kh[r, i] = 2.0 * sqrt(re2 * re2 + im2 * im2) / M
        _free(&w)
        free(loads)
        free(ds)
        free(sc)
        free(sl)
        free(kx)
    return {
        "ppte_m": np.asarray(ppte),
        "ste_max_m": np.asarray(smax),
        "ste_min_m": np.asarray(smin),
        "ste_mean_m": np.asarray(smean),
        "ste_harmonics_m": np.asarray(sh),
        "k_mean_N_per_m": np.asarray(kmean),
        "k_harmonics_N_per_m": np.asarray(kh),
        "max_pressure_Pa": np.asarray(pmax),
        "extended_load_fraction": np.asarray(ext),
        "status": np.asarray(status),
    }


def evaluate_positions(mesh, double[::1] row, long[::1] kinds, double[::1] kargs, double W):
    """Every position of ``mesh`` for one design (same contract as the twin)."""
    cdef _MeshHold h = _MeshHold()
    cdef Mesh m = _mesh(mesh, h)
    cdef int M = m.M, k
    cdef double[:, ::1] rows = np.ascontiguousarray(np.asarray(row)[None, :])
    cdef double[::1] ste = np.empty(M), ktan = np.empty(M), pmax = np.empty(M), ext = np.empty(M)
    cdef double[:, ::1] loads = np.zeros((M, m.J))
    cdef long[::1] status = np.zeros(M, dtype=np.int64)
    cdef Design ds
    cdef Work w
    _design(rows, 0, kinds, kargs, &ds)
    w = _alloc(m.J, m.Su)
    _crown(&m, &ds, &w)
    for k in range(M):
        _solve(&m, k, &ds, W, &w, k > 0, &ste[k], &ktan[k], &pmax[k], &ext[k], &status[k], &loads[k, 0])
    _free(&w)
    return {"ste_m": np.asarray(ste), "k_tangent_N_per_m": np.asarray(ktan), "loads_N": np.asarray(loads),
            "max_pressure_Pa": np.asarray(pmax), "extended_load_fraction": np.asarray(ext),
            "status": np.asarray(status)}
