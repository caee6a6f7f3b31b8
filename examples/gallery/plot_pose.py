"""
The manipulator at a pose
=========================

The two triangles and the three cables of the fig1a design at a pose ``(theta, phi)``,
with the output point P. Cables in the package's order: central (passive), left and
right (active).
"""

import math

import matplotlib.pyplot as plt

import tdesign
from tdesign.geometry import attachment_points, fixed_points, forward

design = tdesign.load_design("fig1a")
theta, phi = 0.3, -math.pi / 2 + 0.2

fixed = fixed_points(design)  # C0, A0, B0 [m]
moving = attachment_points(design, theta, phi)  # C1, A1, B1 [m]
p = forward(design, theta, phi)  # P [m]

fig, ax = plt.subplots(figsize=(5.2, 4.6), layout="constrained")
for tri, colour in ((fixed, "0.3"), (moving, "tab:blue")):
    c, a, b = tri
    ax.fill([a[0], b[0], c[0]], [a[1], b[1], c[1]], color=colour, alpha=0.25)
    ax.plot([a[0], b[0], c[0], a[0]], [a[1], b[1], c[1], a[1]], color=colour)
for i, (name, style) in enumerate((("central", "k-"), ("left", "r-"), ("right", "r--"))):
    ax.plot([fixed[i, 0], moving[i, 0]], [fixed[i, 1], moving[i, 1]], style, lw=2, label=f"{name} cable")
ax.plot(*p, "ko")
ax.annotate("P", p, xytext=(5, 5), textcoords="offset points")
ax.set_aspect("equal")
ax.set_xlabel("x [m]")
ax.set_ylabel("y [m]")
ax.set_title(f"{design.name} at theta = {theta:.2f} rad, phi = {phi:.2f} rad")
fig.legend(loc="outside lower center", ncol=3, fontsize=8)  # below the axes: never over a cable
plt.show()
