"""Checkpoints of a run: the per-generation monitor, the pickled algorithm and the run's spec file.

After every generation :class:`RunMonitor` (a pymoo callback) updates the history and the front
archive, draws the progress bar and, with an output directory, pickles the algorithm — its
``random_state`` included, its problem (and so the kernel model) not — atomically to
``checkpoint.pkl`` (:func:`gearmod.io.atomic_write_bytes`). ``spec.json`` holds the run's
:class:`~gearmod.problems.runspec.RunSpec`. :func:`load_checkpoint` and :func:`read_spec` read
them back for :func:`gearmod.problems.optimise.resume_run`, naming ``--resume`` when a file is
damaged.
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
from .runspec import RunSpec

CHECKPOINT = "checkpoint.pkl"
SPEC_FILE = "spec.json"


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

    def __getstate__(self):
        d = self.__dict__.copy()
        for k in ("bar", "decode", "out_dir", "stop_after", "t0"):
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
        if self.out_dir is not None:
            self.checkpoint(algorithm)
        if self.stop_after is not None and self.generation >= self.stop_after:
            raise RunInterrupted(self.generation)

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
        atomic_write_bytes(self.out_dir / CHECKPOINT, blob)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def load_checkpoint(path: Path):
    """The pickled algorithm of a checkpoint; ``GearmodInputError('--resume', ...)`` when it is damaged."""
    try:
        return pickle.loads(Path(path).read_bytes())
    except Exception as e:  # a truncated or foreign file: say so, never a traceback
        raise GearmodInputError("--resume", f"{path} is damaged ({type(e).__name__}: {e}); "
                                            "delete it to restart the run from its seed") from None


def write_spec(out: Path, spec: RunSpec) -> Path:
    """``out/spec.json``: the run's spec (atomic write)."""
    return atomic_write_text(Path(out) / SPEC_FILE, json.dumps(spec.to_json(), indent=2))


def read_spec(out: Path, case=None) -> RunSpec:
    """The RunSpec of a checkpointed run directory (``--resume DIR``)."""
    out = Path(out)
    if not (out / SPEC_FILE).exists():
        raise GearmodInputError("--resume", f"{out} holds no checkpointed run ({SPEC_FILE} missing)")
    try:
        return RunSpec.from_json(json.loads((out / SPEC_FILE).read_text()), case=case)
    except GearmodInputError:
        raise
    except (OSError, UnicodeDecodeError, ValueError, TypeError, KeyError) as e:
        raise GearmodInputError("--resume", f"{out / SPEC_FILE} is damaged or not a gearmod run spec: "
                                            f"{type(e).__name__}: {e}") from None
