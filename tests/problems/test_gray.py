"""Gray encoding: round trip exact to one quantum, adjacent codes one bit apart, 68 bits."""

import numpy as np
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


def test_decode_formula():
    # k/(2^n - 1): code of k = 5 on 6 bits over [0, 63] decodes to 5
    g = int_to_gray(np.array([5]), 6)
    assert gray_to_int(g)[0] == 5
    assert g.dtype == bool
