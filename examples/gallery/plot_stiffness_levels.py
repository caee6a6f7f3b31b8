"""
Stiffening the joint without moving it
======================================

In the narrow region of fig5, scaling both lateral forces in the ratio 2 : 1 raises the
stiffness while the end point P barely moves. The stable narrow equilibrium at a few
force levels: the stiffness felt at P perpendicular to the central cable, k_perp, and
the drift of P.
"""

import matplotlib.pyplot as plt
import numpy as np

import tdesign

levels = np.linspace(15.0, 120.0, 8)  # t_left [N]; t_right = t_left / 2
table = tdesign.stiffness("fig5", [(f, f / 2) for f in levels])
narrow = table[(table["region"] == "narrow") & table["stable"]].drop_duplicates("t_left")
where = narrow[["x", "y"]].to_numpy()
drift = np.hypot(*(where - where[-1]).T)

fig, ax = plt.subplots(figsize=(5.5, 4.4), layout="constrained")
ax.plot(narrow["t_left"], narrow["k_perp"], "o-", label="k_perp [N/m]")
ax.set_xlabel("t_left [N] (t_right = t_left / 2)")
ax.set_ylabel("k_perp [N/m]")
twin = ax.twinx()
twin.plot(narrow["t_left"], 1e3 * drift, "s--", color="tab:red", label="drift of P [mm]")
twin.set_ylabel("|P - P(120 N)| [mm]")
ax.set_title("fig5: stiffness rises, P stays")
fig.legend(loc="outside lower center", ncol=2, fontsize=8)  # below the axes: off the title and the data
plt.show()
