"""
A sweep of the central cable length
===================================

How the central cable length ``l0`` of the congruent fig5 design changes the share of the
torus in the static workspace and in its narrow region: a six-design sweep.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

import tdesign

spec = {"base": "fig5", "grid": 120, "metrics": ["workspace"], "congruent": True,
        "params": {"l0": {"min": 0.005, "max": 0.03, "num": 6}}}
with tempfile.TemporaryDirectory() as folder:
    frame = tdesign.sweep_designs(spec, Path(folder) / "sweep.csv")

fig, ax = plt.subplots(figsize=(5.5, 4))
ax.plot(1e3 * frame["l0"], frame["joint_fraction"], "o-", label="static workspace")
ax.plot(1e3 * frame["l0"], frame["narrow_joint_fraction"], "s-", label="narrow region")
ax.set_xlabel("l0 [mm]")
ax.set_ylabel("share of the torus [1]")
ax.set_yscale("log")
ax.set_title("fig5 with another central cable")
ax.legend()
plt.show()
