"""
A Pareto front: PPTE against the STE harmonics
==============================================

:class:`gearmod.PPTEHarmonicProblem` has two objectives, the peak-to-peak STE and the mean
amplitude of STE harmonics 1..7 (both µm). pymoo's NSGA-II finds the trade-off.
"""

# %%
import matplotlib.pyplot as plt
import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.optimize import minimize

import gearmod

pair = gearmod.load_case("tractor28x43")
problem = gearmod.PPTEHarmonicProblem(pair, samples=15, slices=1)
res = minimize(problem, NSGA2(pop_size=24), ("n_gen", 12), seed=2, verbose=False)
front = res.F[np.argsort(res.F[:, 0])]
print(f"{len(front)} non-dominated designs; objectives {problem.objective_names}")
print(front.round(3))

# %%
f0 = problem.evaluate(problem.space.baseline_x()[None, :], return_as_dictionary=True)["F"][0]
fig, ax = plt.subplots(figsize=(5, 3.5))
ax.plot(front[:, 0], front[:, 1], "o-", label="NSGA-II front")
ax.plot(*f0, "s", color="k", label="baseline")
ax.set_xlabel("PPTE [µm]")
ax.set_ylabel("mean STE harmonic 1..7 [µm]")
ax.legend()
fig.tight_layout()
