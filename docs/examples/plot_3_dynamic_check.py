"""
A dynamic check of a design
===========================

The method checks its designs with a one-degree-of-freedom dynamic model with backlash: the mesh
stiffness k(t) from the contact analysis drives the normalised dynamic transmission error
x̄ = x/b (docs/theory.md#dynamics). Here the unmodified and the baseline teeth of the
``kahraman1997`` validation pair in a short speed sweep around the main resonance.
"""

# %%
import matplotlib.pyplot as plt

import gearmod
from gearmod.dynamics import DynamicModel, SweepSettings, dynamic_inputs, omega_grid, sweep

pair = gearmod.load_case("kahraman1997")
omegas = omega_grid(0.85, 1.15, 8)  # Ω = ω_mesh / ω_n
settings = SweepSettings(max_periods=300)
fig, ax = plt.subplots(figsize=(5, 3.5))
for label, mods in (("baseline", pair.baseline), ("unmodified", None)):
    inputs = dynamic_inputs(pair, mods, n_harmonics=5, samples=20, label=label)
    model = DynamicModel(inputs, zeta=0.01)
    print(f"{label}: omega_n = {inputs.omega_n_rad_per_s:.0f} rad/s, static load ratio {inputs.static_load_ratio:.3f}")
    for direction in ("up", "down"):
        res = sweep(model, omegas, direction, settings)
        ax.plot(res.omega, res.semi_amplitude, "o-" if direction == "up" else "x--", label=f"{label}, {direction}")
ax.set_xlabel("Ω = ω_m / ω_n")
ax.set_ylabel("semi-amplitude of x/b")
ax.legend(fontsize=8)
fig.tight_layout()
