# Included by cython_ext/lsa_kernel.pyx (textually: it uses the kernel's Mesh, Design, _base_sep,
# _base_sep_r, _crown, _finish, _topk and constants).
#
# Lockstep springs solver: LANES designs solved together (issue 13: the kernel is instruction-bound,
# one design's Newton chain gives the CPU nothing to overlap; several designs per instruction do).
#
# Work arrays are structure-of-arrays [spring][lane] (index i * LANES + b). Every lane performs the
# operations of the scalar solver (_solve_springs, _pl_solve, _linearise) in the same order: the
# conditional updates are selects (a lane whose spring is inactive adds +0.0, which leaves a sum
# unchanged bit for bit), a lane that has finished is frozen (its loads and its iterate d are no
# longer written). So each lane's result equals the scalar solver's bit for bit, whatever the other
# lanes of its block are (tests/unit/test_kernel_lanes.py), and so does not depend on the block
# composition or the thread count.
#
# The arithmetic is written with GCC vector extensions (4 doubles): in the baseline build they are
# two SSE2 operations each; the ``*_avx2`` and ``*_avx512`` functions are the same code compiled for
# AVX2 and AVX-512 (target attributes, no FMA: no contraction, IEEE results equal to the
# baseline's), chosen at run time (``gm_isa``: the widest the CPU has;
# GEARMOD_KERNEL_ISA=baseline|avx2|avx512 overrides it, _kernel_isa() for tests).
#
# Logarithms of a linearisation: the kernel's own vector log (gm_vlog4, lsa_kernel.pyx) inlined over
# the whole [spring][lane] block; with the scalar solver's rule per lane (_lane_log('scalar'): a lane
# with fewer than gm_vlog_min springs takes gm_log1 one by one) the same bits, as gm_log1 and gm_vlog4
# are the same operations: results stay the scalar solver's either way.
#
# Converged mode: each lane runs one design's golden-section state machine (the scalar _golden's
# sequence of fine indices and cache rule); lanes at different fine positions are gathered into one
# block padded to the block's largest spring count with inert springs (separation +inf, weight 0,
# inverse compliance 0, load 0: never active, contributing +0.0 to every sum). The golden phase of
# a chunk of CHUNK designs is one queue: a lane whose design is done takes the next design's state
# saved after its coarse scan (design, relief parameters, crown, warm-start loads), so lanes idle
# only at the chunk's end.
#
# Instruction sets: the same C bodies are compiled three times (baseline SSE2, AVX2 and AVX-512
# F/VL/DQ clones, target attributes, no FMA contraction) and chosen at run time (gm_isa). A block
# solve is one call (gm_solve_same: all lanes at one position; gm_solve_div: lanes at their own
# positions) on a per-thread context of the mesh and work arrays (gm_ctx). 8 lanes in 512-bit GCC
# vectors were tried (2026-12-16) and were 2-4x slower: GCC scalarised the comparisons of the wide
# generic vectors.

cdef extern from *:
    """
    #include <math.h>
    #include <stdlib.h>
    #include <fenv.h>
    /* the caller's floating-point exception flags, saved and restored around a lockstep batch: the
       masked-out work of inert rows and idle lanes (e.g. (d - inf) * 0) raises IEEE "invalid", which
       would otherwise stay set and surface as a spurious RuntimeWarning in the caller's next NumPy
       call (the kernel reports non-finite results through its status bits instead) */
    typedef struct { fexcept_t f; } gm_fe;
    static void gm_fe_save(gm_fe* s) { fegetexceptflag(&s->f, FE_ALL_EXCEPT); }
    static void gm_fe_restore(const gm_fe* s) { fesetexceptflag(&s->f, FE_ALL_EXCEPT); }
    #define GM_L 4
    #define GM_VREC 8  /* doubles per packed window entry (Mesh.vrec: gap0, roll1, roll2, lam0, lfl, ilfl, pfac,
                          kind != 0) */
    #define GM_LOGPASS 1  /* rows from which a linearisation takes its logarithms in a pass of their own */
    typedef double gm_v __attribute__((vector_size(32)));
    typedef long long gm_i __attribute__((vector_size(32)));
    #define GM_LD(p) (*(const gm_v*)(p))
    #define GM_ST(p, v) (*(gm_v*)(p) = (v))
    #define GM_V4(x) ((gm_v){(x), (x), (x), (x)})
    #define GM_SEL(m, a, b) ((gm_v)((((gm_i)(a)) & (m)) | (((gm_i)(b)) & ~(m))))
    #define GM_AND(m, a) ((gm_v)(((gm_i)(a)) & (m)))
    static int gm_isa = 0;  /* 0 baseline (SSE2), 1 AVX2, 2 AVX-512 (F, VL, DQ; still 4 lanes in ymm) */
    /* the AVX-512 clones: the same source, 32 vector registers and mask registers; no contraction
       (FMA comes with AVX-512F: fp-contract off keeps every product and sum rounded as written) */
    #define GM_T512 __attribute__((target("avx2,avx512f,avx512vl,avx512dq"), optimize("fp-contract=off")))
    #define GM_DIRECT 1  /* every clone takes the logarithms on its registers (gm_vlog4, inlined) */
    #define GM_VLOG4(x, avx) ((gm_v)gm_vlog4((gm_lv)(x), (avx)))
    static int gm_avx2_avail(void) {
    #if defined(__x86_64__) && defined(__GNUC__)
        __builtin_cpu_init(); return __builtin_cpu_supports("avx2") ? 1 : 0;
    #else
        return 0;
    #endif
    }
    static int gm_avx512_avail(void) {
    #if defined(__x86_64__) && defined(__GNUC__)
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("avx512f")
            && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") ? 1 : 0;
    #else
        return 0;
    #endif
    }
    static double* gm_amalloc(size_t n) {  /* 32-byte aligned doubles (vector loads); gm_afree */
        void* p = NULL;
        if (n == 0) n = 1;
    #ifdef _WIN32
        p = _aligned_malloc(n * sizeof(double), 32);
    #else
        if (posix_memalign(&p, 32, n * sizeof(double)) != 0) return NULL;
    #endif
        return (double*)p;
    }
    static void gm_afree(void* p) {
    #ifdef _WIN32
        _aligned_free(p);
    #else
        free(p);
    #endif
    }
    static inline __attribute__((always_inline)) int gm_all(gm_i m) {
        /* the four lanes folded in the vector unit (two shuffles, two ands), one lane extracted */
        const gm_i p1 = {2, 3, 0, 1}, p2 = {1, 0, 3, 2};
        gm_i t = m & __builtin_shuffle(m, p1);
        t = t & __builtin_shuffle(t, p2);
        return t[0] != 0;
    }
    static inline __attribute__((always_inline)) int gm_none(gm_i m) {
        return (m[0] | m[1] | m[2] | m[3]) == 0;
    }
    /* x86 MAXPD / MINPD per lane: a > b ? a : b and a < b ? a : b exactly (a NaN or equal operands:
       b), so equal bit for bit to the selects they replace. One instruction for a compare, an and and
       a blend on the loop-carried chains of the row loops (the running extrema). avx (a constant of
       each clone, bit 2 of direct): the 256-bit form, which GCC expands only in the AVX clones (the
       baseline clone's constant-false branch is removed before expansion); else the select itself
       (SSE2 MAXPD on both halves was ~1 % slower there). */
    typedef double gm_v2 __attribute__((vector_size(16)));
    #if defined(__x86_64__) && defined(__GNUC__)
    #define GM_MAX4(avx, a, b) ((avx) ? (gm_v)__builtin_ia32_maxpd256((a), (b)) : GM_SEL((a) > (b), (a), (b)))
    #define GM_MIN4(avx, a, b) ((avx) ? (gm_v)__builtin_ia32_minpd256((a), (b)) : GM_SEL((a) < (b), (a), (b)))
    /* every lane of a mask set: one VMOVMSKPD of the sign bits in the AVX clones (a mask lane is
       all ones or all zeros), else gm_all's folds */
    #define GM_ALL(avx, m) ((avx) ? __builtin_ia32_movmskpd256((gm_v)(m)) == 15 : gm_all(m))
    #define GM_NONE(avx, m) ((avx) ? __builtin_ia32_movmskpd256((gm_v)(m)) == 0 : gm_none(m))
    #else
    #define GM_MAX4(avx, a, b) GM_SEL((a) > (b), (a), (b))
    #define GM_MIN4(avx, a, b) GM_SEL((a) < (b), (a), (b))
    #define GM_ALL(avx, m) gm_all(m)
    #define GM_NONE(avx, m) gm_none(m)
    #endif
    /* the logarithms of n loads (the scalar solver's _linearise and the lockstep fallback): four at a
       time by gm_vlog4, a short tail padded with 1.0 (every value through the vector code), a load at or
       below floor_ taking ln 1 (the caller uses the floor tables there); gm_log1's bits value by value.
       The AVX2 clone where the CPU has it (gm_vlog_avx2: set at import, whatever the lockstep ISA) */
    /* the tail's values read one by one into registers (the empty asm keeps GCC from merging the reads into
       one vector load: values stored one by one just before stall store forwarding) */
    #if defined(__x86_64__) && defined(__GNUC__)
    #define GM_NOMERGE(a, b, c) __asm__("" : "+x"(a), "+x"(b), "+x"(c))
    #else
    #define GM_NOMERGE(a, b, c) ((void)0)
    #endif
    #define GM_VLOG_N_BODY(AVX) \
        int i = 0; \
        gm_lv v, one = GM_LS(1.0), fl = GM_LS(floor_); \
        gm_lm le; \
        for (; i + 4 <= n; i += 4) { \
            memcpy(&v, F + i, sizeof v); \
            le = v <= fl; \
            v = (gm_lv)((((gm_lm)v) & ~le) | (((gm_lm)one) & le)); \
            v = gm_vlog4(v, (AVX)); \
            memcpy(y + i, &v, sizeof v); \
        } \
        if (i < n) { \
            double a0 = F[i], a1 = i + 1 < n ? F[i + 1] : 1.0, a2 = i + 2 < n ? F[i + 2] : 1.0; \
            GM_NOMERGE(a0, a1, a2); \
            v = (gm_lv){a0, a1, a2, 1.0}; \
            le = v <= fl; \
            v = (gm_lv)((((gm_lm)v) & ~le) | (((gm_lm)one) & le)); \
            v = gm_vlog4(v, (AVX)); \
            y[i] = v[0]; \
            if (i + 1 < n) y[i + 1] = v[1]; \
            if (i + 2 < n) y[i + 2] = v[2]; \
        }
    static int gm_vlog_avx2 = 0;
    static void gm_vlog_n_base(int n, const double* F, double floor_, double* y) { GM_VLOG_N_BODY(0) }
    #if defined(__x86_64__) && defined(__GNUC__)
    __attribute__((target("avx2"))) static void gm_vlog_n_avx2(int n, const double* F, double floor_, double* y) {
        GM_VLOG_N_BODY(2) }
    #else
    static void gm_vlog_n_avx2(int n, const double* F, double floor_, double* y) { GM_VLOG_N_BODY(0) }
    #endif
    static void gm_vlog_n(int n, const double* F, double floor_, double* y) {
        if (gm_vlog_avx2) gm_vlog_n_avx2(n, F, floor_, y);
        else gm_vlog_n_base(n, F, floor_, y);
    }
    /* cold start of the PL Newton: the first-touching spring carrying W alone (scalar: _pl_solve) */
    static inline __attribute__((always_inline)) void gm_cold(int nv, const double* es, const double* lam,
                                                              gm_v vW, gm_v* dcold, int avx) {
        long i;
        gm_v ei, emin = {INFINITY, INFINITY, INFINITY, INFINITY}, lmin = {0.0, 0.0, 0.0, 0.0};
        gm_i lt;
        for (i = 0; i < nv; i++) {
            ei = GM_LD(es + i * GM_L);
            lt = ei < emin;
            emin = GM_MIN4(avx, ei, emin);  /* = GM_SEL(lt, ei, emin), off lmin's select */
            lmin = GM_SEL(lt, GM_LD(lam + i * GM_L), lmin);
        }
        *dcold = emin + vW * lmin;
    }
    /* the Hertz linearisation of rows 0..nv-1 at loads F (scalar: _linearise / the set-up pass) */
    static inline __attribute__((always_inline)) int gm_lin_body(
            int nv, const int* nvl, int kap0, double kap, double floor_, const double* e,
            const double* lam0, const double* lfl, const double* ilfl, const double* wt, const double* F,
            double* fl, double* es, double* lam, double* ilam, double* wil, int vlog, int vmin, int direct,
            int fuse, int logged, gm_i frz, double* mk, double* tmp, gm_v d, gm_v* acc) {
        /* fuse: also the sums of the next PL Newton's first pass at d (acc: s1, s2, elo, ehi; the same
           operations in the same row order as gm_pl_body's pass); returns 1 when they were taken.
           logged: fl holds the logarithms of F (the warm logs), none are taken. frz: lanes whose fl
           stays as it is (done lanes: the logarithms of their last linearisation, gm_hertz_body's
           wl). mk: fl itself (rows with no lane above the floor marked in fl, lane 0), or another
           array (gm_hertz_body's wl: no marks, fl only logarithms); tmp: a row array the slow path
           may use */
        long i;
        int b, vec_all = 1;
        const gm_v vk = {kap, kap, kap, kap}, vfl = {floor_, floor_, floor_, floor_};
        const gm_v one = {1.0, 1.0, 1.0, 1.0}, zero = {0.0, 0.0, 0.0, 0.0};
        const gm_v ninf = GM_V4(-INFINITY), pinf = GM_V4(INFINITY);
        gm_v f, f0, lt, it, il, ei, wi, s1 = zero, s2 = zero, elo = ninf, ehi = pinf;
        gm_i m, a;
        const int fz = !GM_NONE(direct & 2, frz), sep = mk != fl;
        if (kap0) {  /* no Hertz term: f0 = 0, the constant compliance */
            for (i = 0; i < nv; i++) {
                il = GM_LD(ilfl + i * GM_L);
                GM_ST(es + i * GM_L, GM_LD(e + i * GM_L) + vk * zero);
                GM_ST(lam + i * GM_L, GM_LD(lam0 + i * GM_L));
                GM_ST(ilam + i * GM_L, il);
                GM_ST(wil + i * GM_L, GM_LD(wt + i * GM_L) * il);
            }
            return 0;
        }
        for (b = 0; b < GM_L; b++) if (nvl[b] < vmin) vec_all = 0;
        if ((direct & 1) && vlog && vec_all) {  /* gm_vlog4 inlined on the registers (gm_vlog_n's bits) */
            /* with GM_LOGPASS rows or more, the logarithms first, in a loop of their own: its rows are
               independent, so their logarithms' latencies overlap (with glibc's libmvec, whose call
               clobbered every vector register, this pass started at 8 rows); a row with
               no lane above the floor is marked there (fl = -inf in lane 0: a log is finite, NaN or
               +inf, never -inf). GM_LOGPASS 1 (every linearisation; 8 measured 0.99-1.01x of it with the
               inlined log, 21 repeats, 2026-12-17); below it the log inside the main loop. Same values,
               same order either way. */
            const int pre = nv >= GM_LOGPASS || fz || logged;
            gm_v lg;
            /* sep (gm_hertz_body's wl): no marks, the main loop tests the floor itself; with logged fl
               holds each lane's logarithm of F already (the warm logs: no pass), with frz the done lanes
               keep theirs. A lane at the floor never uses its fl (the selects below). */
            if (pre && sep) {
                if (!logged) {
                    for (i = 0; i < nv; i++) {
                        f = GM_LD(F + i * GM_L);
                        m = f <= vfl;
                        if (GM_ALL(direct & 2, m)) continue;
                        lg = GM_VLOG4(GM_SEL(m, one, f), direct & 2);
                        GM_ST(fl + i * GM_L, fz ? GM_SEL(frz, GM_LD(fl + i * GM_L), lg) : lg);
                    }
                }
            } else if (pre) {
                for (i = 0; i < nv; i++) {
                    f = GM_LD(F + i * GM_L);
                    m = f <= vfl;
                    if (GM_ALL(direct & 2, m)) fl[i * GM_L] = -INFINITY;
                    else GM_ST(fl + i * GM_L, GM_VLOG4(GM_SEL(m, one, f), direct & 2));
                }
            }
            /* the main loop twice, for a constant pre (GCC did not unswitch it) */
            #define GM_LIN_ROW(PRE, MARK) \
                f = GM_LD(F + i * GM_L); \
                m = f <= vfl; \
                f0 = GM_SEL(m, vfl, f); \
                if ((MARK) ? fl[i * GM_L] == -INFINITY : GM_ALL(direct & 2, m)) {  /* no lane loaded above the floor \
                                                                          (separated, inert): no log, no division */ \
                    il = GM_LD(ilfl + i * GM_L); \
                    GM_ST(lam + i * GM_L, GM_LD(lfl + i * GM_L)); \
                } else { \
                    lg = (PRE) ? GM_LD(fl + i * GM_L) : GM_VLOG4(GM_SEL(m, one, f), direct & 2); \
                    lt = GM_LD(lam0 + i * GM_L) - vk * (lg + one); \
                    it = one / lt; \
                    il = GM_SEL(m, GM_LD(ilfl + i * GM_L), it); \
                    GM_ST(lam + i * GM_L, GM_SEL(m, GM_LD(lfl + i * GM_L), lt)); \
                } \
                ei = GM_LD(e + i * GM_L) + vk * f0; \
                wi = GM_LD(wt + i * GM_L) * il; \
                GM_ST(es + i * GM_L, ei); \
                GM_ST(ilam + i * GM_L, il); \
                GM_ST(wil + i * GM_L, wi); \
                if (fuse) { \
                    a = ei < d; \
                    s1 = s1 + GM_AND(a, wi); \
                    s2 = s2 + GM_AND(a, ei * wi); \
                    elo = GM_MAX4(direct & 2, GM_SEL(a, ei, ninf), elo); \
                    ehi = GM_MIN4(direct & 2, GM_SEL(a, pinf, ei), ehi); \
                }
            if (pre && sep) {
                for (i = 0; i < nv; i++) { GM_LIN_ROW(1, 0) }
            } else if (pre) {
                for (i = 0; i < nv; i++) { GM_LIN_ROW(1, 1) }
            } else {
                for (i = 0; i < nv; i++) { GM_LIN_ROW(0, 0) }
            }
            #undef GM_LIN_ROW
            if (fuse) {
                acc[0] = s1;
                acc[1] = s2;
                acc[2] = elo;
                acc[3] = ehi;
            }
            return fuse;
        }
        if (fz && !logged) for (i = 0; i < nv; i++) GM_ST(tmp + i * GM_L, GM_LD(fl + i * GM_L));
        if (vlog && !logged) gm_vlog_n(nv * GM_L, F, floor_, fl);
        if (!logged && (!vlog || !vec_all)) {  /* lanes below the block log's minimum: gm_log1 one by one (same bits) */
            for (b = 0; b < GM_L; b++) {
                if (vlog && nvl[b] >= vmin) continue;
                for (i = 0; i < nvl[b]; i++) {
                    double x = F[i * GM_L + b];
                    fl[i * GM_L + b] = x <= floor_ ? 0.0 : gm_log1(x);
                }
            }
        }
        if (fz && !logged) for (i = 0; i < nv; i++) GM_ST(fl + i * GM_L, GM_SEL(frz, GM_LD(tmp + i * GM_L), GM_LD(fl + i * GM_L)));
        for (i = 0; i < nv; i++) {
            f = GM_LD(F + i * GM_L);
            m = f <= vfl;
            f0 = GM_SEL(m, vfl, f);
            lt = GM_LD(lam0 + i * GM_L) - vk * (GM_LD(fl + i * GM_L) + one);
            it = one / lt;
            il = GM_SEL(m, GM_LD(ilfl + i * GM_L), it);
            GM_ST(lam + i * GM_L, GM_SEL(m, GM_LD(lfl + i * GM_L), lt));
            GM_ST(es + i * GM_L, GM_LD(e + i * GM_L) + vk * f0);
            GM_ST(ilam + i * GM_L, il);
            GM_ST(wil + i * GM_L, GM_LD(wt + i * GM_L) * il);
        }
        return 0;
    }
    /* the piecewise-linear Newton of every live lane (scalar: _pl_solve); returns the lanes that
       ran out of maxit passes */
    static inline __attribute__((always_inline)) gm_i gm_pl_body(
            int nv, const double* es, const double* lam, const double* wil, double W, gm_v* dio,
            int warm, int maxit, gm_i pd, const gm_v* pre, int direct) {
        /* pre: the first pass's sums at d, taken by gm_lin_body (NULL: none) */
        long i;
        int it;
        const gm_v vW = {W, W, W, W}, inf = {INFINITY, INFINITY, INFINITY, INFINITY};
        const gm_v zero = {0.0, 0.0, 0.0, 0.0};
        gm_v d = *dio, emin = inf, lmin = zero, dcold = zero, ei, wi, s1, s2, elo, ehi, dn, nd;
        gm_i a, lt, live, z, c1, c2, none = {0, 0, 0, 0}, all = {-1, -1, -1, -1};
        int have_cold = 0;
        if (!warm) {
            gm_cold(nv, es, lam, vW, &dcold, direct & 2);
            have_cold = 1;
            d = GM_SEL(pd, d, dcold);
        }
        for (it = 0; it < maxit; it++) {
            if (it == 0 && pre) {
                s1 = pre[0];
                s2 = pre[1];
                elo = pre[2];
                ehi = pre[3];
            } else {
            s1 = zero;
            s2 = zero;
            elo = -inf;
            ehi = inf;
            for (i = 0; i < nv; i++) {
                ei = GM_LD(es + i * GM_L);
                wi = GM_LD(wil + i * GM_L);
                a = ei < d;
                s1 = s1 + GM_AND(a, wi);
                s2 = s2 + GM_AND(a, ei * wi);
                elo = GM_MAX4(direct & 2, GM_SEL(a, ei, -inf), elo);
                ehi = GM_MIN4(direct & 2, GM_SEL(a, inf, ei), ehi);
            }
            }
            live = ~pd;
            z = s1 == zero;
            dn = (vW + s2) / s1;
            c1 = (dn >= d) & (it > 0 ? all : none);
            c2 = (elo < dn) & (ehi >= dn);
            if (!have_cold && !GM_NONE(direct & 2, live & z)) {  /* warm start left of every spring: restart cold */
                gm_cold(nv, es, lam, vW, &dcold, direct & 2);
                have_cold = 1;
            }
            nd = GM_SEL(z, dcold, dn);
            d = GM_SEL(live, nd, d);
            pd = pd | (live & ~z & (c1 | c2));
            if (GM_ALL(direct & 2, pd)) break;
        }
        *dio = d;
        return ~pd;
    }
    /* Hertz Newton of LANES designs (scalar: the loop of _solve_springs); F in: start loads,
       out: loads; stp/sth: per-lane PL-cap and Hertz-cap flags (0/1) */
    static inline __attribute__((always_inline)) void gm_hertz_body(
            int nv, const int* nvl, const int* act, int kap0, double kap, double W, double floor_,
            const double* e, const double* lam0, const double* lfl, const double* ilfl, const double* wt,
            double* F, double* fl, double* es, double* lam, double* ilam, double* wil, int plmax, int hmax,
            double htolW, double hquadW, double hpredTW, double* dout, int* stp, int* sth, int vlog, int vmin,
            int direct, int wl, double* Fb, double* mk, gm_i* fa, gm_i* la) {
        /* wl & 1: also each lane's last linearisation point and its logarithms (the warm start of the
           lane's next solve: the scalar solver's Fold at its loop's exit): the loads alternate between
           F and Fb (iteration it writes Fb when even, F when odd; a done lane's two are kept), the
           logarithms of a done lane stay in fl (frozen; no row marks, mk a scratch row array); out: fa the lanes whose
           final loads are in F (else Fb), la those whose last linearisation point is. wl & 2: fl holds
           the logarithms of the start loads F (the warm logs). wl = 0: the loads in F in place */
        long i;
        int it, b;
        const gm_v inf = {INFINITY, INFINITY, INFINITY, INFINITY}, zero = {0.0, 0.0, 0.0, 0.0};
        const gm_v vtol = {htolW, htolW, htolW, htolW}, vq = {hquadW, hquadW, hquadW, hquadW};
        const gm_v vp = {hpredTW, hpredTW, hpredTW, hpredTW};
        const gm_i sgn = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL,
                          0x7fffffffffffffffLL};
        const gm_i all = {-1, -1, -1, -1}, none = {0, 0, 0, 0};
        gm_v d = zero, dprev = inf, diff, esi, fn, f, df;
        gm_i hd, conv = none, plc = none, live, done, nd;
        hd = (gm_i){act[0] ? 0 : -1, act[1] ? 0 : -1, act[2] ? 0 : -1, act[3] ? 0 : -1};
        gm_v acc[4];
        int fused = 0;
        double* src = F;
        double* dst = (wl & 1) ? Fb : F;
        double* mkp = (wl & 1) ? mk : fl;
        gm_i fin = none;  /* lanes done at an odd iteration (final loads in F) */
        gm_lin_body(nv, nvl, kap0, kap, floor_, e, lam0, lfl, ilfl, wt, F, fl, es, lam, ilam, wil, vlog, vmin, direct,
                    0, (wl & 2) != 0, none, mkp, Fb, d, acc);
        for (it = 0; it < hmax; it++) {
            plc = plc | gm_pl_body(nv, es, lam, wil, W, &d, it > 0, plmax, hd, fused ? acc : NULL, direct);
            diff = zero;
            for (i = 0; i < nv; i++) {
                esi = GM_LD(es + i * GM_L);
                fn = GM_AND(esi < d, (d - esi) * GM_LD(ilam + i * GM_L));
                f = GM_LD(src + i * GM_L);
                if (it > 0) {
                    df = (gm_v)(((gm_i)(fn - f)) & sgn);
                    diff = GM_MAX4(direct & 2, df, diff);
                }
                if (wl & 1) GM_ST(dst + i * GM_L, GM_SEL(hd, GM_LD(dst + i * GM_L), fn));
                else GM_ST(F + i * GM_L, GM_SEL(hd, f, fn));
            }
            live = ~hd;
            if (kap0) {
                done = all;
            } else {
                done = ((diff <= vtol) & (it > 0 ? all : none))
                    | ((diff < dprev) & (diff <= vq) & (diff * diff * diff <= vp * dprev * dprev) & (it > 1 ? all : none));
            }
            nd = live & done;
            conv = conv | nd;
            hd = hd | nd;
            dprev = GM_SEL(live, diff, dprev);
            if (it & 1) fin = fin | nd;
            if (GM_ALL(direct & 2, hd)) break;
            fused = gm_lin_body(nv, nvl, kap0, kap, floor_, e, lam0, lfl, ilfl, wt, dst, fl, es, lam, ilam, wil, vlog,
                                vmin, direct, 1, 0, (wl & 1) ? hd : none, mkp, mk, d, acc);
            if (wl & 1) {
                src = dst;
                dst = dst == F ? Fb : F;
            }
        }
        /* lanes at the Hertz cap (never done): last linearised at their final loads, written by the
           last iteration hmax - 1 */
        nd = ~hd;
        if (hmax > 0 && ((hmax - 1) & 1)) fin = fin | nd;
        *fa = fin;
        *la = ~(fin ^ nd);  /* done lanes: the other buffer; capped lanes: the same */
        for (b = 0; b < GM_L; b++) {
            dout[b] = d[b];
            stp[b] = act[b] && plc[b] ? 1 : 0;
            sth[b] = act[b] && !conv[b] ? 1 : 0;
        }
    }
    /* tip + root relief of one gear for four lanes (scalar: _relief_r); P: that gear's (ts, ta, itl,
       rs, rm, irl) x lane */
    static inline __attribute__((always_inline)) gm_v gm_relief4(gm_v eps, const double* P, int tk, int rk) {
        const gm_v zero = {0.0, 0.0, 0.0, 0.0}, one = {1.0, 1.0, 1.0, 1.0};
        gm_v u, v, out, itl = GM_LD(P + 8), irl = GM_LD(P + 20);
        u = (eps - GM_LD(P)) * itl;
        u = GM_SEL(u < zero, zero, u);
        u = GM_SEL(u > one, one, u);
        if (tk != 1) u = u * u;
        out = GM_SEL(itl > zero, GM_LD(P + 4) * u, zero);
        v = (GM_LD(P + 12) - eps) * irl;
        v = GM_SEL(v < zero, zero, v);
        v = GM_SEL(v > one, one, v);
        if (rk != 1) v = v * v;
        return GM_SEL(irl > zero, out + GM_LD(P + 16) * v, out);
    }
    static inline __attribute__((always_inline)) gm_v gm_splat(double x) { gm_v r = {x, x, x, x}; return r; }
    #if defined(__x86_64__) && defined(__GNUC__)
    static inline __attribute__((always_inline)) gm_v gm_sqrt4(gm_v x) {
        /* SSE2 sqrtpd on both halves (every x86-64 CPU; vsqrtpd in the AVX clones): correctly rounded
           as sqrt(), without its per-value errno test and call */
        gm_v2 lo = {x[0], x[1]}, hi = {x[2], x[3]};
        lo = __builtin_ia32_sqrtpd(lo);
        hi = __builtin_ia32_sqrtpd(hi);
        gm_v r = {lo[0], lo[1], hi[0], hi[1]};
        return r;
    }
    #else
    static inline __attribute__((always_inline)) gm_v gm_sqrt4(gm_v x) {
        gm_v r = {sqrt(x[0]), sqrt(x[1]), sqrt(x[2]), sqrt(x[3])};
        return r;
    }
    #endif
    /* the springs of one position shared by all four lanes (the coarse scan), rows [spring][lane]
       (scalar: the set-up loops of _solve_springs / _setup_phased); returns their number */
    static inline __attribute__((always_inline)) int gm_gather_body(int phased, int t0, int t1, int kb, int Su, const int* vq, const int* vs,
            const double* vrec, const double* swt, const double* P, const int* kd,
            const double* crown, const double* Fw, int warm, double Fref, double* e, double* lam0,
            double* lfl, double* ilfl, double* wt, double* F, const double* Lw, int logged, double* fl) {
        /* logged (spur): also each slot's warm logarithms Lw into fl */
        int t, q, s, i = 0, j;
        gm_v base, fr = gm_splat(Fref);
        for (t = t0; t < t1; t++) {
            const double* r = vrec + (size_t)t * GM_VREC;  /* gap0, roll1, roll2, lam0, lfl, ilfl of entry t */
            q = vq[t];
            base = gm_splat(r[0]) + gm_relief4(gm_splat(r[1]), P, kd[0], kd[1])
                + gm_relief4(gm_splat(r[2]), P + 24, kd[2], kd[3]);
            if (phased) {
                s = vs[t];
                GM_ST(e + i * GM_L, base + GM_LD(crown + s * GM_L));
                GM_ST(lam0 + i * GM_L, gm_splat(r[3]));
                GM_ST(lfl + i * GM_L, gm_splat(r[4]));
                GM_ST(ilfl + i * GM_L, gm_splat(r[5]));
                GM_ST(wt + i * GM_L, gm_splat(swt[s]));
                GM_ST(F + i * GM_L, warm ? GM_LD(Fw + (q - kb) * GM_L) : fr);
                i++;
            } else {
                j = q - kb;
                for (s = 0; s < Su; s++) {
                    GM_ST(e + i * GM_L, base + GM_LD(crown + s * GM_L));
                    GM_ST(lam0 + i * GM_L, gm_splat(r[3]));
                    GM_ST(lfl + i * GM_L, gm_splat(r[4]));
                    GM_ST(ilfl + i * GM_L, gm_splat(r[5]));
                    GM_ST(wt + i * GM_L, gm_splat(swt[s]));
                    GM_ST(F + i * GM_L, warm ? GM_LD(Fw + (j * Su + s) * GM_L) : fr);
                    if (logged) GM_ST(fl + i * GM_L, GM_LD(Lw + (j * Su + s) * GM_L));
                    i++;
                }
            }
        }
        return i;
    }
    /* the springs of four lanes at their own positions of a spur (not phased) mesh (golden-section
       refinement; scalar: the set-up loop of _solve_springs): lane b's nsl[b] window slots from entry
       t0[b] (nsl[b] = 0: lane not active), Su rows per slot, inert rows (separation +inf, weight 0,
       inverse compliance 0, load 0) after a lane's last slot. Returns the row count. */
    static inline __attribute__((always_inline)) int gm_gather_spur_body(const int* t0, const int* nsl,
            const int* kb, int Su, const int* vq, const double* vrec, const double* swt, const double* P, const int* kd, const double* crown, const double* Fw,
            double Fref, int warm, double* e, double* lam0, double* lfl, double* ilfl, double* wt,
            double* F) {
        int t, s, b, q, i, nt = 0, jb[GM_L];
        const gm_v inf = GM_V4(INFINITY), one = GM_V4(1.0), fr = GM_V4(Fref);
        gm_v g0, r1, r2, l0, lf, il, base, f;
        gm_i in;
        for (b = 0; b < GM_L; b++) if (nsl[b] > nt) nt = nsl[b];
        if (nt == 0) {  /* no lane active: one inert row */
            GM_ST(e, inf); GM_ST(lam0, one); GM_ST(lfl, one); GM_ST(ilfl, GM_V4(0.0));
            GM_ST(wt, GM_V4(0.0)); GM_ST(F, GM_V4(0.0));
            return 1;
        }
        for (t = 0; t < nt; t++) {
            for (b = 0; b < GM_L; b++) {
                int live = t < nsl[b];
                int u = live ? t0[b] + t : 0;
                const double* r = vrec + (size_t)u * GM_VREC;
                q = vq[u];
                in[b] = live ? -1 : 0;
                jb[b] = (q - kb[b]) * Su;
                g0[b] = r[0];
                r1[b] = r[1];
                r2[b] = r[2];
                l0[b] = r[3];
                lf[b] = r[4];
                il[b] = r[5];
            }
            base = g0 + gm_relief4(r1, P, kd[0], kd[1]) + gm_relief4(r2, P + 24, kd[2], kd[3]);
            l0 = GM_SEL(in, l0, one);
            lf = GM_SEL(in, lf, one);
            il = GM_AND(in, il);
            for (s = 0; s < Su; s++) {
                i = (t * Su + s) * GM_L;
                GM_ST(e + i, GM_SEL(in, base + GM_LD(crown + s * GM_L), inf));
                GM_ST(lam0 + i, l0);
                GM_ST(lfl + i, lf);
                GM_ST(ilfl + i, il);
                GM_ST(wt + i, GM_AND(in, GM_V4(swt[s])));
                if (warm) {
                    for (b = 0; b < GM_L; b++) f[b] = in[b] ? Fw[(jb[b] + s) * GM_L + b] : 0.0;
                } else {
                    f = GM_AND(in, fr);
                }
                GM_ST(F + i, f);
            }
        }
        return nt * Su;
    }
    /* the springs of four lanes at their own positions of a phased (helical) mesh (golden-section
       refinement; scalar: _setup_phased's gather): lane b's nsl[b] window entries from t0[b]
       (nsl[b] = 0: lane not active), one row each, inert rows after a lane's last entry (as
       gm_gather_spur_body). Returns the row count. */
    static inline __attribute__((always_inline)) int gm_gather_phased_body(const int* t0, const int* nsl,
            const int* kb, const int* vq, const int* vs, const double* vrec, const double* swt, const double* P, const int* kd, const double* crown, const double* Fw,
            double Fref, int warm, double* e, double* lam0, double* lfl, double* ilfl, double* wt,
            double* F) {
        int t, b, q, s, i, nt = 0;
        const gm_v inf = GM_V4(INFINITY), one = GM_V4(1.0), fr = GM_V4(Fref), zero = GM_V4(0.0);
        gm_v g0 = zero, r1 = zero, r2 = zero, l0 = zero, lf = zero, il = zero, cr = zero, wv = zero;
        gm_v fw = zero, base;
        gm_i in = {0, 0, 0, 0};
        for (b = 0; b < GM_L; b++) if (nsl[b] > nt) nt = nsl[b];
        if (nt == 0) {  /* no lane active: one inert row */
            GM_ST(e, inf); GM_ST(lam0, one); GM_ST(lfl, one); GM_ST(ilfl, zero);
            GM_ST(wt, zero); GM_ST(F, zero);
            return 1;
        }
        for (t = 0; t < nt; t++) {
            for (b = 0; b < GM_L; b++) {
                int live = t < nsl[b];
                int u = live ? t0[b] + t : 0;
                const double* r = vrec + (size_t)u * GM_VREC;
                q = vq[u];
                s = live ? vs[u] : 0;
                in[b] = live ? -1 : 0;
                g0[b] = r[0];
                r1[b] = r[1];
                r2[b] = r[2];
                l0[b] = r[3];
                lf[b] = r[4];
                il[b] = r[5];
                cr[b] = crown[s * GM_L + b];
                wv[b] = swt[s];
                fw[b] = live && warm ? Fw[(q - kb[b]) * GM_L + b] : 0.0;
            }
            base = g0 + gm_relief4(r1, P, kd[0], kd[1]) + gm_relief4(r2, P + 24, kd[2], kd[3]);
            i = t * GM_L;
            GM_ST(e + i, GM_SEL(in, base + cr, inf));
            GM_ST(lam0 + i, GM_SEL(in, l0, one));
            GM_ST(lfl + i, GM_SEL(in, lf, one));
            GM_ST(ilfl + i, GM_AND(in, il));
            GM_ST(wt + i, GM_AND(in, wv));
            GM_ST(F + i, warm ? fw : GM_AND(in, fr));
        }
        return nt;
    }
    /* loads -> warm-start loads, peak pressure, extended load of four lanes at their own positions
       of a phased mesh (scalar: _collect_phased per lane); an inactive lane's warm-start loads are
       kept */
    static inline __attribute__((always_inline)) void gm_collect_phased_body(const int* t0, const int* nsl,
            const int* kb, int n, const int* act, const int* vq, const double* vrec, const double* wt, const double* F, double* Fw, double* pm4, double* ex4) {
        int t, b, q, i, nt = 0, jq[GM_L];
        const gm_v zero = GM_V4(0.0);
        gm_v f, pm = zero, ex = zero, p, pf = zero;
        gm_i pos, in = {0, 0, 0, 0}, kd = {0, 0, 0, 0}, keep;
        keep = (gm_i){act[0] ? 0 : -1, act[1] ? 0 : -1, act[2] ? 0 : -1, act[3] ? 0 : -1};
        for (i = 0; i < n; i++) GM_ST(Fw + i * GM_L, GM_AND(keep, GM_LD(Fw + i * GM_L)));
        for (b = 0; b < GM_L; b++) if (nsl[b] > nt) nt = nsl[b];
        for (t = 0; t < nt; t++) {
            for (b = 0; b < GM_L; b++) {
                int live = t < nsl[b];
                int u = live ? t0[b] + t : 0;
                const double* r = vrec + (size_t)u * GM_VREC;
                q = vq[u];
                in[b] = live ? -1 : 0;
                kd[b] = live && r[7] != 0.0 ? -1 : 0;
                jq[b] = live ? q - kb[b] : -1;
                pf[b] = r[6];
            }
            f = GM_LD(F + t * GM_L);
            for (b = 0; b < GM_L; b++) if (jq[b] >= 0) Fw[jq[b] * GM_L + b] = f[b];
            pos = in & (f > zero);
            p = pf * gm_sqrt4(f);
            pm = GM_SEL(pos & (p > pm), p, pm);
            ex = ex + GM_AND(pos & kd, GM_LD(wt + t * GM_L) * f);
        }
        for (b = 0; b < GM_L; b++) {
            pm4[b] = pm[b];
            ex4[b] = ex[b];
        }
    }
    /* loads -> warm-start loads, peak pressure, extended load of the four lanes at one shared
       position (scalar: the tail of _solve_springs / _collect_phased) */
    static inline __attribute__((always_inline)) void gm_collect_body(int phased, int t0, int t1, int kb, int Su, int n, const int* vq,
            const double* pfac, const long* kind, const double* wt, const double* F, double* Fw,
            double* pm4, double* ex4, int pt0, int pt1, int pkb, const double* Fb, gm_i fa, gm_i la,
            const double* fl, double* Lw) {
        /* Fb != NULL (spur, gm_hertz_body's wl): lane b's final loads in F when fa[b] (else Fb), its
           last linearisation point (the warm-start loads) in F when la[b], its logarithms in fl (they
           go to Lw, slots as Fw); Fb NULL: the loads and the warm start in F */
        /* pt0 <= pt1, pkb: the window entries of the lanes' previous solve (the coarse scan's position
           k - 1), the only rows of Fw that are not zero (every collect leaves the rows outside its
           window zero); pt0 < 0: unknown, every row is cleared */
        int t, q, s, i = 0, j;
        const gm_v zero = {0.0, 0.0, 0.0, 0.0};
        gm_v f, pm = zero, ex = zero, lj, fm, p;
        gm_i pos;
        if (pt0 < 0) {
            for (i = 0; i < n; i++) GM_ST(Fw + i * GM_L, zero);
        } else if (phased) {
            for (t = pt0; t < pt1; t++) GM_ST(Fw + (vq[t] - pkb) * GM_L, zero);
        } else {
            for (t = pt0; t < pt1; t++)
                for (s = 0; s < Su; s++) GM_ST(Fw + ((vq[t] - pkb) * Su + s) * GM_L, zero);
        }
        i = 0;
        for (t = t0; t < t1; t++) {
            q = vq[t];
            if (phased) {
                f = GM_LD(F + i * GM_L);
                GM_ST(Fw + (q - kb) * GM_L, f);
                pos = f > zero;
                p = gm_splat(pfac[q]) * gm_sqrt4(f);
                pm = GM_SEL(pos & (p > pm), p, pm);
                if (kind[q] != 0) ex = ex + GM_AND(pos, GM_LD(wt + i * GM_L) * f);
                i++;
            } else {
                j = q - kb;
                lj = zero;
                fm = zero;
                for (s = 0; s < Su; s++) {
                    if (Fb) {
                        gm_v fA = GM_LD(F + i * GM_L), fB = GM_LD(Fb + i * GM_L);
                        f = GM_SEL(fa, fA, fB);
                        GM_ST(Fw + (j * Su + s) * GM_L, GM_SEL(la, fA, fB));
                        GM_ST(Lw + (j * Su + s) * GM_L, GM_LD(fl + i * GM_L));
                    } else {
                        f = GM_LD(F + i * GM_L);
                        GM_ST(Fw + (j * Su + s) * GM_L, f);
                    }
                    pos = f > zero;
                    lj = lj + GM_AND(pos, GM_LD(wt + i * GM_L) * f);
                    fm = GM_SEL(pos & (f > fm), f, fm);
                    i++;
                }
                pos = fm > zero;
                p = gm_splat(pfac[q]) * gm_sqrt4(fm);
                pm = GM_SEL(pos & (p > pm), p, pm);
                if (kind[q] != 0) ex = ex + lj;
            }
        }
        for (i = 0; i < GM_L; i++) {
            pm4[i] = pm[i];
            ex4[i] = ex[i];
        }
    }
    /* the same for four lanes at their own positions of a spur (not phased) mesh (golden-section
       refinement; scalar: the tail of _solve_springs per lane): rows as gm_gather_spur_body laid
       them out, lane b's nsl[b] slots from entry t0[b]; an inactive lane's warm-start loads are
       kept. Per lane the same operations in the same order as the scalar collect (an inert or
       inactive row adds +0.0). */
    static inline __attribute__((always_inline)) void gm_collect_spur_body(const int* t0, const int* nsl,
            const int* kb, int Su, int n, const int* act, const int* vq, const double* vrec, const double* wt, const double* F, double* Fw, double* pm4, double* ex4,
            const double* Fb, gm_i fa, gm_i la) {
        /* Fb != NULL: final loads and warm start (last linearisation point) of lane b in F when
           fa[b] / la[b], else in Fb (gm_hertz_body's wl); NULL: both in F */
        int t, s, b, q, i, nt = 0, jb[GM_L];
        const gm_v zero = GM_V4(0.0);
        gm_v f, pm = zero, ex = zero, lj, fm, p, pf;
        gm_i pos, in, kd, keep;
        keep = (gm_i){act[0] ? 0 : -1, act[1] ? 0 : -1, act[2] ? 0 : -1, act[3] ? 0 : -1};
        for (i = 0; i < n; i++) GM_ST(Fw + i * GM_L, GM_AND(keep, GM_LD(Fw + i * GM_L)));
        for (b = 0; b < GM_L; b++) if (nsl[b] > nt) nt = nsl[b];
        for (t = 0; t < nt; t++) {
            for (b = 0; b < GM_L; b++) {
                int live = t < nsl[b];
                int u = live ? t0[b] + t : 0;
                const double* r = vrec + (size_t)u * GM_VREC;
                q = vq[u];
                in[b] = live ? -1 : 0;
                kd[b] = live && r[7] != 0.0 ? -1 : 0;
                jb[b] = live ? (q - kb[b]) * Su : -1;
                pf[b] = r[6];
            }
            lj = zero;
            fm = zero;
            for (s = 0; s < Su; s++) {
                i = (t * Su + s) * GM_L;
                f = GM_LD(F + i);
                if (Fb) {
                    gm_v fB = GM_LD(Fb + i), fw = GM_SEL(la, f, fB);
                    for (b = 0; b < GM_L; b++) if (jb[b] >= 0) Fw[(jb[b] + s) * GM_L + b] = fw[b];
                    f = GM_SEL(fa, f, fB);
                } else {
                    for (b = 0; b < GM_L; b++) if (jb[b] >= 0) Fw[(jb[b] + s) * GM_L + b] = f[b];
                }
                pos = in & (f > zero);
                lj = lj + GM_AND(pos, GM_LD(wt + i) * f);
                fm = GM_SEL(pos & (f > fm), f, fm);
            }
            pos = fm > zero;
            p = pf * gm_sqrt4(fm);
            pm = GM_SEL(pos & (p > pm), p, pm);
            ex = ex + GM_AND(kd, lj);
        }
        for (b = 0; b < GM_L; b++) {
            pm4[b] = pm[b];
            ex4[b] = ex[b];
        }
    }
    /* one kernel call per block solve: the mesh, the work arrays and the constants of a batch in a
       context, so the gather, the Hertz Newton and the collect of a solve are inlined into one
       function per instruction set (no per-call marshalling of some 30 arguments three times) */
    typedef struct {
        int phased, J, Su, n, kap0, plmax, hmax, vlog, vmin;
        const int* voff; const int* vq; const int* vs; const double* vrec;
        const double* gap0; const double* roll1; const double* roll2; const double* lam0m;
        const double* lflm; const double* ilflm; const double* swt; const double* pfac; const long* kind;
        const double* P; const int* kd; const double* crown;
        double* Fw; double* e; double* lam0; double* lfl; double* ilfl; double* wt; double* F; double* fl;
        double* es; double* lam; double* ilam; double* wil;
        double* Lw; double* Fp; double* Lr;  /* warm logs per slot; rows: gm_hertz_body's Fb and mk */
        double kap, W, floor_, Fref, htolW, hquadW, hpredTW;
    } gm_ctx;
    /* all four lanes at position k (the coarse scan; scalar: _solve_springs / _setup_phased and
       _collect_phased) */
    static inline __attribute__((always_inline)) void gm_solve_same_body(const gm_ctx* c, int k, int warm,
            double* dout, int* stp, int* sth, double* pm4, double* ex4, int prev, int direct) {
        /* prev: the position of the lanes' previous solve on this context when known (the coarse scan:
           k - 1), else -1 */
        const int act[GM_L] = {1, 1, 1, 1};
        int nvl[GM_L], b, nv, t0 = c->voff[k], t1 = c->voff[k + 1];
        gm_i fa, la;
        int kb = k * c->J * (c->phased ? c->Su : 1);
        /* spur with Hertz: the warm start is each lane's last linearisation point, and in the coarse scan
           (prev >= 0: the previous solve was this one at k - 1) its logarithms are reused */
        const int wl = !c->phased && !c->kap0;
        const int logged = wl && warm && prev >= 0;
        nv = gm_gather_body(c->phased, t0, t1, kb, c->Su, c->vq, c->vs, c->vrec, c->swt, c->P, c->kd, c->crown, c->Fw, warm, c->Fref, c->e, c->lam0,
                            c->lfl, c->ilfl, c->wt, c->F, c->Lw, logged, c->fl);
        if (nv == 0) {  /* no spring in the window (not a valid mesh): one inert row */
            nv = 1;
            GM_ST(c->e, GM_V4(INFINITY)); GM_ST(c->lam0, GM_V4(1.0)); GM_ST(c->lfl, GM_V4(1.0));
            GM_ST(c->ilfl, GM_V4(0.0)); GM_ST(c->wt, GM_V4(0.0)); GM_ST(c->F, GM_V4(0.0));
        }
        for (b = 0; b < GM_L; b++) nvl[b] = (t1 - t0) * (c->phased ? 1 : c->Su);
        /* wl as a constant in each call: the inlined body is specialised (no test of it per row) */
        #define GM_HERTZ_SAME(WL) gm_hertz_body(nv, nvl, act, c->kap0, c->kap, c->W, c->floor_, c->e, c->lam0, c->lfl, \
                      c->ilfl, c->wt, c->F, c->fl, c->es, c->lam, c->ilam, c->wil, c->plmax, c->hmax, c->htolW, \
                      c->hquadW, c->hpredTW, dout, stp, sth, c->vlog, c->vmin, direct, (WL), c->Fp, c->Lr, &fa, &la)
        if (logged && nv == (t1 - t0) * c->Su) GM_HERTZ_SAME(3);
        else if (wl) GM_HERTZ_SAME(1);
        else GM_HERTZ_SAME(0);
        #undef GM_HERTZ_SAME
        gm_collect_body(c->phased, t0, t1, kb, c->Su, c->n, c->vq, c->pfac, c->kind, c->wt, c->F, c->Fw, pm4, ex4,
                        prev >= 0 ? c->voff[prev] : -1, prev >= 0 ? c->voff[prev + 1] : -1,
                        prev * c->J * (c->phased ? c->Su : 1), wl ? c->Fp : NULL, fa, la, c->fl, c->Lw);
    }
    /* lane b at its own position k[b] when act[b] (the golden phase) */
    static inline __attribute__((always_inline)) void gm_solve_div_body(const gm_ctx* c, const int* k,
            const int* act, int warm, double* dout, int* stp, int* sth, double* pm4, double* ex4, int direct) {
        int t0[GM_L], nsl[GM_L], kbl[GM_L], nvl[GM_L], b, nv;
        const int wl = !c->phased && !c->kap0;  /* as gm_solve_same_body (no warm logs here) */
        gm_i fa, la;
        for (b = 0; b < GM_L; b++) {
            int cnt = act[b] ? c->voff[k[b] + 1] - c->voff[k[b]] : 0;
            t0[b] = act[b] ? c->voff[k[b]] : 0;
            nsl[b] = cnt;
            nvl[b] = cnt * (c->phased ? 1 : c->Su);
            kbl[b] = k[b] * c->J * (c->phased ? c->Su : 1);
        }
        if (c->phased) {
            nv = gm_gather_phased_body(t0, nsl, kbl, c->vq, c->vs, c->vrec, c->swt, c->P, c->kd, c->crown, c->Fw, c->Fref, warm,
                                       c->e, c->lam0, c->lfl, c->ilfl, c->wt, c->F);
        } else {
            nv = gm_gather_spur_body(t0, nsl, kbl, c->Su, c->vq, c->vrec, c->swt, c->P, c->kd, c->crown, c->Fw, c->Fref, warm, c->e,
                                     c->lam0, c->lfl, c->ilfl, c->wt, c->F);
        }
        #define GM_HERTZ_DIV(WL) gm_hertz_body(nv, nvl, act, c->kap0, c->kap, c->W, c->floor_, c->e, c->lam0, c->lfl, \
                      c->ilfl, c->wt, c->F, c->fl, c->es, c->lam, c->ilam, c->wil, c->plmax, c->hmax, c->htolW, \
                      c->hquadW, c->hpredTW, dout, stp, sth, c->vlog, c->vmin, direct, (WL), c->Fp, c->Lr, &fa, &la)
        if (wl) GM_HERTZ_DIV(1);
        else GM_HERTZ_DIV(0);
        #undef GM_HERTZ_DIV
        if (c->phased) {
            gm_collect_phased_body(t0, nsl, kbl, c->n, act, c->vq, c->vrec, c->wt, c->F, c->Fw, pm4, ex4);
        } else {
            gm_collect_spur_body(t0, nsl, kbl, c->Su, c->n, act, c->vq, c->vrec, c->wt, c->F, c->Fw, pm4, ex4,
                                 wl ? c->Fp : NULL, fa, la);
        }
    }
    #define GM_SAME_ARGS const gm_ctx* c, int k, int warm, double* dout, int* stp, int* sth, double* pm4, double* ex4, \
            int prev
    #define GM_SAME_PASS c, k, warm, dout, stp, sth, pm4, ex4, prev
    #define GM_DIV_ARGS const gm_ctx* c, const int* k, const int* act, int warm, double* dout, int* stp, int* sth, \
            double* pm4, double* ex4
    #define GM_DIV_PASS c, k, act, warm, dout, stp, sth, pm4, ex4
    /* setup.py compiles the kernel with -mno-mmx on x86-64: GCC otherwise spilled to %mm registers
       in the baseline clone without an EMMS, which leaves the x87 stack tagged full and makes the
       caller's next x87 (long double) code produce NaN ("invalid value" in NumPy's FFT;
       tests/unit/test_kernel_lanes.py) */
    static void gm_same_base(GM_SAME_ARGS) { gm_solve_same_body(GM_SAME_PASS, GM_DIRECT); }
    static void gm_div_base(GM_DIV_ARGS) { gm_solve_div_body(GM_DIV_PASS, GM_DIRECT); }
    #if defined(__x86_64__) && defined(__GNUC__)
    __attribute__((target("avx2"))) static void gm_same_avx2(GM_SAME_ARGS) { gm_solve_same_body(GM_SAME_PASS, GM_DIRECT | 2); }
    __attribute__((target("avx2"))) static void gm_div_avx2(GM_DIV_ARGS) { gm_solve_div_body(GM_DIV_PASS, GM_DIRECT | 2); }
    GM_T512 static void gm_same_avx512(GM_SAME_ARGS) { gm_solve_same_body(GM_SAME_PASS, GM_DIRECT | 2); }
    GM_T512 static void gm_div_avx512(GM_DIV_ARGS) { gm_solve_div_body(GM_DIV_PASS, GM_DIRECT | 2); }
    #else
    static void gm_same_avx2(GM_SAME_ARGS) { gm_solve_same_body(GM_SAME_PASS, GM_DIRECT); }
    static void gm_div_avx2(GM_DIV_ARGS) { gm_solve_div_body(GM_DIV_PASS, GM_DIRECT); }
    static void gm_same_avx512(GM_SAME_ARGS) { gm_solve_same_body(GM_SAME_PASS, GM_DIRECT); }
    static void gm_div_avx512(GM_DIV_ARGS) { gm_solve_div_body(GM_DIV_PASS, GM_DIRECT); }
    #endif
    /* the logarithms of n values through one clone's inlined gm_vlog4 (tests: _log); a short tail is
       padded with 1.0, so every value goes through the vector code */
    #define GM_VLOG_ARR_BODY(AVX) \
        long i, j; \
        gm_lv v = GM_LS(1.0); \
        for (i = 0; i + 4 <= n; i += 4) { \
            memcpy(&v, x + i, sizeof v); \
            v = gm_vlog4(v, (AVX)); \
            memcpy(y + i, &v, sizeof v); \
        } \
        if (i < n) { \
            v = GM_LS(1.0); \
            for (j = 0; i + j < n; j++) v[j] = x[i + j]; \
            v = gm_vlog4(v, (AVX)); \
            for (j = 0; i + j < n; j++) y[i + j] = v[j]; \
        }
    static void gm_vlog_arr_base(long n, const double* x, double* y) { GM_VLOG_ARR_BODY(0) }
    #if defined(__x86_64__) && defined(__GNUC__)
    __attribute__((target("avx2"))) static void gm_vlog_arr_avx2(long n, const double* x, double* y) {
        GM_VLOG_ARR_BODY(2) }
    GM_T512 static void gm_vlog_arr_avx512(long n, const double* x, double* y) { GM_VLOG_ARR_BODY(2) }
    #else
    static void gm_vlog_arr_avx2(long n, const double* x, double* y) { GM_VLOG_ARR_BODY(0) }
    static void gm_vlog_arr_avx512(long n, const double* x, double* y) { GM_VLOG_ARR_BODY(0) }
    #endif
    static inline void gm_solve_same(GM_SAME_ARGS) {
        if (gm_isa == 2) gm_same_avx512(GM_SAME_PASS);
        else if (gm_isa) gm_same_avx2(GM_SAME_PASS);
        else gm_same_base(GM_SAME_PASS);
    }
    static inline void gm_solve_div(GM_DIV_ARGS) {
        if (gm_isa == 2) gm_div_avx512(GM_DIV_PASS);
        else if (gm_isa) gm_div_avx2(GM_DIV_PASS);
        else gm_div_base(GM_DIV_PASS);
    }
    """
    ctypedef struct gm_fe:
        pass
    void gm_fe_save(gm_fe* s) noexcept nogil
    void gm_fe_restore(const gm_fe* s) noexcept nogil
    ctypedef struct gm_ctx:
        int phased, J, Su, n, kap0, plmax, hmax, vlog, vmin
        const int* voff
        const int* vq
        const int* vs
        const double* vrec
        const double* gap0
        const double* roll1
        const double* roll2
        const double* lam0m
        const double* lflm
        const double* ilflm
        const double* swt
        const double* pfac
        const long* kind
        const double* P
        const int* kd
        const double* crown
        double* Fw
        double* e
        double* lam0
        double* lfl
        double* ilfl
        double* wt
        double* F
        double* fl
        double* es
        double* lam
        double* ilam
        double* wil
        double* Lw
        double* Fp
        double* Lr
        double kap, W, floor_, Fref, htolW, hquadW, hpredTW
    void gm_solve_same(const gm_ctx* c, int k, int warm, double* dout, int* stp, int* sth, double* pm4,
                       double* ex4, int prev) noexcept nogil
    void gm_solve_div(const gm_ctx* c, const int* k, const int* act, int warm, double* dout, int* stp, int* sth,
                      double* pm4, double* ex4) noexcept nogil
    int gm_isa
    int gm_avx2_avail() nogil
    int gm_avx512_avail() nogil
    double* gm_amalloc(size_t n) noexcept nogil
    void gm_afree(void* p) noexcept nogil
    int gm_vlog_min
    int gm_vlog_avx2
    void gm_vlog_arr_base(long n, const double* x, double* y) noexcept nogil
    void gm_vlog_arr_avx2(long n, const double* x, double* y) noexcept nogil
    void gm_vlog_arr_avx512(long n, const double* x, double* y) noexcept nogil


# the vector log's minimum spring count per lane: 0, every lane's logarithms from the vector log (one
# call over the block); gm_vlog_min: the scalar solver's rule (its results bit for bit; _lane_log)
cdef int gm_lane_vmin = 0


def _lane_log(str rule=None):
    """'block' (default: the inlined vector log for every lane) or 'scalar' (the scalar solver's rule: a
    lane with fewer than gm_vlog_min springs takes gm_log1 one by one; the same bits, another code path);
    test-only switch, returns the rule."""
    global gm_lane_vmin
    if rule is not None:
        if rule not in ("block", "scalar"):
            raise ValueError(f"rule must be 'block' or 'scalar', got {rule!r}")
        gm_lane_vmin = 0 if rule == "block" else gm_vlog_min
    return "block" if gm_lane_vmin == 0 else "scalar"


cdef enum:
    LANES = 4  # designs per lockstep block (GM_L)
    CHUNK = 32  # designs per OpenMP work item: coarse blocks of LANES, then one golden queue (multiple of LANES)
    GSTATE_NEW = 0  # golden-section lane states: start the next search
    GSTATE_G1 = 1  # waiting for the value at x1
    GSTATE_G2 = 2  # ... at x2
    GSTATE_GE = 3  # ... at the new interior point
    GSTATE_DONE = 4  # all searches of the lane done


cdef struct Gold:
    # one lane's golden-section state (scalar: the locals of _golden and the loop of _design_batch)
    int state, srch, idx, nc
    int kx[2 * NTOP]  # the searches: NTOP maxima then NTOP minima (coarse indices, -1 absent)
    double kv[2 * NTOP]  # their coarse values
    double dstep  # _coarse_step of the design's coarse STE (_dominated)
    int cidx[GCACHE]
    double cval[GCACHE]
    double a, b, x, x1, x2, g1, g2, best, na, nb, nx1, nx2, sign, hi, lo
    bint left


cdef struct LaneWork:
    # one thread's work space for a chunk of CHUNK designs solved LANES at a time (n = J x Su springs
    # per design)
    int n
    double* e
    double* lam0
    double* lfl
    double* ilfl
    double* wt
    double* F
    double* fl
    double* es
    double* lam
    double* ilam
    double* wil
    double* Fw  # (n, LANES) warm-start loads of each lane ([spring][lane])
    double* Lw  # (n, LANES) their logarithms (spur with Hertz, coarse scan: the warm logs)
    double* Fp  # (n, LANES) rows: the second load buffer of gm_hertz_body (wl)
    double* Lr  # (n, LANES) rows: gm_hertz_body's row marks (lane 0) and the slow path's scratch
    double* crown  # (Su, LANES)
    double* ctmp  # (Su,) one lane's crown
    double* P  # (12, LANES) the lanes' relief parameters (ts, ta, itl, rs, rm, irl per gear; gm_relief4)
    int kd[4]  # relief kinds tk1, rk1, tk2, rk2 (one per batch)
    double* ste  # (CHUNK, M) coarse STE of each design of the chunk
    double* kv  # (M,) stiffness samples (one design at a time)
    double* hy  # (4 (M/2 + 1),)
    Design ds[LANES]  # the design in each lane
    # the chunk's designs between the coarse scan and the golden phase (a lane takes a design's
    # state when it starts its searches)
    Design cds[CHUNK]
    double* cFw  # (CHUNK, n) warm-start loads at the end of each design's coarse scan
    double* cP  # (CHUNK, 12)
    double* ccrown  # (CHUNK, Su)
    Gold g[CHUNK]
    # the chunk's outputs (per design; sh/kh (CHUNK, max(nh, 1)))
    double o_ppte[CHUNK]
    double o_smax[CHUNK]
    double o_smin[CHUNK]
    double o_smean[CHUNK]
    double o_kmean[CHUNK]
    double o_pmax[CHUNK]
    double o_ext[CHUNK]
    long o_st[CHUNK]
    double* o_sh
    double* o_kh
    gm_ctx cc  # the coarse and fine meshes' contexts of the solves (_ctx_init)
    gm_ctx cf


cdef LaneWork _lalloc(int J, int Su, int M, int nh, bint fail) noexcept nogil:
    cdef LaneWork w
    cdef int n = J * Su, i
    cdef size_t nl = (<size_t>n) * LANES
    w.n = n
    w.e = gm_amalloc(nl)
    w.lam0 = gm_amalloc(nl)
    w.lfl = gm_amalloc(nl)
    w.ilfl = gm_amalloc(nl)
    w.wt = gm_amalloc(nl)
    w.F = gm_amalloc(nl)
    w.fl = gm_amalloc(nl)
    w.es = gm_amalloc(nl)
    w.lam = gm_amalloc(nl)
    w.ilam = gm_amalloc(nl)
    w.wil = gm_amalloc(nl)
    w.Fw = gm_amalloc(nl)
    w.Lw = gm_amalloc(nl)
    w.Fp = gm_amalloc(nl)
    w.Lr = gm_amalloc(nl)
    w.crown = gm_amalloc((<size_t>Su) * LANES)
    w.ctmp = gm_amalloc(Su)
    w.P = gm_amalloc(12 * LANES)
    w.ste = gm_amalloc((<size_t>(M if M > 0 else 1)) * CHUNK)
    w.kv = gm_amalloc(M if M > 0 else 1)
    w.hy = gm_amalloc(4 * (M // 2 + 1))
    w.cFw = gm_amalloc((<size_t>n) * CHUNK)
    w.cP = gm_amalloc(12 * CHUNK)
    w.ccrown = gm_amalloc((<size_t>Su) * CHUNK)
    w.o_sh = gm_amalloc((<size_t>(nh if nh > 0 else 1)) * CHUNK)
    w.o_kh = gm_amalloc((<size_t>(nh if nh > 0 else 1)) * CHUNK)
    if fail:
        gm_afree(w.Fw)
        w.Fw = NULL
    if w.fl != NULL and w.Lw != NULL and w.Fp != NULL and w.Lr != NULL:
        for i in range(n * LANES):
            w.fl[i] = 0.0
            w.Lw[i] = 0.0
            w.Fp[i] = 0.0
            w.Lr[i] = 0.0
    return w


cdef bint _lalloc_ok(const LaneWork* w) noexcept nogil:
    return not (w.e == NULL or w.lam0 == NULL or w.lfl == NULL or w.ilfl == NULL or w.wt == NULL
                or w.F == NULL or w.fl == NULL or w.es == NULL or w.lam == NULL or w.ilam == NULL
                or w.wil == NULL or w.Fw == NULL or w.crown == NULL or w.ste == NULL or w.kv == NULL
                or w.hy == NULL or w.ctmp == NULL or w.P == NULL or w.o_sh == NULL or w.o_kh == NULL
                or w.cFw == NULL or w.cP == NULL or w.ccrown == NULL or w.Lw == NULL or w.Fp == NULL
                or w.Lr == NULL)


cdef void _lfree(LaneWork* w) noexcept nogil:
    gm_afree(w.e); gm_afree(w.lam0); gm_afree(w.lfl); gm_afree(w.ilfl); gm_afree(w.wt); gm_afree(w.F)
    gm_afree(w.fl); gm_afree(w.es); gm_afree(w.lam); gm_afree(w.ilam); gm_afree(w.wil); gm_afree(w.Fw)
    gm_afree(w.crown); gm_afree(w.ste); gm_afree(w.kv); gm_afree(w.hy); gm_afree(w.o_sh); gm_afree(w.o_kh)
    gm_afree(w.ctmp); gm_afree(w.P); gm_afree(w.cFw); gm_afree(w.cP); gm_afree(w.ccrown)
    gm_afree(w.Lw); gm_afree(w.Fp); gm_afree(w.Lr)


cdef void _ctx_init(gm_ctx* c, const Mesh* m, LaneWork* w, double W) noexcept nogil:
    """The solve context of mesh m on w's work arrays (gm_solve_same, gm_solve_div)."""
    c.phased = m.phased
    c.J = m.J
    c.Su = m.Su
    c.n = w.n
    c.kap0 = 1 if m.kappa == 0.0 else 0
    c.plmax = m.pl_maxit
    c.hmax = m.hertz_maxit
    c.vlog = gm_vlog_on
    c.vmin = gm_lane_vmin
    c.voff = m.voff
    c.vq = m.vq
    c.vs = m.vs
    c.vrec = m.vrec
    c.gap0 = m.gap0
    c.roll1 = m.roll1
    c.roll2 = m.roll2
    c.lam0m = m.lam0
    c.lflm = m.lfl
    c.ilflm = m.ilfl
    c.swt = m.swt
    c.pfac = m.pfac
    c.kind = m.kind
    c.P = w.P
    c.kd = w.kd
    c.crown = w.crown
    c.Fw = w.Fw
    c.Lw = w.Lw
    c.Fp = w.Fp
    c.Lr = w.Lr
    c.e = w.e
    c.lam0 = w.lam0
    c.lfl = w.lfl
    c.ilfl = w.ilfl
    c.wt = w.wt
    c.F = w.F
    c.fl = w.fl
    c.es = w.es
    c.lam = w.lam
    c.ilam = w.ilam
    c.wil = w.wil
    c.kap = m.kappa
    c.W = W
    c.floor_ = FLOOR * W / m.S
    c.Fref = W / m.S
    c.htolW = HERTZ_TOL * W
    c.hquadW = HERTZ_QUAD * W
    c.hpredTW = HERTZ_PRED * HERTZ_TOL * W


cdef void _lsolve(const Mesh* m, const gm_ctx* c, const int* k, const int* act, double W, bint warm,
                  double* ste, double* pmax, double* ext, long* status, int prev) noexcept nogil:
    """Equilibrium of the LANES designs of a block, lane b at position k[b] when act[b] (the
    scalar _solve_springs, batch mode: no tangent stiffness, no slot loads), on the context c of
    mesh m. Lanes not active keep their warm-start loads and outputs. All lanes active at one
    position (the coarse scan): gm_solve_same (gm_gather_same, gm_hertz, gm_collect_same inlined);
    lanes at their own positions (golden phase): gm_solve_div (gm_gather_spur / gm_collect_spur,
    gm_gather_phased / gm_collect_phased for helical meshes). All vectorised, with the scalar
    solver's operations per lane."""
    cdef int L = LANES, b
    cdef int stp[LANES]
    cdef int sth[LANES]
    cdef double dl[LANES]
    cdef double pm4[LANES]
    cdef double ex4[LANES]
    cdef long st
    cdef bint same = True
    for b in range(L):
        same = same and act[b] and k[b] == k[0]
    if same:
        gm_solve_same(c, k[0], warm, dl, stp, sth, pm4, ex4, prev)
    else:
        gm_solve_div(c, k, act, warm, dl, stp, sth, pm4, ex4)
    for b in range(L):
        if not act[b]:
            continue
        st = (ST_PL_MAXIT if stp[b] else 0) | (ST_HERTZ if sth[b] else 0)
        pmax[b] = pm4[b]
        ext[b] = ex4[b] / W
        _finish(m, dl[b], W, &ste[b], &st)
        status[b] = st


cdef int _gnext(const Mesh* fm, Gold* g, int stride) noexcept nogil:
    """Advance lane g's golden-section searches up to the next fine index that needs a solve
    (returned; -1 when all its searches are done). Cache hits are consumed here (scalar: _gold_eval
    returns the remembered value)."""
    cdef int idx, c, ks
    cdef bint hit
    while True:
        if g.state == GSTATE_DONE:
            return -1
        if g.state == GSTATE_NEW:
            if g.srch >= 2 * NTOP:
                g.state = GSTATE_DONE
                return -1
            ks = g.kx[g.srch]
            g.sign = 1.0 if g.srch < NTOP else -1.0
            if ks < 0 or _dominated(g.kv[g.srch], g.hi if g.srch < NTOP else g.lo, g.sign, g.dstep):
                g.srch = g.srch + 1
                continue
            g.a = (ks - 1.0) * stride
            g.b = (ks + 1.0) * stride
            g.x1 = g.b - GOLD * (g.b - g.a)
            g.x2 = g.a + GOLD * (g.b - g.a)
            g.nc = 0
            g.state = GSTATE_G1
            g.x = g.x1
        idx = (<int>floor(g.x + 0.5)) % fm.M
        if idx < 0:
            idx = idx + fm.M
        hit = False
        for c in range(g.nc):
            if g.cidx[c] == idx:
                hit = True
                _gapply(g, g.cval[c], stride)
                break
        if not hit:
            g.idx = idx
            return idx


cdef void _gapply(Gold* g, double val, int stride) noexcept nogil:
    """Lane g receives the value sign * STE at its pending point (scalar: the body of _golden,
    its early stop _beaten included)."""
    cdef double v, ge
    if g.state == GSTATE_G1:
        g.g1 = val
        g.state = GSTATE_G2
        g.x = g.x2
        return
    if g.state == GSTATE_G2:
        g.g2 = val
        g.best = g.g1 if g.g1 > g.g2 else g.g2
    else:  # GSTATE_GE
        ge = val
        if g.left:
            g.g2 = g.g1
            g.g1 = ge
        else:
            g.g1 = g.g2
            g.g2 = ge
        g.a = g.na
        g.b = g.nb
        g.x1 = g.nx1
        g.x2 = g.nx2
        if ge > g.best:
            g.best = ge
    if g.b - g.a > 2.0 and not _beaten(g.best, g.sign * (g.hi if g.srch < NTOP else g.lo), g.dstep,
                                        g.b - g.a, stride):
        # equal grid points are a tie: keep the left part
        g.left = g.g1 >= g.g2 or floor(g.x1 + 0.5) == floor(g.x2 + 0.5)
        if g.left:
            g.na = g.a
            g.nb = g.x2
            g.nx1 = g.nb - GOLD * (g.nb - g.na)
            g.nx2 = g.x1
            g.x = g.nx1
        else:
            g.na = g.x1
            g.nb = g.b
            g.nx1 = g.x2
            g.nx2 = g.na + GOLD * (g.nb - g.na)
            g.x = g.nx2
        g.state = GSTATE_GE
        return
    v = g.sign * g.best
    if g.srch < NTOP:
        if v > g.hi:
            g.hi = v
    elif v < g.lo:
        g.lo = v
    g.srch = g.srch + 1
    g.state = GSTATE_NEW


cdef void _lanes_coarse(const Mesh* cm, LaneWork* w, double W, bint converged, int c0) noexcept nogil:
    """The coarse part of the per-design driver (_design_batch) for the LANES designs w.ds of a
    block, in lockstep (every lane at the same position): the scan and the statistics of chunk
    designs c0 .. c0 + LANES - 1 (outputs w.o_*[c0 + b], coarse STE in w.ste[(c0 + b) * M:]); in
    converged mode also each design's searches (w.g[c0 + b]) and its lane state (design, relief
    parameters, crown, warm-start loads) saved for the golden phase (_lanes_golden)."""
    cdef int M = cm.M, L = LANES, n = w.n
    cdef int k, b, i, c
    cdef int kk[LANES]
    cdef int act[LANES]
    cdef double s_[LANES]
    cdef double p_[LANES]
    cdef double e_[LANES]
    cdef long t_[LANES]
    cdef double hi, lo, acc, kv, y
    cdef double* ste
    cdef Gold* gl
    for b in range(L):
        c = c0 + b
        _crown_to(cm, &w.ds[b], w.ctmp)
        for i in range(cm.Su):
            w.crown[i * L + b] = w.ctmp[i]
        w.P[b] = w.ds[b].ts1
        w.P[4 + b] = w.ds[b].ta1
        w.P[8 + b] = w.ds[b].itl1
        w.P[12 + b] = w.ds[b].rs1
        w.P[16 + b] = w.ds[b].rm1
        w.P[20 + b] = w.ds[b].irl1
        w.P[24 + b] = w.ds[b].ts2
        w.P[28 + b] = w.ds[b].ta2
        w.P[32 + b] = w.ds[b].itl2
        w.P[36 + b] = w.ds[b].rs2
        w.P[40 + b] = w.ds[b].rm2
        w.P[44 + b] = w.ds[b].irl2
        w.o_pmax[c] = 0.0
        w.o_ext[c] = 0.0
        w.o_st[c] = 0
        act[b] = 1
    w.kd[0] = w.ds[0].tk1
    w.kd[1] = w.ds[0].rk1
    w.kd[2] = w.ds[0].tk2
    w.kd[3] = w.ds[0].rk2
    for k in range(M):
        for b in range(L):
            kk[b] = k
        _lsolve(cm, &w.cc, kk, act, W, k > 0, s_, p_, e_, t_, k - 1)  # k - 1: the lanes' previous position
        for b in range(L):
            c = c0 + b
            w.ste[c * M + k] = s_[b]
            if p_[b] > w.o_pmax[c]:
                w.o_pmax[c] = p_[b]
            w.o_ext[c] = w.o_ext[c] + e_[b]
            w.o_st[c] = w.o_st[c] | t_[b]
    for b in range(L):
        c = c0 + b
        ste = w.ste + c * M
        hi = ste[0]
        lo = ste[0]
        acc = 0.0
        kv = 0.0
        for k in range(M):
            y = ste[k]
            acc = acc + y
            kv = kv + W / y
            if y > hi:
                hi = y
            if y < lo:
                lo = y
        w.o_smean[c] = acc / M
        w.o_kmean[c] = kv / M
        w.o_ext[c] = w.o_ext[c] / M
        w.o_smax[c] = hi
        w.o_smin[c] = lo
        if converged:
            gl = &w.g[c]
            _topk(ste, M, 1.0, gl.kx)
            _topk(ste, M, -1.0, &gl.kx[NTOP])
            for i in range(2 * NTOP):
                gl.kv[i] = ste[gl.kx[i]] if gl.kx[i] >= 0 else 0.0
            gl.dstep = _coarse_step(ste, M)
            gl.state = GSTATE_NEW
            gl.srch = 0
            gl.hi = hi
            gl.lo = lo
            w.cds[c] = w.ds[b]
            for i in range(12):
                w.cP[c * 12 + i] = w.P[i * L + b]
            for i in range(cm.Su):
                w.ccrown[c * cm.Su + i] = w.crown[i * L + b]
            for i in range(n):
                w.cFw[c * n + i] = w.Fw[i * L + b]


cdef inline void _lane_take(const Mesh* fm, LaneWork* w, int b, int* nxt, int nd, int stride, int* dl, int* kk,
                            int* act) noexcept nogil:
    """Lane b takes the next design of the chunk's queue that has a fine position to solve (its
    saved state loaded into the lane); no design left: the lane goes idle."""
    cdef int L = LANES, n = w.n, Su = fm.Su, d, k, i
    while nxt[0] < nd:
        d = nxt[0]
        nxt[0] = d + 1
        k = _gnext(fm, &w.g[d], stride)
        if k < 0:  # no search (no local extreme): done
            continue
        w.ds[b] = w.cds[d]
        for i in range(12):
            w.P[i * L + b] = w.cP[d * 12 + i]
        for i in range(Su):
            w.crown[i * L + b] = w.ccrown[d * Su + i]
        for i in range(n):
            w.Fw[i * L + b] = w.cFw[d * n + i]
        dl[b] = d
        kk[b] = k
        act[b] = 1
        return
    dl[b] = -1
    kk[b] = 0  # an inactive lane's position is unused: keep it a valid index
    act[b] = 0


cdef void _lanes_golden(const Mesh* fm, LaneWork* w, double W, int nd, int stride) noexcept nogil:
    """The golden-section refinement (converged mode) of the chunk's designs 0 .. nd - 1, LANES
    at a time: each lane runs one design's searches (its own sequence of fine positions, cache and
    warm-start loads, as the scalar _golden); a lane whose design is done takes the next design of
    the chunk, so a block runs with idle lanes only at the chunk's end. A design's solves, their
    order and its warm starts are those of the scalar driver, so its result does not depend on the
    chunk's other designs."""
    cdef int L = LANES, b, d, nxt = 0
    cdef int kk[LANES]
    cdef int act[LANES]
    cdef int dl[LANES]
    cdef double s_[LANES]
    cdef double p_[LANES]
    cdef double e_[LANES]
    cdef long t_[LANES]
    cdef double g
    cdef bint any_ = False
    cdef Gold* gl
    for b in range(L):
        _lane_take(fm, w, b, &nxt, nd, stride, dl, kk, act)
        any_ = any_ or act[b]
    while any_:
        _lsolve(fm, &w.cf, kk, act, W, True, s_, p_, e_, t_, -1)
        any_ = False
        for b in range(L):
            if not act[b]:
                continue
            d = dl[b]
            gl = &w.g[d]
            g = gl.sign * s_[b]
            if p_[b] > w.o_pmax[d]:
                w.o_pmax[d] = p_[b]
            w.o_st[d] = w.o_st[d] | t_[b]
            if gl.nc < GCACHE:
                gl.cidx[gl.nc] = gl.idx
                gl.cval[gl.nc] = g
                gl.nc = gl.nc + 1
            _gapply(gl, g, stride)
            kk[b] = _gnext(fm, gl, stride)
            if kk[b] < 0:
                _lane_take(fm, w, b, &nxt, nd, stride, dl, kk, act)
            any_ = any_ or act[b]
    for d in range(nd):
        w.o_smax[d] = w.g[d].hi
        w.o_smin[d] = w.g[d].lo


cdef void _lanes_harmonics(LaneWork* w, int M, double W, int nh, int d, const double* ctab,
                           const double* stab) noexcept nogil:
    """Harmonics of chunk design d's coarse STE and stiffness (as _design_batch)."""
    cdef int nhm = nh if nh > 0 else 1, hp = (M - 1) // 2, k, i
    cdef double re_, im_, re2, im2, cc, sn
    cdef double* ste = w.ste + d * M
    for k in range(M):
        w.kv[k] = W / ste[k]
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
            cc = ctab[i * M + k]
            sn = stab[i * M + k]
            re_ = re_ + w.hy[4 * k] * cc
            im_ = im_ + w.hy[4 * k + 1] * sn
            re2 = re2 + w.hy[4 * k + 2] * cc
            im2 = im2 + w.hy[4 * k + 3] * sn
        if 2 * hp + 2 == M:  # the Nyquist sample
            k = hp + 1
            re_ = re_ + ste[k] * ctab[i * M + k]
            im_ = im_ + ste[k] * stab[i * M + k]
            re2 = re2 + w.kv[k] * ctab[i * M + k]
            im2 = im2 + w.kv[k] * stab[i * M + k]
        w.o_sh[d * nhm + i] = 2.0 * sqrt(re_ * re_ + im_ * im_) / M
        w.o_kh[d * nhm + i] = 2.0 * sqrt(re2 * re2 + im2 * im2) / M


cdef void _batch_lanes(const Mesh* cm, const Mesh* fm, const double[:, ::1] rows, const long[::1] kinds,
                       const double[::1] kargs, double W, int nh, bint converged, bint harmonics,
                       const double* ctab, const double* stab, int threads, bint fail, double[:, ::1] ste,
                       double[::1] ppte, double[::1] smax, double[::1] smin, double[::1] smean,
                       double[::1] kmean, double[::1] pmax, double[::1] ext, long[::1] status,
                       double[:, ::1] sh, double[:, ::1] kh) noexcept:
    """evaluate_batch of the springs solver in chunks of CHUNK designs (OpenMP over chunks): the
    coarse scan in lockstep blocks of LANES designs, then the golden phase of the whole chunk
    LANES designs at a time (_lanes_golden). A block's leftover lanes (a chunk not a multiple of
    LANES) hold copies of its first design and are discarded: a design's result does not depend on
    the other designs, so neither on the chunk composition nor on the thread count."""
    cdef Py_ssize_t n = rows.shape[0], nch = (n + CHUNK - 1) // CHUNK, ch, r, r0
    cdef int M = cm.M, nhm = nh if nh > 0 else 1, b, k, i, d, nd, bi, stride = fm.M // cm.M
    cdef LaneWork w
    cdef bint ok
    cdef double nan = np.nan
    cdef gm_fe fe
    if n == 0:
        return
    gm_fe_save(&fe)
    with nogil, parallel(num_threads=threads if threads > 0 else 1):
        w = _lalloc(cm.J, cm.Su, M, nh, fail)
        ok = _lalloc_ok(&w)
        if ok:
            _ctx_init(&w.cc, cm, &w, W)
            _ctx_init(&w.cf, fm, &w, W)
        for ch in prange(nch, schedule="dynamic", chunksize=1):  # a descheduled thread does not stall the rest
            r0 = ch * CHUNK
            nd = CHUNK if r0 + CHUNK <= n else n - r0
            if not ok:  # no work space: nothing is solved, the designs are flagged
                for d in range(nd):
                    r = r0 + d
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
                    for k in range(nh):
                        sh[r, k] = nan
                        kh[r, k] = nan
                continue
            for bi in range((nd + LANES - 1) // LANES):
                for b in range(LANES):
                    d = bi * LANES + b
                    r = r0 + d if d < nd else r0 + bi * LANES
                    _design(&rows[r, 0], &kinds[0], &kargs[0], &w.ds[b])
                _lanes_coarse(cm, &w, W, converged, bi * LANES)
            if converged:
                _lanes_golden(fm, &w, W, nd, stride)
            for d in range(nd):
                r = r0 + d
                ppte[r] = w.o_smax[d] - w.o_smin[d]
                smax[r] = w.o_smax[d]
                smin[r] = w.o_smin[d]
                smean[r] = w.o_smean[d]
                kmean[r] = w.o_kmean[d]
                pmax[r] = w.o_pmax[d]
                ext[r] = w.o_ext[d]
                status[r] = w.o_st[d]
                for k in range(M):
                    ste[r, k] = w.ste[d * M + k]
                if harmonics:
                    _lanes_harmonics(&w, M, W, nh, d, ctab, stab)
                    for i in range(nh):
                        sh[r, i] = w.o_sh[d * nhm + i]
                        kh[r, i] = w.o_kh[d * nhm + i]
        _lfree(&w)
    gm_fe_restore(&fe)


KERNEL_ISAS = ("auto", "baseline", "avx2", "avx512")


def _cpu_has(str isa):
    """Whether this CPU can run the lockstep clone ``isa`` ('baseline', 'avx2', 'avx512': AVX-512
    F, VL and DQ); for tests and benchmarks."""
    if isa not in KERNEL_ISAS[1:]:
        raise ValueError(f"isa must be one of {KERNEL_ISAS[1:]}, got {isa!r}")
    return isa == "baseline" or bool(gm_avx2_avail() if isa == "avx2" else gm_avx512_avail())


def _kernel_isa(isa=None):
    """The instruction set of the lockstep solver in use, 'baseline' (SSE2), 'avx2' or 'avx512'
    (AVX-512 F/VL/DQ: the same four lanes in 256-bit registers, with 32 of them and mask
    registers); ``isa`` 'auto' | 'baseline' | 'avx2' | 'avx512' switches it ('auto': the widest the
    CPU has; ValueError for one the CPU lacks). Not thread-safe: for tests and benchmarks (the
    environment variable GEARMOD_KERNEL_ISA chooses it at import)."""
    global gm_isa
    if isa is not None:
        if isa not in KERNEL_ISAS:
            raise ValueError(f"kernel ISA must be one of {KERNEL_ISAS}, got {isa!r}")
        if isa == "avx2" and not gm_avx2_avail():
            raise ValueError("kernel ISA 'avx2': this CPU has no AVX2")
        if isa == "avx512" and not gm_avx512_avail():
            raise ValueError("kernel ISA 'avx512': this CPU lacks AVX-512 F, VL or DQ")
        if isa == "auto":
            gm_isa = 2 if gm_avx512_avail() else (1 if gm_avx2_avail() else 0)
        else:
            gm_isa = {"baseline": 0, "avx2": 1, "avx512": 2}[isa]
    return ("baseline", "avx2", "avx512")[gm_isa]


def _log(x, str path="scalar"):
    """The kernel's logarithm (gm_log1 / gm_vlog4) of every value of ``x`` (float64 array), through
    ``path`` 'scalar' (gm_log1, the scalar solver's) or one lockstep clone's inlined vector code
    'baseline' | 'avx2' | 'avx512' (ValueError for one the CPU lacks). Test-only (accuracy and
    equality of the paths, tests/unit/test_kernel_vector_log.py)."""
    cdef double[::1] xv = np.ascontiguousarray(x, dtype=np.float64).ravel()
    out = np.empty(xv.shape[0], dtype=np.float64)
    cdef double[::1] yv = out
    cdef long i, n = xv.shape[0]
    if path not in ("scalar", "baseline", "avx2", "avx512"):
        raise ValueError(f"path must be 'scalar', 'baseline', 'avx2' or 'avx512', got {path!r}")
    if path == "avx2" and not gm_avx2_avail():
        raise ValueError("path 'avx2': this CPU has no AVX2")
    if path == "avx512" and not gm_avx512_avail():
        raise ValueError("path 'avx512': this CPU lacks AVX-512 F, VL or DQ")
    cdef int code = ("scalar", "baseline", "avx2", "avx512").index(path)
    if n == 0:
        return out
    with nogil:
        if code == 0:
            for i in range(n):
                yv[i] = gm_log1(xv[i])
        elif code == 1:
            gm_vlog_arr_base(n, &xv[0], &yv[0])
        elif code == 2:
            gm_vlog_arr_avx2(n, &xv[0], &yv[0])
        else:
            gm_vlog_arr_avx512(n, &xv[0], &yv[0])
    return out


def _isa_from_env():
    import os

    from gearmod.errors import GearmodInputError

    v = os.environ.get("GEARMOD_KERNEL_ISA", "auto").strip().lower() or "auto"
    try:
        _kernel_isa(v)
    except ValueError as exc:
        raise GearmodInputError("environment variable GEARMOD_KERNEL_ISA", f"{v!r}: {exc}") from None


gm_vlog_avx2 = gm_avx2_avail()  # the scalar solver's block logarithms (gm_vlog_n): same bits either way
_isa_from_env()
