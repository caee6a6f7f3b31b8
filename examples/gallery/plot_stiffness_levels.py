"""
Stiffening the joint without moving it
======================================

In the narrow region of fig5, scaling both lateral forces in the ratio 2 : 1 raises the
stiffness while the end point P barely moves. The stable narrow equilibrium at a few
force levels: the paper's perpendicular eigenvalue k2 and the drift of P.
"""

import matplotlib.pyplot as plt
import numpy as np

import tdesign

levels = np.linspace(15.0, 120.0, 8)  # t_left [N]; t_right = t_left / 2
k2, where = [], []
for f in levels:
    eqs = [e for e in tdesign.stiffness("fig5", f, f / 2) if e.region == "narrow" and e.stable]
    k2.append(eqs[0].k[1])
    where.append((eqs[0].x, eqs[0].y))
where = np.array(where)
drift = np.hypot(*(where - where[-1]).T)

fig, ax = plt.subplots(figsize=(5.5, 4))
ax.plot(levels, k2, "o-", label="k2 [N/m]")
ax.set_xlabel("t_left [N] (t_right = t_left / 2)")
ax.set_ylabel("k2 [N/m]")
twin = ax.twinx()
twin.plot(levels, 1e3 * drift, "s--", color="tab:red", label="drift of P [mm]")
twin.set_ylabel("|P - P(120 N)| [mm]")
ax.set_title("fig5: stiffness rises, P stays")
fig.legend(loc="upper center", fontsize=8)
plt.show()
