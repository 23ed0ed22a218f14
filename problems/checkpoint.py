"""Checkpoints of a run: the per-generation monitor, the pickled algorithm and the run's spec file.

After every generation :class:`RunMonitor` (a pymoo callback) updates the history and the front
archive and draws the progress bar; with an output directory it pickles the algorithm — its
``random_state`` included, its problem (and so the kernel model) not —, signs it
(:mod:`gearmod.problems.identity`) and writes it atomically to ``checkpoint.pkl``
(:func:`gearmod.io.atomic_write_bytes`) when :data:`CHECKPOINT_SECONDS` have passed since the last
checkpoint (``$GEARMOD_CHECKPOINT_SECONDS``; 0: every generation) and after the last generation. The
run is a deterministic function of the pickled state, so a resume from any checkpoint gives the same
result; a kill loses at most that interval of work. ``spec.json`` holds the run's
:class:`~gearmod.problems.runspec.RunSpec`. :func:`load_checkpoint` and :func:`read_spec` read
them back for :func:`gearmod.problems.optimise.resume_run`, naming ``--resume`` when a file is
damaged, too large (:data:`gearmod.limits.MAX_RUN_FILE_BYTES`, ``MAX_RUN_SPEC_BYTES``) or not a regular
file (a FIFO or a link to a device is never opened for reading). :func:`remove_previous_run` clears a
folder's previous run for a new one.
"""

from __future__ import annotations

import json
import math
import pickle
import sys
import time
from pathlib import Path

import numpy as np

from ..errors import GearmodInputError
from ..io import atomic_write_bytes, atomic_write_text
from .runspec import RunSpec, check_stored

CHECKPOINT = "checkpoint.pkl"
SPEC_FILE = "spec.json"
CHECKPOINT_SECONDS = 30.0  # default interval between checkpoints [s] (every generation cost +45 % on a GA run)
#: what a run of ``gearmod optimize`` writes into its folder besides spec.json and identity.json (records.py,
#: problems/dynamic.py, the figure of problems/cli.py); :func:`remove_previous_run` removes them
RUN_OUTPUTS = (CHECKPOINT, "record.json", "best_design.toml", "designs.csv", "history.csv", "optimize.png")


def checkpoint_interval() -> float:
    """Seconds between checkpoints: ``$GEARMOD_CHECKPOINT_SECONDS`` (>= 0) or :data:`CHECKPOINT_SECONDS`."""
    import os

    v = os.environ.get("GEARMOD_CHECKPOINT_SECONDS")
    if v is None or v == "":
        return CHECKPOINT_SECONDS
    try:
        f = float(v)
    except ValueError:
        f = math.nan
    if not (math.isfinite(f) and f >= 0):
        raise GearmodInputError("GEARMOD_CHECKPOINT_SECONDS", f"must be a number of seconds >= 0, got {v!r}")
    return f


class RunInterrupted(RuntimeError):
    """Raised by the monitor when a test stops a run after a number of generations."""


def _nondominated(F: np.ndarray) -> np.ndarray:
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

    if len(F) == 0:
        return np.zeros(0, dtype=int)
    return np.asarray(NonDominatedSorting().do(F, only_non_dominated_front=True), dtype=int)


class RunMonitor:
    """pymoo callback: history, front archive, tqdm progress and checkpoints after each generation."""

    def __init__(self, spec: RunSpec, n_obj: int, ref_point=None, total=None, unit="gen"):
        self.spec = spec
        self.n_obj = n_obj
        self.ref_point = None if ref_point is None else np.asarray(ref_point, dtype=float)
        self.total, self.unit = total, unit
        self.n_evals: list[int] = []
        self.values: list[float] = []
        self.best_F = None
        self.best_X = None
        self.archive_X = None
        self.archive_F = None
        self.generation = 0
        self.seconds_before = 0.0
        self._bind(None, None, False, None)

    def _bind(self, out_dir, decode, progress, stop_after):
        self.out_dir = None if out_dir is None else Path(out_dir)
        self.decode = decode
        self.progress = progress
        self.stop_after = stop_after
        self.bar = None
        self.t0 = time.perf_counter()
        self.last_checkpoint = time.monotonic()
        self.interval_s = checkpoint_interval() if out_dir is not None else math.inf
        self.spec_hash = getattr(self, "spec_hash", "")

    def __getstate__(self):
        d = self.__dict__.copy()
        for k in ("bar", "decode", "out_dir", "stop_after", "t0", "last_checkpoint", "interval_s"):
            d[k] = None
        return d

    def seconds(self) -> float:
        return self.seconds_before + (time.perf_counter() - self.t0)

    def __call__(self, algorithm):
        self.generation += 1
        n_eval = int(algorithm.evaluator.n_eval)
        opt = algorithm.opt
        feas = opt.get("feas") if opt is not None else np.zeros(0, bool)
        if opt is not None and np.any(feas):
            X = self.decode(opt.get("X")[feas])
            F = opt.get("F")[feas]
            if self.n_obj == 1:
                i = int(np.argmin(F[:, 0]))
                if self.best_F is None or F[i, 0] < self.best_F:
                    self.best_F, self.best_X = float(F[i, 0]), X[i].copy()
            else:
                AX = X if self.archive_X is None else np.vstack([self.archive_X, X])
                AF = F if self.archive_F is None else np.vstack([self.archive_F, F])
                _, uniq = np.unique(np.round(AF, 12), axis=0, return_index=True)
                AX, AF = AX[np.sort(uniq)], AF[np.sort(uniq)]
                keep = _nondominated(AF)
                self.archive_X, self.archive_F = AX[keep], AF[keep]
        if self.n_obj == 1:
            value = math.nan if self.best_F is None else self.best_F
        else:
            from pymoo.indicators.hv import HV

            value = 0.0 if self.archive_F is None else float(HV(ref_point=self.ref_point)(self.archive_F))
        self.n_evals.append(n_eval)
        self.values.append(value)
        if self.progress:
            if self.bar is None:
                from ..progress import progress_bar  # tqdm on a terminal, plain lines otherwise

                self.bar = progress_bar(
                    total=self.total,
                    unit=self.unit,
                    file=sys.stderr,
                    leave=False,
                    desc=f"{self.spec.algorithm} {self.spec.objective}",
                    initial=self.generation - 1,
                )
            self.bar.update(1)
            self.bar.set_postfix_str(f"evals={n_eval} {'best' if self.n_obj == 1 else 'hv'}={value:.4g}")
        if self.out_dir is not None and self._due(algorithm):
            self.checkpoint(algorithm)
        if self.stop_after is not None and self.generation >= self.stop_after:
            raise RunInterrupted(self.generation)

    def _due(self, algorithm) -> bool:
        if self.stop_after is not None and self.generation >= self.stop_after:
            return True
        term = getattr(algorithm, "termination", None)
        if term is not None and term.has_terminated():  # updated before the callback (pymoo _post_advance)
            return True
        return time.monotonic() - self.last_checkpoint >= self.interval_s

    def checkpoint(self, algorithm):
        """Pickle the algorithm (without its problem) atomically to ``out_dir/checkpoint.pkl``."""
        problem = algorithm.problem
        real = getattr(problem, "problem", problem)  # the Gray wrapper holds the real problem
        self.status_before = dict(getattr(real, "status_counts", {}))
        saved = self.seconds_before
        self.seconds_before = self.seconds()
        algorithm.problem = None
        try:
            blob = pickle.dumps(algorithm, protocol=pickle.HIGHEST_PROTOCOL)
        finally:
            algorithm.problem = problem
            self.seconds_before = saved
        from .identity import sign

        atomic_write_bytes(self.out_dir / CHECKPOINT, sign(blob, self.spec_hash))
        self.last_checkpoint = time.monotonic()

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def load_checkpoint(path: Path, spec_hash: str = "", *, trust: bool = False):
    """The pickled algorithm of a checkpoint, its signature verified first (:func:`identity.verify`);
    ``GearmodInputError('--resume', ...)`` when it is foreign, of another run or damaged."""
    from ..limits import MAX_RUN_FILE_BYTES
    from ..paths import read_input_bytes
    from .identity import verify

    blob = read_input_bytes(path, "--resume", max_bytes=MAX_RUN_FILE_BYTES)  # a FIFO or device is refused
    payload = verify(blob, Path(path), spec_hash, trust=trust)
    try:
        return pickle.loads(payload)
    except Exception as e:  # a truncated or foreign file: say so, never a traceback
        raise GearmodInputError("--resume", f"{path} is damaged ({type(e).__name__}: {e}); "
                                            "delete it to restart the run from its seed") from None


def remove_previous_run(out: Path) -> None:
    """A new (not resumed) run into ``out`` replaces the run that was there: the previous run's
    :data:`RUN_OUTPUTS` are removed before anything else (the checkpoint first, so that it is never resumed
    later), so that an interrupted new run leaves no old results beside its own spec.json for ``gearmod
    report`` to take as its own. Only these names: the user's other files in the folder stay."""
    for name in RUN_OUTPUTS:
        (Path(out) / name).unlink(missing_ok=True)  # a link is removed, never what it points to


def write_spec(out: Path, spec: RunSpec, options: dict | None = None) -> Path:
    """``out/spec.json``: the run's spec, plus the objective's extra ``options`` (atomic write)."""
    d = spec.to_json()
    if options is not None:
        d["options"] = options
    return atomic_write_text(Path(out) / SPEC_FILE, json.dumps(d, indent=2))


def read_spec(out: Path, case=None) -> RunSpec:
    """The RunSpec of a checkpointed run directory (``--resume DIR``)."""
    return read_spec_options(out, case)[0]


def read_spec_options(out: Path, case=None) -> tuple[RunSpec, dict | None]:
    """(RunSpec, the objective's extra options or None) of a run directory (``spec.json``), checked as a fresh
    run's flags are (:func:`~gearmod.problems.runspec.check_stored`)."""
    from ..limits import MAX_RUN_SPEC_BYTES
    from ..paths import read_input_bytes

    out = Path(out)
    if not (out / SPEC_FILE).exists() and not (out / SPEC_FILE).is_symlink():
        raise GearmodInputError("--resume", f"{out} holds no checkpointed run ({SPEC_FILE} missing)")
    raw = read_input_bytes(out / SPEC_FILE, "--resume", max_bytes=MAX_RUN_SPEC_BYTES)  # a FIFO is refused
    try:
        d = json.loads(raw.decode("utf-8"))
        if not isinstance(d, dict):
            raise ValueError("not a JSON object")
        # face_coupling, slices: written only when not the default (RunSpec.to_json), so runs made before them resume
        missing = sorted(set(RunSpec.__dataclass_fields__) - set(d) - {"label", "face_coupling", "slices"})
        if missing:  # a spec.json of {} started a default run (issue 12)
            raise GearmodInputError("--resume", f"{out / SPEC_FILE} is incomplete (missing {', '.join(missing)})")
        options = d.pop("options", None)
        if options is not None and not isinstance(options, dict):
            raise ValueError("options is not a JSON object")
        spec = RunSpec.from_json(d, case=case)
        check_stored(spec, out / SPEC_FILE, options)  # the size limits and start design of a fresh run
        return spec, options
    except GearmodInputError:
        raise
    except RecursionError:
        raise GearmodInputError("--resume", f"{out / SPEC_FILE} is damaged (JSON nested too deeply)") from None
    except (OSError, UnicodeDecodeError, ValueError, TypeError, KeyError) as e:
        raise GearmodInputError("--resume", f"{out / SPEC_FILE} is damaged or not a gearmod run spec: "
                                            f"{type(e).__name__}: {e}") from None
