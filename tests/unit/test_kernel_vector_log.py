"""The kernel's vector logarithm (glibc libmvec, AVX2, chosen at run time; lsa_kernel ``gm_vlog_avx2``).

The Hertz linearisation takes the logarithms of a position's springs together through the AVX2
vector log where the build links libmvec and the CPU has AVX2, else one by one through the C
library. Both are accurate to a few ulp, so the results of the two paths may differ in the last
bits only; the results stay bitwise independent of the thread count with the vector log on.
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
FIELDS = ("ppte_m", "ste_max_m", "ste_min_m", "ste_mean_m", "ste_harmonics_m", "k_mean_N_per_m",
          "k_harmonics_N_per_m", "max_pressure_Pa", "extended_load_fraction")
# the two logs differ in the last bit (measured here: <= 2.2e-16 relative on 1024 arguments from
# 1e-6 to 2e7); the outputs then differ by rounding only: <= ~1e-13 relative where a value is of
# its field's size; a near-zero value (the extended-load fraction of a barely touching spring,
# a small harmonic) is a difference of nearly equal numbers, so it is held absolutely, to 1e-12
# of its field's largest magnitude. 1e-11 relative is 100x above the largest difference seen and
# 100x inside the twin parity (1e-9, tests/unit/test_kernel_parity.py)
RTOL = 1e-11
ATOL_OF_SCALE = 1e-12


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
    on = K._vector_log(True)  # True only where the build and the CPU have it
    assert isinstance(on, bool) and K._vector_log() is on


@pytest.mark.parametrize("kind", ["spur", "helical"])
def test_vector_and_scalar_log_agree(kind, restore_vector_log):
    if not K._vector_log(True):
        pytest.skip("no AVX2 vector log in this build / on this CPU: only the scalar path exists")
    m = _models()[kind]
    b = random_designs(m.geo, m.pair.baseline, 40, seed=5)
    vec = m.evaluate_rows(b, threads=1)
    K._vector_log(False)
    sca = m.evaluate_rows(b, threads=1)
    np.testing.assert_array_equal(vec.status, sca.status)
    for f in FIELDS:
        ref = getattr(sca, f)
        np.testing.assert_allclose(getattr(vec, f), ref, rtol=RTOL, atol=ATOL_OF_SCALE * np.max(np.abs(ref)),
                                   err_msg=f)


@pytest.mark.parametrize("kind", ["spur", "helical"])
def test_vector_log_results_identical_for_any_thread_count(kind, restore_vector_log):
    K._vector_log(True)
    m = _models()[kind]
    b = random_designs(m.geo, m.pair.baseline, 37, seed=8)  # not a multiple of the OpenMP chunk
    ref = m.evaluate_rows(b, threads=1)
    out = m.evaluate_rows(b, threads=2)
    for f in FIELDS + ("status",):
        np.testing.assert_array_equal(getattr(out, f), getattr(ref, f), err_msg=f)
