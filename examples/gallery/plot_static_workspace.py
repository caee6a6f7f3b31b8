"""
Static workspace on the torus
=============================

The statically feasible poses of fig1a on a grid of the joint torus (every cable tension
within its bounds), with the pose Q* where the two narrow bands meet.
"""

import matplotlib.pyplot as plt
import numpy as np

import tdesign

design = tdesign.load_design("fig1a")
summary = tdesign.static_workspace(design, grid=300)
grid = summary.grid

fig, ax = plt.subplots(figsize=(5.5, 4.5))
ax.imshow(grid.feasible.T, origin="lower", extent=(-np.pi, np.pi, -np.pi, np.pi), cmap="Greens",
          vmin=0, vmax=2.5, interpolation="nearest", aspect="auto")
data = summary.to_dict()
ax.set_xlabel("theta [rad]")
ax.set_ylabel("phi [rad]")
ax.set_title(f"{design.name}: {100 * data['joint_fraction']:.1f} % of the torus feasible "
             f"(narrow {100 * data['narrow_joint_fraction']:.2f} %)")
ax.plot(0.0, -np.pi / 2, "k+", ms=12)
ax.annotate("Q*", (0.0, -np.pi / 2), xytext=(6, -12), textcoords="offset points")
plt.show()
