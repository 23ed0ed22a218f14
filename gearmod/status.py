"""Status flags of gearmod's evaluations and their messages: the one place they are defined.

Kernel status (per design, bit flags OR-ed over every mesh position the kernel solved):

============================  ====  ==========================================================
name                          bit   meaning
============================  ====  ==========================================================
``STATUS_HERTZ``                1   the Hertz (load-dependent compliance) iteration hit its cap
``STATUS_WINDOW``               2   deflection beyond the extended-contact window
``STATUS_NONFINITE``            4   a non-finite STE (design outside the tooth?)
``STATUS_LCP``                  8   the coupled (FE) complementarity pivoting hit its cap
``STATUS_PL_MAXIT``            16   the piecewise-linear load-sharing Newton hit its cap
``STATUS_ALLOC``               32   the kernel could not allocate its work space
============================  ====  ==========================================================

Model validity (per pair, not per design; reported by ``analyze`` and its JSON):

``STATUS_OUTSIDE_FIT``         64   a gear lies outside the range of the FE calibration data or
                                    of Sainsot's foundation formula (the result is an extrapolation)

Codes the problems give a design the kernel did not evaluate (negative, never bit flags):
``STATUS_NONFINITE_OUTPUT`` (−1) an objective came out non-finite; ``STATUS_OUT_OF_DOMAIN`` (−2)
the design lies outside the kernel's domain (negative or huge modifications, beyond bounds).
"""

from __future__ import annotations

STATUS_OK = 0
STATUS_HERTZ = 1
STATUS_WINDOW = 2
STATUS_NONFINITE = 4
STATUS_LCP = 8
STATUS_PL_MAXIT = 16
STATUS_ALLOC = 32
STATUS_OUTSIDE_FIT = 64
STATUS_NONFINITE_OUTPUT = -1
STATUS_OUT_OF_DOMAIN = -2

STATUS_MESSAGES = {
    STATUS_HERTZ: "Hertz fixed-point iteration did not converge",
    STATUS_WINDOW: "deflection exceeds the extended-contact window (load too high for the modelled corner zone)",
    STATUS_NONFINITE: "non-finite result (design outside the tooth?)",
    STATUS_LCP: "coupled (FE) complementarity pivoting did not converge",
    STATUS_PL_MAXIT: "piecewise-linear load-sharing iteration did not converge",
    STATUS_ALLOC: "the kernel could not allocate its work space (out of memory)",
    STATUS_OUTSIDE_FIT: "a gear lies outside the validity range of the calibration or of Sainsot's formula",
}
NEGATIVE_MESSAGES = {
    STATUS_NONFINITE_OUTPUT: "non-finite objective value",
    STATUS_OUT_OF_DOMAIN: "design outside the kernel's domain",
}


def status_message(code: int) -> str:
    """Message of a status code: the negative codes' own text, else the messages of its bits ('ok' for 0)."""
    code = int(code)
    if code < 0:
        return NEGATIVE_MESSAGES.get(code, f"status {code}")
    return "; ".join(m for b, m in STATUS_MESSAGES.items() if code & b) or "ok"
