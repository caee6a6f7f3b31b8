"""The paper's colours and a shared figure setup, in one place."""

from __future__ import annotations

from typing import Any

__all__ = ["COLORS", "LINESTYLES", "new_figure", "torus_axes"]

#: Colours of the paper's figures (Fig 2-5).
COLORS: dict[str, str] = {
    "workspace": "#7fc97f",  # static workspace, green
    "workspace_edge": "#2e7d32",
    "narrow": "#1b5e20",  # narrow region, darker green
    "parallel": "red",
    "serial": "black",
    "t_central": "blue",  # dotted
    "t_left": "cyan",
    "t_right": "blue",  # solid
    "pose": "magenta",
}

#: Line styles keyed like :data:`COLORS`.
LINESTYLES: dict[str, str] = {
    "parallel": "-",
    "serial": "-",
    "t_central": ":",
    "t_left": "-",
    "t_right": "-",
}


def new_figure(ncols: int = 1, width: float = 5.0, height: float = 4.2) -> tuple[Any, Any]:
    """A figure with ``ncols`` axes side by side, on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, ncols, figsize=(width * ncols, height), squeeze=False)
    return fig, axes[0]


def torus_axes(ax: Any) -> None:
    """Ticks in multiples of pi/2 and the angle labels of a (theta, phi) panel."""
    import numpy as np

    ticks = np.linspace(-np.pi, np.pi, 5)
    labels = ["$-\\pi$", "$-\\pi/2$", "0", "$\\pi/2$", "$\\pi$"]
    ax.set_xticks(ticks, labels)
    ax.set_yticks(ticks, labels)
    ax.set_xlabel(r"$\theta$ [rad]")
    ax.set_ylabel(r"$\phi$ [rad]")
