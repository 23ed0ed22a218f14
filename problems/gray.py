"""Gray-coded binary wrapper of a real-coded problem (docs/theory.md#optimisers, the method's encoding).

Each variable, in the problem's variable order, is an n-bit Gray code (most significant bit
first): 11 bits for a roll angle, 6 for a magnitude (and 6 for a split fraction of the
reparametrised space, an end-relief length [mm] or a helix slope [µm] of the lead spaces),
so the method's 8 variables make 4·11 + 4·6 = 68 bits. An n-bit code
whose binary value is k decodes to

    x = lo + (hi − lo)·k/(2ⁿ − 1),

so both bounds are reachable and the quantum is (hi − lo)/(2ⁿ − 1). Gray code g of binary b:
g = b XOR (b >> 1); decoding takes the cumulative XOR of the bits from the most significant
one. Bits are ``bool`` (pymoo's bit-flip mutation uses ``~X``).
"""

from __future__ import annotations

import operator

import numpy as np
from pymoo.core.problem import Problem

from ..errors import GearmodInputError

BITS_BY_UNIT = {"deg": 11, "um": 6, "1": 6, "mm": 6}


def gray_to_int(bits) -> np.ndarray:
    """Integer values of Gray codes ``bits`` (..., n) bool, MSB first."""
    b = np.bitwise_xor.accumulate(np.asarray(bits, dtype=np.uint8), axis=-1)
    n = b.shape[-1]
    weights = (1 << np.arange(n - 1, -1, -1)).astype(np.int64)
    return b.astype(np.int64) @ weights


def int_to_gray(k, n: int) -> np.ndarray:
    """n-bit Gray codes (..., n) bool of integers k (MSB first)."""
    k = np.asarray(k, dtype=np.int64)
    if np.any(k < 0) or np.any(k >= (1 << n)):
        raise GearmodInputError("code", f"integers must lie in [0, {(1 << n) - 1}]")
    g = k ^ (k >> 1)
    shifts = np.arange(n - 1, -1, -1)
    return ((g[..., None] >> shifts) & 1).astype(bool)


class GrayBinaryProblem(Problem):
    """A bit-string problem that Gray-decodes to the real-coded ``problem`` and evaluates it.

    Parameters
    ----------
    problem : GearDesignProblem (or any real-coded pymoo Problem with bounds)
    bits : sequence of int, optional
        Bits per variable; default from the variable units (:data:`BITS_BY_UNIT`), or 11 for all
        when the problem has no ``space``.
    """

    def __init__(self, problem: Problem, bits=None):
        if not isinstance(problem, Problem):  # was an AttributeError on problem.n_var
            raise GearmodInputError("problem", f"must be a pymoo Problem (e.g. gearmod.PPTEProblem), got "
                                               f"{type(problem).__name__}")
        self.problem = problem
        if bits is None:
            space = getattr(problem, "space", None)
            bits = [BITS_BY_UNIT[u] for u in space.units] if space is not None else [11] * problem.n_var
        try:
            bits = [operator.index(b) for b in bits]
        except TypeError:  # an int (bits=0), or a float / str count: was "'int' object is not iterable"
            raise GearmodInputError("bits", f"must be a sequence of {problem.n_var} integer bit counts in 1..30, "
                                            f"got {bits!r:.80}") from None
        if len(bits) != problem.n_var or any(b < 1 or b > 30 for b in bits):
            raise GearmodInputError("bits", f"need {problem.n_var} bit counts in 1..30, got {bits}")
        self.bits = tuple(bits)
        self.offsets = np.concatenate([[0], np.cumsum(bits)]).astype(int)
        self.lo = np.asarray(problem.xl, dtype=float)
        self.hi = np.asarray(problem.xu, dtype=float)
        super().__init__(
            n_var=int(sum(bits)),
            n_obj=problem.n_obj,
            n_ieq_constr=problem.n_ieq_constr,
            n_eq_constr=problem.n_eq_constr,
            xl=0,
            xu=1,
            vtype=bool,
        )

    # delegate the design helpers of the wrapped problem
    def __getattr__(self, name):
        inner = self.__dict__.get("problem")
        if inner is None or name.startswith("__"):
            raise AttributeError(name)
        return getattr(inner, name)

    @property
    def quantum(self) -> np.ndarray:
        """Decoding step (hi − lo)/(2ⁿ − 1) per real variable."""
        return (self.hi - self.lo) / (2.0 ** np.asarray(self.bits) - 1.0)

    def decode(self, B) -> np.ndarray:
        """Real design vectors (n, n_real) of bit strings B (n, n_bits)."""
        B = np.atleast_2d(np.asarray(B)).astype(bool)
        if B.shape[1] != self.n_var:
            raise GearmodInputError("bits", f"expected {self.n_var} bits per string, got {B.shape[1]}")
        X = np.empty((len(B), len(self.bits)))
        for j, n in enumerate(self.bits):
            k = gray_to_int(B[:, self.offsets[j] : self.offsets[j + 1]])
            X[:, j] = self.lo[j] + (self.hi[j] - self.lo[j]) * k / (2.0**n - 1.0)
        return X

    def encode(self, X) -> np.ndarray:
        """Bit strings of real vectors X (nearest code; values clipped into the bounds)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        B = np.empty((len(X), self.n_var), dtype=bool)
        for j, n in enumerate(self.bits):
            span = self.hi[j] - self.lo[j]
            t = (np.clip(X[:, j], self.lo[j], self.hi[j]) - self.lo[j]) / span if span > 0 else 0.0 * X[:, j]
            k = np.rint(t * (2.0**n - 1.0)).astype(np.int64)
            B[:, self.offsets[j] : self.offsets[j + 1]] = int_to_gray(k, n)
        return B

    def _evaluate(self, B, out, *args, **kwargs):
        X = self.decode(B)
        res = self.problem.evaluate(X, return_values_of=["F", "G"], return_as_dictionary=True)
        out["F"] = res["F"]
        if self.n_ieq_constr > 0:
            out["G"] = res["G"]
