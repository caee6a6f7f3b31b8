"""The stack jobs of the public API: the static workspace (joint and tip) and one pose.

Thin wrappers that accept a :class:`~tdesign.stack.Stack`, a built-in stack name or a
stack file, check sizes before any work and return result objects with ``to_dict`` and
(for the workspace) ``plot``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy.typing as npt

from tdesign.display import Plotted
from tdesign.stack.model import Stack
from tdesign.stack.statics import StackStatics, stack_statics
from tdesign.stack.tip import DEFAULT_TIP_GRID, TipWorkspace, tip_cells_for, tip_samples, tip_workspace
from tdesign.stack.workspace import (
    DEFAULT_SAMPLES,
    DEFAULT_SCRAMBLES,
    StackWorkspace,
    check_stack_grid,
    joint_workspace,
)

__all__ = ["StackWorkspaceSummary", "as_stack", "stack_pose_statics", "stack_workspace"]


def as_stack(stack: Stack | str | Path) -> Stack:
    """A :class:`Stack` from itself, a built-in stack name or a stack file."""
    if isinstance(stack, Stack):
        return stack
    from tdesign.stack.files import load_stack

    return load_stack(stack)


@dataclass(frozen=True, repr=False)
class StackWorkspaceSummary(Plotted):
    """The joint-space share of a stack and its tip workspace (see :func:`stack_workspace`).

    ``plot(ax=None)`` draws the tip map (orientation span, cells reached only near a
    singularity) and returns the axes.
    """

    joint: StackWorkspace
    tip: TipWorkspace

    def to_dict(self) -> dict[str, Any]:
        """The keys of ``tdesign workspace STACK --json``."""
        return {**self.joint.to_dict(), **self.tip.to_dict()}


def stack_workspace(stack: Stack | str | Path, grid: int = 64, tip_cells: int | None = None,
                    tip_grid: int = DEFAULT_TIP_GRID, samples: int = DEFAULT_SAMPLES,
                    scrambles: int = DEFAULT_SCRAMBLES) -> StackWorkspaceSummary:
    """Static workspace of a stack: the feasible share of its 2N-torus and its tip workspace.

    Parameters
    ----------
    stack : Stack, str or Path
        A stack, a built-in stack name (``"s2"``) or a stack file.
    grid : int
        Cells per axis of the 2N-torus grid for one or two modules [1].
    tip_cells : int, optional
        Cells per axis of the tip map [1] (default: :func:`~tdesign.stack.tip.tip_cells_for`,
        the joint grid for one module, as ``tdesign workspace`` and ``evaluate`` take it).
    tip_grid : int
        Module 1's joint grid of a two-module tip map [1].
    samples, scrambles : int
        Sobol points per scramble (a power of two) and scrambles, for three modules or more.

    Returns
    -------
    StackWorkspaceSummary
        ``joint`` (share, confidence interval, per-module limits) and ``tip`` (area with its
        error estimate, map, orientation spans).

    Examples
    --------
    >>> import tdesign
    >>> w = tdesign.stack_workspace("s2", grid=32, tip_cells=40, tip_grid=32)
    >>> round(w.joint.joint_fraction, 5)
    0.01982
    """
    s = as_stack(stack)
    check_stack_grid("grid", s, grid, samples, scrambles)
    joint = joint_workspace(s, grid, samples=samples, scrambles=scrambles)
    tip = tip_workspace(s, tip_cells_for(s, grid, tip_cells), grid=tip_grid,
                        samples=tip_samples(samples, scrambles))
    return StackWorkspaceSummary(joint, tip)


def stack_pose_statics(stack: Stack | str | Path, theta: npt.ArrayLike, phi: npt.ArrayLike) -> StackStatics:
    """Every module's load, tensions and feasibility at one stack pose.

    Parameters
    ----------
    stack : Stack, str or Path
    theta, phi : array_like, shape (N,)
        Joint angles [rad], module 1 first.

    Returns
    -------
    StackStatics
        ``tensions`` (N, 3) [N], ``module_feasible``, ``limiting`` (module, cable), ``to_dict()``.

    Examples
    --------
    >>> import tdesign
    >>> s = tdesign.stack_pose_statics("s2", [0.0, 0.0], [-1.5, -1.5])
    >>> s.source
    ('closed-form', 'closed-form')
    """
    return stack_statics(as_stack(stack), theta, phi)
