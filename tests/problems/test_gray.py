"""Gray encoding: round trip exact to one quantum, adjacent codes one bit apart, 68 bits."""

import numpy as np
import pytest
from gearmod.problems.gray import GrayBinaryProblem, gray_to_int, int_to_gray
from gearmod.problems.problems import PPTEProblem
from hypothesis import given, settings
from hypothesis import strategies as st


def test_adjacent_codes_differ_by_one_bit():
    for n in (6, 11):
        k = np.arange(2**n)
        g = int_to_gray(k, n)
        assert np.all(np.sum(g[1:] != g[:-1], axis=1) == 1)
        np.testing.assert_array_equal(gray_to_int(g), k)  # a bijection


def test_method_bit_layout(tractor, fake_model):
    gp = GrayBinaryProblem(PPTEProblem(tractor, model=fake_model, samples=15))
    assert gp.n_var == 68 and gp.bits == (11, 6, 11, 6, 11, 6, 11, 6)
    # all-zero / all-ones-binary codes decode to the bounds exactly
    lo = gp.decode(np.zeros((1, 68), bool))[0]
    np.testing.assert_array_equal(lo, gp.lo)
    top = gp.encode(gp.hi[None])
    np.testing.assert_allclose(gp.decode(top)[0], gp.hi, rtol=1e-15)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=8, max_size=8))
def test_round_trip_within_one_quantum(tractor, fake_model, u):
    gp = GrayBinaryProblem(PPTEProblem(tractor, model=fake_model, samples=15))
    x = gp.lo + (gp.hi - gp.lo) * np.array(u)
    back = gp.decode(gp.encode(x[None]))[0]
    # nearest code: within half a quantum (+ rounding), i.e. exact to one quantum
    assert np.all(np.abs(back - x) <= 0.5 * gp.quantum * (1 + 1e-9))
    # a decoded value is a fixed point
    np.testing.assert_array_equal(gp.decode(gp.encode(back[None]))[0], back)


# the reflected binary (Gray) code of 0..7, as tabulated from its definition (each code is the
# previous one with one bit changed, the lower half mirrored into the upper half with the MSB set)
GRAY_3 = ["000", "001", "011", "010", "110", "111", "101", "100"]


def test_gray_codes_match_the_table():
    g = int_to_gray(np.arange(8), 3)
    assert ["".join("1" if b else "0" for b in row) for row in g] == GRAY_3
    np.testing.assert_array_equal(gray_to_int(np.array([[c == "1" for c in code] for code in GRAY_3])), np.arange(8))
    assert g.dtype == bool


def _decode_by_hand(bits, lo, hi, widths):
    """x_j = lo_j + (hi_j − lo_j)·k_j/(2^n_j − 1), k_j the binary value of the Gray field j.

    Binary digits from the Gray digits MSB first: b_0 = g_0, b_i = b_(i−1) XOR g_i; k by int(·, 2).
    """
    out, i = [], 0
    for j, n in enumerate(widths):
        field, i = bits[i : i + n], i + n
        b, prev = [], 0
        for gbit in field:
            prev ^= int(gbit)
            b.append(str(prev))
        k = int("".join(b), 2)
        out.append(lo[j] + (hi[j] - lo[j]) * k / (2**n - 1))
    return out


@settings(max_examples=80, deadline=None)
@given(st.lists(st.booleans(), min_size=68, max_size=68))
def test_decode_formula(tractor, fake_model, bits):
    gp = GrayBinaryProblem(PPTEProblem(tractor, model=fake_model, samples=15))
    x = gp.decode(np.array([bits]))[0]
    ref = _decode_by_hand(bits, gp.lo, gp.hi, gp.bits)
    np.testing.assert_allclose(x, ref, rtol=1e-15, atol=0)


@pytest.mark.parametrize("problem, bits, field", [("x", None, "problem"), (None, 0, "bits"), (None, [5.5] * 8, "bits"),
                                                  (None, ["7"] * 8, "bits"), (None, [0] * 8, "bits")])
def test_gray_refuses_a_foreign_problem_or_malformed_bits(problem, bits, field):
    """GrayBinaryProblem('x') was an AttributeError, bits=0 "'int' object is not iterable", 5.5 truncated."""
    from gearmod.errors import GearmodInputError

    with pytest.raises(GearmodInputError) as e:
        GrayBinaryProblem(problem if problem is not None else PPTEProblem("tractor28x43", samples=15), bits)
    assert e.value.field == field
