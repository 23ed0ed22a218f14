"""Upper bounds of the CLI's size flags, from memory estimates (issue 12; docs/contract.md#file-limits).

Without bounds ``--samples 1e9`` or ``--pop 1e9`` ran out of memory (more than 4 GB) or raised
deep inside NumPy. Each bound is refused before any computation with one line naming the flag.

Memory of the contact analysis, measured (``/usr/bin/time -f %M gearmod analyze tractor28x43
--samples M --json``, 10 slices): 139 MB at M = 16384, 390 MB at M = 65536, i.e. about
:data:`BYTES_PER_SAMPLE_SLICE` = 520 bytes per sample and face slice above a ~60 MB base. The
estimate ``samples × slices × 520 B`` (× the population for ``optimize``, whose kernel evaluates a
generation at once: an assumption, the rows are independent) is bounded by :data:`MAX_ESTIMATE_BYTES`.

Files a run reads back (docs/contract.md#file-limits), each read only when it is a regular file
(:func:`gearmod.paths.read_input_bytes`): ``record.json`` and ``checkpoint.pkl`` of a run folder at
most :data:`MAX_RUN_FILE_BYTES` (measured: a checkpoint holds about 0.5 kB per member of the population,
200 kB at ``--pop 400``, so about 5 MB at the largest ``--pop``; a record about 40 bytes per generation
of its history, so about 40 MB at the largest ``--generations``), ``spec.json`` and ``identity.json``
at most :data:`MAX_RUN_SPEC_BYTES` (a few kB; ``--torques`` lists included), the checkpoint key at
most :data:`MAX_KEY_BYTES` (it is 32 bytes).
"""

from __future__ import annotations

from .errors import GearmodInputError

BYTES_PER_SAMPLE_SLICE = 520  # measured, see the module docstring
MAX_ESTIMATE_BYTES = 2 * 1024**3  # 2 GiB
MAX_SAMPLES = 65536  # 390 MB measured with 10 slices
MAX_SLICES = 200
MAX_POP = 10000
MAX_GENERATIONS = 1_000_000
MAX_EVALS = 100_000_000
MAX_POINTS = 2000  # speeds per sweep; each is an integration of the dynamic model
MAX_HARMONICS = 50  # gearmod.spec_types.N_HARMONICS_RANGE
# loads of --torques: every design is evaluated at each (analyze, map, optimize multiply their work by
# it); the bound is the largest --grid of a map (problems.cli.run_map), whose Harris x axis the list can be
MAX_TORQUES = 401
# files read back (docs/contract.md#file-limits; the module docstring)
MAX_RUN_FILE_BYTES = 256 * 1024**2  # record.json, checkpoint.pkl of a run folder
MAX_RUN_SPEC_BYTES = 4 * 1024**2  # spec.json, identity.json
MAX_KEY_BYTES = 4096  # the checkpoint key (gearmod.problems.identity.user_key)


def _int(args, dest):
    v = getattr(args, dest, None)
    return v if isinstance(v, int) and not isinstance(v, bool) else None


def check_size_flags(args, names: dict | None = None) -> None:
    """Refuse a size flag above its bound, or a combination whose memory estimate exceeds the limit.

    ``names``: the name each flag has in the error (default the flag itself): a run's spec.json read back
    on ``--resume`` names its keys (:func:`gearmod.problems.runspec.check_stored`)."""
    def name(flag):
        return flag if names is None else names.get(flag, flag)

    for dest, flag, hi in (("samples", "--samples", MAX_SAMPLES), ("slices", "--slices", MAX_SLICES),
                           ("pop", "--pop", MAX_POP), ("generations", "--generations", MAX_GENERATIONS),
                           ("evals", "--evals", MAX_EVALS), ("points", "--points", MAX_POINTS),
                           ("dyn_points", "--points", MAX_POINTS), ("harmonics", "--harmonics", MAX_HARMONICS),
                           ("dyn_harmonics", "--harmonics", MAX_HARMONICS)):
        v = _int(args, dest)
        if v is not None and v > hi:
            raise GearmodInputError(name(flag), f"{v} is above the limit {hi} (docs/contract.md#file-limits)")
    torques = getattr(args, "torques", None)
    if torques is not None:  # counted before the items are parsed (20 000 loads ran on and on)
        n = torques.count(",") + 1 if isinstance(torques, str) else len(torques)
        if n > MAX_TORQUES:
            raise GearmodInputError(name("--torques"), f"{n} loads are above the limit {MAX_TORQUES} "
                                                       "(docs/contract.md#file-limits)")
    samples = _int(args, "samples")
    if samples is not None:
        slices = _int(args, "slices")
        rows = _int(args, "pop") or 1
        est = samples * (slices or 10) * rows * BYTES_PER_SAMPLE_SLICE
        if est > MAX_ESTIMATE_BYTES:
            what = " × ".join(name(f) for f, used in (("--samples", True), ("--slices", slices is not None),
                                                      ("--pop", rows > 1)) if used)
            raise GearmodInputError(name("--samples"), f"{what} needs about {est / 1024**3:.1f} GiB (limit "
                                                       f"{MAX_ESTIMATE_BYTES / 1024**3:g} GiB): use fewer samples")
