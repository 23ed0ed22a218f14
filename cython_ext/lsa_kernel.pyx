# cython: language_level=3
"""Compiled load-sharing kernel of gearmod (model: gearmod/contact.py, MODEL.md §3).

Evaluates batches of designs over the mesh cycle without the GIL (OpenMP over designs).
Its NumPy twin, gearmod/_lsa_twin.py, implements the same algorithm step for step and
is the test oracle (parity to 1e-9 relative on seeded random designs;
tests/unit/test_kernel_parity.py). Speed (studies/benchmarks/bench_kernel.py):

- mirrored face slices are solved once with weight 2 (MeshData.slice_weight);
- 1/λ is stored per spring (multiplications in the Newton sums and loads), unloaded
  springs take the tabulated floor compliance (no log, no division);
- the piecewise-linear Newton skips its confirming pass when the active set cannot
  change (bitwise the same result); the Hertz Newton stops predictively once its
  observed quadratic rate makes the next change negligible (twin alike);
- the golden section reuses values of repeated fine indices (twin alike);
- batch mode computes neither the tangent stiffness nor per-slot loads.
"""

import numpy as np

cimport cython
from cython.parallel cimport parallel, prange
from libc.math cimport fabs, floor, log, sqrt, cos, sin, M_PI, INFINITY
from libc.stdlib cimport malloc, free

cdef double HERTZ_QUAD = 1e-6  # predictive stop only once the load changes are below this x W ...
cdef double HERTZ_PRED = 1e-3  # ... and the predicted next change is below this x HERTZ_TOL x W
include "_lsa_common.pxi"


cdef struct Mesh:
    int M
    int J
    int S  # face slices of the model (floor and cold-start loads are per slice of W/S)
    int Su  # slices actually solved (weight > 0, contact.MeshData.slice_weight)
    const double* gap0
    const double* roll1
    const double* roll2
    const double* lam0
    const double* pfac
    const long* kind
    const double* lfl  # (M, J) compliance of a spring at the load floor: lam0 - kappa (ln floor + 1)
    const double* ilfl  # (M, J) its inverse
    const double* crown_z  # (Su,) face positions of the solved slices
    const double* swt  # (Su,) their multiplicities
    double kappa
    double cw
    double edge


cdef struct Work:
    double* e  # separation of each spring (slot x solved slice)
    double* es  # separation shifted by the Hertz linearisation (kappa F_n)
    double* lam  # tangent compliance of the linearisation
    double* ilam  # 1 / lam
    double* wil  # weight / lam
    double* wt  # weight (multiplicity) of each spring
    double* lam0
    double* F
    double* Fold
    double* Fw  # (J, Su) warm-start loads
    double* crown  # (Su,)
    double* kv  # (M,) stiffness samples of the batch loop
    int* slot


cdef inline double _pl_solve(int n, const double* e, const double* lam, const double* wil, double W, double d0, bint warm) noexcept nogil:
    """Root of sum w max(0, d - e)/lam = W: Newton on the convex piecewise-linear left side.

    Cold start at the first-touching spring carrying W alone (right of the root); a warm
    start d0 may lie on either side: one step from the left lands right of the root
    (convexity), after which the iterates decrease monotonically to the exact root.

    Early exit (not in the twin, result bitwise identical): when no separation lies
    between the current iterate and the Newton step, the active set at the step is the
    one just summed, so the twin's confirming pass would recompute the same sums in the
    same order and return the same value; it is skipped.
    """
    cdef int i, i0 = 0, it
    cdef double emin = INFINITY, d, dn, s1, s2, elo, ehi, ei
    if warm:
        d = d0
    else:
        for i in range(n):
            if e[i] < emin:
                emin = e[i]
                i0 = i
        d = e[i0] + W * lam[i0]
    for it in range(200):
        s1 = 0.0
        s2 = 0.0
        elo = -INFINITY  # largest active separation
        ehi = INFINITY  # smallest inactive separation
        for i in range(n):
            ei = e[i]
            if ei < d:
                s1 = s1 + wil[i]
                s2 = s2 + ei * wil[i]
                if ei > elo:
                    elo = ei
            elif ei < ehi:
                ehi = ei
        if s1 == 0.0:  # warm start left of every spring: restart cold
            for i in range(n):
                if e[i] < emin:
                    emin = e[i]
                    i0 = i
            d = e[i0] + W * lam[i0]
            continue
        dn = (W + s2) / s1
        if it > 0 and dn >= d:
            d = dn
            break
        d = dn
        if elo < dn and ehi >= dn:  # same active set at dn: the next pass returns dn again
            break
    return d


cdef void _solve(const Mesh* m, int k, const Design* ds, double W, Work* w, bint warm, bint detail,
                 double* ste, double* ktan, double* pmax, double* ext, long* status,
                 double* loads) noexcept nogil:
    """Equilibrium at mesh position k (see gearmod/_lsa_twin.solve_positions).

    Load-dependent Hertz by Newton: each spring's law F(λ0 − κ ln F) = d − e is linearised
    at the current load F_n (tangent compliance λ0 − κ(ln F_n + 1), separation shifted by
    κ F_n), which keeps every iterate an exact piecewise-linear complementarity solve.
    Stops when the loads change by <= HERTZ_TOL W, or earlier when the observed quadratic
    rate (C = Δ_n / Δ_{n-1}²) predicts a next change Δ_n³/Δ_{n-1}² <= 1e-3 HERTZ_TOL W
    (with Δ_n <= 1e-6 W and contracting): that saves the confirming pass of most solves
    and leaves the loads within ~1e-16 W of the fixed point.
    ``w.Fw`` holds the warm-start loads (the previous position's) when ``warm``. Springs
    at the load floor (unloaded ones) take the compliance and its inverse from the mesh
    tables ``lfl``/``ilfl`` (same formula, evaluated once per batch). ``ktan`` and the
    per-slot ``loads`` are only computed with ``detail`` (the batch needs neither; the
    extended-load fraction is accumulated directly).
    """
    cdef int J = m.J, Su = m.Su
    cdef int j, s, i, it, nv = 0, kJ = k * J
    cdef double g0, r1, r2, base, d = 0.0, floor_ = FLOOR * W / m.S, Fref = W / m.S
    cdef double diff, f, s1, lt, p, pm = 0.0, ex = 0.0, f0, lj, fm, l0, lam, ev, kap = m.kappa
    cdef double il, lfl, ilfl, dprev = INFINITY
    cdef double* tmp
    cdef bint converged = False
    cdef long st = 0
    for j in range(J):
        g0 = m.gap0[kJ + j]
        if g0 >= BIG_HALF:
            continue
        r1 = m.roll1[kJ + j]
        r2 = m.roll2[kJ + j]
        base = g0 + _relief(r1, ds.ts1, ds.ta1, ds.tip1, ds.rs1, ds.rm1, ds.re1, ds.tk1, ds.rk1) \
                  + _relief(r2, ds.ts2, ds.ta2, ds.tip2, ds.rs2, ds.rm2, ds.re2, ds.tk2, ds.rk2)
        l0 = m.lam0[kJ + j]
        lfl = m.lfl[kJ + j]
        ilfl = m.ilfl[kJ + j]
        for s in range(Su):
            ev = base + w.crown[s]
            w.slot[nv] = j
            w.e[nv] = ev
            w.lam0[nv] = l0
            w.wt[nv] = m.swt[s]
            if kap == 0.0:
                lam = l0
                il = ilfl
                w.es[nv] = ev
            else:
                f0 = w.Fw[j * Su + s] if warm else Fref
                if f0 <= floor_:
                    f0 = floor_
                    lam = lfl
                    il = ilfl
                else:
                    lam = l0 - kap * (log(f0) + 1.0)
                    il = 1.0 / lam
                w.es[nv] = ev + kap * f0
            w.lam[nv] = lam
            w.ilam[nv] = il
            w.wil[nv] = m.swt[s] * il
            nv = nv + 1
    for it in range(HERTZ_MAXIT):
        d = _pl_solve(nv, w.es, w.lam, w.wil, W, d, it > 0)
        diff = 0.0
        for i in range(nv):
            f = (d - w.es[i]) * w.ilam[i] if w.es[i] < d else 0.0
            w.F[i] = f
            if it > 0:
                f = fabs(f - w.Fold[i])
                if f > diff:
                    diff = f
        if kap == 0.0 or (it > 0 and diff <= HERTZ_TOL * W):
            converged = True
            break
        # predictive stop (as the twin): Newton converges quadratically, the next change is
        # about C diff^2 with C = diff / dprev^2 observed; stop when that is negligible
        if it > 1 and diff < dprev and diff <= HERTZ_QUAD * W \
                and diff * diff * diff <= HERTZ_PRED * HERTZ_TOL * W * dprev * dprev:
            converged = True
            break
        dprev = diff
        for i in range(nv):
            f0 = w.F[i]
            if f0 <= floor_:  # unloaded: the tabulated floor compliance (no log, no division)
                f0 = floor_
                lam = m.lfl[kJ + w.slot[i]]
                il = m.ilfl[kJ + w.slot[i]]
            else:
                lam = w.lam0[i] - kap * (log(f0) + 1.0)
                il = 1.0 / lam
            w.lam[i] = lam
            w.es[i] = w.e[i] + kap * f0
            w.ilam[i] = il
            w.wil[i] = w.wt[i] * il
        tmp = w.Fold  # F becomes the previous iterate
        w.Fold = w.F
        w.F = tmp
    if not converged:
        st = st | 1
    s1 = 0.0
    i = 0
    for j in range(J):
        if m.gap0[kJ + j] >= BIG_HALF:
            for s in range(Su):
                w.Fw[j * Su + s] = 0.0
            if detail:
                loads[j] = 0.0
            continue
        lj = 0.0
        fm = 0.0
        for s in range(Su):
            f = w.F[i]
            w.Fw[j * Su + s] = f
            if f > 0.0:
                lj = lj + w.wt[i] * f
                if f > fm:
                    fm = f
                if detail:
                    lt = w.lam0[i] if kap == 0.0 else w.lam0[i] - kap * (log(f) + 1.0)
                    s1 = s1 + w.wt[i] / lt
            i = i + 1
        if detail:
            loads[j] = lj
        if fm > 0.0:  # pfac sqrt(F) is monotone in F: the slot's largest load gives its peak
            p = m.pfac[kJ + j] * sqrt(fm)
            if p > pm:
                pm = p
        if m.kind[kJ + j] != 0:
            ex = ex + lj
    ste[0] = d + m.cw * W
    if detail:
        ktan[0] = 1.0 / (m.cw + 1.0 / s1)
    pmax[0] = pm
    ext[0] = ex / W
    if d > m.edge:
        st = st | 2
    if not (ste[0] == ste[0]) or ste[0] == INFINITY or ste[0] == -INFINITY:
        st = st | 4
    status[0] = st


def _solved_slices(md):
    """(positions, weights) of the slices the kernel solves (weight > 0), float64 arrays."""
    w = np.asarray(md.slice_weight, dtype=np.float64)
    sel = np.flatnonzero(w > 0.0)
    return (np.ascontiguousarray(np.asarray(md.crown_z_m, dtype=np.float64)[sel]),
            np.ascontiguousarray(w[sel]))


def _floor_tables(md, double W):
    """(lfl, ilfl) (M, J): compliance at the load floor FLOOR W/S, lam0 - kappa (ln floor + 1), and 1/it."""
    lam0 = np.asarray(md.lam0, dtype=np.float64)
    if md.kappa == 0.0:
        lfl = np.ascontiguousarray(lam0)
    else:
        floor_ = FLOOR * W / md.crown_z_m.shape[0]
        lfl = np.ascontiguousarray(lam0 - md.kappa * (np.log(floor_) + 1.0))
    return lfl, np.ascontiguousarray(1.0 / lfl)


cdef Mesh _mesh(object md, const double[:, ::1] gap0, const double[:, ::1] roll1,
                const double[:, ::1] roll2, const double[:, ::1] lam0, const double[:, ::1] pfac,
                const long[:, ::1] kind, const double[::1] cz, const double[::1] sw,
                const double[:, ::1] lfl, const double[:, ::1] ilfl):
    cdef Mesh m
    m.M = gap0.shape[0]
    m.J = gap0.shape[1]
    m.S = md.crown_z_m.shape[0]
    m.Su = cz.shape[0]
    m.gap0 = &gap0[0, 0]
    m.roll1 = &roll1[0, 0]
    m.roll2 = &roll2[0, 0]
    m.lam0 = &lam0[0, 0]
    m.pfac = &pfac[0, 0]
    m.kind = &kind[0, 0]
    m.lfl = &lfl[0, 0]
    m.ilfl = &ilfl[0, 0]
    m.crown_z = &cz[0]
    m.swt = &sw[0]
    m.kappa = md.kappa
    m.cw = md.windup_m_per_N
    m.edge = md.window_edge_gap_m
    return m


cdef Work _alloc(int J, int S, int M) noexcept nogil:
    cdef Work w
    cdef int n = J * S
    w.e = <double*>malloc(n * sizeof(double))
    w.es = <double*>malloc(n * sizeof(double))
    w.lam = <double*>malloc(n * sizeof(double))
    w.ilam = <double*>malloc(n * sizeof(double))
    w.wil = <double*>malloc(n * sizeof(double))
    w.wt = <double*>malloc(n * sizeof(double))
    w.lam0 = <double*>malloc(n * sizeof(double))
    w.F = <double*>malloc(n * sizeof(double))
    w.Fold = <double*>malloc(n * sizeof(double))
    w.Fw = <double*>malloc(n * sizeof(double))
    w.crown = <double*>malloc(S * sizeof(double))
    w.kv = <double*>malloc((M if M > 0 else 1) * sizeof(double))
    w.slot = <int*>malloc(n * sizeof(int))
    return w


cdef void _free(Work* w) noexcept nogil:
    free(w.e); free(w.es); free(w.lam); free(w.ilam); free(w.wil); free(w.wt); free(w.lam0)
    free(w.F); free(w.Fold); free(w.Fw); free(w.crown); free(w.kv); free(w.slot)


cdef inline void _crown(const Mesh* m, const Design* d, Work* w) noexcept nogil:
    cdef int s
    cdef double z
    for s in range(m.Su):
        z = m.crown_z[s]
        w.crown[s] = d.cb1 * (2.0 * z / d.b1) * (2.0 * z / d.b1) + d.cb2 * (2.0 * z / d.b2) * (2.0 * z / d.b2)


cdef enum:
    GCACHE = 64  # golden-section evaluations remembered per search (one takes ~12 at stride 64)


cdef inline double _gold_eval(const Mesh* fm, double x, double sign, const Design* ds, double W,
                              Work* w, double* loads, double* pmax, long* status, int* cidx,
                              double* cval, int* nc) noexcept nogil:
    """sign * STE at fine index floor(x + 0.5) mod M; an index already evaluated in this
    search returns its first value (no solve; pressure and status already counted)."""
    cdef int idx = (<int>floor(x + 0.5)) % fm.M, c
    cdef double ste, ktan, pm, ex, g
    cdef long st
    if idx < 0:
        idx = idx + fm.M
    for c in range(nc[0]):
        if cidx[c] == idx:
            return cval[c]
    _solve(fm, idx, ds, W, w, True, False, &ste, &ktan, &pm, &ex, &st, loads)
    g = sign * ste
    if pm > pmax[0]:
        pmax[0] = pm
    status[0] = status[0] | st
    if nc[0] < GCACHE:
        cidx[nc[0]] = idx
        cval[nc[0]] = g
        nc[0] = nc[0] + 1
    return g


cdef double _golden(const Mesh* fm, int k_star, int stride, double sign, const Design* ds,
                    double W, Work* w, double* loads, double* pmax, long* status) noexcept nogil:
    """Golden-section refinement on the fine grid (see _lsa_twin._golden)."""
    cdef double a = (k_star - 1.0) * stride, b = (k_star + 1.0) * stride
    cdef double x1 = b - GOLD * (b - a), x2 = a + GOLD * (b - a)
    cdef double g1, g2, ge, best, na, nb, nx1, nx2
    cdef int cidx[GCACHE]
    cdef double cval[GCACHE]
    cdef int nc = 0
    cdef bint left
    g1 = _gold_eval(fm, x1, sign, ds, W, w, loads, pmax, status, cidx, cval, &nc)
    g2 = _gold_eval(fm, x2, sign, ds, W, w, loads, pmax, status, cidx, cval, &nc)
    best = g1 if g1 > g2 else g2
    while b - a > 2.0:
        # equal grid points are a tie: keep the left part
        left = g1 >= g2 or floor(x1 + 0.5) == floor(x2 + 0.5)
        if left:
            na = a
            nb = x2
            nx1 = nb - GOLD * (nb - na)
            nx2 = x1
            ge = _gold_eval(fm, nx1, sign, ds, W, w, loads, pmax, status, cidx, cval, &nc)
            g2 = g1
            g1 = ge
        else:
            na = x1
            nb = b
            nx1 = x2
            nx2 = na + GOLD * (nb - na)
            ge = _gold_eval(fm, nx2, sign, ds, W, w, loads, pmax, status, cidx, cval, &nc)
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
    """Objectives of n designs (same contract as gearmod._lsa_twin.evaluate_batch)."""
    if fine.crown_z_m.shape[0] != coarse.crown_z_m.shape[0]:
        raise ValueError("coarse and fine meshes must have the same slices")
    czc, swc = _solved_slices(coarse)
    czf, swf = _solved_slices(fine)
    lflc, ilflc = _floor_tables(coarse, W)
    lflf, ilflf = (lflc, ilflc) if fine is coarse else _floor_tables(fine, W)
    cdef Mesh cm = _mesh(coarse, coarse.gap0, coarse.roll1, coarse.roll2, coarse.lam0, coarse.pfac,
                         coarse.kind, czc, swc, lflc, ilflc)
    cdef Mesh fm = _mesh(fine, fine.gap0, fine.roll1, fine.roll2, fine.lam0, fine.pfac,
                         fine.kind, czf, swf, lflf, ilflf)
    if fm.Su != cm.Su or fm.J != cm.J:
        raise ValueError("coarse and fine meshes must have the same slots and solved slices")
    cdef Py_ssize_t n = rows.shape[0], r
    cdef int M = cm.M, k, i, stride = fm.M // cm.M, Su = cm.Su
    cdef double[:, ::1] ste = np.empty((n, M))
    cdef double[::1] ppte = np.empty(n), smean = np.empty(n), kmean = np.empty(n)
    cdef double[::1] smax = np.empty(n), smin = np.empty(n)
    cdef double[::1] pmax = np.zeros(n), ext = np.zeros(n)
    cdef double[:, ::1] sh = np.zeros((n, nh)), kh = np.zeros((n, nh))
    cdef long[::1] status = np.zeros(n, dtype=np.int64)
    cdef double[:, ::1] ctab = np.cos(2.0 * np.pi * np.outer(np.arange(1, nh + 1), np.arange(M)) / M)
    cdef double[:, ::1] stab = np.sin(2.0 * np.pi * np.outer(np.arange(1, nh + 1), np.arange(M)) / M)
    cdef Design* ds
    cdef Work w
    cdef double* loads
    cdef double* sc
    cdef long* sl
    cdef int* kx
    cdef double hi, lo, re_, im_, re2, im2, kv, acc, v, y, c, sn
    if kinds.shape[0] != 4 or kargs.shape[0] != 4:
        raise ValueError("kinds and kargs must have 4 entries")
    with nogil, parallel(num_threads=threads if threads > 0 else 1):
        # per-thread work space (pointers assigned here are private to the thread)
        w = _alloc(cm.J, Su, M)
        loads = <double*>malloc(cm.J * sizeof(double))
        ds = <Design*>malloc(sizeof(Design))
        sc = <double*>malloc(4 * sizeof(double))
        sl = <long*>malloc(sizeof(long))
        kx = <int*>malloc(4 * sizeof(int))
        for r in prange(n, schedule="dynamic", chunksize=16):  # a descheduled thread does not stall the rest
            _design(rows, r, kinds, kargs, ds)
            _crown(&cm, ds, &w)
            pmax[r] = 0.0
            ext[r] = 0.0
            status[r] = 0
            for k in range(M):
                _solve(&cm, k, ds, W, &w, k > 0, False, &sc[0], &sc[1], &sc[2], &sc[3], sl, loads)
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
                y = ste[r, k]
                w.kv[k] = W / y
                acc = acc + y
                kv = kv + w.kv[k]
                if y > hi:
                    hi = y
                if y < lo:
                    lo = y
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
                            v = _golden(&fm, kx[k], stride, 1.0 if i == 0 else -1.0, ds, W, &w, loads, &sc[2], sl)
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
                    y = ste[r, k]
                    c = ctab[i, k]
                    sn = stab[i, k]
                    re_ = re_ + y * c
                    im_ = im_ + y * sn
                    re2 = re2 + w.kv[k] * c
                    im2 = im2 + w.kv[k] * sn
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
    cz, sw = _solved_slices(mesh)
    lfl, ilfl = _floor_tables(mesh, W)
    cdef Mesh m = _mesh(mesh, mesh.gap0, mesh.roll1, mesh.roll2, mesh.lam0, mesh.pfac, mesh.kind, cz, sw,
                        lfl, ilfl)
    cdef int M = m.M, k
    cdef double[:, ::1] rows = np.ascontiguousarray(np.asarray(row)[None, :])
    cdef double[::1] ste = np.empty(M), ktan = np.empty(M), pmax = np.empty(M), ext = np.empty(M)
    cdef double[:, ::1] loads = np.zeros((M, m.J))
    cdef long[::1] status = np.zeros(M, dtype=np.int64)
    cdef Design ds
    cdef Work w
    _design(rows, 0, kinds, kargs, &ds)
    w = _alloc(m.J, m.Su, 0)
    _crown(&m, &ds, &w)
    for k in range(M):
        _solve(&m, k, &ds, W, &w, k > 0, True, &ste[k], &ktan[k], &pmax[k], &ext[k], &status[k], &loads[k, 0])
    _free(&w)
    return {"ste_m": np.asarray(ste), "k_tangent_N_per_m": np.asarray(ktan), "loads_N": np.asarray(loads),
            "max_pressure_Pa": np.asarray(pmax), "extended_load_fraction": np.asarray(ext),
            "status": np.asarray(status)}
