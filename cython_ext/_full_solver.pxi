# Included by cython_ext/lsa_kernel.pyx (textually: it uses the kernel's Mesh, Work, _base_sep,
# _base_sep_r, _hertz_done, _finish and constants).
#
# Solver (c): SOLVER_FULL, the full (slot x slice) spring matrix.
#
# Mesh data with a dense spring matrix C_full (M, J*S, J*S) [m/N], flat index j*S + s, the Hertz
# constant part on its diagonal: --face-coupling elastic (gearmod/compliance/face_coupling.py
# elastic_mesh_data) and --stiffness fe3d (gearmod/compliance/fe3d_pair.py fe3d_mesh_data). The
# springs (slot, slice) of the slots inside the window are flattened into ONE block of the coupled
# LCP, so the face and neighbour-tooth coupling enter one complementarity problem:
#
#     gap = e + C F - delta >= 0,   F >= 0,   F^T gap = 0,   sum F = W
#
# solved by the same primal active-set method as the per-slice coupled solver (_lcp, Lawson-Hanson
# pivoting, one index in or out per step) inside the same Hertz Newton linearisation and stop rule
# (_hertz_done). Twin: gearmod/_lsa_twin.py _solve_full_one (lcp_solve with one block, _hertz_lcp),
# step for step; parity 1e-9 relative (tests/unit/test_full_solver.py). Every slice is solved
# (slice weights 1, checked in _mesh). Phased (helical) mesh data: a slot is solved when any of its
# slices is inside the window; its other slices keep their BIG_GAP_M separations and stay unloaded;
# pressure and extended load per spring.
#
# Work space: the per-spring arrays of the other solvers (e, es, lam, lam0, F, Fold, Fw, Fs, Fst, A:
# J*Su entries, = J*S here) plus the fields allocated by _alloc_full (the n x n matrices and the
# active-set index vectors), only when the mesh data are full-matrix ones.

import weakref

from libc.math cimport NAN


cdef void _gauss2_skip(int n, double* A, double* b1, double* b2) noexcept nogil:
    """_gauss2 (Gaussian elimination with partial pivoting, two right-hand sides, as the twin's
    _block_solve) skipping the updates of rows whose multiplier is exactly zero: subtracting
    0 x A[c, q] leaves a finite entry unchanged, so the result is the same bit for bit on finite
    matrices, and a block-diagonal matrix (--face-coupling elastic: no coupling between slots,
    springs ordered slot by slot) costs the sum of its blocks' eliminations, not the whole one's."""
    cdef int c, r, p, q
    cdef double mx, f, tmp, piv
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
        piv = A[c * n + c]
        for r in range(c + 1, n):
            if A[r * n + c] == 0.0:
                continue
            f = A[r * n + c] / piv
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


cdef void _free_solve(int n, int na, const double* diag, const double* rhs2, bint blk, int S,
                      Work* w) noexcept nogil:
    """M_A x = (1, rhs2_A) on the free set A = w.fidx[:na] (ascending): M_A has w.fC off the diagonal
    and ``diag`` on it; x in w.fr1, w.fr2 (in fidx order). ``blk`` (Mesh.fblk): the matrix has no
    coupling between different slots, so M_A is block-diagonal by slot (springs a S + s, slot-major)
    and each block is eliminated on its own: the same pivots and the same nonzero arithmetic as
    _gauss2_skip on the whole M_A (whose zero multipliers it skips), without visiting the zeros."""
    cdef int a, c, a0, a1, nb, bl, ia
    cdef const double* row
    if not blk:
        for a in range(na):
            ia = w.fidx[a]
            row = &w.fC[ia * n]
            for c in range(na):
                w.fM[a * na + c] = row[w.fidx[c]] if a != c else diag[ia]
            w.fr1[a] = 1.0
            w.fr2[a] = rhs2[ia]
        _gauss2_skip(na, w.fM, w.fr1, w.fr2)
        return
    a0 = 0
    while a0 < na:
        bl = w.fidx[a0] // S
        a1 = a0 + 1
        while a1 < na and w.fidx[a1] // S == bl:
            a1 = a1 + 1
        nb = a1 - a0
        for a in range(nb):
            ia = w.fidx[a0 + a]
            row = &w.fC[ia * n]
            for c in range(nb):
                w.fM[a * nb + c] = row[w.fidx[a0 + c]] if a != c else diag[ia]
            w.fr1[a0 + a] = 1.0
            w.fr2[a0 + a] = rhs2[ia]
        _gauss2_skip(nb, w.fM, &w.fr1[a0], &w.fr2[a0])
        a0 = a1


cdef void _alloc_full(Work* w, int n) noexcept nogil:
    """The full solver's work space for n = J*S springs (n = 0: none, every pointer NULL)."""
    cdef size_t nn = (<size_t>n) * (<size_t>n) * sizeof(double)
    w.nfull = n
    w.fC = NULL
    w.fM = NULL
    w.fr1 = NULL
    w.fr2 = NULL
    w.fidx = NULL
    w.fg = NULL
    if n <= 0:
        return
    w.fC = <double*>malloc(nn)
    w.fM = <double*>malloc(nn)
    w.fr1 = <double*>malloc(n * sizeof(double))
    w.fr2 = <double*>malloc(n * sizeof(double))
    w.fidx = <int*>malloc(n * sizeof(int))
    w.fg = <int*>malloc(n * sizeof(int))


cdef inline bint _full_ok(const Work* w) noexcept nogil:
    """False when a full-solver work space was asked for and any part of it is missing."""
    return w.nfull <= 0 or not (w.fC == NULL or w.fM == NULL or w.fr1 == NULL or w.fr2 == NULL
                                or w.fidx == NULL or w.fg == NULL)


cdef inline void _free_full(Work* w) noexcept nogil:
    free(w.fC); free(w.fM); free(w.fr1); free(w.fr2); free(w.fidx); free(w.fg)
    w.fC = NULL
    w.fM = NULL
    w.fr1 = NULL
    w.fr2 = NULL
    w.fidx = NULL
    w.fg = NULL
    w.nfull = 0


cdef bint _lcp_full(int n, int S, bint blk, double W, bint warm, Work* w, double* d_out) noexcept nogil:
    """Primal active-set solve of the flattened LCP (twin: lcp_solve with one block of weight 1).

    Springs i < n with shifted separations w.es, diagonal compliances w.lam and the off-diagonal
    matrix w.fC (n x n, zero diagonal). Cold start (``warm`` False): the first-touching spring
    carries W; warm: the feasible start w.Fst (F >= 0, sum F = W). Loads in w.F, delta in d_out;
    False at the LCP_MAXIT cap (the caller sets STATUS_LCP). ``blk``: no coupling between slots
    (_free_solve; a gap sums the loads of its own slot only: the other terms are exact zeros).
    """
    cdef int a, c, na, i, ia, it, jm, i0, c0, c1, cb
    cdef double sa, sb, d = 0.0, g, gmin, tol, alpha, t, emin
    cdef const double* row
    cdef bint neg
    if not warm:
        emin = INFINITY
        i0 = 0
        for i in range(n):
            if w.es[i] < emin:
                emin = w.es[i]
                i0 = i
            w.F[i] = 0.0
        w.F[i0] = W
    else:
        for i in range(n):
            w.F[i] = w.Fst[i]
    for i in range(n):
        w.A[i] = 1 if w.F[i] > 0.0 else 0
    for it in range(LCP_MAXIT):
        # equality-constrained solve on the free set: F_A = delta M_A^-1 1 - M_A^-1 es_A
        na = 0
        for i in range(n):
            if w.A[i]:
                w.fidx[na] = i
                na = na + 1
        _free_solve(n, na, w.lam, w.es, blk, S, w)
        sa = 0.0
        sb = 0.0
        for a in range(na):
            sa = sa + w.fr1[a]
            sb = sb + w.fr2[a]
        d = (W + sb) / sa
        neg = False
        for i in range(n):
            w.Fs[i] = 0.0
        for a in range(na):
            ia = w.fidx[a]
            w.Fs[ia] = d * w.fr1[a] - w.fr2[a]
            if w.Fs[ia] < 0.0:
                neg = True
        if not neg:
            for i in range(n):
                w.F[i] = w.Fs[i]
            # gaps of the fixed springs (only the free ones carry load)
            gmin = 0.0
            jm = -1
            tol = -GAP_TOL * fabs(d)
            c0 = 0
            c1 = 0 if blk else na
            cb = -1
            for i in range(n):
                if w.A[i]:
                    continue
                g = w.es[i]
                row = &w.fC[i * n]
                if blk and i // S != cb:  # the free springs of i's slot: fidx[c0:c1] (both ascending)
                    cb = i // S
                    c0 = c1
                    while c0 < na and w.fidx[c0] // S < cb:
                        c0 = c0 + 1
                    c1 = c0
                    while c1 < na and w.fidx[c1] // S == cb:
                        c1 = c1 + 1
                for c in range(c0, c1):
                    g = g + row[w.fidx[c]] * w.F[w.fidx[c]]
                g = g - d
                if g < tol and g < gmin:
                    gmin = g
                    jm = i
            if jm < 0:
                d_out[0] = d
                return True
            w.A[jm] = 1
            continue
        # step towards Fs until the first free load reaches zero; drop it
        alpha = 1.0
        jm = -1
        for i in range(n):
            if w.A[i] and w.Fs[i] < 0.0:
                t = w.F[i] / (w.F[i] - w.Fs[i])
                if t < alpha:
                    alpha = t
                    jm = i
        for i in range(n):
            w.F[i] = w.F[i] + alpha * (w.Fs[i] - w.F[i]) if w.A[i] else 0.0
        if jm < 0:  # cannot happen (some Fs < 0 <= F); guard, as the twin
            for i in range(n):
                if jm < 0 and w.A[i] and w.Fs[i] < 0.0:
                    jm = i
        w.F[jm] = 0.0
        w.A[jm] = 0
    d_out[0] = d
    return False


cdef void _solve_full(const Mesh* m, int k, const Design* ds, double W, Work* w, bint warm, bint detail,
                      double* ste, double* ktan, double* pmax, double* ext, long* status,
                      double* loads) noexcept nogil:
    """Equilibrium at mesh position k with the full spring matrix (twin: _solve_full_one).

    Springs (valid slot a, slice s), flat index i = a S + s, matrix index g = j S + s; separations
    as the springs solver (phased: per slice, _base_sep_r), the diagonal of C_full[k] as the
    constant compliance λ0 (Hertz-linearised λ0 − κ(ln F + 1), loads floored at FLOOR W/S), the
    off-diagonal entries as the coupling. Warm start: the previous solve's loads rescaled to W.
    ``ktan`` only with ``detail`` (NaN when nothing is loaded); ``loads`` (J,) always.
    """
    cdef int J = m.J, S = m.Su, N = m.J * m.Su, kJ = k * m.J
    cdef int j, s, a, c, i, it, nv = 0, n, na, q, gi, c0, c1
    cdef double floor_ = FLOOR * W / m.S, Fref = W / m.S, kap = m.kappa
    cdef double d = 0.0, f0, f, tot, diff, dprev = INFINITY, s1 = 0.0, pm = 0.0, ex = 0.0, p, base = 0.0
    cdef double ev, l0
    cdef const double* Ck = m.Cf + (<size_t>k) * (<size_t>N) * (<size_t>N)
    cdef const double* row
    cdef bint converged = False, ok, wstart, inside
    cdef long st = 0
    for j in range(J):
        if m.phased:
            inside = False
            for s in range(S):
                if m.gap0[(kJ + j) * S + s] < BIG_HALF:
                    inside = True
                    break
        else:
            inside = m.gap0[kJ + j] < BIG_HALF
        if inside:
            w.vs[nv] = j
            nv = nv + 1
    n = nv * S
    for j in range(J):
        loads[j] = 0.0
    if n == 0:  # nothing inside the window: no equilibrium (STATUS_NONFINITE from _finish)
        for i in range(N):
            w.Fw[i] = 0.0
        if detail:
            ktan[0] = NAN
        pmax[0] = 0.0
        ext[0] = 0.0
        _finish(m, NAN, W, ste, &st)
        status[0] = st
        return
    for a in range(nv):
        j = w.vs[a]
        if not m.phased:
            base = _base_sep(m, kJ + j, ds)
        for s in range(S):
            i = a * S + s
            gi = j * S + s
            w.fg[i] = gi
            ev = (_base_sep_r(m, (kJ + j) * S + s, ds) if m.phased else base) + w.crown[s]
            l0 = Ck[gi * N + gi]
            w.e[i] = ev
            w.lam0[i] = l0
            if kap == 0.0:
                w.lam[i] = l0
                w.es[i] = ev
            else:
                f0 = w.Fw[gi] if warm else Fref
                if f0 <= floor_:
                    f0 = floor_
                w.lam[i] = l0 - kap * (gm_log1(f0) + 1.0)
                w.es[i] = ev + kap * f0
    for a in range(n):  # the off-diagonal matrix (m.fblk: only the slot blocks, the rest is never read)
        row = &Ck[w.fg[a] * N]
        c0 = (a // S) * S if m.fblk else 0
        c1 = c0 + S if m.fblk else n
        for c in range(c0, c1):
            w.fC[a * n + c] = row[w.fg[c]] if a != c else 0.0
    # feasible warm start of the active set: the previous loads rescaled to W
    wstart = False
    if warm:
        tot = 0.0
        for i in range(n):
            f = w.Fw[w.fg[i]]
            w.Fst[i] = f if f > 0.0 else 0.0
            tot = tot + w.Fst[i]
        if tot > 0.0:
            wstart = True
            f = W / tot
            for i in range(n):
                w.Fst[i] = w.Fst[i] * f
    for it in range(m.hertz_maxit):
        ok = _lcp_full(n, S, m.fblk, W, wstart, w, &d)
        if not ok:
            st = st | ST_LCP
        for i in range(n):
            w.Fst[i] = w.F[i]
        wstart = True
        diff = 0.0
        if it > 0:
            for i in range(n):
                f = fabs(w.F[i] - w.Fold[i])
                if f > diff:
                    diff = f
        if kap == 0.0 or _hertz_done(it, diff, dprev, W):
            converged = True
            break
        dprev = diff
        for i in range(n):
            w.Fold[i] = w.F[i]
            f0 = w.F[i]
            if f0 <= floor_:
                f0 = floor_
            w.lam[i] = w.lam0[i] - kap * (gm_log1(f0) + 1.0)
            w.es[i] = w.e[i] + kap * f0
    if not converged:
        st = st | ST_HERTZ
    if detail:  # tangent stiffness: 1ᵀ M_t⁻¹ 1 over the loaded springs
        na = 0
        for i in range(n):
            w.Fold[i] = 0.0  # second right-hand side: zeros
            if w.F[i] > 0.0:
                w.fidx[na] = i
                na = na + 1
                w.Fs[i] = w.lam0[i] - kap * (gm_log1(w.F[i]) + 1.0) if kap != 0.0 else w.lam0[i]
        _free_solve(n, na, w.Fs, w.Fold, m.fblk, S, w)
        for a in range(na):
            s1 = s1 + w.fr1[a]
        ktan[0] = 1.0 / (m.cw + 1.0 / s1) if na > 0 and s1 > 0.0 else NAN
    for i in range(N):  # the warm start of the next position: these loads, zero outside the window
        w.Fw[i] = 0.0
    for a in range(nv):
        j = w.vs[a]
        for s in range(S):
            i = a * S + s
            f = w.F[i]
            w.Fw[w.fg[i]] = f
            loads[j] = loads[j] + f
            if f > 0.0:
                q = (kJ + j) * S + s if m.phased else kJ + j
                p = m.pfac[q] * sqrt(f)
                if p > pm:
                    pm = p
                if m.phased and m.kind[q] != 0:
                    ex = ex + f
        if not m.phased and m.kind[kJ + j] != 0:
            ex = ex + loads[j]
    pmax[0] = pm
    ext[0] = ex / W
    _finish(m, d, W, ste, &st)
    status[0] = st


_FBLK_CACHE = {}


def _slot_blocks(md, Cf, int M, int J, int S):
    """1 when the full matrix Cf (M, J*S, J*S) couples no two different slots (Mesh.fblk), else 0;
    remembered per mesh data object (a weak reference: the scan reads all of Cf once, not per load)."""
    hit = _FBLK_CACHE.get(id(md))
    if hit is not None and hit[0]() is md:
        return hit[1]
    Cr = Cf.reshape(M, J, S, J, S)
    pairs = [(j, l) for j in range(J) for l in range(J) if j != l]
    flag = 0 if any(np.any(Cr[0, j, :, l, :]) for j, l in pairs) \
        or any(np.any(Cr[:, j, :, l, :]) for j, l in pairs) else 1
    try:
        ref = weakref.ref(md)
    except TypeError:  # not weakly referenceable: not remembered
        return flag
    if len(_FBLK_CACHE) >= _CACHE_MAX:
        _FBLK_CACHE.pop(next(iter(_FBLK_CACHE)))
    _FBLK_CACHE[id(md)] = (ref, flag)
    return flag
