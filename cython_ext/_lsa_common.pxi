# Shared nogil helpers of the load-sharing kernels (lsa_kernel.pyx, lsa_coupled.pyx), included
# textually by both: the design row, relief shapes (MODEL.md §2) and the coarse-extremum scan.
# Their NumPy twins (_lsa_twin.py, _lsa_coupled_twin.py) mirror them step for step.

cdef double HERTZ_TOL = 1e-13
cdef int HERTZ_MAXIT = 40
cdef double FLOOR = 1e-9
cdef double GOLD = 0.6180339887498949
cdef double BIG_HALF = 0.5
# Converged mode refines the NTOP best coarse local maxima (and minima): a narrow kink whose
# coarse samples sit below two other local extrema is still found (gearmod/contact.py docstring).
cdef enum:
    NTOP = 3


cdef struct Design:
    double ts1, ta1, rs1, rm1, re1, cb1
    double ts2, ta2, rs2, rm2, re2, cb2
    int tk1, rk1, tk2, rk2
    double tip1, tip2, b1, b2




cdef inline double _pow_k(double u, int k) noexcept nogil:
    return u if k == 1 else u * u


cdef inline double _clip01(double u) noexcept nogil:
    if u < 0.0:
        return 0.0
    if u > 1.0:
        return 1.0
    return u


cdef inline double _relief(double eps, double ts, double ta, double tip, double rs, double rm,
                           double re, int tk, int rk) noexcept nogil:
    cdef double out = 0.0
    cdef double tl = tip - ts
    cdef double rl = rs - re
    if tl > 0.0:
        out = out + ta * _pow_k(_clip01((eps - ts) / tl), tk)
    if rl > 0.0:
        out = out + rm * _pow_k(_clip01((rs - eps) / rl), rk)
    return out




cdef inline void _design(const double[:, ::1] rows, Py_ssize_t r, const long[::1] kinds,
                         const double[::1] kargs, Design* d) noexcept nogil:
    d.ts1 = rows[r, 0]; d.ta1 = rows[r, 1]; d.rs1 = rows[r, 2]; d.rm1 = rows[r, 3]
    d.re1 = rows[r, 4]; d.cb1 = rows[r, 5]
    d.ts2 = rows[r, 6]; d.ta2 = rows[r, 7]; d.rs2 = rows[r, 8]; d.rm2 = rows[r, 9]
    d.re2 = rows[r, 10]; d.cb2 = rows[r, 11]
    d.tk1 = <int>kinds[0]; d.rk1 = <int>kinds[1]; d.tk2 = <int>kinds[2]; d.rk2 = <int>kinds[3]
    d.tip1 = kargs[0]; d.tip2 = kargs[1]; d.b1 = kargs[2]; d.b2 = kargs[3]




cdef void _topk(const double* y, int M, double sign, int* out) noexcept nogil:
    """The NTOP largest cyclic local maxima of sign*y, best first (indices, -1 if absent).

    A scan in index order inserting each local maximum before the first kept one it strictly
    exceeds (so ties keep the lower index first); the twin's _topk is the same scan.
    """
    cdef int k, i, j
    cdef double v, p, q
    cdef double vals[NTOP]
    for i in range(NTOP):
        out[i] = -1
        vals[i] = -INFINITY
    for k in range(M):
        v = sign * y[k]
        p = sign * y[(k + M - 1) % M]
        q = sign * y[(k + 1) % M]
        if v >= p and v >= q:
            for i in range(NTOP):
                if v > vals[i]:
                    for j in range(NTOP - 1, i, -1):
                        vals[j] = vals[j - 1]
                        out[j] = out[j - 1]
                    vals[i] = v
                    out[i] = k
                    break


cdef extern from *:
    """
    #ifndef GEARMOD_SRC_HASH
    #define GEARMOD_SRC_HASH "unknown"
    #endif
    """
    const char* GEARMOD_SRC_HASH

# digest of cython_ext/ at build time (setup.py); gearmod._ext.load compares it with the sources
SOURCE_HASH = GEARMOD_SRC_HASH.decode("ascii")
