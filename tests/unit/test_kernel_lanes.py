"""The lockstep springs solver (cython_ext/_lanes.pxi): LANES designs per block, one result per lane.

Every lane performs the scalar solver's operations in the same order (selects instead of branches,
+0.0 for an inactive spring, finished lanes frozen), so with the same logarithms a lane's result
equals the scalar solver's bit for bit, whatever the other lanes of its block are. The AVX2 and AVX-512
clones and the baseline (SSE2) build of the same code give the same IEEE results (no FMA contraction).
"""

import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from gearmod._ext import load
from gearmod.contact import ContactModel, ContactSettings
from gearmod.helical_variant import helical_variant
from gearmod.modifications import random_designs
from gearmod.spec import load_case

K = load("lsa_kernel")
ROOT = Path(__file__).resolve().parents[2]
AVX2 = K._cpu_has("avx2")
AVX512 = K._cpu_has("avx512")
WIDEST = "avx512" if AVX512 else ("avx2" if AVX2 else "baseline")


def _models():
    sp = load_case("tractor28x43")
    return {
        "s15_S1": ContactModel("kahraman1997", ContactSettings(samples=15, slices=1)),
        "s15_S10": ContactModel("tractor28x43", ContactSettings(samples=15, slices=10)),
        "conv_S4": ContactModel("kahraman1997", ContactSettings(slices=4)),
        "helical_conv_S8": ContactModel(helical_variant(sp, math.radians(15.0)), ContactSettings(slices=8)),
    }


MODELS = _models()


def _args(m, n, seed):
    b = random_designs(m.geo, m.pair.baseline, n, seed=seed)
    inp = m.kernel_inputs()
    return (inp.coarse, inp.fine, b.rows, b.kinds, *inp.args())


def _same(a, b, where):
    for k, v in a.items():
        if v is None:
            assert b[k] is None, (where, k)
            continue
        np.testing.assert_array_equal(v, b[k], err_msg=f"{where}: {k}")


@pytest.fixture
def restore():
    isa, rule, vlog = K._kernel_isa(), K._lane_log(), K._vector_log()
    yield
    K._kernel_isa(isa)
    K._lane_log(rule)
    K._vector_log(vlog)


@pytest.mark.parametrize("rule", ["scalar", "block"])
@pytest.mark.parametrize("name", list(MODELS))
def test_lanes_equal_the_scalar_solver_bit_for_bit(name, rule, restore):
    # the kernel's one logarithm (gm_log1 / gm_vlog4, the same bits): with the scalar solver's rule (the
    # block log from gm_vlog_min springs on) and with the block log for every lane alike
    K._lane_log(rule)
    m = MODELS[name]
    args = _args(m, 37, seed=3)  # 37: a block with leftover lanes
    lanes = K.evaluate_batch(*args, threads=1, ste_samples=True, _lanes=True)
    scalar = K.evaluate_batch(*args, threads=1, ste_samples=True, _lanes=False)
    _same(lanes, scalar, name)


@pytest.mark.parametrize("name", list(MODELS))
def test_a_lane_does_not_depend_on_its_block(name, restore):
    # the default block log: design r alone (its block padded with copies of it), at another place
    # in a shuffled batch, and on 3 threads gives the same bits
    # 70 designs: more than one chunk of the golden-phase queue (CHUNK = 32), the last one partial
    m = MODELS[name]
    args = _args(m, 70, seed=5)
    ref = K.evaluate_batch(*args, threads=1, _lanes=True)
    perm = np.random.default_rng(1).permutation(70)
    shuf = K.evaluate_batch(*args[:2], np.ascontiguousarray(args[2][perm]), *args[3:], threads=3, _lanes=True)
    for r in (0, 6, 12, 33, 69):
        one = K.evaluate_batch(*args[:2], np.ascontiguousarray(args[2][r:r + 1]), *args[3:], threads=1, _lanes=True)
        i = int(np.flatnonzero(perm == r)[0])
        for k, v in ref.items():
            if v is None:
                continue
            np.testing.assert_array_equal(one[k][0], v[r], err_msg=f"{name} {k} alone, design {r}")
            np.testing.assert_array_equal(shuf[k][i], v[r], err_msg=f"{name} {k} shuffled, design {r}")


@pytest.mark.parametrize("isa", ["avx2", "avx512"])
@pytest.mark.parametrize("name", list(MODELS))
def test_vector_clones_and_baseline_build_agree_bit_for_bit(name, isa, restore):
    if not (AVX512 if isa == "avx512" else AVX2):
        pytest.skip(f"this CPU has no {isa}")
    m = MODELS[name]
    args = _args(m, 21, seed=7)
    K._kernel_isa(isa)
    a = K.evaluate_batch(*args, threads=1, ste_samples=True, _lanes=True)
    K._kernel_isa("baseline")
    b = K.evaluate_batch(*args, threads=1, ste_samples=True, _lanes=True)
    _same(a, b, name)


def test_default_path_follows_the_isa(restore):
    # default: lockstep blocks on AVX2 / AVX-512, the scalar solver on the baseline ISA; every path takes
    # the same bits (one logarithm, no contraction), so each default is checked for equality with the path
    # it should take
    m = MODELS["s15_S1"]
    args = _args(m, 9, seed=2)
    K._kernel_isa("baseline")
    _same(K.evaluate_batch(*args, threads=1), K.evaluate_batch(*args, threads=1, _lanes=False), "baseline")
    for isa, have in (("avx2", AVX2), ("avx512", AVX512)):
        if have:
            K._kernel_isa(isa)
            _same(K.evaluate_batch(*args, threads=1), K.evaluate_batch(*args, threads=1, _lanes=True), isa)


def test_isa_switch_rejects_unknown_names(restore):
    with pytest.raises(ValueError, match="kernel ISA must be one of"):
        K._kernel_isa("sse9")
    with pytest.raises(ValueError, match="rule must be"):
        K._lane_log("fast")
    assert K._kernel_isa("baseline") == "baseline"
    assert K._kernel_isa("auto") == WIDEST  # the widest the CPU has
    if not AVX512:
        with pytest.raises(ValueError, match="lacks AVX-512"):
            K._kernel_isa("avx512")


def test_bad_isa_environment_variable_is_one_clear_error():
    code = ("from gearmod.errors import GearmodInputError\n"
            "try:\n    from gearmod._ext import load; load('lsa_kernel')\n"
            "except GearmodInputError as e:\n    print('ERR', e)\n")
    env = dict(os.environ, GEARMOD_KERNEL_ISA="avx1024", PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=str(ROOT))
    assert out.returncode == 0, out.stderr
    assert "ERR environment variable GEARMOD_KERNEL_ISA: 'avx1024'" in out.stdout
    env["GEARMOD_KERNEL_ISA"] = "baseline"
    code = "from gearmod._ext import load; print(load('lsa_kernel')._kernel_isa())"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=str(ROOT))
    assert out.stdout.strip() == "baseline", out.stderr


@pytest.mark.parametrize("isa", ["baseline", "avx2", "avx512"])
def test_no_floating_point_flag_leaks_to_numpy(isa, restore):
    # the blocks' masked-out work (inert rows: (d - inf) * 0) raises IEEE "invalid"; the kernel
    # restores the caller's flags, else the caller's next NumPy FFT warns "invalid value
    # encountered in rfft" on finite data (seen in the parity tests run after these). The baseline
    # clone must also leave the x87 state clean (no MMX spills without EMMS: NaN from the FFT's
    # long double code)
    if not K._cpu_has(isa):
        pytest.skip(f"this CPU has no {isa}")
    K._kernel_isa(isa)
    args = _args(MODELS["helical_conv_S8"], 9, seed=4)
    np.add(np.ones(2), 1.0)  # a plain ufunc clears the status flags before its loop: a clean start
    K.evaluate_batch(*args, threads=1, _lanes=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.fft.rfft(np.linspace(1.0, 2.0, 15))


@pytest.mark.parametrize("cap", [2, 3])  # an even and an odd cap: the lanes' two load buffers alternate
@pytest.mark.parametrize("name", ["s15_S10", "conv_S4", "helical_conv_S8"])
def test_at_the_hertz_cap_lanes_scalar_and_twin_agree(name, cap, restore):
    """A design whose Hertz Newton reaches the cap (flagged STATUS_HERTZ) reports the newest iterate in every
    path. The scalar springs solver reported the iterate before it (its buffer swap), the lanes the newest."""
    from gearmod import _lsa_twin as twin
    from gearmod.status import STATUS_HERTZ

    m = MODELS[name]
    args = _args(m, 37, seed=3)
    lanes = K.evaluate_batch(*args, threads=1, ste_samples=True, _lanes=True, _hertz_maxit=cap)
    scalar = K.evaluate_batch(*args, threads=1, ste_samples=True, _lanes=False, _hertz_maxit=cap)
    capped = (scalar["status"] & STATUS_HERTZ) != 0
    assert capped.any(), "the cap is not reached: the test would show nothing"
    _same(lanes, scalar, f"{name} at a cap of {cap}")
    tw = twin.evaluate_batch(*args, _hertz_maxit=cap)
    np.testing.assert_array_equal(tw["status"], scalar["status"])
    # the twin is the same algorithm in NumPy (its logarithm is numpy's): the parity tests' tolerance
    np.testing.assert_allclose(tw["ppte_m"], scalar["ppte_m"], rtol=1e-9, atol=1e-15)
    default = K.evaluate_batch(*args, threads=1)
    assert not (default["status"] & STATUS_HERTZ).any()
