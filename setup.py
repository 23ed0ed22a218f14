"""Build of gearmod's compiled kernel.

Metadata lives in pyproject.toml; this file only declares the Cython extensions
(cython_ext/lsa_kernel.pyx -> gearmod._ext.lsa_kernel, all solvers; it includes cython_ext/_full_solver.pxi and
cython_ext/_lanes.pxi, the lockstep springs solver whose AVX2 clone is a target attribute chosen at run time, no
-march flag; cython_ext/problem_path.pyx ->
gearmod._ext.problem_path, the problems' per-call decode and checks). A failed compilation fails the build: there is
no silent pure-Python fallback in production (the NumPy twin is a test oracle).
"""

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


# x86-64 with GCC/Clang: no MMX registers in the kernel (GCC spilled to them without EMMS, leaving the
# x87 state dirty for the caller: NaN in NumPy's long double FFT code; cython_ext/_lanes.pxi)
NO_MMX = (["-mno-mmx"] if platform.machine() in ("x86_64", "AMD64") and platform.system() != "Windows"
          else [])
# no contraction of a product and a sum into an FMA anywhere in the kernel (GCC's default on targets with
# FMA, e.g. aarch64): its logarithm (gm_log1 / gm_vlog4) and the lockstep clones are written as separate
# IEEE roundings so that every path gives the same bits (cython_ext/lsa_kernel.pyx)
NO_CONTRACT = ["-ffp-contract=off"] if platform.system() != "Windows" else []
MACROS = [("GEARMOD_SRC_HASH", f'"{_source_hash()}"')]

extensions = [
    Extension(
        "gearmod._ext.lsa_kernel",
        ["cython_ext/lsa_kernel.pyx"],
        # OpenMP parallelises the batch over designs
        # (docs/architecture.md#building-the-kernel: without -fopenmp prange is serial)
        # no -march: the AVX2 / AVX-512 clones of the lockstep solver are functions with target
        # attributes, chosen at run time (cython_ext/_lanes.pxi gm_isa)
        extra_compile_args=["-O3", "-fopenmp"] + NO_MMX + NO_CONTRACT,
        extra_link_args=["-fopenmp"],
        define_macros=MACROS,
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
