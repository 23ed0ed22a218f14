"""The σ_H constraint of an optimisation (``optimize --sigma-h``; docs/theory.md#pressures).

g = σ_H,max(T·K_A) / σ_HP − 1 ≤ 0: σ_H,max the largest Hertz pressure on the *nominal path* of
contact (tip-edge springs excluded, :func:`gearmod.pressures.pressure_split`) at the torque times
the application factor K_A, maximised over the load list; σ_HP = σ_Hlim Z_NT Z_L Z_v Z_R Z_W Z_X /
S_Hmin from the case's ``[rating]`` table. The edge pressure is not constrained (it is an elastic
value for an assumed corner; see the theory page). It is appended after the problem's own
constraints. For a robust problem the constraint is evaluated on the nominal design (not under
scatter). Cost: one kernel call per load with the corner pressure factors zeroed.
"""

from __future__ import annotations

import numpy as np

from ..contact import row_domain_errors
from ..errors import GearmodInputError
from ..pressures import pressure_split
from .problems import GearDesignProblem
from .robust import RobustProblem


class SigmaHMixin:
    """Adds the σ_H constraint column and the ``sigma_H_max_MPa`` metric (module docstring)."""

    def _init_sigma_h(self):
        if self.pair.rating is None:
            raise GearmodInputError("--sigma-h", "the case has no [rating] table (sigma_Hlim_MPa, K_A, Z_NT, S_Hmin)")
        self.n_ieq_constr += 1
        self._sigma_last = None

    @property
    def sigma_HP_MPa(self) -> float:
        return self.pair.rating.allowable_Pa / 1e6

    def metrics(self, X, *, complete: bool = True):
        m = super().metrics(X, complete=complete)
        rows, kinds = self.space.decode(X)
        rows = np.array(rows, dtype=float)
        bad = np.array([e is not None for e in row_domain_errors(rows)], dtype=bool)
        if bad.any():
            safe, _ = self.space.decode(np.atleast_2d(self.space.baseline_x()))
            rows[bad] = safe[0]
        KA = self.pair.rating.K_A
        s = np.zeros(len(rows))
        for T in self.torques_Nm:
            T = self.pair.torque_Nm if T is None else T
            s = np.maximum(s, pressure_split(self.model, np.ascontiguousarray(rows), kinds, T * KA)
                           ["nominal_max_pressure_Pa"] / 1e6)
        s[bad] = np.nan
        m["sigma_H_max_MPa"] = s
        self._sigma_last = s
        return m

    def _evaluate(self, X, out, *args, **kwargs):
        super()._evaluate(X, out, *args, **kwargs)
        s = self._sigma_last
        bad = (out["F"] >= 1e3).any(axis=1) | ~np.isfinite(s)  # the problem's penalty marks a flagged design
        with np.errstate(invalid="ignore"):
            g = np.where(bad, 1.0, s / self.sigma_HP_MPa - 1.0)
        out["G"] = np.column_stack([out["G"], g])

    def settings(self) -> dict:
        d = super().settings()
        d.update({"sigma_h": True, "sigma_HP_MPa": self.sigma_HP_MPa, "K_A": self.pair.rating.K_A})
        return d


class RatedProblem(SigmaHMixin, GearDesignProblem):
    """A nominal problem with the σ_H constraint."""

    def __init__(self, pair, **kw):
        super().__init__(pair, **kw)
        self._init_sigma_h()


class RatedRobustProblem(SigmaHMixin, RobustProblem):
    """A robust problem with the σ_H constraint (on the nominal design)."""

    def __init__(self, pair, **kw):
        super().__init__(pair, **kw)
        self._init_sigma_h()


def make_rated_problem(pair, objective: str = "ppte", *, under_scatter: bool = False, **kw):
    """The problem of ``objective`` with the σ_H constraint (robust, with ``scatter=...``, when ``under_scatter``)."""
    from .. import objectives as registry

    registry.resolve(objective)
    if objective == "dynamic":
        raise GearmodInputError("--sigma-h", "the dynamic objective has no sigma_H constraint")
    if under_scatter:
        from .robust import DEFAULT_DRAWS

        if kw.get("draws") is None:
            kw["draws"] = DEFAULT_DRAWS
        return RatedRobustProblem(pair, objective=objective, **kw)
    return RatedProblem(pair, objective=objective, **kw)
