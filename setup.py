"""Build of gearmod's compiled kernel.

Metadata lives in pyproject.toml; this file only declares the Cython extensions
(cython_ext/lsa_kernel.pyx -> gearmod._ext.lsa_kernel, all solvers; it includes cython_ext/_full_solver.pxi and
cython_ext/_lanes.pxi, the lockstep springs solver whose AVX2 clone is a target attribute chosen at run time, no
-march flag; cython_ext/problem_path.pyx ->
gearmod._ext.problem_path, the problems' per-call decode and checks). A failed compilation fails the build: there is
no silent pure-Python fallback in production (the NumPy twin is a test oracle).
"""

import ctypes.util
import hashlib
import platform
from pathlib import Path

from Cython.Build import cythonize
from setuptools import Extension, setup


def _source_hash() -> str:
    """Digest of the kernel sources, compiled in as SOURCE_HASH (same as gearmod._source_tree.source_hash)."""
    h = hashlib.sha256()
    for p in sorted((Path(__file__).resolve().parent / "cython_ext").glob("*.p[xy][xid]")):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def _libmvec() -> bool:
    """glibc's vector math library is there (Linux x86-64, glibc >= 2.22): the kernel's Hertz
    logarithms may use its AVX2 log, chosen at run time on CPUs that have AVX2 (lsa_kernel gm_vlog)."""
    if platform.system() != "Linux" or platform.machine() not in ("x86_64", "AMD64"):
        return False
    lib, ver = platform.libc_ver()
    try:
        if lib != "glibc" or tuple(int(v) for v in ver.split(".")[:2]) < (2, 22):
            return False
    except ValueError:
        return False
    return ctypes.util.find_library("mvec") is not None


MVEC = _libmvec()
# x86-64 with GCC/Clang: no MMX registers in the kernel (GCC spilled to them without EMMS, leaving the
# x87 state dirty for the caller: NaN in NumPy's long double FFT code; cython_ext/_lanes.pxi)
NO_MMX = (["-mno-mmx"] if platform.machine() in ("x86_64", "AMD64") and platform.system() != "Windows"
          else [])
MACROS = [("GEARMOD_SRC_HASH", f'"{_source_hash()}"')]

extensions = [
    Extension(
        "gearmod._ext.lsa_kernel",
        ["cython_ext/lsa_kernel.pyx"],
        # OpenMP parallelises the batch over designs
        # (docs/architecture.md#building-the-kernel: without -fopenmp prange is serial)
        # no -march: the AVX2 vector log is one function with a target attribute, used only
        # where the CPU has AVX2 (cython_ext/lsa_kernel.pyx gm_vlog)
        extra_compile_args=["-O3", "-fopenmp"] + NO_MMX,
        extra_link_args=["-fopenmp"] + (["-lmvec"] if MVEC else []),
        define_macros=MACROS + ([("GEARMOD_MVEC", "1")] if MVEC else []),
    ),
    Extension(
        "gearmod._ext.problem_path",
        ["cython_ext/problem_path.pyx"],
        extra_compile_args=["-O3"],  # no -ffast-math: the decode must equal NumPy's bit for bit
        define_macros=MACROS,
    ),
]

setup(
    ext_modules=cythonize(
        extensions,
        language_level=3,
        compiler_directives={
            "boundscheck": False,
            "wraparound": False,
            "cdivision": True,
            "initializedcheck": False,
        },
    ),
)
