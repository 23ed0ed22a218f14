# cython: language_level=3
"""Compiled contact engine of gearmod: one per-design driver, two per-position solvers.

Model: gearmod/contact.py (springs) and gearmod/compliance/fe.py (coupled FE compliances).
Evaluates batches of designs over the mesh cycle without the GIL (OpenMP over designs). Its
NumPy twin, gearmod/_lsa_twin.py, implements the same algorithm step for step and is the test
oracle (parity to 1e-9 relative on seeded random designs; tests/unit/test_kernel_parity.py,
tests/unit/test_coupled_lcp.py).

Structure
---------
- ONE driver per design (``_design_batch``): coarse scan of the M positions (warm-started
  from the previous position), statistics (mean STE and stiffness, extrema), in converged
  mode golden-section refinement around the NTOP best coarse local maxima and minima on the
  fine grid (with its evaluation cache; a search that cannot beat the best so far by the
  DOMINANCE margin is skipped, ``_dominated``, and a running one stops once its bracket cannot,
  ``_beaten``), harmonics of STE and stiffness (on request,
  default on), the coarse STE samples (on request).
- TWO per-position solvers behind one BLOCK interface (``_solve_block``: B designs, design
  b at mesh position k[b] with its own work space w[b], outputs (B,) arrays):
  ``SOLVER_SPRINGS`` local slice springs in series with the shared body term (the
  piecewise-linear Newton on Σ w max(0, d − e)/λ = W), ``SOLVER_COUPLED`` the full
  influence-matrix complementarity problem (primal active-set LCP, ``--stiffness fe``),
  and a third, ``SOLVER_FULL`` (cython_ext/_full_solver.pxi: the same LCP over the full
  (slot x slice) matrix C_full of --stiffness fe3d and --face-coupling elastic).
  The scalar driver calls it with B = 1; the springs solver's batch runs in lockstep blocks
  instead (below, cython_ext/_lanes.pxi).
- the springs solver's batch in LOCKSTEP blocks of LANES = 4 designs (``_batch_lanes``,
  ``_lanes_coarse``, ``_lanes_golden``, ``_lsolve``; cython_ext/_lanes.pxi), in chunks of CHUNK =
  32 designs per OpenMP work item: the coarse scan and statistics block by block with every lane at
  the same position, then the chunk's golden-section searches as one queue (each lane runs one
  design's searches at its own fine positions and, when they are done, takes the next design's
  saved state), then the harmonics per design; work arrays [spring][lane], the Newton iterations
  as selects on GCC vector extensions, finished lanes frozen. A design's result equals the scalar
  driver's bit for bit given the same logarithms, so it does not depend on the other designs of
  its block or chunk or on the thread count. Used where the CPU has AVX2 (runtime dispatch,
  ``_kernel_isa``: an AVX2 and an AVX-512 clone); elsewhere the scalar driver (``_design_batch``)
  runs.

Choices where the two former kernels (lsa_kernel, lsa_coupled) differed, now one rule:

- golden section: both solvers reuse the value of a fine index already evaluated in the
  same search (no second solve; pressure and status were counted the first time);
- OpenMP: ``schedule="dynamic", chunksize=16`` for both (a descheduled thread does not stall
  the rest; every design is solved by one thread, so results do not depend on it; the lockstep
  batch: dynamic over chunks of 32 designs);
- Hertz Newton: one stopping rule (``_hertz_done``) for both: loads change by <= HERTZ_TOL W,
  or the predictive stop once the observed quadratic rate makes the next change negligible;
- load floor: a load ``<= FLOOR W/S`` is at the floor, and takes the tabulated floor
  compliance ``lfl`` (the same formula, evaluated once per batch) in both solvers;
- ``slice_weight`` is a required MeshData field for both (no silent "all ones" default);
- every exit sets a status bit: Hertz cap STATUS_HERTZ, beyond the window STATUS_WINDOW,
  non-finite STATUS_NONFINITE, LCP cap STATUS_LCP, piecewise-linear Newton cap
  STATUS_PL_MAXIT, and STATUS_ALLOC when a thread could not allocate its work space inside
  the nogil block (that thread's designs are returned as NaN with this bit; nothing is solved
  with a NULL pointer). The flags' values come from gearmod.status.

Speed (studies/benchmarks/bench_kernel.py):

- lockstep blocks of 4 designs (above): the kernel is instruction-bound, so the gain comes from
  doing four designs per instruction (AVX2: 4 doubles per operation; the code is compiled a second
  time for AVX2 through a ``target`` attribute, without FMA, so no contraction and IEEE results equal
  to the baseline build's; no -march flag), and a third time for AVX-512 F/VL/DQ (the same 4 lanes
  in 256-bit registers: 32 registers and mask registers; ``fp-contract=off`` since AVX-512F brings
  FMA). Their Hertz logarithms are the kernel's own vector log (``gm_vlog4``) inlined over the
  block (the scalar driver's bits, whatever ``_lane_log``), skipped for a row where no lane is loaded
  above the floor; one inlined function per block solve (gather, Hertz Newton, collect) on a per-thread mesh
  context (``gm_ctx``); the golden phase as a queue per chunk (no block runs with idle lanes before
  the chunk's end), its gathers and collects vectorised and branch-free for spur and helical
  meshes, reading each window entry's mesh values from one packed 64-byte record (``Mesh.vrec``:
  the fine helical mesh's arrays are megabytes); dominated golden-section searches skipped
  (DOMINANCE; about a third of them) and beaten ones stopped early (about a third of the rest);
  the linearisation's logarithms in a loop of their own (``GM_LOGPASS``: independent rows overlap
  the logarithm's latency; with libmvec, from 8 rows, because its call clobbered every vector
  register). Two
  blocks interleaved per loop body (two Newton chains to overlap) were tried and were neutral;

- mirrored face slices are solved once with weight 2 (MeshData.slice_weight);
- the Hertz logarithms are gearmod's own (``gm_log1`` / ``gm_vlog4``: the same IEEE operations for
  one value and for four lanes, no FMA contraction, <= 1 ulp; the same bits on every path and CPU),
  a position's springs taken four at a time (``_linearise``, ``gm_vlog_n``, an AVX2 clone where the
  CPU has it; 4+ springs), else one by one;
- per design the reciprocal relief lengths (``_crown``), per mesh the list of each position's
  entries inside the window (``Mesh.voff``/``vq``): no division and no window test per position;
- springs: 1/λ is stored per spring, unloaded springs take the tabulated floor compliance
  (no log, no division); the piecewise-linear Newton skips its confirming pass when the
  active set cannot change (bitwise the same result, the twin has the same test);
- batch mode computes neither the tangent stiffness nor per-slot loads (springs);
- per-call costs once: the Mesh struct of each mesh data object (and load) and the harmonic
  trig tables are cached between calls (``_mesh_cached``, ``_trig``); harmonics only on request,
  with the samples k and M − k paired (half the products; rounding differs from the plain sum).
"""

import numpy as np

cimport cython
from cython.parallel cimport parallel, prange
from libc.math cimport fabs, floor, sqrt, INFINITY
from libc.stdlib cimport malloc, free

cdef extern from *:
    """
    /* gearmod's own natural logarithm (the Hertz linearisation's ln F): one sequence of IEEE double
       operations, written once for a scalar (gm_log1) and once for four lanes on GCC vector extensions
       (gm_vlog4), so the scalar solver and every lockstep clone (baseline SSE2, AVX2, AVX-512) give the
       same bits on any x86-64 CPU (and the scalar one elsewhere); no FMA contraction (setup.py builds
       with -ffp-contract=off; the AVX-512 clones add fp-contract=off). Derived from the mathematics
       (cython_ext/fit_log.py): x = 2^k m, m in [sqrt(1/2), sqrt(2)), f = m - 1 (exact), s = f / (2 + f),
       ln m = 2 atanh(s) = 2s + s R(s^2) = f - s (f - R(s^2)) (as 2s = f - s f) with R(z) = 2 atanh(s)/s
       - 2 = z P(z), P a degree-6 Chebyshev fit (Estrin's scheme); k ln 2 in a hi/lo split (k LN2HI
       exact). Accuracy against long double and mpmath (tests/unit/test_kernel_vector_log.py): <= 1 ulp
       (max 0.89 ulp measured on 10^6 arguments). Specials as C99 log: +inf ->
       +inf, NaN -> NaN, +-0 -> -inf, x < 0 -> NaN; subnormals scaled by 2^54 first. */
    #include <math.h>
    #include <float.h>
    #include <stdint.h>
    #include <string.h>
    #if defined(__x86_64__) && defined(__GNUC__)
    #include <immintrin.h>  /* the 256-bit builtins of the AVX clones (cython_ext/_lanes.pxi) */
    #endif
    /* cython_ext/fit_log.py: Chebyshev fit of P (degree 6) on [0, 17 - 12 sqrt 2]; |P error| 3.10e-16,
       |R error| 9.30e-18 */
    #define GM_LC1 0x1.5555555555558p-1  /* 0.666666666666667 */
    #define GM_LC2 0x1.99999999952e2p-2  /* 0.39999999999899505 */
    #define GM_LC3 0x1.2492492df148dp-2  /* 0.28571428625975487 */
    #define GM_LC4 0x1.c71c62e5800a1p-3  /* 0.2222221113479508 */
    #define GM_LC5 0x1.7462b4ab2ef6bp-3  /* 0.18182889125261723 */
    #define GM_LC6 0x1.39fe606542ddep-3  /* 0.15331721600556042 */
    #define GM_LC7 0x1.2b584aae78a57p-3  /* 0.14616449685043406 */
    #define GM_LN2HI 0x1.62e42fefa3800p-1  /* 0.6931471805598903: ln 2's leading 42 bits */
    #define GM_LN2LO 0x1.ef35793c76730p-45  /* 5.497923018708371e-14: ln 2 - GM_LN2HI */
    /* bits(x) + GM_LOFF carries into the exponent field exactly when m would reach sqrt(2):
       GM_LOFF = bits(1.0) - bits(sqrt(1/2) rounded down) */
    #define GM_LOFF 0x00095f619980c433ULL
    #define GM_EXPM 0xfff0000000000000ULL
    #define GM_ONEB 0x3ff0000000000000ULL
    #define GM_KMAG 0x4330000000000000ULL  /* bits(2^52): 2^52 + n for an integer 0 <= n < 2^52 */
    #define GM_KOFF 0x1.00000000003ffp+52  /* 2^52 + 1023 */
    /* the core, x positive and normal; adj (a constant): add kadj to k (the scaled subnormals) */
    static inline __attribute__((always_inline)) double gm_log_core1(double x, int adj, double kadj) {
        uint64_t ix, u, mb, kb;
        double m, kd, f, s, z, w, r;
        memcpy(&ix, &x, 8);
        u = ix + GM_LOFF;
        mb = (ix + GM_ONEB) - (u & GM_EXPM);
        kb = (u >> 52) | GM_KMAG;
        memcpy(&m, &mb, 8);
        memcpy(&kd, &kb, 8);
        kd = kd - GM_KOFF;
        if (adj) kd = kd + kadj;
        f = m - 1.0;
        s = f / (m + 1.0);  /* m + 1 = 2 + f, one rounding of the same sum, off f's latency */
        z = s * s;
        w = z * z;
        r = z * (((GM_LC1 + z * GM_LC2) + w * (GM_LC3 + z * GM_LC4)) + (w * w) * ((GM_LC5 + z * GM_LC6) + w * GM_LC7));
        return kd * GM_LN2HI - ((s * (f - r) - kd * GM_LN2LO) - f);
    }
    static inline double gm_log1(double x) {
        if (__builtin_expect(!(x >= DBL_MIN && x <= DBL_MAX), 0)) {
            if (x != x) return x + x;          /* NaN */
            if (x == 0.0) return -INFINITY;
            if (x < 0.0) return NAN;
            if (x > DBL_MAX) return x;         /* +inf */
            return gm_log_core1(x * 0x1p54, 1, -54.0);  /* subnormal */
        }
        return gm_log_core1(x, 0, 0.0);
    }
    typedef double gm_lv __attribute__((vector_size(32)));
    typedef unsigned long long gm_lu __attribute__((vector_size(32)));
    typedef long long gm_lm __attribute__((vector_size(32)));
    #define GM_LS(c) ((gm_lv){(c), (c), (c), (c)})
    #define GM_LU(c) ((gm_lu){(c), (c), (c), (c)})
    /* four lanes, the same operations as gm_log1's core lane by lane. When a lane is outside
       [DBL_MIN, DBL_MAX] (a special or subnormal value: never in the kernel's normal work) the four
       lanes are taken again by gm_log1 itself (a cold call), so every lane still equals gm_log1.
       avx (a constant of the caller): the lane test as one VMOVMSKPD */
    static inline __attribute__((always_inline)) gm_lv gm_vlog4_core(gm_lv x) {
        gm_lu ix, u, mb, kb;
        gm_lv m, kd, f, s, z, w, r;
        ix = (gm_lu)x;
        u = ix + GM_LU(GM_LOFF);
        mb = (ix + GM_LU(GM_ONEB)) - (u & GM_LU(GM_EXPM));
        kb = (u >> 52) | GM_LU(GM_KMAG);
        m = (gm_lv)mb;
        kd = (gm_lv)kb;
        kd = kd - GM_LS(GM_KOFF);
        f = m - GM_LS(1.0);
        s = f / (m + GM_LS(1.0));
        z = s * s;
        w = z * z;
        r = z * (((GM_LS(GM_LC1) + z * GM_LS(GM_LC2)) + w * (GM_LS(GM_LC3) + z * GM_LS(GM_LC4)))
                 + (w * w) * ((GM_LS(GM_LC5) + z * GM_LS(GM_LC6)) + w * GM_LS(GM_LC7)));
        return kd * GM_LS(GM_LN2HI) - ((s * (f - r) - kd * GM_LS(GM_LN2LO)) - f);
    }
    static __attribute__((noinline, cold)) void gm_vlog4_special(const double* xp, double* rp) {
        /* the cold path: gm_log1 itself per lane (scalar; the same operations) */
        int b;
        for (b = 0; b < 4; b++) rp[b] = gm_log1(xp[b]);
    }
    static inline __attribute__((always_inline)) gm_lv gm_vlog4(gm_lv x, int avx) {
        gm_lv r = gm_vlog4_core(x);
        gm_lm ok = (x >= GM_LS(DBL_MIN)) & (x <= GM_LS(DBL_MAX));
        int all;
    #if defined(__x86_64__) && defined(__GNUC__)
        all = avx ? __builtin_ia32_movmskpd256((gm_lv)ok) == 15 : (ok[0] & ok[1] & ok[2] & ok[3]) != 0;
    #else
        all = (ok[0] & ok[1] & ok[2] & ok[3]) != 0;
    #endif
        if (__builtin_expect(!all, 0)) {
            double xa[4], ra[4];
            memcpy(xa, &x, sizeof xa);
            gm_vlog4_special(xa, ra);
            memcpy(&r, ra, sizeof ra);
        }
        return r;
    }
    static int gm_vlog_on = 1;
    static const int gm_vlog_min = 4;  /* springs from which _linearise takes its logs together (gm_vlog_n) */
    static inline int gm_vlog_use(int n) { return gm_vlog_on && n >= gm_vlog_min; }
    """
    int gm_vlog_on
    int gm_vlog_use(int n) noexcept nogil
    void gm_vlog_n(int n, const double* F, double floor_, double* y) noexcept nogil
    double gm_log1(double x) noexcept nogil

from gearmod import status as _st
from gearmod.design_batch import N_KINDS, ROW_LENGTH

# status bits (values from gearmod.status, the one place they are defined)
cdef long ST_HERTZ = _st.STATUS_HERTZ
cdef long ST_WINDOW = _st.STATUS_WINDOW
cdef long ST_NONFINITE = _st.STATUS_NONFINITE
cdef long ST_LCP = _st.STATUS_LCP
cdef long ST_PL_MAXIT = _st.STATUS_PL_MAXIT
cdef long ST_ALLOC = _st.STATUS_ALLOC

cdef double HERTZ_TOL = 1e-13
cdef int HERTZ_MAXIT = 40
cdef double HERTZ_QUAD = 1e-6  # predictive stop only once the load changes are below this x W ...
cdef double HERTZ_PRED = 1e-2  # ... and the predicted next change is below this x HERTZ_TOL x W (_hertz_done)
cdef double FLOOR = 1e-9
cdef double GOLD = 0.6180339887498949
cdef double BIG_HALF = 0.5
cdef int LCP_MAXIT = 200
cdef double GAP_TOL = 1e-12
PL_MAXIT = 200  # piecewise-linear Newton cap (a test may lower it: evaluate_*(_pl_maxit=...))
SOLVERS = ("springs", "coupled")

# Converged mode refines the NTOP best coarse local maxima (and minima): a narrow kink whose
# coarse samples sit below two other local extrema is still found (gearmod/contact.py docstring).
# A search (beyond the first of its kind) is skipped when its coarse extremum trails the best value
# so far by more than DOMINANCE x the largest change between adjacent coarse samples (_dominated):
# an assumption, measured (studies/benchmarks/bench_golden_skip.py, 2026-12-16): no search gained more
# than 0.54 x that change over its coarse extremum on 1000 random designs per built-in case (10 slices),
# so 1.5 leaves a factor ~2.8; it removes ~1/3 of the searches. A running search stops before a step
# once its best value trails the best so far by more than DOMINANCE x that change x its bracket width /
# (2 stride) (_beaten: the same margin at the first step, shrinking with the bracket): no running
# search gained more than 0.42 x that scale after any step (same designs; factor ~3.6), it stops
# 26-38 % of the searches that run. The converged PPTE equals the one with every search run (100
# designs per case, 4 slices, against the 4096-position brute force: gearmod/contact.py docstring).
cdef double DOMINANCE = 1.5
cdef enum:
    NTOP = 3
    VREC = 8  # doubles per packed window entry (Mesh.vrec)
    GCACHE = 64  # golden-section evaluations remembered per search (one takes ~12 at stride 64)
    SOLVER_SPRINGS = 0
    SOLVER_COUPLED = 1
    SOLVER_FULL = 2  # coupled mesh data with a full (slot x slice) matrix C_full (_full_solver.pxi)


cdef struct Design:
    double ts1, ta1, rs1, rm1, re1, cb1
    double ts2, ta2, rs2, rm2, re2, cb2
    double eim1, eil1, eiim1, eiil1, hs1  # lead: end reliefs I/II (magnitude, length), helix slope
    double eim2, eil2, eiim2, eiil2, hs2
    int tk1, rk1, tk2, rk2, ek1, ek2
    double tip1, tip2, b1, b2
    double itl1, irl1, itl2, irl2  # 1 / relief lengths (0: no relief), set by _crown


cdef struct Mesh:
    int M
    int J
    int S  # face slices of the model (floor and cold-start loads are per slice of W/S)
    int Su  # slices actually solved (weight > 0, contact.MeshData.slice_weight)
    int solver  # SOLVER_SPRINGS or SOLVER_COUPLED
    int pl_maxit
    int hertz_maxit  # the Hertz Newton's cap: HERTZ_MAXIT (a test may lower it: _hertz_maxit)
    int phased  # 1: gap0 .. kind are (M, J, Su) (a per-slice phase, helical), 0: (M, J)
    const int* voff  # (M + 1,) offsets into vq of each position's entries inside the window
    const int* vq  # their mesh index: phased (kJ + j) Su + s in (j, s) order, else kJ + j
    const int* vj  # phased: their slot j
    const int* vs  # phased: their solved slice s
    const double* vrec  # (len(vq), VREC) their mesh values packed, one 64-byte line each (_mesh: gap0,
    # roll1, roll2, lam0, lfl, ilfl, pfac, kind != 0), read by the golden phase's per-lane gathers
    const double* gap0
    const double* roll1
    const double* roll2
    const double* lam0
    const double* pfac
    const long* kind
    const double* lfl  # (M, J) compliance of a spring at the load floor: lam0 - kappa (ln floor + 1)
    const double* ilfl  # (M, J) its inverse
    const double* crown_z  # (Su,) face positions of the solved slices (contact-width centre)
    const double* fz1  # (Su,) their positions on the pinion's own face (from its face centre)
    const double* fz2  # (Su,) ... on the gear's own face
    const double* lgap  # (Su,) design-independent lead separation (misalignment) [m]
    double hand  # hand sign of the pinion (+1 right / spur, -1 left); the gear's is -hand
    const double* swt  # (Su,) their multiplicities
    const double* C  # (M, J, J) coupling per unit width (coupled solver; NULL for springs)
    double Ls  # slice width (coupled: the slice matrix is C / Ls)
    const double* Cf  # (M, J*Su, J*Su) full spring matrix C_full (SOLVER_FULL; NULL otherwise)
    int fblk  # SOLVER_FULL: 1 when C_full couples no two different slots (block-diagonal by slot)
    double kappa
    double cw
    double edge
    int has_lf  # 1: lf holds the lead frame (MeshData.lead_frame_m) and the lead separation is counted from its minimum
    double lf[6]  # (z_lo, z_hi, off1, off2, slope, intercept): common face, gears' face centres, lead_gap_m's line


cdef struct Work:
    # one design's work space (n = J x Su springs); both solvers
    double* e  # separation of each spring
    double* es  # separation shifted by the Hertz linearisation (kappa F_n)
    double* lam  # tangent compliance of the linearisation
    double* lam0  # springs: per spring; coupled: per valid slot
    double* F
    double* Fold
    double* Fw  # (J, Su) warm-start loads (the previous solve's)
    double* crown  # (Su,)
    double* kv  # (M,) stiffness samples of the batch loop
    double* hy  # (4 (M/2 + 1),) paired sample sums/differences of the harmonics (STE, stiffness)
    double* loads  # (J,) per-slot loads (coupled; springs with detail)
    # springs
    double* ilam  # 1 / lam
    double* wil  # weight / lam
    double* wt  # weight (multiplicity) of each spring
    double* f0  # the loads the set-up's linearisation starts from (warm start or W/S)
    double* fl  # the logarithms of a linearisation (_linearise)
    int* slot
    int* mi  # mesh-array index of each spring (kJ + j; phased (kJ + j) Su + s)
    # coupled
    int* vs  # valid slots (nv)
    double* Cs  # (J*J) off-diagonal coupling per slice among valid slots, a*J + c
    double* Fs
    double* Fst
    int* A  # free-set flags
    double* Mat  # (J*J) block matrix
    double* r1
    double* r2
    double* av  # M^-1 1 of each block
    double* bv  # M^-1 e of each block
    int* idx
    # full (SOLVER_FULL; _alloc_full: NULL and nfull 0 for the other solvers)
    int nfull  # n = J*Su springs
    double* fC  # (n*n) off-diagonal full matrix among the valid springs
    double* fM  # (n*n) matrix of the free set
    double* fr1
    double* fr2
    int* fidx  # free set
    int* fg  # matrix index j*Su + s of each valid spring
    # per-design scalars of the driver
    Design ds
    int kx[NTOP]


# --------------------------------------------------------------------------- shared pieces
cdef inline double _pow_k(double u, int k) noexcept nogil:
    return u if k == 1 else u * u


cdef inline double _clip01(double u) noexcept nogil:
    if u < 0.0:
        return 0.0
    if u > 1.0:
        return 1.0
    return u


cdef inline double _relief_r(double eps, double ts, double ta, double itl, double rs, double rm, double irl,
                             int tk, int rk) noexcept nogil:
    """Tip + root relief [m] at roll angle eps (gearmod/modifications.py), with the design's
    reciprocal relief lengths itl, irl (0: no relief; one rounding away from the twin's division,
    whose parity is 1e-9)."""
    cdef double out = 0.0
    if itl > 0.0:
        out = ta * _pow_k(_clip01((eps - ts) * itl), tk)
    if irl > 0.0:
        out = out + rm * _pow_k(_clip01((rs - eps) * irl), rk)
    return out


cdef inline double _base_sep_r(const Mesh* m, int q, const Design* ds) noexcept nogil:
    """Kinematic gap + pinion relief + gear relief of mesh entry q (reciprocal relief lengths)."""
    return m.gap0[q] \
        + _relief_r(m.roll1[q], ds.ts1, ds.ta1, ds.itl1, ds.rs1, ds.rm1, ds.irl1, ds.tk1, ds.rk1) \
        + _relief_r(m.roll2[q], ds.ts2, ds.ta2, ds.itl2, ds.rs2, ds.rm2, ds.irl2, ds.tk2, ds.rk2)


cdef inline double _base_sep(const Mesh* m, int kj, const Design* ds) noexcept nogil:
    """Kinematic gap + pinion relief + gear relief of slot entry kj = k*J + j (the design's
    reciprocal relief lengths, _crown: no division per position)."""
    return _base_sep_r(m, kj, ds)


cdef inline void _design(const double* row, const long* kinds, const double* kargs, Design* d) noexcept nogil:
    """One design row in the gearmod.design_batch layout (pinion then gear, ROW_FIELDS per gear:
    tip_start_roll_rad, tip_mag_m, root_start_roll_rad, root_mag_m, root_end_roll_rad,
    crowning_m, end_I_mag_m, end_I_len_m, end_II_mag_m, end_II_len_m, helix_slope_m) and the
    kinds (tip_p, root_p, tip_g, root_g, end_p, end_g)."""
    d.ts1 = row[0]; d.ta1 = row[1]; d.rs1 = row[2]; d.rm1 = row[3]; d.re1 = row[4]; d.cb1 = row[5]
    d.eim1 = row[6]; d.eil1 = row[7]; d.eiim1 = row[8]; d.eiil1 = row[9]; d.hs1 = row[10]
    d.ts2 = row[11]; d.ta2 = row[12]; d.rs2 = row[13]; d.rm2 = row[14]; d.re2 = row[15]; d.cb2 = row[16]
    d.eim2 = row[17]; d.eil2 = row[18]; d.eiim2 = row[19]; d.eiil2 = row[20]; d.hs2 = row[21]
    d.tk1 = <int>kinds[0]; d.rk1 = <int>kinds[1]; d.tk2 = <int>kinds[2]; d.rk2 = <int>kinds[3]
    d.ek1 = <int>kinds[4]; d.ek2 = <int>kinds[5]
    d.tip1 = kargs[0]; d.tip2 = kargs[1]; d.b1 = kargs[2]; d.b2 = kargs[3]


cdef inline double _lead1(double z, double b, double cb, double eim, double eil, double eiim, double eiil,
                          double hs, int ek, double h) noexcept nogil:
    """Lead removal [m] of one gear at its own face position z (gearmod/modifications.py
    lead_removal): crowning, end reliefs I/II (kind ek), helix slope (hand sign h)."""
    cdef double out = cb * (2.0 * z / b) * (2.0 * z / b)
    if eil > 0.0 and eim != 0.0:
        out = out + eim * _pow_k(_clip01((eil - (z + 0.5 * b)) / eil), ek)
    if eiil > 0.0 and eiim != 0.0:
        out = out + eiim * _pow_k(_clip01((eiil - (0.5 * b - z)) / eiil), ek)
    if hs != 0.0:
        out = out + hs * h * z / b + 0.5 * fabs(hs)
    return out


cdef inline double _lead_at(const Mesh* m, const Design* d, double z) noexcept nogil:
    """Both gears' lead removal + the design-independent lead gap at pair coordinate z [m] (the lead frame lf)."""
    return _lead1(z - m.lf[2], d.b1, d.cb1, d.eim1, d.eil1, d.eiim1, d.eiil1, d.hs1, d.ek1, m.hand) \
        + _lead1(z - m.lf[3], d.b2, d.cb2, d.eim2, d.eil2, d.eiim2, d.eiil2, d.hs2, d.ek2, -m.hand) \
        + (m.lf[4] * z + m.lf[5])


cdef inline void _add_break(double* p, int* n, double v, double lo, double hi) noexcept nogil:
    if v > lo and v < hi:
        p[n[0]] = v
        n[0] += 1


cdef double _lead_min(const Mesh* m, const Design* d) noexcept nogil:
    """The minimum over the common face [z_lo, z_hi] of :func:`_lead_at` (twin: _lsa_twin.lead_min): the faces' first
    touch. Between the end reliefs' breakpoints the sum is a quadratic in z (crowning, parabolic or linear end
    reliefs, helix slopes, the misalignment line), so each interval's minimum is at an end or at the vertex of the
    parabola through its ends and midpoint (exact up to rounding; docs/theory.md#helical-geometry, *Lead
    modifications and misalignment*)."""
    cdef double p[6]
    cdef int n = 0, i, k
    cdef double lo = m.lf[0], hi = m.lf[1], a, b, La, Lb, Lm, A, B, u, cand, best, t
    if d.eil1 > 0.0 and d.eim1 != 0.0:
        _add_break(p, &n, m.lf[2] - 0.5 * d.b1 + d.eil1, lo, hi)
    if d.eiil1 > 0.0 and d.eiim1 != 0.0:
        _add_break(p, &n, m.lf[2] + 0.5 * d.b1 - d.eiil1, lo, hi)
    if d.eil2 > 0.0 and d.eim2 != 0.0:
        _add_break(p, &n, m.lf[3] - 0.5 * d.b2 + d.eil2, lo, hi)
    if d.eiil2 > 0.0 and d.eiim2 != 0.0:
        _add_break(p, &n, m.lf[3] + 0.5 * d.b2 - d.eiil2, lo, hi)
    for i in range(1, n):  # insertion sort of the (at most 4) breakpoints
        t = p[i]
        k = i - 1
        while k >= 0 and p[k] > t:
            p[k + 1] = p[k]
            k -= 1
        p[k + 1] = t
    best = INFINITY
    a = lo
    La = _lead_at(m, d, lo)
    for i in range(n + 1):
        b = p[i] if i < n else hi
        Lb = _lead_at(m, d, b)
        cand = La if La < Lb else Lb
        if b > a:
            Lm = _lead_at(m, d, 0.5 * (a + b))
            A = 0.5 * (La + Lb) - Lm
            B = 0.5 * (Lb - La)
            if A > 0.0:
                u = -B / (2.0 * A)
                if u > -1.0 and u < 1.0 and Lm - B * B / (4.0 * A) < cand:
                    cand = Lm - B * B / (4.0 * A)
        if cand < best:
            best = cand
        a = b
        La = Lb
    return best


cdef inline void _crown(const Mesh* m, Design* d, Work* w) noexcept nogil:
    _crown_to(m, d, w.crown)


cdef inline void _crown_to(const Mesh* m, Design* d, double* crown) noexcept nogil:
    """Per solved slice: the lead separation of both gears (each on its own face) + MeshData.lead_gap_m
    (into ``crown`` (Su,)). Also the design's reciprocal relief lengths (_relief_r), hoisted out of
    the position loop."""
    cdef int s
    d.itl1 = 1.0 / (d.tip1 - d.ts1) if d.tip1 - d.ts1 > 0.0 and d.ta1 != 0.0 else 0.0
    d.irl1 = 1.0 / (d.rs1 - d.re1) if d.rs1 - d.re1 > 0.0 and d.rm1 != 0.0 else 0.0
    d.itl2 = 1.0 / (d.tip2 - d.ts2) if d.tip2 - d.ts2 > 0.0 and d.ta2 != 0.0 else 0.0
    d.irl2 = 1.0 / (d.rs2 - d.re2) if d.rs2 - d.re2 > 0.0 and d.rm2 != 0.0 else 0.0
    cdef double ref = _lead_min(m, d) if m.has_lf else 0.0
    for s in range(m.Su):
        crown[s] = _lead1(m.fz1[s], d.b1, d.cb1, d.eim1, d.eil1, d.eiim1, d.eiil1, d.hs1, d.ek1, m.hand) \
            + _lead1(m.fz2[s], d.b2, d.cb2, d.eim2, d.eil2, d.eiim2, d.eiil2, d.hs2, d.ek2, -m.hand) \
            + m.lgap[s] - ref


cdef inline bint _hertz_done(int it, double diff, double dprev, double W) noexcept nogil:
    """The Hertz Newton's stopping rule (both solvers; twin: _hertz_done).

    Stop when the loads changed by <= HERTZ_TOL W, or earlier when the observed quadratic
    rate (C = Δ_n / Δ_{n-1}²) predicts a next change Δ_n³/Δ_{n-1}² <= HERTZ_PRED HERTZ_TOL W =
    1e-15 W (with Δ_n <= 1e-6 W and contracting): that saves the confirming pass of most solves and
    leaves the loads within ~1e-15 W of the fixed point, the rounding level of the load balance
    Σ w F = W itself (a few tens of springs x 2.2e-16 W). HERTZ_PRED is an assumption, measured
    (2026-12-17, 8000 random designs per built-in case at 15 samples, against 1e-3; bench_kernel.py
    settings): outputs within 4e-14 relative (STE; PPTE 3.4e-13; the smallest harmonics 3.5e-11),
    the same status; 1e-1 let mispredicted stops through (an extended load fraction 1.6e-4 off).
    ``diff`` is meaningful for it > 0.
    """
    if it > 0 and diff <= HERTZ_TOL * W:
        return True
    return it > 1 and diff < dprev and diff <= HERTZ_QUAD * W \
        and diff * diff * diff <= HERTZ_PRED * HERTZ_TOL * W * dprev * dprev


cdef inline void _finish(const Mesh* m, double d, double W, double* ste, long* st) noexcept nogil:
    """STE = δ + c_w W and the window / non-finite status bits (both solvers)."""
    ste[0] = d + m.cw * W
    if d > m.edge:
        st[0] = st[0] | ST_WINDOW
    if not (ste[0] == ste[0]) or ste[0] == INFINITY or ste[0] == -INFINITY:
        st[0] = st[0] | ST_NONFINITE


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


# --------------------------------------------------------------------------- solver (a): springs
cdef inline void _linearise(const Mesh* m, Work* w, int nv, const double* F, double floor_) noexcept nogil:
    """The Hertz linearisation of springs 0..nv-1 at loads F: tangent compliance
    λ = λ0 − κ(ln F + 1), its inverse, weight / λ, separation shifted by κ F; a load at or below
    the floor takes the floor and the tabulated floor compliance (no log, no division). With
    gm_vlog_use the logarithms are taken together (gm_vlog_n), else one by one (gm_log1): the
    same bits (twin: np.log)."""
    cdef int i
    cdef double f0, lam, il, kap = m.kappa
    cdef bint vec = gm_vlog_use(nv)
    if vec:
        gm_vlog_n(nv, F, floor_, w.fl)
    for i in range(nv):
        f0 = F[i]
        if f0 <= floor_:
            f0 = floor_
            lam = m.lfl[w.mi[i]]
            il = m.ilfl[w.mi[i]]
        else:
            lam = w.lam0[i] - kap * ((w.fl[i] if vec else gm_log1(f0)) + 1.0)
            il = 1.0 / lam
        w.lam[i] = lam
        w.es[i] = w.e[i] + kap * f0
        w.ilam[i] = il
        w.wil[i] = w.wt[i] * il


cdef void _setup_phased(const Mesh* m, int k, const Design* ds, double W, Work* w, bint warm,
                        int* nv_out) noexcept nogil:
    """The springs of position k of a phased mesh (helical: gap, roll angles, compliance per
    slot AND slice, index (kJ + j) Su + s); the same quantities as the spur loop of
    _solve_springs, spring order (j, s) (twin: _separations with a phased mesh)."""
    cdef int j, s, q, nv = 0, t, kb = k * m.J * m.Su
    cdef double ev, l0, f0, lam, il, floor_ = FLOOR * W / m.S, Fref = W / m.S, kap = m.kappa
    # enough springs for the vector log: their start loads first, one _linearise after the loop
    cdef bint vec = kap != 0.0 and gm_vlog_use(m.voff[k + 1] - m.voff[k])
    for t in range(m.voff[k], m.voff[k + 1]):  # the springs inside the window (precomputed list)
        q = m.vq[t]
        j = m.vj[t]
        s = m.vs[t]
        ev = _base_sep_r(m, q, ds) + w.crown[s]
        l0 = m.lam0[q]
        w.slot[nv] = j
        w.mi[nv] = q
        w.e[nv] = ev
        w.lam0[nv] = l0
        w.wt[nv] = m.swt[s]
        if vec:
            w.f0[nv] = w.Fw[q - kb] if warm else Fref
        else:  # in the same pass (_linearise's scalar branch, one spring)
            if kap == 0.0:
                f0 = 0.0
                lam = l0
                il = m.ilfl[q]
            else:
                f0 = w.Fw[q - kb] if warm else Fref
                if f0 <= floor_:
                    f0 = floor_
                    lam = m.lfl[q]
                    il = m.ilfl[q]
                else:
                    lam = l0 - kap * (gm_log1(f0) + 1.0)
                    il = 1.0 / lam
            w.es[nv] = ev + kap * f0
            w.lam[nv] = lam
            w.ilam[nv] = il
            w.wil[nv] = m.swt[s] * il
        nv = nv + 1
    if vec:
        _linearise(m, w, nv, w.f0, floor_)
    nv_out[0] = nv


cdef void _collect_phased(const Mesh* m, int k, double W, Work* w, bint detail, double* ktan, double* pmax,
                          double* ext, double* loads) noexcept nogil:
    """Warm-start loads, slot loads, peak pressure (per spring), extended-load fraction (per
    spring kind) and the tangent stiffness of a phased position (the spur tail of _solve_springs)."""
    cdef int J = m.J, Su = m.Su, j, q, i = 0, t, base = k * J * Su
    cdef double f, lt, p, pm = 0.0, ex = 0.0, s1 = 0.0, kap = m.kappa
    for q in range(J * Su):
        w.Fw[q] = 0.0
    if detail:
        for j in range(J):
            loads[j] = 0.0
    for t in range(m.voff[k], m.voff[k + 1]):
        q = m.vq[t]
        f = w.F[i]
        w.Fw[q - base] = f
        if f > 0.0:
            if detail:
                j = w.slot[i]
                loads[j] = loads[j] + w.wt[i] * f
            p = m.pfac[q] * sqrt(f)
            if p > pm:
                pm = p
            if m.kind[q] != 0:
                ex = ex + w.wt[i] * f
            if detail:
                lt = w.lam0[i] if kap == 0.0 else w.lam0[i] - kap * (gm_log1(f) + 1.0)
                s1 = s1 + w.wt[i] / lt
        i = i + 1
    if detail:
        ktan[0] = 1.0 / (m.cw + 1.0 / s1)
    pmax[0] = pm
    ext[0] = ex / W


cdef inline double _pl_solve(int n, const double* e, const double* lam, const double* wil, double W, double d0,
                             bint warm, int maxit, long* st) noexcept nogil:
    """Root of sum w max(0, d - e)/lam = W: Newton on the convex piecewise-linear left side.

    Cold start at the first-touching spring carrying W alone (right of the root); a warm
    start d0 may lie on either side: one step from the left lands right of the root
    (convexity), after which the iterates decrease monotonically to the exact root.

    Early exit (the twin has the same test): when no separation lies between the current
    iterate and the Newton step, the active set at the step is the one just summed, so a
    confirming pass would recompute the same sums in the same order and return the same
    value; it is skipped. Running out of ``maxit`` passes sets STATUS_PL_MAXIT.
    """
    cdef int i, i0 = 0, it
    cdef double emin = INFINITY, d, dn, s1, s2, elo, ehi, ei
    cdef bint done = False
    if warm:
        d = d0
    else:
        for i in range(n):
            if e[i] < emin:
                emin = e[i]
                i0 = i
        d = e[i0] + W * lam[i0]
    for it in range(maxit):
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
            done = True
            break
        d = dn
        if elo < dn and ehi >= dn:  # same active set at dn: the next pass returns dn again
            done = True
            break
    if not done:
        st[0] = st[0] | ST_PL_MAXIT
    return d


cdef void _solve_springs(const Mesh* m, int k, const Design* ds, double W, Work* w, bint warm, bint detail,
                         double* ste, double* ktan, double* pmax, double* ext, long* status,
                         double* loads) noexcept nogil:
    """Equilibrium at mesh position k, local springs + shared body term (twin: _solve_springs).

    Load-dependent Hertz by Newton: each spring's law F(λ0 − κ ln F) = d − e is linearised
    at the current load F_n (tangent compliance λ0 − κ(ln F_n + 1), separation shifted by
    κ F_n), which keeps every iterate an exact piecewise-linear complementarity solve; stop
    rule ``_hertz_done``. ``w.Fw`` holds the warm-start loads when ``warm``. Springs at the
    load floor take the compliance and its inverse from the mesh tables ``lfl``/``ilfl``.
    ``ktan`` and the per-slot ``loads`` only with ``detail`` (the batch needs neither; the
    extended-load fraction is accumulated directly).
    """
    cdef int J = m.J, Su = m.Su
    cdef int j, s, i, it, nv = 0, kJ = k * J, t, kj
    cdef double base, d = 0.0, floor_ = FLOOR * W / m.S, Fref = W / m.S
    cdef double diff, f, s1, lt, p, pm = 0.0, ex = 0.0, lj, fm, l0, ev, kap = m.kappa
    cdef double f0, lam, il, lfl, ilfl, dprev = INFINITY
    cdef double* tmp
    cdef double* Fs
    cdef bint converged = False, vec
    cdef long st = 0
    if m.phased:
        _setup_phased(m, k, ds, W, w, warm, &nv)
    else:
        vec = kap != 0.0 and gm_vlog_use((m.voff[k + 1] - m.voff[k]) * Su)
        for t in range(m.voff[k], m.voff[k + 1]):  # the slots inside the window (precomputed list)
            kj = m.vq[t]
            j = kj - kJ
            base = _base_sep(m, kj, ds)
            l0 = m.lam0[kj]
            lfl = m.lfl[kj]
            ilfl = m.ilfl[kj]
            for s in range(Su):
                ev = base + w.crown[s]
                w.slot[nv] = j
                w.mi[nv] = kj
                w.e[nv] = ev
                w.lam0[nv] = l0
                w.wt[nv] = m.swt[s]
                if vec:
                    w.f0[nv] = w.Fw[j * Su + s] if warm else Fref
                else:  # in the same pass (_linearise's scalar branch, one spring)
                    if kap == 0.0:
                        f0 = 0.0
                        lam = l0
                        il = ilfl
                    else:
                        f0 = w.Fw[j * Su + s] if warm else Fref
                        if f0 <= floor_:
                            f0 = floor_
                            lam = lfl
                            il = ilfl
                        else:
                            lam = l0 - kap * (gm_log1(f0) + 1.0)
                            il = 1.0 / lam
                    w.es[nv] = ev + kap * f0
                    w.lam[nv] = lam
                    w.ilam[nv] = il
                    w.wil[nv] = m.swt[s] * il
                nv = nv + 1
        if vec:
            _linearise(m, w, nv, w.f0, floor_)
    for it in range(m.hertz_maxit):
        d = _pl_solve(nv, w.es, w.lam, w.wil, W, d, it > 0, m.pl_maxit, &st)
        diff = 0.0
        for i in range(nv):
            f = (d - w.es[i]) * w.ilam[i] if w.es[i] < d else 0.0
            w.F[i] = f
            if it > 0:
                f = fabs(f - w.Fold[i])
                if f > diff:
                    diff = f
        if kap == 0.0 or _hertz_done(it, diff, dprev, W):
            converged = True
            break
        dprev = diff
        _linearise(m, w, nv, w.F, floor_)  # at the new loads
        tmp = w.Fold  # F becomes the previous iterate
        w.Fold = w.F
        w.F = tmp
    if not converged:  # at the cap: report the newest iterate (now Fold), as the lanes, the twin and the
        st = st | ST_HERTZ  # coupled solvers do; it is also the last linearisation point (the warm start)
        tmp = w.Fold
        w.Fold = w.F
        w.F = tmp
    s1 = 0.0
    i = 0
    if m.phased:
        _collect_phased(m, k, W, w, detail, ktan, pmax, ext, loads)
        _finish(m, d, W, ste, &st)
        status[0] = st
        return
    for i in range(J * Su):  # slots outside the window: no warm-start load
        w.Fw[i] = 0.0
    # the warm start of the batch (not detail): the last linearisation point Fold, whose logarithms the
    # lockstep solver keeps (gm_hertz_body's warm logs); detail (evaluate_positions): the loads it reports
    Fs = w.F if detail or kap == 0.0 or not converged else w.Fold
    if detail:
        for j in range(J):
            loads[j] = 0.0
    i = 0
    for t in range(m.voff[k], m.voff[k + 1]):
        kj = m.vq[t]
        j = kj - kJ
        lj = 0.0
        fm = 0.0
        for s in range(Su):
            f = w.F[i]
            w.Fw[j * Su + s] = Fs[i]
            if f > 0.0:
                lj = lj + w.wt[i] * f
                if f > fm:
                    fm = f
                if detail:
                    lt = w.lam0[i] if kap == 0.0 else w.lam0[i] - kap * (gm_log1(f) + 1.0)
                    s1 = s1 + w.wt[i] / lt
            i = i + 1
        if detail:
            loads[j] = lj
        if fm > 0.0:  # pfac sqrt(F) is monotone in F: the slot's largest load gives its peak
            p = m.pfac[kj] * sqrt(fm)
            if p > pm:
                pm = p
        if m.kind[kj] != 0:
            ex = ex + lj
    if detail:
        ktan[0] = 1.0 / (m.cw + 1.0 / s1)
    pmax[0] = pm
    ext[0] = ex / W
    _finish(m, d, W, ste, &st)
    status[0] = st


# --------------------------------------------------------------------------- solver (b): coupled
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
    """Primal active-set solve (see _lsa_twin.lcp_solve); loads in w.F; False at the LCP cap."""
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


cdef void _solve_coupled(const Mesh* m, int k, const Design* ds, double W, Work* w, bint warm, bint detail,
                         double* ste, double* ktan, double* pmax, double* ext, long* status,
                         double* loads) noexcept nogil:
    """Equilibrium at mesh position k with the full influence matrix (twin: _solve_coupled).

    Springs (slot, solved slice) with the uncoupled solver's separations, per slice the
    matrix C/L_s off the diagonal and the Hertz-linearised λ_t on it; the LCP by the primal
    active-set method warm-started from the previous solve's loads (rescaled to W); Hertz by
    the same Newton linearisation and stop rule as the springs solver. ``ktan`` only with
    ``detail``; ``loads`` (J,) always (the extended-load fraction needs them).
    """
    cdef int J = m.J, Su = m.Su
    cdef int j, b, a, c, i, it, nv = 0, n, kJ = k * J
    cdef double base, d = 0.0, floor_ = FLOOR * W / m.S, Fref = W / m.S, f0, f, tot, diff
    cdef double s1 = 0.0, pm = 0.0, ex = 0.0, p, sumA, dprev = INFINITY, kap = m.kappa
    cdef bint converged = False, ok, wstart
    cdef long st = 0
    for j in range(J):
        if m.gap0[kJ + j] < BIG_HALF:
            w.vs[nv] = j
            nv = nv + 1
    for a in range(nv):
        j = w.vs[a]
        base = _base_sep(m, kJ + j, ds)
        w.lam0[a] = m.lam0[kJ + j]
        for b in range(Su):
            w.e[a * Su + b] = base + w.crown[b]
            if kap == 0.0:
                w.lam[a * Su + b] = w.lam0[a]
                w.es[a * Su + b] = w.e[a * Su + b]
            else:
                f0 = w.Fw[j * Su + b] if warm else Fref
                if f0 <= floor_:
                    f0 = floor_
                    w.lam[a * Su + b] = m.lfl[kJ + j]
                else:
                    w.lam[a * Su + b] = w.lam0[a] - kap * (gm_log1(f0) + 1.0)
                w.es[a * Su + b] = w.e[a * Su + b] + kap * f0
        for c in range(nv):
            w.Cs[a * J + c] = m.C[(kJ + j) * J + w.vs[c]] / m.Ls if c != a else 0.0
    wstart = False
    if warm:
        tot = 0.0
        for a in range(nv):
            for b in range(Su):
                f = w.Fw[w.vs[a] * Su + b]
                w.Fst[a * Su + b] = f if f > 0.0 else 0.0
                tot = tot + w.Fst[a * Su + b] * m.swt[b]
        if tot > 0.0:
            wstart = True
            for i in range(nv * Su):
                w.Fst[i] = w.Fst[i] * (W / tot)
    for it in range(m.hertz_maxit):
        ok = _lcp(nv, Su, J, m.swt, W, wstart, w, &d)
        if not ok:
            st = st | ST_LCP
        for i in range(nv * Su):
            w.Fst[i] = w.F[i]
        wstart = True
        diff = 0.0
        if it > 0:
            for i in range(nv * Su):
                f = fabs(w.F[i] - w.Fold[i])
                if f > diff:
                    diff = f
        if kap == 0.0 or _hertz_done(it, diff, dprev, W):
            converged = True
            break
        dprev = diff
        for i in range(nv * Su):
            w.Fold[i] = w.F[i]
            f0 = w.F[i]
            if f0 <= floor_:
                f0 = floor_
                w.lam[i] = m.lfl[kJ + w.vs[i // Su]]
            else:
                w.lam[i] = w.lam0[i // Su] - kap * (gm_log1(f0) + 1.0)
            w.es[i] = w.e[i] + kap * f0
    if not converged:
        st = st | ST_HERTZ
    for j in range(J):
        loads[j] = 0.0
    for b in range(Su):
        if detail:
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
                        elif kap != 0.0:
                            w.Mat[a * n + c] = w.lam0[w.idx[a]] - kap * (gm_log1(w.F[w.idx[a] * Su + b]) + 1.0)
                        else:
                            w.Mat[a * n + c] = w.lam0[w.idx[a]]
                    w.r1[a] = 1.0
                    w.r2[a] = 0.0
                _gauss2(n, w.Mat, w.r1, w.r2)
                sumA = 0.0
                for a in range(n):
                    sumA = sumA + w.r1[a]
                s1 = s1 + m.swt[b] * sumA
        for a in range(nv):
            f = w.F[a * Su + b]
            if f > 0.0:
                j = w.vs[a]
                loads[j] = loads[j] + m.swt[b] * f
                p = m.pfac[kJ + j] * sqrt(f)
                if p > pm:
                    pm = p
    for i in range(J * Su):
        w.Fw[i] = 0.0
    for a in range(nv):
        j = w.vs[a]
        for b in range(Su):
            w.Fw[j * Su + b] = w.F[a * Su + b]
        if m.kind[kJ + j] != 0:
            ex = ex + loads[j]
    if detail:
        ktan[0] = 1.0 / (m.cw + 1.0 / s1)
    pmax[0] = pm
    ext[0] = ex / W
    _finish(m, d, W, ste, &st)
    status[0] = st


# --------------------------------------------------------------------------- solver (c): full matrix
include "_full_solver.pxi"


# --------------------------------------------------------------------------- block interface
cdef void _solve_block(const Mesh* m, int B, const int* k, Work* w, double W, bint warm, bint detail,
                       double* ste, double* ktan, double* pmax, double* ext, long* status,
                       double* loads) noexcept nogil:
    """Equilibrium of a block of B designs (structure of arrays): design b, with its design
    and work space in w[b] (its warm-start loads travel with it), at mesh position k[b].
    Outputs (B,) arrays (``ktan`` only with ``detail``) and ``loads`` (B, J)."""
    cdef int b
    for b in range(B):
        if m.solver == SOLVER_FULL:
            _solve_full(m, k[b], &w[b].ds, W, &w[b], warm, detail, &ste[b], &ktan[b], &pmax[b], &ext[b],
                        &status[b], &loads[b * m.J])
        elif m.solver == SOLVER_COUPLED:
            _solve_coupled(m, k[b], &w[b].ds, W, &w[b], warm, detail, &ste[b], &ktan[b], &pmax[b], &ext[b],
                           &status[b], &loads[b * m.J])
        else:
            _solve_springs(m, k[b], &w[b].ds, W, &w[b], warm, detail, &ste[b], &ktan[b], &pmax[b], &ext[b],
                           &status[b], &loads[b * m.J])


cdef Work _alloc(int J, int Su, int M, bint fail, bint full) noexcept nogil:
    """One design's work space; check it with _alloc_ok (``fail``: tests of the failure path;
    ``full``: with the full solver's (_alloc_full)."""
    cdef Work w
    cdef int n = J * Su, i
    cdef size_t nb = (<size_t>n) * sizeof(double)
    w.e = <double*>malloc(nb)
    w.es = <double*>malloc(nb)
    w.lam = <double*>malloc(nb)
    w.lam0 = <double*>malloc(nb)
    w.F = <double*>malloc(nb)
    w.Fold = <double*>malloc(nb)
    w.Fw = <double*>malloc(nb)
    w.crown = <double*>malloc(Su * sizeof(double))
    w.kv = <double*>malloc((M if M > 0 else 1) * sizeof(double))
    w.hy = <double*>malloc(4 * (M // 2 + 1) * sizeof(double))
    w.loads = <double*>malloc(J * sizeof(double))
    w.ilam = <double*>malloc(nb)
    w.wil = <double*>malloc(nb)
    w.wt = <double*>malloc(nb)
    w.f0 = <double*>malloc(nb)
    w.fl = <double*>malloc(nb)
    w.slot = <int*>malloc(n * sizeof(int))
    w.mi = <int*>malloc(n * sizeof(int))
    w.vs = <int*>malloc(J * sizeof(int))
    w.Cs = <double*>malloc(J * J * sizeof(double))
    w.Fs = <double*>malloc(nb)
    w.Fst = <double*>malloc(nb)
    w.A = <int*>malloc(n * sizeof(int))
    w.Mat = <double*>malloc(J * J * sizeof(double))
    w.r1 = <double*>malloc(J * sizeof(double))
    w.r2 = <double*>malloc(J * sizeof(double))
    w.av = <double*>malloc(nb)
    w.bv = <double*>malloc(nb)
    w.idx = <int*>malloc(J * sizeof(int))
    _alloc_full(&w, n if full else 0)
    if fail:
        free(w.Fw)
        w.Fw = NULL
    if w.Fw != NULL:
        for i in range(n):
            w.Fw[i] = 0.0
    return w


cdef bint _alloc_ok(const Work* w) noexcept nogil:
    return not (w.e == NULL or w.es == NULL or w.lam == NULL or w.lam0 == NULL or w.F == NULL
                or w.Fold == NULL or w.Fw == NULL or w.crown == NULL or w.kv == NULL or w.hy == NULL or w.loads == NULL
                or w.ilam == NULL or w.wil == NULL or w.wt == NULL or w.f0 == NULL or w.fl == NULL or w.slot == NULL or w.mi == NULL or w.vs == NULL
                or w.Cs == NULL or w.Fs == NULL or w.Fst == NULL or w.A == NULL or w.Mat == NULL
                or w.r1 == NULL or w.r2 == NULL or w.av == NULL or w.bv == NULL or w.idx == NULL
                or not _full_ok(w))


cdef void _free(Work* w) noexcept nogil:
    free(w.e); free(w.es); free(w.lam); free(w.lam0); free(w.F); free(w.Fold); free(w.Fw); free(w.crown)
    free(w.kv); free(w.hy); free(w.loads); free(w.ilam); free(w.wil); free(w.wt); free(w.f0); free(w.fl); free(w.slot); free(w.mi); free(w.vs); free(w.Cs)
    free(w.Fs); free(w.Fst); free(w.A); free(w.Mat); free(w.r1); free(w.r2); free(w.av); free(w.bv)
    free(w.idx)
    _free_full(w)


# --------------------------------------------------------------------------- driver
cdef inline double _gold_eval(const Mesh* fm, double x, double sign, double W, Work* w, double* pmax,
                              long* status, int* cidx, double* cval, int* nc) noexcept nogil:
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
    _solve_block(fm, 1, &idx, w, W, True, False, &ste, &ktan, &pm, &ex, &st, w.loads)
    g = sign * ste
    if pm > pmax[0]:
        pmax[0] = pm
    status[0] = status[0] | st
    if nc[0] < GCACHE:
        cidx[nc[0]] = idx
        cval[nc[0]] = g
        nc[0] = nc[0] + 1
    return g


cdef double _golden(const Mesh* fm, int k_star, int stride, double sign, double W, Work* w,
                    double* pmax, long* status, double top, double dstep) noexcept nogil:
    """Golden-section refinement on the fine grid (see _lsa_twin._golden); stops before a step
    once the bracket cannot beat ``top`` (sign x the best extremum so far [m], _beaten)."""
    cdef double a = (k_star - 1.0) * stride, b = (k_star + 1.0) * stride
    cdef double x1 = b - GOLD * (b - a), x2 = a + GOLD * (b - a)
    cdef double g1, g2, ge, best, na, nb, nx1, nx2
    cdef int cidx[GCACHE]
    cdef double cval[GCACHE]
    cdef int nc = 0
    cdef bint left
    g1 = _gold_eval(fm, x1, sign, W, w, pmax, status, cidx, cval, &nc)
    g2 = _gold_eval(fm, x2, sign, W, w, pmax, status, cidx, cval, &nc)
    best = g1 if g1 > g2 else g2
    while b - a > 2.0:
        if _beaten(best, top, dstep, b - a, stride):
            break
        # equal grid points are a tie: keep the left part
        left = g1 >= g2 or floor(x1 + 0.5) == floor(x2 + 0.5)
        if left:
            na = a
            nb = x2
            nx1 = nb - GOLD * (nb - na)
            nx2 = x1
            ge = _gold_eval(fm, nx1, sign, W, w, pmax, status, cidx, cval, &nc)
            g2 = g1
            g1 = ge
        else:
            na = x1
            nb = b
            nx1 = x2
            nx2 = na + GOLD * (nb - na)
            ge = _gold_eval(fm, nx2, sign, W, w, pmax, status, cidx, cval, &nc)
            g1 = g2
            g2 = ge
        a = na
        b = nb
        x1 = nx1
        x2 = nx2
        if ge > best:
            best = ge
    return sign * best


cdef inline bint _beaten(double best, double top, double dstep, double width, int stride) noexcept nogil:
    """Whether a running golden-section search (its best value so far ``best``, sign x STE [m];
    bracket ``width`` fine indices) cannot beat ``top`` (sign x the best extremum so far [m]):
    best < top - DOMINANCE dstep width / (2 stride), _dominated's margin at the first step,
    shrinking with the bracket (an assumption, measured: studies/benchmarks/bench_golden_skip.py;
    twin: _beaten, the same expression)."""
    return best < top - DOMINANCE * dstep * width / (2.0 * stride)


cdef inline double _coarse_step(const double* ste, int M) noexcept nogil:
    """The largest change |y[k+1] - y[k]| between cyclically adjacent coarse samples [m]."""
    cdef int k
    cdef double dmax = 0.0, dy
    for k in range(M):
        dy = fabs(ste[(k + 1) % M] - ste[k])
        if dy > dmax:
            dmax = dy
    return dmax


cdef inline bint _dominated(double c, double best, double sign, double dstep) noexcept nogil:
    """Whether a search around a coarse extremum of value c [m] cannot beat ``best`` [m] (sign +1
    maxima, -1 minima; dstep: _coarse_step): sign c < sign best - DOMINANCE dstep (twin: the same)."""
    return sign * c < sign * best - DOMINANCE * dstep


cdef void _design_batch(const Mesh* cm, const Mesh* fm, Work* w, double W, int nh, bint converged,
                        bint harmonics, const double* ctab, const double* stab, double* ste,
                        double* ppte, double* smax, double* smin, double* smean, double* kmean,
                        double* pmax, double* ext, long* status, double* sh, double* kh) noexcept nogil:
    """The per-design driver (twin: evaluate_batch): coarse scan, statistics, golden refinement
    (converged), harmonics (``harmonics``). ``w.ds`` holds the design; ``ste`` its (M,) row."""
    cdef int M = cm.M, k, i, stride = fm.M // cm.M, hp
    cdef double hi, lo, re_, im_, re2, im2, kv, acc, v, y, c, sn, s_, kt, p_, e_, dstep, sg
    cdef long t_
    _crown(cm, &w.ds, w)
    pmax[0] = 0.0
    ext[0] = 0.0
    status[0] = 0
    for k in range(M):
        _solve_block(cm, 1, &k, w, W, k > 0, False, &s_, &kt, &p_, &e_, &t_, w.loads)
        ste[k] = s_
        if p_ > pmax[0]:
            pmax[0] = p_
        ext[0] = ext[0] + e_
        status[0] = status[0] | t_
    hi = ste[0]
    lo = ste[0]
    acc = 0.0
    kv = 0.0
    for k in range(M):
        y = ste[k]
        w.kv[k] = W / y
        acc = acc + y
        kv = kv + w.kv[k]
        if y > hi:
            hi = y
        if y < lo:
            lo = y
    smean[0] = acc / M
    kmean[0] = kv / M
    ext[0] = ext[0] / M
    if converged:
        dstep = _coarse_step(ste, M)
        for i in range(2):
            sg = 1.0 if i == 0 else -1.0
            _topk(ste, M, sg, w.kx)
            for k in range(NTOP):
                if w.kx[k] >= 0 and not _dominated(ste[w.kx[k]], hi if i == 0 else lo, sg, dstep):
                    v = _golden(fm, w.kx[k], stride, sg, W, w, pmax, status, sg * (hi if i == 0 else lo), dstep)
                    if i == 0 and v > hi:
                        hi = v
                    if i == 1 and v < lo:
                        lo = v
    ppte[0] = hi - lo
    smax[0] = hi
    smin[0] = lo
    if harmonics:
        # samples k and M - k paired (cos even, sin odd in k): sums and differences once, then
        # half the products per harmonic; k = 0 and, for even M, k = M/2 alone
        hp = (M - 1) // 2
        for k in range(1, hp + 1):
            w.hy[4 * k] = ste[k] + ste[M - k]
            w.hy[4 * k + 1] = ste[k] - ste[M - k]
            w.hy[4 * k + 2] = w.kv[k] + w.kv[M - k]
            w.hy[4 * k + 3] = w.kv[k] - w.kv[M - k]
        for i in range(nh):
            re_ = ste[0]
            im_ = 0.0
            re2 = w.kv[0]
            im2 = 0.0
            for k in range(1, hp + 1):
                c = ctab[i * M + k]
                sn = stab[i * M + k]
                re_ = re_ + w.hy[4 * k] * c
                im_ = im_ + w.hy[4 * k + 1] * sn
                re2 = re2 + w.hy[4 * k + 2] * c
                im2 = im2 + w.hy[4 * k + 3] * sn
            if 2 * hp + 2 == M:  # the Nyquist sample
                k = hp + 1
                re_ = re_ + ste[k] * ctab[i * M + k]
                im_ = im_ + ste[k] * stab[i * M + k]
                re2 = re2 + w.kv[k] * ctab[i * M + k]
                im2 = im2 + w.kv[k] * stab[i * M + k]
            sh[i] = 2.0 * sqrt(re_ * re_ + im_ * im_) / M
            kh[i] = 2.0 * sqrt(re2 * re2 + im2 * im2) / M


# --------------------------------------------------------------------------- lockstep springs solver
include "_lanes.pxi"


cdef class _MeshHold:
    """Keeps the (contiguous) arrays a Mesh struct points into alive."""
    cdef public object gap0, roll1, roll2, lam0, pfac, kind, lfl, ilfl, cz, sw, C, fz1, fz2, lg, voff, vq, vj, vs, Cf
    cdef public object vrec


def _vector_log(on=None):
    """Whether the Hertz linearisation takes a position's logarithms four at a time (``gm_vlog4``, from
    gm_vlog_min springs on) or one by one (``gm_log1``): the same operations, so the same bits either
    way (tests/unit/test_kernel_vector_log.py); ``on`` True/False switches it and returns the new
    state. Not thread-safe: for tests and benchmarks."""
    global gm_vlog_on
    if on is not None:
        gm_vlog_on = 1 if on else 0
    return bool(gm_vlog_on)


def _solver_of(md, solver):
    """The solver for mesh data ``md``: 'coupled' when it carries a coupling matrix C, else 'springs'."""
    if solver is None:
        solver = "coupled" if getattr(md, "C", None) is not None else "springs"
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    if solver == "coupled" and getattr(md, "C", None) is None:
        raise ValueError("the coupled solver needs mesh data with a coupling matrix C (compliance.fe.FEMeshData)")
    return solver


cdef Mesh _mesh(object md, _MeshHold h, double W, str solver, int pl_maxit) except *:
    cdef Mesh m
    cdef const double[::1] gap0
    cdef const double[::1] roll1
    cdef const double[::1] roll2
    cdef const double[::1] lam0
    cdef const double[::1] pfac
    cdef const long[::1] kind
    cdef const double[::1] lfl
    cdef const double[::1] ilfl
    cdef const double[::1] cz
    cdef const double[::1] sw
    cdef const double[::1] fz1
    cdef const double[::1] fz2
    cdef const double[::1] lg
    cdef const int[::1] voff
    cdef const int[::1] vq
    cdef const int[::1] vj
    cdef const int[::1] vs
    cdef const double[::1] vrec
    cdef const double[:, :, ::1] C
    cdef const double[:, :, ::1] Cf
    S = md.crown_z_m.shape[0]
    wt = np.asarray(md.slice_weight, dtype=np.float64)
    if wt.shape != (S,):
        raise ValueError(f"slice_weight must have shape ({S},), got {wt.shape}")
    sel = np.flatnonzero(wt > 0.0)
    phased = bool(getattr(md, "phased", False))
    shape = np.shape(md.gap0)
    full = solver == "coupled" and getattr(md, "C_full", None) is not None
    if full and not (wt == 1.0).all():
        raise ValueError("full-matrix mesh data solve every slice (slice weights 1)")
    if phased and solver == "coupled" and not full:
        raise ValueError("the coupled (FE) solver has no phased (helical) mesh data: use the springs solver")
    if phased:
        if len(shape) != 3 or shape[2] != S:
            raise ValueError(f"phased mesh data must have shape (M, J, {S}), got {shape}")
    elif len(shape) != 2:
        raise ValueError(f"mesh data must have shape (M, J), got {shape}")

    def arr(a, dt=np.float64):
        a = np.asarray(a, dtype=dt)
        if phased:
            a = a[:, :, sel]  # the solved slices only, (M, J, Su)
        if a.shape[:2] != shape[:2]:
            raise ValueError(f"mesh arrays must share the shape of gap0 {shape}, got {a.shape}")
        return np.ascontiguousarray(a).reshape(-1)

    h.gap0 = arr(md.gap0)
    h.roll1 = arr(md.roll1)
    h.roll2 = arr(md.roll2)
    h.lam0 = arr(md.lam0)
    h.pfac = arr(md.pfac)
    h.kind = arr(md.kind, np.int64)
    h.cz = np.ascontiguousarray(np.asarray(md.crown_z_m, dtype=np.float64)[sel])
    fp = getattr(md, "face_pos_m", None)
    fp = np.vstack([md.crown_z_m, md.crown_z_m]) if fp is None else np.asarray(fp, dtype=np.float64)
    if fp.shape != (2, S):
        raise ValueError(f"face_pos_m must have shape (2, {S}), got {fp.shape}")
    h.fz1 = np.ascontiguousarray(fp[0, sel])
    h.fz2 = np.ascontiguousarray(fp[1, sel])
    lgap = getattr(md, "lead_gap_m", None)
    lgap = np.zeros(S) if lgap is None else np.asarray(lgap, dtype=np.float64)
    if lgap.shape != (S,):
        raise ValueError(f"lead_gap_m must have shape ({S},), got {lgap.shape}")
    h.lg = np.ascontiguousarray(lgap[sel])
    h.sw = np.ascontiguousarray(wt[sel])
    # compliance at the load floor FLOOR W/S, lam0 - kappa (ln floor + 1), and its inverse
    if md.kappa == 0.0:
        h.lfl = h.lam0
    else:
        h.lfl = np.ascontiguousarray(h.lam0 - md.kappa * (np.log(FLOOR * W / S) + 1.0))
    h.ilfl = np.ascontiguousarray(1.0 / h.lfl)
    gap0 = h.gap0
    roll1 = h.roll1
    roll2 = h.roll2
    lam0 = h.lam0
    pfac = h.pfac
    kind = h.kind
    lfl = h.lfl
    ilfl = h.ilfl
    cz = h.cz
    sw = h.sw
    fz1 = h.fz1
    fz2 = h.fz2
    lg = h.lg
    m.M = shape[0]
    m.J = shape[1]
    m.S = S
    m.Su = cz.shape[0]
    m.phased = 1 if phased else 0
    m.solver = (SOLVER_FULL if full else SOLVER_COUPLED) if solver == "coupled" else SOLVER_SPRINGS
    m.pl_maxit = pl_maxit
    m.hertz_maxit = HERTZ_MAXIT
    m.gap0 = &gap0[0]
    m.roll1 = &roll1[0]
    m.roll2 = &roll2[0]
    m.lam0 = &lam0[0]
    m.pfac = &pfac[0]
    m.kind = &kind[0]
    m.lfl = &lfl[0]
    m.ilfl = &ilfl[0]
    m.crown_z = &cz[0]
    m.fz1 = &fz1[0]
    m.fz2 = &fz2[0]
    m.lgap = &lg[0]
    m.hand = float(getattr(md, "hand_sign", 1.0))
    # each position's entries inside the window (flat mesh index: phased (kJ + j) Su + s in (j, s)
    # order, else the slot entry kJ + j in slot order): the solvers skip the others without a test
    inside = (h.gap0 < BIG_HALF).reshape(m.M, -1)
    h.vq = np.ascontiguousarray(np.flatnonzero(inside.reshape(-1)).astype(np.int32))
    if h.vq.shape[0] == 0:
        h.vq = np.zeros(1, dtype=np.int32)
    h.voff = np.ascontiguousarray(np.concatenate([[0], np.cumsum(inside.sum(axis=1))]).astype(np.int32))
    js = h.vq % (m.J * m.Su) if phased else h.vq
    h.vj = np.ascontiguousarray((js // m.Su if phased else js % m.J).astype(np.int32))
    h.vs = np.ascontiguousarray((js % m.Su if phased else np.zeros_like(js)).astype(np.int32))
    # the window entries' values packed in vq order, one 64-byte aligned record of VREC doubles each:
    # a lane of the golden phase gathers its position's entries from consecutive lines of one array
    # instead of eight arrays of the large fine mesh (helical: 4096 x J x Su entries each)
    nrec = h.vq.shape[0]
    buf = np.zeros(nrec * VREC + 8)
    off = ((-buf.ctypes.data) % 64) // 8
    rec = buf[off:off + nrec * VREC].reshape(nrec, VREC)
    for c, a in enumerate((h.gap0, h.roll1, h.roll2, h.lam0, h.lfl, h.ilfl, h.pfac)):
        rec[:, c] = a[h.vq]
    rec[:, 7] = h.kind[h.vq] != 0
    h.vrec = buf[off:off + nrec * VREC]
    vrec = h.vrec
    m.vrec = &vrec[0]
    vq = h.vq
    vj = h.vj
    vs = h.vs
    voff = h.voff
    m.vq = &vq[0]
    m.vj = &vj[0]
    m.vs = &vs[0]
    m.voff = &voff[0]
    m.swt = &sw[0]
    m.C = NULL
    m.Cf = NULL
    m.fblk = 0
    m.Ls = 1.0
    if m.solver == SOLVER_FULL:  # the full matrix C_full (its C field is unused)
        h.Cf = np.ascontiguousarray(md.C_full, dtype=np.float64)
        if h.Cf.shape != (m.M, m.J * S, m.J * S):
            raise ValueError(f"C_full must have shape ({m.M}, {m.J * S}, {m.J * S}), got {h.Cf.shape}")
        Cf = h.Cf
        m.Cf = &Cf[0, 0, 0]
        m.fblk = _slot_blocks(md, h.Cf, m.M, m.J, S)
    if m.solver == SOLVER_COUPLED:
        h.C = np.ascontiguousarray(md.C, dtype=np.float64)
        if h.C.shape != (m.M, m.J, m.J):
            raise ValueError(f"C must have shape ({m.M}, {m.J}, {m.J}), got {h.C.shape}")
        C = h.C
        m.C = &C[0, 0, 0]
        m.Ls = md.slice_width_m
    m.kappa = md.kappa
    m.cw = md.windup_m_per_N
    m.edge = md.window_edge_gap_m
    lf = getattr(md, "lead_frame_m", None)
    m.has_lf = 0
    if lf is not None:
        lf = np.asarray(lf, dtype=np.float64)
        if lf.shape != (6,) or not np.isfinite(lf).all() or not lf[0] < lf[1]:
            raise ValueError(f"lead_frame_m must be 6 finite numbers with z_lo < z_hi, got {lf!r}")
        for i in range(6):
            m.lf[i] = lf[i]
        m.has_lf = 1
    return m


cdef class _MeshEntry:
    """A built Mesh struct with the arrays it points into (the per-call cache of _mesh_cached)."""
    cdef Mesh m
    cdef _MeshHold h
    cdef object md


_MESH_CACHE = {}
_TRIG_CACHE = {}
_CACHE_MAX = 16


cdef _MeshEntry _mesh_cached(object md, double W, str solver, int pl_maxit):
    """_mesh of (md, W, solver, pl_maxit), built once: mesh data are immutable (frozen dataclasses),
    the entry keeps ``md`` alive so its id is not reused while cached. The caller holds the
    entry for as long as it uses the struct (an eviction then frees nothing in use)."""
    key = (id(md), W, solver, pl_maxit)
    cdef _MeshEntry e = _MESH_CACHE.get(key)
    if e is None or e.md is not md:
        e = _MeshEntry()
        e.h = _MeshHold()
        e.m = _mesh(md, e.h, W, solver, pl_maxit)
        e.md = md
        if len(_MESH_CACHE) >= _CACHE_MAX:
            _MESH_CACHE.pop(next(iter(_MESH_CACHE)))
        _MESH_CACHE[key] = e
    return e


def _trig(int nh, int M):
    """(cos, sin) tables (nh, M) of harmonics 1..nh at M samples, computed once per (nh, M)."""
    key = (nh, M)
    t = _TRIG_CACHE.get(key)
    if t is None:
        ang = 2.0 * np.pi * np.outer(np.arange(1, nh + 1), np.arange(M)) / M
        t = (np.ascontiguousarray(np.cos(ang)), np.ascontiguousarray(np.sin(ang)))
        for a in t:
            a.setflags(write=False)
        if len(_TRIG_CACHE) >= _CACHE_MAX:
            _TRIG_CACHE.pop(next(iter(_TRIG_CACHE)))
        _TRIG_CACHE[key] = t
    return t


def evaluate_batch(coarse, fine, double[:, ::1] rows, long[::1] kinds, double[::1] kargs,
                   double W, int nh, bint converged, int threads=1, *, solver=None, bint harmonics=True,
                   bint ste_samples=False, int _pl_maxit=PL_MAXIT, bint _fail_alloc=False, _lanes=None,
                   int _hertz_maxit=0):
    """Objectives of n designs (same contract as gearmod._lsa_twin.evaluate_batch).

    ``rows`` (n, 22) in the gearmod.design_batch layout, ``kinds`` (6,), ``kargs`` (4,) =
    (tip roll pinion, tip roll gear, face width pinion, face width gear) (ContactModel.kernel_args).
    ``solver`` 'springs' or 'coupled' (default: 'coupled' when the mesh data carry C).
    ``harmonics`` False leaves ``ste_harmonics_m``/``k_harmonics_N_per_m`` None (not computed);
    ``ste_samples`` True adds ``ste_samples_m`` (n, M) the STE at the coarse grid.
    ``_pl_maxit`` / ``_hertz_maxit`` / ``_fail_alloc``: test-only (the PL Newton cap, the Hertz Newton cap
    (0: HERTZ_MAXIT), a forced allocation failure);
    ``_lanes`` (test-only): the springs solver in lockstep blocks of LANES designs (True) or one
    design at a time (False); default: the blocks where the CPU has AVX2 (``_kernel_isa()`` avx2 or avx512),
    else one at a time (the blocks' SSE2 build is slower than the scalar solver). Both give the same
    results bit for bit with the same logarithms (``_lane_log('scalar')``; tests/unit/test_kernel_lanes.py).
    """
    solver = _solver_of(coarse, solver)
    _solver_of(fine, solver)  # the fine mesh must suit the same solver
    if fine.crown_z_m.shape[0] != coarse.crown_z_m.shape[0]:
        raise ValueError("coarse and fine meshes must have the same slices")
    if kinds.shape[0] != N_KINDS or kargs.shape[0] != 4:
        raise ValueError(f"kinds must have {N_KINDS} entries and kargs 4")
    if rows.shape[1] != ROW_LENGTH:
        raise ValueError(f"rows must have {ROW_LENGTH} columns, got {rows.shape[1]}")
    if _pl_maxit < 1:
        raise ValueError("_pl_maxit must be >= 1")
    cdef _MeshEntry ec = _mesh_cached(coarse, W, solver, _pl_maxit)
    cdef _MeshEntry ef = ec if fine is coarse else _mesh_cached(fine, W, solver, _pl_maxit)
    cdef Mesh cm = ec.m
    cdef Mesh fm = ef.m
    if _hertz_maxit < 0:
        raise ValueError("_hertz_maxit must be >= 1 (0: the default)")
    if _hertz_maxit > 0:  # the local copies only: the cached meshes keep HERTZ_MAXIT
        cm.hertz_maxit = _hertz_maxit
        fm.hertz_maxit = _hertz_maxit
    if fm.Su != cm.Su or fm.J != cm.J:
        raise ValueError("coarse and fine meshes must have the same slots and solved slices")
    if fm.solver != cm.solver:
        raise ValueError("coarse and fine meshes must both carry a full spring matrix C_full, or neither")
    cdef Py_ssize_t n = rows.shape[0], r
    cdef int M = cm.M, Su = cm.Su, nhh = nh if harmonics else 0, k
    cdef double[:, ::1] ste = np.empty((n, M))
    cdef double[::1] ppte = np.empty(n), smean = np.empty(n), kmean = np.empty(n)
    cdef double[::1] smax = np.empty(n), smin = np.empty(n)
    cdef double[::1] pmax = np.zeros(n), ext = np.zeros(n)
    cdef double[:, ::1] sh = np.zeros((n, max(nhh, 1))), kh = np.zeros((n, max(nhh, 1)))
    cdef long[::1] status = np.zeros(n, dtype=np.int64)
    tabs = _trig(max(nhh, 1), M)
    cdef const double[:, ::1] ctab = tabs[0]
    cdef const double[:, ::1] stab = tabs[1]
    cdef Work w
    cdef bint ok
    cdef double nan = np.nan
    if _lanes is None:
        _lanes = gm_isa >= 1
    if _lanes and cm.solver == SOLVER_SPRINGS:
        _batch_lanes(&cm, &fm, rows, kinds, kargs, W, nhh, converged, harmonics, &ctab[0, 0], &stab[0, 0],
                     threads, _fail_alloc, ste, ppte, smax, smin, smean, kmean, pmax, ext, status, sh, kh)
        n = 0  # done: the loop below has nothing to do
    with nogil, parallel(num_threads=threads if threads > 0 else 1):
        # per-thread work space (variables assigned here are private to the thread)
        w = _alloc(cm.J, Su, M, _fail_alloc, cm.solver == SOLVER_FULL)
        ok = _alloc_ok(&w)
        for r in prange(n, schedule="dynamic", chunksize=16):  # a descheduled thread does not stall the rest
            if not ok:  # no work space: nothing is solved, the design is flagged
                status[r] = ST_ALLOC
                ppte[r] = nan
                smax[r] = nan
                smin[r] = nan
                smean[r] = nan
                kmean[r] = nan
                pmax[r] = nan
                ext[r] = nan
                for k in range(M):
                    ste[r, k] = nan
                for k in range(nhh):
                    sh[r, k] = nan
                    kh[r, k] = nan
                continue
            _design(&rows[r, 0], &kinds[0], &kargs[0], &w.ds)
            _design_batch(&cm, &fm, &w, W, nhh, converged, harmonics, &ctab[0, 0], &stab[0, 0], &ste[r, 0],
                          &ppte[r], &smax[r], &smin[r], &smean[r], &kmean[r], &pmax[r], &ext[r], &status[r],
                          &sh[r, 0], &kh[r, 0])
        _free(&w)
    out = {
        "ppte_m": np.asarray(ppte),
        "ste_max_m": np.asarray(smax),
        "ste_min_m": np.asarray(smin),
        "ste_mean_m": np.asarray(smean),
        "ste_harmonics_m": np.asarray(sh)[:, :nh] if harmonics else None,
        "k_mean_N_per_m": np.asarray(kmean),
        "k_harmonics_N_per_m": np.asarray(kh)[:, :nh] if harmonics else None,
        "max_pressure_Pa": np.asarray(pmax),
        "extended_load_fraction": np.asarray(ext),
        "status": np.asarray(status),
    }
    if ste_samples:
        out["ste_samples_m"] = np.asarray(ste)
    return out


def evaluate_positions(mesh, double[::1] row, long[::1] kinds, double[::1] kargs, double W, *, solver=None,
                       int _pl_maxit=PL_MAXIT, bint _fail_alloc=False, int _hertz_maxit=0):
    """Every position of ``mesh`` for one design (same contract as the twin); MemoryError when
    the work space cannot be allocated."""
    solver = _solver_of(mesh, solver)
    if kinds.shape[0] != N_KINDS or kargs.shape[0] != 4 or row.shape[0] != ROW_LENGTH:
        raise ValueError(f"row must have {ROW_LENGTH} entries, kinds {N_KINDS} and kargs 4")
    if _pl_maxit < 1:
        raise ValueError("_pl_maxit must be >= 1")
    cdef _MeshHold h = _MeshHold()
    cdef Mesh m = _mesh(mesh, h, W, solver, _pl_maxit)
    if _hertz_maxit < 0:
        raise ValueError("_hertz_maxit must be >= 1 (0: the default)")
    if _hertz_maxit > 0:
        m.hertz_maxit = _hertz_maxit
    cdef int M = m.M, k
    cdef double[::1] ste = np.empty(M), ktan = np.empty(M), pmax = np.empty(M), ext = np.empty(M)
    cdef double[:, ::1] loads = np.zeros((M, m.J))
    cdef double[:, :, ::1] sload = np.zeros((M, m.J, m.Su))
    cdef long[::1] status = np.zeros(M, dtype=np.int64)
    cdef int q
    cdef Work w = _alloc(m.J, m.Su, 0, _fail_alloc, m.solver == SOLVER_FULL)
    if not _alloc_ok(&w):
        _free(&w)
        raise MemoryError("gearmod kernel: cannot allocate the work space (STATUS_ALLOC)")
    _design(&row[0], &kinds[0], &kargs[0], &w.ds)
    _crown(&m, &w.ds, &w)
    for k in range(M):
        _solve_block(&m, 1, &k, &w, W, k > 0, True, &ste[k], &ktan[k], &pmax[k], &ext[k], &status[k],
                     &loads[k, 0])
        for q in range(m.J * m.Su):  # the solved slices' loads (the warm start of the next position)
            sload[k, q // m.Su, q % m.Su] = w.Fw[q]
    _free(&w)
    return {"ste_m": np.asarray(ste), "k_tangent_N_per_m": np.asarray(ktan), "loads_N": np.asarray(loads),
            "slice_loads_N": _full_slices(mesh, np.asarray(sload)),
            "max_pressure_Pa": np.asarray(pmax), "extended_load_fraction": np.asarray(ext),
            "status": np.asarray(status)}


def _full_slices(mesh, F):
    """Loads (M, J, Su) of the solved slices as (M, J, S): a mirror slice (weight 0) copies the
    slice it mirrors (gearmod.contact._slice_weights); each entry is the load of ONE slice [N]."""
    w = np.asarray(mesh.slice_weight, dtype=np.float64)
    S = w.shape[0]
    sel = np.flatnonzero(w > 0.0)
    pos = np.full(S, -1, dtype=np.int64)
    pos[sel] = np.arange(sel.shape[0])
    full = np.array([pos[s] if w[s] > 0.0 else pos[S - 1 - s] for s in range(S)], dtype=np.int64)
    return np.ascontiguousarray(F[:, :, full])


cdef extern from *:
    """
    #ifndef GEARMOD_SRC_HASH
    #define GEARMOD_SRC_HASH "unknown"
    #endif
    """
    const char* GEARMOD_SRC_HASH

# digest of cython_ext/ at build time (setup.py); gearmod._ext.load compares it with the sources
SOURCE_HASH = GEARMOD_SRC_HASH.decode("ascii")
