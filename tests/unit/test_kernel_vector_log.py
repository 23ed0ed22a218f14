"""The kernel's own logarithm (lsa_kernel ``gm_log1`` / ``gm_vlog4``; coefficients: cython_ext/fit_log.py).

One sequence of IEEE double operations, written once for a scalar and once for four lanes, no FMA
contraction: the scalar solver and every lockstep clone (baseline SSE2, AVX2, AVX-512) take the same
bits on any CPU, so the solver's results do not depend on the instruction set (they did with glibc's
libmvec, used only where the CPU had AVX2). Accuracy: within 1 ulp of the correctly rounded logarithm.
"""

import math

import numpy as np
import pytest

from gearmod._ext import load
from gearmod.contact import ContactModel, ContactSettings
from gearmod.helical_variant import helical_variant
from gearmod.modifications import random_designs
from gearmod.spec import load_case

K = load("lsa_kernel")
PATHS = ["scalar", "baseline"] + [p for p in ("avx2", "avx512") if K._cpu_has(p)]
FIELDS = ("ppte_m", "ste_max_m", "ste_min_m", "ste_mean_m", "ste_harmonics_m", "k_mean_N_per_m",
          "k_harmonics_N_per_m", "max_pressure_Pa", "extended_load_fraction", "status")
TINY = 5e-324  # the smallest subnormal
# the kernel's claim (cython_ext/lsa_kernel.pyx): at most 1 ulp from the exact logarithm (measured 0.89)
MAX_ULP = 1.0


def _arguments(n_random=600_000, seed=0):
    """>= 1e6 positive arguments: random bit patterns over all positive finite doubles (subnormals
    included), the kernel's range (1e-12 .. 1e8: loads in N and their floor), near 1 (both sides of
    m = 1 and of the reduction's sqrt(2) boundary), and every power of two."""
    rng = np.random.default_rng(seed)
    return np.concatenate([
        rng.integers(1, 0x7FF0000000000000, n_random, dtype=np.int64).view(np.float64),
        np.exp(rng.uniform(math.log(1e-12), math.log(1e8), 200_000)),
        1.0 + rng.uniform(-0.3, 0.42, 100_000),
        1.0 + rng.standard_normal(50_000) * 1e-8,
        np.sqrt(2.0) * (1.0 + rng.standard_normal(50_000) * 1e-12),
        np.ldexp(1.0, np.arange(-1074, 1024)),
    ])


def _ulp_error(x, y, ref):
    ulp = np.spacing(np.abs(ref.astype(np.float64))).astype(ref.dtype)
    return np.abs((y.astype(ref.dtype) - ref) / ulp).astype(np.float64)


def test_every_path_gives_the_same_bits():
    x = _arguments(200_000, seed=1)
    ref = K._log(x, "scalar").view(np.int64)
    for p in PATHS[1:]:
        np.testing.assert_array_equal(K._log(x, p).view(np.int64), ref, err_msg=p)


@pytest.mark.skipif(np.finfo(np.longdouble).nmant < 63, reason="needs an extended long double reference")
def test_within_one_ulp_of_an_extended_precision_reference():
    # reference: the C library's long double log (64-bit significand: its own error is ~2^-11 of a
    # double ulp, so an error measured here is the kernel's to 0.001 ulp)
    x = _arguments()
    assert x.size >= 1_000_000
    y = K._log(x, "scalar")
    err = _ulp_error(x, y, np.log(x.astype(np.longdouble)))
    assert err.max() <= MAX_ULP, (err.max(), x[np.argmax(err)])


def test_within_one_ulp_of_mpmath():
    # mpmath at 120 bits: the exact logarithm to far below an ulp, on the kernel's range and the
    # arguments the extended-precision sweep found worst (m near sqrt(2) and sqrt(1/2))
    import mpmath as mp  # a test dependency (pyproject [test]): the check must run, not skip
    rng = np.random.default_rng(2)
    x = np.concatenate([np.exp(rng.uniform(math.log(1e-12), math.log(1e8), 3000)),
                        1.40 + 0.015 * rng.random(1000), 0.70 + 0.01 * rng.random(1000),
                        rng.integers(1, 0x7FF0000000000000, 1000, dtype=np.int64).view(np.float64)])
    y = K._log(x, PATHS[-1])
    mp.mp.prec = 120
    worst = 0.0
    for xi, yi in zip(x.tolist(), y.tolist(), strict=True):
        r = mp.log(mp.mpf(xi))
        worst = max(worst, float(abs((mp.mpf(yi) - r) / math.ulp(float(r)))) if r != 0 else abs(yi))
    assert worst <= MAX_ULP, worst


@pytest.mark.parametrize("path", PATHS)
def test_special_values_follow_c99_log(path):
    x = np.array([np.inf, np.nan, -np.nan, 0.0, -0.0, -1.0, -np.inf, -TINY, 1.0, TINY, 1e-310,
                  2.2250738585072014e-308, np.finfo(float).max, 2.0])
    with np.errstate(divide="ignore", invalid="ignore"):
        ref = np.log(x)
    y = K._log(x, path)
    assert y[0] == np.inf and np.isnan(y[1]) and np.isnan(y[2])
    assert y[3] == -np.inf and y[4] == -np.inf
    assert np.isnan(y[5]) and np.isnan(y[6]) and np.isnan(y[7])
    assert y[8] == 0.0 and not np.signbit(y[8])  # ln 1 = +0
    np.testing.assert_allclose(y[9:], ref[9:], rtol=2.3e-16)  # 1 ulp at these magnitudes


def test_log_path_is_checked():
    with pytest.raises(ValueError, match="path must be"):
        K._log(np.ones(3), "sse9")


def _models():
    sp = load_case("tractor28x43")
    return {"spur": ContactModel(sp, ContactSettings(samples=15, slices=10)),
            "helical": ContactModel(helical_variant(sp, math.radians(15.0)), ContactSettings(slices=8))}


@pytest.fixture
def restore_vector_log():
    state = K._vector_log()
    yield
    K._vector_log(state)


def test_switch_reports_state(restore_vector_log):
    assert K._vector_log(False) is False
    assert K._vector_log() is False
    assert K._vector_log(True) is True and K._vector_log() is True


@pytest.mark.parametrize("kind", ["spur", "helical"])
def test_block_and_one_by_one_logarithms_give_the_same_bits(kind, restore_vector_log):
    # the scalar solver takes a position's logarithms four at a time (gm_vlog4) or one by one (gm_log1,
    # _vector_log(False)): the same operations, so identical results (with libmvec they differed in the
    # last bits)
    m = _models()[kind]
    b = random_designs(m.geo, m.pair.baseline, 40, seed=5)
    inp = m.kernel_inputs()
    args = (inp.coarse, inp.fine, b.rows, b.kinds, *inp.args())
    K._vector_log(True)
    vec = K.evaluate_batch(*args, threads=1, ste_samples=True, _lanes=False)
    K._vector_log(False)
    one = K.evaluate_batch(*args, threads=1, ste_samples=True, _lanes=False)
    for k, v in vec.items():
        if v is not None:
            np.testing.assert_array_equal(v, one[k], err_msg=k)


@pytest.mark.parametrize("kind", ["spur", "helical"])
def test_vector_log_results_identical_for_any_thread_count(kind, restore_vector_log):
    K._vector_log(True)
    m = _models()[kind]
    b = random_designs(m.geo, m.pair.baseline, 37, seed=8)  # not a multiple of the OpenMP chunk
    ref = m.evaluate_rows(b, threads=1)
    out = m.evaluate_rows(b, threads=2)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(out, f), getattr(ref, f), err_msg=f)
