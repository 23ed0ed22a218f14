"""Robust design: the objective is a statistic of the design's objective under scatter (docs/theory.md#scatter).

:class:`RobustProblem` is a :class:`~gearmod.problems.problems.GearDesignProblem` whose
:meth:`~RobustProblem.metrics` evaluate every design vector under the same N draws of a
:class:`~gearmod.scatter.ScatterSpec` (common random numbers: the draws are made once from the
SPEC, N and the seed, so every design of every generation sees the same perturbations and the
selection compares like with like; a resumed run rebuilds the same draws from its RunSpec) and
return, per registered objective, the chosen statistic over the draws (``mean``, ``q50``, ``q95``
or ``max``), then the load-list aggregation (``robust``) over the torques as the nominal problem.

A design any of whose draws the kernel flags is flagged (status of its first flagged draw; the
reason says how many draws of N), so it is a penalty for the algorithm, never a NaN. The
``metrics`` also carry ``<key>_<stat>`` for every statistic of the problem's objectives and
``flagged_draws`` per design.
"""

from __future__ import annotations

import numpy as np

from .. import objectives as registry
from ..contact import row_domain_errors
from ..errors import GearmodInputError
from ..scatter import STATISTICS, ScatterEvaluator, check_draws, parse_scatter, statistic
from .problems import GearDesignProblem, _reason

DEFAULT_DRAWS = 32


class RobustProblem(GearDesignProblem):
    """A problem whose objectives are a statistic over scatter draws (module docstring).

    ``scatter`` the SPEC text, ``stat`` the statistic, ``draws`` N, ``scatter_seed`` the seed of the
    draws; ``scatter_flag`` the option its errors name (``optimize --robust-scatter``, ``map --scatter``);
    every other keyword as :class:`GearDesignProblem`.
    """

    def __init__(self, pair, *, scatter: str, stat: str = "q95", draws: int = DEFAULT_DRAWS,
                 scatter_seed: int = 1, scatter_flag: str = "--robust-scatter", **kw):
        self.scatter_spec = parse_scatter(scatter, scatter_flag)
        if stat not in STATISTICS:
            raise GearmodInputError("--robust-stat", f"must be one of {', '.join(STATISTICS)}, got {stat!r}")
        self.stat = stat
        self.n_draws = check_draws(draws)
        if isinstance(scatter_seed, bool) or not isinstance(scatter_seed, (int, np.integer)) or scatter_seed < 0:
            raise GearmodInputError("--seed", f"must be an integer >= 0, got {scatter_seed!r}")
        self.scatter_seed = int(scatter_seed)
        self._evaluator = None
        self.flagged_draws = 0
        super().__init__(pair, **kw)

    def __getstate__(self):
        state = super().__getstate__().copy()
        state["_evaluator"] = None  # rebuilt from the SPEC, N and the seed: the same draws
        return state

    @property
    def evaluator(self) -> ScatterEvaluator:
        if self._evaluator is None:
            m = self.model
            settings = getattr(m, "settings", None)
            self._evaluator = ScatterEvaluator(self.pair, self.scatter_spec, self.n_draws, self.scatter_seed,
                                               settings=settings, model=m if settings is not None else None)
        return self._evaluator

    def metrics(self, X, *, complete: bool = True) -> dict[str, np.ndarray]:
        # ``complete`` (GearDesignProblem.metrics): the robust statistic always evaluates every objective
        rows, kinds = self.space.decode(X)
        rows = np.array(rows, dtype=float)
        n, N = len(rows), self.n_draws
        every = registry.objectives()
        mine = {o.key for o in self.objectives}
        status = np.zeros(n, dtype=np.int64)
        reasons = [""] * n
        outside = np.zeros(n, dtype=bool)
        for i, err in enumerate(row_domain_errors(rows)):
            if err is not None:
                outside[i], status[i] = True, -2
                reasons[i] = f"design outside the modelled domain: {err}"
        if outside.any():
            safe, _ = self.space.decode(np.atleast_2d(self.space.baseline_x()))
            rows[outside] = safe[0]
        requests = self._requests()
        per = {o.key: [] for o in every}
        stats = {f"{k}_{s}": [] for k in mine for s in STATISTICS}
        pmax, ext = [], []
        flagged = np.zeros(n, dtype=np.int64)
        for torque in self.torques_Nm:
            res = self.evaluator.evaluate(np.ascontiguousarray(rows), kinds, torque, **requests)
            for o in every:
                if o.key in mine or o.available(res):
                    v = np.asarray(o(res), dtype=float).reshape(n, N)
                    per[o.key].append(statistic(v, self.stat, axis=1))
                    if o.key in mine:
                        for s in STATISTICS:
                            stats[f"{o.key}_{s}"].append(statistic(v, s, axis=1))
            pmax.append(np.asarray(res.max_pressure_Pa, dtype=float).reshape(n, N).max(axis=1) / 1e6)
            ext.append(np.asarray(res.extended_load_fraction, dtype=float).reshape(n, N).max(axis=1))
            st = np.asarray(res.status).astype(np.int64).reshape(n, N)
            bad = st != 0
            flagged += bad.sum(axis=1)
            messages = getattr(res, "messages", {}) or {}
            for i in np.flatnonzero(bad.any(axis=1) & (status == 0)):
                code = int(st[i][bad[i]][0])
                status[i] = code
                reasons[i] = f"{int(bad[i].sum())} of {N} scatter draws flagged: {_reason(code, messages)}"
        agg = np.mean if self.robust == "mean" else np.max
        out = {o.key: agg(np.vstack(per[o.key]), axis=0) for o in every if len(per[o.key]) == len(self.torques_Nm)}
        for k, v in stats.items():
            out[k] = agg(np.vstack(v), axis=0)
        out["max_pressure_MPa"] = np.max(np.vstack(pmax), axis=0)
        out["extended_load_fraction"] = np.max(np.vstack(ext), axis=0)
        for v in out.values():
            v[outside] = np.nan
        needed = [out[k] for k in self.objective_names]
        if self.max_pressure_MPa is not None:
            needed.append(out["max_pressure_MPa"])
        finite = np.all(np.isfinite(np.vstack(needed)), axis=0)
        for i in np.flatnonzero(~finite & (status == 0)):
            status[i] = -1
            reasons[i] = "non-finite kernel output under scatter"
        out["status"] = status
        out["reasons"] = reasons
        out["flagged_draws"] = flagged
        self.flagged_draws += int(flagged.sum())
        self.n_designs_evaluated += n
        return out

    def settings(self) -> dict:
        d = super().settings()
        d.update({"robust_scatter": self.scatter_spec.canonical(), "robust_stat": self.stat,
                  "draws": self.n_draws, "scatter_seed": self.scatter_seed,
                  "scatter_variants": self.scatter_spec.n_variants(self.n_draws)})
        return d


def make_robust_problem(pair, objective: str = "ppte", *, scatter: str, stat: str = "q95",
                        draws: int | None = None, scatter_seed: int = 1, **kw) -> RobustProblem:
    """The robust problem of an objective name (a registered objective, or ``both``)."""
    registry.resolve(objective)  # GearmodInputError("--objective", ...) for an unknown name
    if objective == "dynamic":
        raise GearmodInputError("--robust-scatter", "the dynamic objective has no robust variant")
    return RobustProblem(pair, objective=objective, scatter=scatter, stat=stat,
                         draws=DEFAULT_DRAWS if draws is None else draws, scatter_seed=scatter_seed, **kw)
