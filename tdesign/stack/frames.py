"""Frames of a stack and the load each module carries (the model guide, "Stacks").

Pure, batch-first functions. Joint angles come as ``theta, phi`` of shape ``(..., N)``
(module 1 first); module ``k`` is the single module in body ``k-1``'s frame, so its output
point there is :func:`tdesign.geometry.forward` of its own design, and body ``k``'s frame
has origin ``P_k`` and x axis ``(cos theta_k, sin theta_k)`` in body ``k-1``'s frame:

    P_k = P_(k-1) + R(Theta_(k-1)) P_k^(k-1),   Theta_k = Theta_(k-1) + theta_k,

with ``P_0 = 0`` and ``Theta_0 = 0`` (the ground, the world frame).

Cutting module ``k``'s three cables frees bodies ``k..N``; their weights, as a wrench about
``P_k`` in body ``k-1``'s frame, are the load ``G_k`` with ``W_k t_k + G_k = 0``:

    G_k = (R(-Theta_(k-1)) (0, -g sum_(j>=k) m_j),  sum_(j>k) (P_j - P_k) x (0, -m_j g)),

the moment being the same in every frame. For ``N = 1``, ``G_1 = (0, -m g, 0)``, the single
module's ``w_p``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tdesign.geometry import FloatArray, forward
from tdesign.stack.model import Stack

__all__ = ["StackPose", "module_loads", "stack_pose"]


@dataclass(frozen=True)
class StackPose:
    """World poses of the bodies of a stack, batch shape ``(...)``.

    Attributes
    ----------
    position : ndarray, shape (..., N, 2)
        ``P_k`` in the world frame [m]; ``position[..., -1, :]`` is the tip.
    orientation : ndarray, shape (..., N)
        Absolute orientation ``Theta_k = theta_1 + ... + theta_k`` of body ``k`` [rad],
        not wrapped.
    local : ndarray, shape (..., N, 2)
        ``P_k`` in body ``k-1``'s frame (each module's own Eq 1) [m].
    """

    position: FloatArray
    orientation: FloatArray
    local: FloatArray

    @property
    def tip(self) -> FloatArray:
        """Tip point ``P_N`` in the world frame, shape ``(..., 2)`` [m]."""
        return np.asarray(self.position[..., -1, :])


def _angles(stack: Stack, theta: npt.ArrayLike, phi: npt.ArrayLike) -> tuple[FloatArray, FloatArray]:
    th, ph = np.broadcast_arrays(np.asarray(theta, dtype=float), np.asarray(phi, dtype=float))
    if th.shape[-1:] != (stack.n_modules,):
        raise ValueError(f"angles need a trailing axis of length {stack.n_modules}, got shape {th.shape}")
    return th, ph


def stack_pose(stack: Stack, theta: npt.ArrayLike, phi: npt.ArrayLike) -> StackPose:
    """World positions and orientations of every body.

    Parameters
    ----------
    stack : Stack
    theta, phi : array_like, shape (..., N)
        Each module's platform orientation and central-cable angle in its base's frame [rad].
    """
    th, ph = _angles(stack, theta, phi)
    local = np.stack([forward(d, th[..., k], ph[..., k]) for k, d in enumerate(stack.modules)], axis=-2)
    orientation = np.cumsum(th, axis=-1)
    before = orientation - th  # Theta_(k-1)
    c, s = np.cos(before), np.sin(before)
    step_x = c * local[..., 0] - s * local[..., 1]
    step_y = s * local[..., 0] + c * local[..., 1]
    position = np.stack([np.cumsum(step_x, axis=-1), np.cumsum(step_y, axis=-1)], axis=-1)
    return StackPose(position=position, orientation=orientation, local=local)


def module_loads(stack: Stack, theta: npt.ArrayLike, phi: npt.ArrayLike) -> FloatArray:
    """The load ``G_k`` of every module in its base's frame, shape ``(..., N, 3)``.

    Rows ``(f_x [N], f_y [N], m_z [N m])``: the weight of bodies ``k..N`` rotated into
    body ``k-1``'s frame and its moment about ``P_k``; ``W_k t_k + G_k = 0``.
    """
    pose = stack_pose(stack, theta, phi)
    weights = np.array([d.mass * d.g for d in stack.modules], dtype=float)  # m_j g [N]
    above = np.cumsum(weights[::-1])[::-1]  # sum_(j>=k) m_j g
    before = pose.orientation - np.asarray(theta, dtype=float)  # Theta_(k-1)
    fx = np.sin(before) * (-above)  # R(-a) (0, -w) = (-w sin a, -w cos a)
    fy = np.cos(before) * (-above)
    x = pose.position[..., 0]
    # sum_(j>k) (x_j - x_k) (-m_j g) = -(sum_(j>k) m_j g x_j) + x_k sum_(j>k) m_j g
    moment_x = np.cumsum((weights * x)[..., ::-1], axis=-1)[..., ::-1]  # sum_(j>=k) m_j g x_j
    mz = -(moment_x - weights * x) + x * (above - weights)
    return np.stack(np.broadcast_arrays(fx, fy, mz), axis=-1)
