"""
Singularity and tension-boundary curves
=======================================

The parallel singularity (det W = 0), the serial singularities and the curves where a
cable tension reaches a bound, traced on the joint torus of the congruent fig5 design.
"""

import matplotlib.pyplot as plt

import tdesign

curves = tdesign.trace_curves("fig5", resolution=240)

fig, ax = plt.subplots(figsize=(5.5, 4.5))
colours = {"parallel": "k", "serial": "0.6", "t_central_min": "tab:blue", "t_left_min": "tab:red",
           "t_right_min": "tab:orange"}
for kind, colour in colours.items():
    for i, line in enumerate(curves.by_kind(kind)):
        ax.plot(line.theta, line.phi, color=colour, lw=1.2, label=kind if i == 0 else None)
ax.set_xlabel("theta [rad]")
ax.set_ylabel("phi [rad]")
ax.set_title("fig5: singularities and zero-tension curves")
ax.legend(fontsize=7, loc="upper right")
plt.show()
