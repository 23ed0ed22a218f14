"""The contact engine's shared pieces: mesh data, kernel inputs, the kernel call.

Both the fast model (:mod:`gearmod.contact`) and the FE compliances (:mod:`gearmod.compliance.fe`)
import this module; neither imports the other's internals (``contact`` uses ``compliance.fe``
for its FE mesh data, ``compliance.fe`` never imports ``contact``).

- :class:`MeshData`: the design-independent arrays at a grid of mesh positions;
- :class:`KernelInputs`: everything the kernel needs besides the designs (the coarse and fine
  mesh data, the four per-pair numbers ``kargs``, the load W, the number of harmonics, the
  evaluation mode, the solver);
- :func:`kernel`: the compiled kernel (``gearmod._ext.load``) or its NumPy twin;
- :func:`run_batch` / :func:`run_positions`: one call of the kernel on a design batch;
- :func:`auto_threads`: the kernel threads a batch gets when the caller does not say
  (docs/architecture.md#kernel-threads).
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass

import numpy as np

from .design_batch import LEGACY_ROW_LENGTH, N_KINDS, ROW_LENGTH, DesignBatch, widen_kinds, widen_rows
from .errors import GearmodInputError

BIG_GAP_M = 1.0  # separation of slots outside the extended window [m]: never loaded
N_HARMONICS = 7
CONVERGED_COARSE = 64
CONVERGED_FINE = 4096
BACKENDS = ("cython", "numpy")
# Smallest batch that gets more than one kernel thread by default (auto_threads), in units of
# solved springs x positions x designs: below it the threads' start-up and hand-over cost more
# than they gain (studies/benchmarks/bench_public_path.py --threads measures the break-even).
AUTO_THREADS_MIN_WORK = 200_000
# Full-matrix mesh data (``C_full``: --face-coupling elastic, --stiffness fe3d) cost more per unit of
# design_work than the springs solver: measured 2026-12-16 on kahraman1997 converged, elastic 9.5x the
# independent slices' time per design at 2x their work units (4.75), and 5.8-11x at equal units on
# helical28x45 (studies/benchmarks/bench_face_coupling.py); 5 is the lower end, so an elastic batch of
# 20 designs (1.74x on 2 threads, measured then) gets its second thread.
FULL_MATRIX_WORK_FACTOR = 5


@dataclass(frozen=True)
class MeshData:
    """Design-independent data at a grid of mesh positions (arrays (M, J), or (M, J, S) when
    ``phased``; C-contiguous).

    ``gap0`` kinematic gap [m] (BIG_GAP_M outside the window); ``roll1``/``roll2`` roll
    angles [rad] where the pinion/gear relief is evaluated; ``lam0`` slice secant compliance
    without the log term [m/N] (q_local/L_s + A); ``pfac`` Hertz pressure factor [Pa/√N];
    ``kind`` 0 nominal path, 1 approach corner (gear tip), 2 recess corner (pinion tip).
    ``slice_weight`` (S,): the kernel solves only slices of weight > 0 and counts each
    ``weight`` times in every sum over springs (see ``gearmod.contact._slice_weights``); a
    required field of both solvers.

    Lead (issue 16): ``face_pos_m`` (2, S) the slice centres on each gear's own face coordinate
    (None: ``crown_z_m`` for both, aligned faces); the kernel adds per slice the lead
    modifications of both gears (crowning, end reliefs, helix slope with ``hand_sign``) and the
    design-independent ``lead_gap_m`` (S,) (the mesh misalignment; None: zero), less the design's minimum of that sum
    over the common face when ``lead_frame_m`` is given (the contact model always gives it). ``phased``
    (helical): every slice has its own mesh phase, so the gap, roll, compliance, pressure and
    kind arrays carry a slice axis; only the springs solver takes such data.
    """

    positions_m: np.ndarray
    gap0: np.ndarray
    roll1: np.ndarray
    roll2: np.ndarray
    lam0: np.ndarray
    pfac: np.ndarray
    kind: np.ndarray
    below_form: np.ndarray
    crown_z_m: np.ndarray  # slice centres from the contact-width centre [m]
    slice_weight: np.ndarray  # (S,) multiplicity of each slice in the solve: 2, 1 or 0 (a mirror)
    kappa: float  # Weber log coefficient per slice [m/N] (0 for constant Hertz)
    windup_m_per_N: float  # shared series compliance c_w1 + c_w2 [m/N]
    window_edge_gap_m: float
    # helical / lead (issue 16); the defaults are the spur model
    phased: bool = False  # True: gap0 .. below_form are (M, J, S), a phase per slice (helical)
    face_pos_m: np.ndarray | None = None  # (2, S) slice centres on the pinion's / gear's own face [m]
    lead_gap_m: np.ndarray | None = None  # (S,) design-independent separation (misalignment) [m]
    hand_sign: float = 1.0  # +1 right-hand pinion (and spur), -1 left-hand
    # (6,) (z_lo, z_hi, off1, off2, slope, intercept) [m, m, m, m, -, m]: the common face [z_lo, z_hi] in the pair
    # frame, each gear's face centre there (face_pos = z - off), and lead_gap_m = slope z + intercept; when given the
    # kernel counts each design's lead separation from its minimum over the common face (the faces' first touch:
    # docs/theory.md#helical-geometry, *Lead modifications and misalignment*); None: from each term's own zero
    # (the model before)
    lead_frame_m: np.ndarray | None = None

    @property
    def n_positions(self) -> int:
        return self.gap0.shape[0]

    @property
    def n_slots(self) -> int:
        return self.gap0.shape[1]


@dataclass(frozen=True)
class KernelInputs:
    """Everything the kernel needs besides the designs (public form of the kernel arguments).

    ``coarse``/``fine``: mesh data of the coarse scan and of the golden refinement (the same
    object in sampled mode); ``kargs`` (4,) [pinion tip roll rad, gear tip roll rad, pinion
    face width m, gear face width m]; ``W`` the normal load [N]; ``n_harmonics`` harmonics
    1..n of STE and stiffness; ``converged`` golden refinement on ``fine``; ``solver``
    'springs' (local springs + shared body term) or 'coupled' (FE influence matrix).
    """

    coarse: MeshData
    fine: MeshData
    kargs: np.ndarray
    W: float
    n_harmonics: int
    converged: bool
    solver: str

    def args(self) -> tuple:
        """The positional arguments of ``evaluate_batch`` after the designs' rows and kinds."""
        return (self.kargs, self.W, self.n_harmonics, self.converged)


# ---- partial fine data of full-matrix models (converged mode)
#: Converged mode refines each design's STE extrema on the fine grid by golden section inside a bracket of one
#: coarse interval either side of its NTOP best coarse local maxima and minima (the kernel's _golden and _topk;
#: twin gearmod._lsa_twin). A full-matrix model (``C_full``: --stiffness fe3d, --face-coupling elastic) therefore
#: needs its (slots·slices)² spring matrix at those fine positions only: ContactModel builds it there
#: (:class:`PartialFullMatrix`, docs/architecture.md#partial-fine-data), the results the same as with every fine
#: position built. False: every fine position built up front (the behaviour before; tests and benchmarks).
PARTIAL_FINE = True
#: the per-position fields of :class:`MeshData` (first axis: positions)
PER_POSITION_FIELDS = ("positions_m", "gap0", "roll1", "roll2", "lam0", "pfac", "kind", "below_form")


def take_positions(mesh: MeshData, idx: np.ndarray) -> MeshData:
    """``mesh`` at the positions ``idx`` only (its per-position fields indexed; the rest shared)."""
    import dataclasses

    return dataclasses.replace(mesh, **{f: np.asarray(getattr(mesh, f))[idx] for f in PER_POSITION_FIELDS})


def golden_positions(ste_coarse: np.ndarray, n_fine: int) -> np.ndarray:
    """The fine-grid indices converged mode can evaluate for designs whose coarse STE samples are ``ste_coarse``
    (n, M) [m]: for each design and sign, the brackets k*·stride ± stride (stride = n_fine // M, cyclic) around the
    NTOP best coarse local extrema k* (:func:`gearmod._lsa_twin._topk`, the kernel's scan on the same values), sorted
    and unique. A superset of the positions the kernel's golden search visits (it skips dominated extrema and stops
    early; it never leaves a bracket)."""
    from ._lsa_twin import _topk

    y = np.atleast_2d(np.asarray(ste_coarse, dtype=float))
    stride = n_fine // y.shape[1]
    centres = np.concatenate([_topk(sign * y).ravel() for sign in (1.0, -1.0)])
    centres = np.unique(centres[centres >= 0])
    span = np.arange(-stride, stride + 1)
    return np.unique(np.mod(centres[:, None] * stride + span[None, :], n_fine))


class PartialFullMatrix:
    """Fine mesh data of a full-matrix model whose spring matrix ``C_full`` (M, n, n) [m/N] is built only at the
    positions asked for (:meth:`ensure`). ``mesh``: the mesh data, every per-position field complete, ``C_full``
    allocated by ``np.zeros`` (pages never written cost no memory) and filled in place; ``fill(idx)`` returns the
    spring matrices (len(idx), n, n) of positions ``idx``, the same entries the full build has there;
    ``field``: the option named in a refusal. Not thread-safe (like the model cache it lives in)."""

    CHUNK = 256  # positions built per fill call (fe3d_pair.pair_matrices_phased's own chunk)

    def __init__(self, mesh: MeshData, fill, field: str):
        self.mesh, self.fill, self.field = mesh, fill, field
        self.filled = np.zeros(mesh.n_positions, dtype=bool)

    @property
    def complete(self) -> bool:
        return bool(self.filled.all())

    def ensure(self, idx=None) -> MeshData:
        """``mesh`` with ``C_full`` built at positions ``idx`` (None: all); refuses (``field``) when the built
        positions' matrices would exceed :data:`gearmod.limits.MAX_ESTIMATE_BYTES`."""
        from . import limits

        M = self.mesh.n_positions
        idx = np.arange(M) if idx is None else np.asarray(idx, dtype=np.int64)
        todo = idx[~self.filled[idx]]
        if todo.size:
            n = self.mesh.C_full.shape[1]
            need = 8.0 * (int(self.filled.sum()) + todo.size) * n * n
            if need > limits.MAX_ESTIMATE_BYTES:
                raise GearmodInputError(self.field, f"a {need / 1024**3:.1f} GiB spring matrix at {todo.size} more "
                                                    f"fine positions ({n} springs; limit "
                                                    f"{limits.MAX_ESTIMATE_BYTES / 1024**3:.1f} GiB): use fewer "
                                                    "--slices or --samples")
            for k in range(0, todo.size, self.CHUNK):  # in chunks: no second whole-size array beside C_full
                part = todo[k:k + self.CHUNK]
                self.mesh.C_full[part] = self.fill(part)
                self.filled[part] = True
        return self.mesh


def n_harmonics(samples: int | None) -> int:
    """Harmonics computed from M coarse samples: N_HARMONICS, ⌊(M−1)/2⌋ below M = 2·N_HARMONICS + 1."""
    if samples is not None and samples < 2 * N_HARMONICS + 1:
        return (samples - 1) // 2
    return N_HARMONICS


_KERNEL = {}


def kernel(backend: str = "cython"):
    """The kernel module: the compiled ``gearmod._ext.lsa_kernel`` or the NumPy twin ``gearmod._lsa_twin``.

    The compiled kernel is loaded (and its build checked against the sources) once per process.
    """
    if backend in _KERNEL:
        return _KERNEL[backend]
    if backend == "cython":
        from ._ext import load

        mod = load("lsa_kernel")
    elif backend == "numpy":
        from . import _lsa_twin as mod
    else:
        raise GearmodInputError("backend", f"must be 'cython' or 'numpy', got {backend!r}")
    _KERNEL[backend] = mod
    return mod


def available_cores() -> int:
    """Cores this process may run on: its CPU affinity (``os.sched_getaffinity``) where the OS has one,
    capped by ``OMP_NUM_THREADS`` when that is set to a positive integer."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    env = os.environ.get("OMP_NUM_THREADS", "").split(",")[0].strip()
    if env.isdigit() and int(env) > 0:
        n = min(n, int(env))
    return max(1, n)


def _in_dask_worker() -> bool:
    """True inside a Dask ``distributed`` worker (its parallelism is the workers, one thread each)."""
    dist = sys.modules.get("distributed")  # never imported here: only a process that uses Dask has it
    if dist is None:
        return False
    try:
        dist.get_worker()
    except (ValueError, AttributeError):
        return False
    return True


def design_work(inputs: KernelInputs) -> int:
    """The work of one design in :func:`auto_threads`' units: coarse positions × slots × solved
    slices (weight > 0), ×2 for the converged refinement, ×:data:`FULL_MATRIX_WORK_FACTOR` for
    full-matrix mesh data (the compiled full-matrix solver)."""
    c = inputs.coarse
    w = c.n_positions * c.n_slots * int((c.slice_weight > 0).sum()) * (2 if inputs.converged else 1)
    return w * FULL_MATRIX_WORK_FACTOR if getattr(c, "C_full", None) is not None else w


def auto_threads(n_designs: int, inputs: KernelInputs) -> int:
    """Kernel threads for a batch when the caller does not choose (docs/architecture.md#kernel-threads).

    min(available cores, ``OMP_NUM_THREADS``), 1 inside a Dask worker, and 1 for a batch whose work
    (designs × coarse positions × slots × solved slices, ×2 for the converged refinement) is below
    :data:`AUTO_THREADS_MIN_WORK`, so a small batch never pays for threads it cannot use. The
    results do not depend on the thread count (every design is solved by one thread).
    """
    work = n_designs * design_work(inputs)
    if work < AUTO_THREADS_MIN_WORK:
        return 1
    if _in_dask_worker():
        return 1
    cores = available_cores()
    # at least ~AUTO_THREADS_MIN_WORK / 2 of work per thread
    return max(1, min(cores, int(work // (AUTO_THREADS_MIN_WORK // 2))))


def as_batch(rows, kinds=None) -> DesignBatch:
    """A DesignBatch from a DesignBatch or from (rows (n, 22), kinds (6,)); GearmodInputError if malformed.

    Legacy rows (n, 12) and kinds (4,) are widened (:func:`gearmod.design_batch.widen_rows`).
    """
    if isinstance(rows, DesignBatch):
        if kinds is not None:
            raise GearmodInputError("relief type", "give the kinds once: inside the DesignBatch")
        rows, kinds = rows.rows, rows.kinds
    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    if rows.ndim == 2 and rows.shape[1] == LEGACY_ROW_LENGTH:
        rows = widen_rows(rows)
    rows = np.ascontiguousarray(rows)
    if rows.ndim != 2 or rows.shape[1] != ROW_LENGTH:
        raise GearmodInputError("design", f"rows must have shape (n, {ROW_LENGTH}), got {rows.shape}")
    kinds = np.asarray(kinds)
    if kinds.shape == (4,):
        kinds = widen_kinds(kinds)
    if kinds.shape != (N_KINDS,) or not ((kinds == 1) | (kinds == 2)).all():
        raise GearmodInputError("relief type", f"kinds must be {N_KINDS} values in {{1 (linear), 2 (parabolic)}}")
    return DesignBatch.of(rows, kinds)  # no copy of rows (already contiguous float64)


def run_batch(inputs: KernelInputs, batch: DesignBatch, *, backend: str = "cython", threads: int | None = None,
              harmonics: bool = True, ste_samples: bool = False) -> dict:
    """One kernel call on ``batch``: the dict of evaluate_batch (keys of BatchResult).

    ``threads`` OpenMP threads of the compiled kernel; None chooses them (:func:`auto_threads`).
    """
    impl = kernel(backend)
    if backend == "cython":
        kw = {"threads": auto_threads(len(batch.rows), inputs) if threads is None else threads}
    else:
        kw = {}
    return impl.evaluate_batch(inputs.coarse, inputs.fine, batch.rows, batch.kinds, *inputs.args(),
                               solver=inputs.solver, harmonics=harmonics, ste_samples=ste_samples, **kw)


def run_positions(mesh: MeshData, row, kinds, kargs, W: float, *, backend: str = "cython") -> dict:
    """Every position of ``mesh`` for one design (STE, tangent stiffness, loads, pressure, status)."""
    return kernel(backend).evaluate_positions(mesh, np.ascontiguousarray(row, dtype=np.float64),
                                              np.ascontiguousarray(kinds, dtype=np.int64), kargs, W)
