"""Coefficients of the kernel's own logarithm (cython_ext/lsa_kernel.pyx, ``gm_log1`` / ``gm_vlog4``).

Mathematics (no code taken from any library): x = 2^k m with m in [sqrt(1/2), sqrt(2)), f = m - 1,
s = f / (2 + f) = (m - 1) / (m + 1), and

    ln m = ln((1 + s) / (1 - s)) = 2 atanh(s) = 2 (s + s^3/3 + s^5/5 + ...),

so with z = s^2 and R(z) = 2 atanh(s) / s - 2 = sum_{n >= 1} 2 z^n / (2n + 1):

    ln m = 2s + s R(z) = f - s f + s R(z) = f - s (f - R(z))

(2s = f - s f since s (2 + f) = f; the kernel evaluates the last form). |s| <= 3 - 2 sqrt(2), so
z <= ZMAX = (3 - 2 sqrt(2))^2 = 17 - 12 sqrt(2) ~ 0.0294. R(z) = z P(z) with P a polynomial of degree
DEG fitted here: a Chebyshev fit (mpmath.chebyfit, 60 digits) of P on [0, ZMAX], coefficients rounded
to double. ln 2 is split as LN2_HI (its leading 42 bits, so k LN2_HI is exact for |k| < 2^11) plus
LN2_LO (the rest, rounded to double).

Run: ``python cython_ext/fit_log.py`` prints the C constants pasted into lsa_kernel.pyx and the fit's
error (the kernel's accuracy itself is measured against mpmath in tests/unit/test_kernel_vector_log.py).
"""

from __future__ import annotations

import mpmath as mp

DEG = 6  # P of degree 6: R(z) = z (c1 + c2 z + ... + c7 z^6)


def fit():
    mp.mp.dps = 60
    zmax = 17 - 12 * mp.sqrt(2)

    def p(z):
        if z == 0:
            return mp.mpf(2) / 3
        s = mp.sqrt(z)
        return (2 * mp.atanh(s) / s - 2) / z

    poly, err = mp.chebyfit(p, [0, zmax], DEG + 1, error=True)
    coeffs = [float(c) for c in reversed(poly)]  # c1 (z^0 of P) first
    # largest error of the rounded coefficients' P, times z (R's error), on a dense grid
    worst = mp.mpf(0)
    for i in range(2001):
        z = zmax * i / 2000
        pz = mp.mpf(0)
        for c in reversed(coeffs):
            pz = pz * z + mp.mpf(c)
        worst = max(worst, abs((pz - p(z)) * z))
    ln2 = mp.log(2)
    hi = mp.floor(ln2 * 2 ** 42) / 2 ** 42
    lo = float(ln2 - hi)
    return coeffs, float(hi), lo, float(err), float(worst)


def main() -> None:
    coeffs, hi, lo, err, worst = fit()
    print(f"/* cython_ext/fit_log.py: Chebyshev fit of P (degree {DEG}) on [0, 17 - 12 sqrt 2];"
          f" |P error| {err:.2e}, |R error| {worst:.2e} */")
    for i, c in enumerate(coeffs, 1):
        print(f"#define GM_LC{i} {c.hex()}  /* {c!r} */")
    print(f"#define GM_LN2HI {hi.hex()}  /* {hi!r} */")
    print(f"#define GM_LN2LO {lo.hex()}  /* {lo!r} */")


if __name__ == "__main__":
    main()
