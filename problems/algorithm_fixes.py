"""Corrections of pymoo algorithms as gearmod uses them (pymoo 0.6.2), kept apart from the runner.

:class:`PSO` is pymoo's ``PSO`` with its adaptation step (``_adapt``) run under
``np.errstate(over="ignore")``. The adaptation computes the evolutionary factor
``f = (g_D - min mD) / (max mD - min mD + 1e-32)`` and the inertia ``w = 1 / (1 + 1.5 exp(-2.6 f))``
(Zhan et al. 2009, adaptive PSO, as implemented in ``pymoo.algorithms.soo.nonconvex.pso``). When
every particle has the same mean distance to the others (always so for a swarm of two: the distance
matrix is symmetric) the denominator is 1e-32, ``|f|`` is ~1e30 and ``exp(-2.6 f)`` overflows to
``inf`` for ``f < 0``: numpy warns ``overflow encountered in exp``, which the project's
warnings-as-errors standard turns into a traceback (``optimize --algorithm pso --pop 2``). The value
pymoo then uses, ``w = 1 / (1 + inf) = 0``, is the exact limit of the formula, so ignoring the
overflow changes no number: a run is bit-for-bit the run pymoo makes when the warning is not an
error. Only the overflow flag is silenced, and only inside ``_adapt``.
"""

from __future__ import annotations

import numpy as np
from pymoo.algorithms.soo.nonconvex.pso import PSO as _PymooPSO


class PSO(_PymooPSO):
    """pymoo's PSO whose adaptive inertia tolerates a degenerate swarm (module docstring).

    Same name as pymoo's class so that records (``settings.algorithm_class``) are unchanged.
    """

    def _adapt(self):
        with np.errstate(over="ignore"):
            return super()._adapt()


__all__ = ["PSO"]
