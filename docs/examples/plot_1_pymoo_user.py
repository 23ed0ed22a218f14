"""
A pymoo user's script
=====================

gearmod's design problems are ordinary pymoo problems: build one from a case, hand it to any
pymoo algorithm, and write the best design as a DESIGN file that ``gearmod analyze --design``
reads back. Here pymoo's real-coded GA on the method's 8 variables (start roll [deg] and magnitude
[µm] of the four reliefs) of the built-in tractor pair, minimising the peak-to-peak STE.
"""

# %%
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
from pymoo.algorithms.soo.nonconvex.ga import GA
from pymoo.optimize import minimize

import gearmod

pair = gearmod.load_case("tractor28x43")
problem = gearmod.PPTEProblem(pair, samples=15, slices=1)  # quick: the method's 15 samples, one slice
print(problem.space.names)
print("bounds:", problem.xl.round(2), problem.xu.round(2))

# %%
# The baseline design (the case's own reliefs) and the optimisation.
x0 = problem.space.baseline_x()
f0 = problem.evaluate(x0[None, :], return_as_dictionary=True)["F"][0, 0]
res = minimize(problem, GA(pop_size=20), ("n_gen", 10), seed=1, save_history=True, verbose=False)
print(f"baseline PPTE {f0:.3f} um -> optimised {res.F[0]:.3f} um after {res.algorithm.evaluator.n_eval} designs")
print(problem.params(res.X))

# %%
# G is the scaled, signed slack (``G <= 0`` feasible): column 0 is 0 for every design the kernel evaluated.
print("G of the best design:", res.G)

# %%
# The best design as a DESIGN file, read back and re-analysed.
out = Path(tempfile.mkdtemp()) / "best_design.toml"
problem.write_design(res.X, out, label="ga-best")
print(out.read_text())
doc = gearmod.analyze(pair, gearmod.load_design(out, pair), settings=gearmod.ContactSettings(samples=15, slices=1))
print(f"re-analysed PPTE {doc['ppte_um']:.3f} um ({doc['evaluation']}, {doc['samples_per_cycle']} samples)")

# %%
best = [min(e.opt.get("F")[:, 0]) for e in res.history]
n_eval = [e.evaluator.n_eval for e in res.history]
fig, ax = plt.subplots(figsize=(5, 3))
ax.plot(n_eval, best, marker="o")
ax.axhline(f0, color="grey", ls="--", label="baseline")
ax.set_xlabel("designs evaluated")
ax.set_ylabel("best PPTE [µm]")
ax.legend()
fig.tight_layout()
