"""The static runs' contract for ``optimize --objective dynamic`` (issue 12): validation first,
the run folder (spec, identity, lock) before the first evaluation, signed checkpoints and resume.

- :func:`parse_options` turns the raw CLI values (``--rpm``, ``--omega``, ``--points``, ``--metric``,
  ``--harmonics``, ``--zeta``; ``None`` = default) into validated settings; every bad value is one
  ``GearmodInputError`` naming the flag. The raw values are what ``spec.json`` stores (``options``)
  and what ``--resume`` compares the flags given with.
- :func:`check_model` builds the dynamic model of the baseline design once, so that a setting the
  model refuses (ζ, harmonics, ...) is an input error before any evaluation, not a penalty value.
- :class:`DynamicMonitor` is the per-generation callback (history, flagged designs, progress,
  checkpoints as :class:`gearmod.problems.checkpoint.RunMonitor`).
- :func:`minimize_resumable` runs a fresh algorithm or continues the checkpointed one.
"""

from __future__ import annotations

import math
import pickle
import sys
import time
from pathlib import Path

import numpy as np

from ..errors import GearmodInputError
from ..limits import MAX_POINTS
from ..spec import N_HARMONICS_RANGE

METRICS = ("semi_amplitude", "dynamic_factor")
OPTION_KEYS = ("rpm", "omega", "points", "metric", "harmonics", "zeta")


def raw_options(args) -> dict:
    """The dynamic options as given on the command line (None: default)."""
    return {k: getattr(args, f"dyn_{k}", None) for k in OPTION_KEYS}


def parse_options(raw: dict, pair, samples: int | None) -> dict:
    """Validated settings of the raw options (module docstring)."""
    from ..cli_args import parse_range

    raw = {k: raw.get(k) for k in OPTION_KEYS}
    def rng(v, flag):
        if v is None or v == "":
            return None
        if isinstance(v, (tuple, list)):  # the API's (A, B)
            if len(v) != 2:
                raise GearmodInputError(flag, f"expected (A, B), got {v!r}")
            v = f"{float(v[0])!r}:{float(v[1])!r}"
        return parse_range(v, flag)

    rpm, omega = rng(raw["rpm"], "--rpm"), rng(raw["omega"], "--omega")
    if rpm is not None and omega is not None:
        raise GearmodInputError("--rpm", "give either --rpm or --omega, not both")
    points = raw["points"]
    if points is None:
        points = 20
    if isinstance(points, bool) or not isinstance(points, int) or not 2 <= points <= MAX_POINTS:
        raise GearmodInputError("--points", f"must be an integer in 2..{MAX_POINTS}, got {points!r}")
    metric = raw["metric"] or "semi_amplitude"
    if metric not in METRICS:
        raise GearmodInputError("--metric", f"must be one of {', '.join(METRICS)}, got {metric!r}")
    zeta = 0.01 if raw["zeta"] is None else raw["zeta"]
    if isinstance(zeta, bool) or not isinstance(zeta, (int, float)) or not math.isfinite(zeta) \
            or not 0 < zeta < 1:
        raise GearmodInputError("--zeta", f"must be a damping ratio in (0, 1), got {zeta!r}")
    nh = raw["harmonics"] if raw["harmonics"] is not None else pair.dynamic_harmonics
    lo, hi = N_HARMONICS_RANGE
    if isinstance(nh, bool) or not isinstance(nh, int) or not lo <= nh <= hi:
        raise GearmodInputError("--harmonics", f"must be an integer in {lo}..{hi}, got {nh!r}")
    if samples is not None and nh > (samples - 1) // 2:
        raise GearmodInputError("--harmonics", f"{nh} harmonics need at least {2 * nh + 1} samples per mesh "
                                               f"cycle; --samples is {samples}")
    return {"rpm_range": rpm, "omega_range": omega, "n_points": points, "metric": metric,
            "n_harmonics": nh, "zeta": float(zeta)}


_MODEL_FIELDS = {"zeta": "--zeta", "n_harmonics": "--harmonics", "sigma_per_m": "--sigma"}


def check_model(prob) -> None:
    """Build the baseline design's dynamic model once: a refused setting is an input error now."""
    try:
        model = prob.design_model(prob.space.baseline_x())
    except GearmodInputError as e:
        if e.field == "backlash_half_m":
            from ..dynamics.cli import NO_BACKLASH

            raise GearmodInputError("pair.centre_distance_mm", NO_BACKLASH) from None
        raise GearmodInputError(_MODEL_FIELDS.get(e.field, e.field), e.reason) from None
    if prob.rpm_range is not None:  # the baseline's speeds (a design's ω_n differs from it by its modifications)
        from ..dynamics.sweep import check_speeds

        check_speeds(prob.omegas(model), "--rpm", np.linspace(*prob.rpm_range, prob.n_points))


class DynamicMonitor:
    """Per-generation callback of a dynamic run: history, flagged count, progress, checkpoints."""

    def __init__(self, algorithm_name: str, spec_hash: str = ""):
        self.algorithm_name = algorithm_name
        self.spec_hash = spec_hash
        self.history: list[dict] = []
        self.flagged = 0
        self.generation = 0
        self.seconds_before = 0.0
        self.bind(None, False, None)

    def bind(self, out_dir, progress, stop_after):
        from .checkpoint import checkpoint_interval

        self.out_dir = None if out_dir is None else Path(out_dir)
        self.progress = progress
        self.stop_after = stop_after
        self.t0 = time.perf_counter()
        self.last_checkpoint = time.monotonic()
        self.interval_s = checkpoint_interval() if out_dir is not None else math.inf

    def __getstate__(self):
        d = self.__dict__.copy()
        for k in ("out_dir", "progress", "stop_after", "t0", "last_checkpoint", "interval_s"):
            d[k] = None
        return d

    def seconds(self) -> float:
        return self.seconds_before + (time.perf_counter() - self.t0)

    def __call__(self, alg):
        self.generation += 1
        # the designs evaluated in this generation: the offspring (the initial population first)
        pop = alg.off if (getattr(alg, "off", None) is not None and alg.n_gen > 1) else alg.pop
        F = pop.get("F")
        G = pop.get("G")
        ok = (G <= 0).all(axis=1) if G is not None and G.size else np.ones(len(F), dtype=bool)
        self.flagged += int((~ok).sum())
        cur = float(F[ok, 0].min()) if ok.any() else math.inf
        prev = self.history[-1]["best"] if self.history and self.history[-1]["best"] is not None else math.inf
        best = min(prev, cur)
        self.history.append({"n_evals": int(alg.evaluator.n_eval), "best": best if math.isfinite(best) else None})
        if self.progress:
            sys.stderr.write(f"dynamic {self.algorithm_name}: {alg.evaluator.n_eval} evals, best {best:.4f}\n")
        if self.out_dir is not None and self._due(alg):
            self.checkpoint(alg)
        if self.stop_after is not None and self.generation >= self.stop_after:
            from .checkpoint import RunInterrupted

            raise RunInterrupted(self.generation)

    def _due(self, alg) -> bool:
        if self.stop_after is not None and self.generation >= self.stop_after:
            return True
        term = getattr(alg, "termination", None)
        if term is not None and term.has_terminated():
            return True
        return time.monotonic() - self.last_checkpoint >= self.interval_s

    def checkpoint(self, alg):
        from ..io import atomic_write_bytes
        from .checkpoint import CHECKPOINT
        from .identity import sign

        problem = alg.problem
        saved = self.seconds_before
        self.seconds_before = self.seconds()
        alg.problem = None  # the problem holds the worker pool / Dask client
        try:
            blob = pickle.dumps(alg, protocol=pickle.HIGHEST_PROTOCOL)
        finally:
            alg.problem = problem
            self.seconds_before = saved
        atomic_write_bytes(self.out_dir / CHECKPOINT, sign(blob, self.spec_hash))
        self.last_checkpoint = time.monotonic()


def minimize_resumable(algo_problem, algorithm, termination, *, seed: int, monitor: DynamicMonitor,
                       out: Path | None, resume: bool, trust: bool, progress: bool, stop_after=None):
    """(pymoo result, monitor): a fresh run, or the continuation of ``out/checkpoint.pkl`` (resume)."""
    from pymoo.optimize import minimize

    from .checkpoint import CHECKPOINT, load_checkpoint

    ckpt = None if out is None else out / CHECKPOINT
    if resume and ckpt is not None and ckpt.exists():
        alg = load_checkpoint(ckpt, monitor.spec_hash, trust=trust)
        mon = getattr(alg, "callback", None)
        if not isinstance(mon, DynamicMonitor):
            raise GearmodInputError("--resume", f"{ckpt} is not a checkpoint of a dynamic run")
        mon.spec_hash = monitor.spec_hash
        mon.bind(out, progress, stop_after)
        alg.problem = algo_problem
        alg.n_iter += 1  # the checkpoint was taken inside _post_advance, before its increment
        return minimize(algo_problem, alg, copy_algorithm=False), mon
    monitor.bind(out, progress, stop_after)
    return minimize(algo_problem, algorithm, termination, seed=seed, callback=monitor), monitor
