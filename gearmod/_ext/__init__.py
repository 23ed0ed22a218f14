"""Compiled kernels (built from cython_ext/ by setup.py).

In a source checkout whose kernel was not built in place (``python setup.py build_ext
--inplace`` or ``pip install -e .``) but which pip installed with ``pip install .``, the
installed copy's compiled kernels are used, provided they were built from the same kernel
sources (the digest compiled in as ``SOURCE_HASH``, see :mod:`gearmod._source_tree`).

Importing this package sets ``OMP_WAIT_POLICY=passive`` unless ``OMP_WAIT_POLICY`` or
``GOMP_SPINCOUNT`` is already set (idle kernel threads sleep, they do not spin).
"""

import os as _os
from pathlib import Path as _Path

# Idle OpenMP threads sleep instead of spinning after a threaded kernel call (libgomp's default
# spins for a while, burning a core another process could use). Set before the kernel's OpenMP
# runtime starts (it reads the environment once, when the kernel is first imported), and only when
# the user chose no wait policy of their own (docs/architecture.md#kernel-threads).
if "OMP_WAIT_POLICY" not in _os.environ and "GOMP_SPINCOUNT" not in _os.environ:
    _os.environ["OMP_WAIT_POLICY"] = "passive"

_here = _Path(__file__).resolve().parent
if not any(_here.glob("lsa_kernel*.so")) and not any(_here.glob("lsa_kernel*.pyd")):
    from .._source_tree import installed_ext_dir as _installed

    _dir = _installed()
    if _dir is not None:
        __path__.append(str(_dir))  # noqa: F821 - the package's own __path__


class KernelNotBuilt(ImportError):
    """The compiled kernel is missing or was built from other sources: an installation problem the
    user fixes by building it (the CLI reports it on one line with exit status 3, OS)."""


def load(name: str):
    """Import the compiled kernel ``name``; in a source checkout refuse one built from other sources.

    Raises KernelNotBuilt (an ImportError) naming the fix when the binary's compiled-in ``SOURCE_HASH`` differs from
    the digest of ``cython_ext/`` (an edited kernel not rebuilt, or a stale ``pip install .``).
    """
    import importlib

    from .._source_tree import is_source_checkout, source_hash

    try:
        mod = importlib.import_module(f"{__name__}.{name}")
    except ImportError as exc:
        raise KernelNotBuilt(f"gearmod's compiled kernel {name!r} is not built: run `pip install -e .` "
                          f"(or `python setup.py build_ext --inplace`) in the repository root ({exc})") from exc
    if is_source_checkout():
        built, current = getattr(mod, "SOURCE_HASH", "unknown"), source_hash()
        if built != current:
            raise KernelNotBuilt(f"gearmod's compiled kernel {name!r} was built from other sources "
                              f"(digest {built}, cython_ext/ is {current}): rebuild it with "
                              "`python setup.py build_ext --inplace` or reinstall")
    return mod
