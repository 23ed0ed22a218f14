"""
A custom spec
=============

A case is a TOML file (docs/contract.md#spec-file-format; lengths in mm, angles in deg, torque in
N m). ``gearmod show CASE`` prints any case in this format: here the built-in tractor pair's spec
is edited (a wider face, a higher torque, no baseline reliefs) and analysed from the file.
"""

# %%
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

import gearmod
from gearmod.spec import case_to_toml

text = case_to_toml(gearmod.load_case("tractor28x43"))
print(text[:600])

# %%
# The edit: every ``face_width_mm`` 27 -> 30, the torque x1.5, and the baseline modifications dropped.
lines = []
for line in text.splitlines():
    if line.startswith("[modifications"):
        break
    if line.startswith("face_width_mm"):
        line = "face_width_mm = 30.0"
    if line.startswith("torque_Nm"):
        line = f"torque_Nm = {1.5 * float(line.split('=')[1]):.3f}"
    if line.startswith("name"):
        line = 'name = "tractor-wide"'
    lines.append(line)
path = Path(tempfile.mkdtemp()) / "tractor-wide.toml"
path.write_text("\n".join(lines) + "\n", encoding="utf-8")
pair = gearmod.load_case(path)
print(pair.name, pair.torque_Nm, "N m,", pair.pinion.face_width_m * 1e3, "mm face")

# %%
quick = gearmod.ContactSettings(samples=15, slices=1)
doc = gearmod.analyze(pair, settings=quick)
print(f"PPTE {doc['ppte_um']:.3f} um, k0 {doc['k0_N_per_m'] / 1e6:.1f} N/um, "
      f"p_max {doc['max_contact_pressure_MPa']:.0f} MPa, model warnings: {doc['model_warnings']}")

fig, ax = plt.subplots(figsize=(5, 3))
pos = doc["positions"]
ax.plot([p["phase_rad"] for p in pos], [p["ste_um"] for p in pos], "o-")
ax.set_xlabel("mesh phase [rad]")
ax.set_ylabel("STE [µm]")
ax.set_title(f"{pair.name}: unmodified teeth, {pair.torque_Nm:.0f} N m")
fig.tight_layout()
