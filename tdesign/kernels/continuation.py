"""Continuation along a force ratio, compiled: a branch in one call, its ends in one call each.

Along ``t_left = F``, ``t_right = F / ratio`` an equilibrium is carried from level to
level by :func:`tdesign.kernels.equilibrium.refine` (Newton from the neighbouring level,
:data:`STEP_ITER` iterations, residual :data:`STEP_TOL`, an angle jump above
:data:`MAX_JUMP` is leaving the branch). A step that fails is split at the geometric mean
of its levels, up to :data:`STEP_DEPTH` times. Equilibria are rows of
:data:`tdesign.kernels.equilibrium.FIELDS`; a step starts from a row's angles wrapped to
``[-pi, pi)`` and its central length, as :func:`tdesign.kinetostatics.refine_equilibrium`
does from an :class:`~tdesign.kinetostatics.Equilibrium`.

The conditions of :mod:`tdesign.modulation` are margins of a row (``>= 0`` where they
hold), numbered by :data:`CONDITIONS`; :func:`boundary_root` is Brent's method
(:func:`tdesign.roots.brentq`, step for step) on one of them along the branch. The
capacity margin (``load``) needs a conic program where ``W`` is ill conditioned and is not
compiled: its root is found in Python.
"""

from __future__ import annotations

import numpy as np

from tdesign.kernels import brent
from tdesign.kernels._jit import kernel
from tdesign.kernels.equilibrium import N_FIELDS, refine
from tdesign.kernels.labels import distances_to

#: Newton iterations of one step.
STEP_ITER = 15
#: Largest residual of an accepted step [N, N m].
STEP_TOL = 1e-9
#: Largest angle change of one step [rad]: beyond it Newton left the branch.
MAX_JUMP = 0.5
#: Times a failed step is split in two.
STEP_DEPTH = 4

#: The margins a row is checked on, in the order of their codes (``load`` is not compiled).
CONDITIONS: tuple[str, ...] = (
    "t_central", "t_left", "t_right", "stability", "region", "cable_length", "f_min",
    "k_floor", "load", "drift",
)
#: Entries of the float vector of :func:`margin` (the options and the branch's reference point).
OPTIONS: tuple[str, ...] = (
    "t_min", "t_max", "cable_min", "f_min", "k_floor", "delta", "x_ref", "y_ref", "eps", "cell",
)
_NARROW = 1  # tdesign.regions.NARROW


@kernel(inline=True)
def start_of(row, z):  # type: ignore[no-untyped-def]
    """Newton unknowns ``(theta, phi, rho)`` of a row: its angles wrapped, its central length."""
    two_pi = 2.0 * np.pi
    z[0] = (row[2] + np.pi) % two_pi - np.pi
    z[1] = (row[3] + np.pi) % two_pi - np.pi
    z[2] = row[7]


@kernel()
def step(p, z0, f0, level, ratio, depth, out):  # type: ignore[no-untyped-def]
    """Equilibrium at ``level`` [N] continued from ``z0 = (theta, phi, rho)`` at ``f0``, into ``out``.

    A failed Newton step from ``e`` to ``F`` is replaced by a step to the geometric mean
    of ``F`` and ``e``'s level (their mean unless both are positive) and one from there to
    ``F``, each split again up to ``depth`` times. Returns False when a step of depth 0
    fails (``out`` is then undefined).
    """
    z = z0.copy()
    f_from = f0
    trial = np.empty(N_FIELDS)
    targets = np.empty(depth + 2)
    depths = np.empty(depth + 2, dtype=np.int64)
    targets[0], depths[0] = level, depth
    n = 1
    while n > 0:
        f, d = targets[n - 1], depths[n - 1]
        if refine(p, z, f, f / ratio, False, STEP_ITER, STEP_TOL, MAX_JUMP, trial):
            out[:] = trial
            start_of(trial, z)
            f_from = trial[5]
            n -= 1
        elif d == 0:
            return False
        else:
            mid = np.sqrt(f * f_from) if (f > 0 and f_from > 0) else 0.5 * (f + f_from)
            depths[n - 1] = d - 1
            targets[n], depths[n] = mid, d - 1
            n += 1
    return True


@kernel()
def track(p, z0, f0, seed_index, levels, ratio, rows, found):  # type: ignore[no-untyped-def]
    """The branch of the seed ``z0`` (at ``f0 = levels[seed_index]``) at every other level it reaches.

    Continued outward from the seed in both directions until a step fails; ``rows[i]`` is
    the equilibrium at ``levels[i]`` where ``found[i]`` (the seed's own row is not written).
    """
    z = np.empty(3)
    for i in range(levels.size):
        found[i] = False
    for direction in (1, -1):
        z[:] = z0
        f_from = f0
        i = seed_index + direction
        while 0 <= i < levels.size:
            if not step(p, z, f_from, levels[i], ratio, STEP_DEPTH, rows[i]):
                break
            found[i] = True
            start_of(rows[i], z)
            f_from = rows[i, 5]
            i += direction


@kernel()
def follow(p, z0, f0, levels, ratio, rows):  # type: ignore[no-untyped-def]
    """Rows at ``levels`` in turn from ``z0`` at ``f0``, each from the one before; returns how
    many were reached before the first failed step."""
    z = z0.copy()
    f_from = f0
    for i in range(levels.size):
        if not step(p, z, f_from, levels[i], ratio, STEP_DEPTH, rows[i]):
            return i
        start_of(rows[i], z)
        f_from = rows[i, 5]
    return levels.size


@kernel()
def branch_end(p, z0, f0, f_bad, ratio, rtol, out):  # type: ignore[no-untyped-def]
    """Last level of the branch between ``z0`` at ``f0`` and ``f_bad`` [N] (bisection).

    Halves the bracket until it is within ``rtol max(1, |F|)``, each trial level a step
    of depth 2 from the last one reached. Returns that level and whether a trial was
    reached (then its row is in ``out``; else the end is ``f0`` itself).
    """
    z = z0.copy()
    trial = np.empty(N_FIELDS)
    f_ok = f0
    moved = False
    for _ in range(60):
        if abs(f_bad - f_ok) <= rtol * max(1.0, abs(f_ok)):
            break
        mid = 0.5 * (f_ok + f_bad)
        if step(p, z, f_ok, mid, ratio, 2, trial):
            f_ok = mid
            out[:] = trial
            start_of(trial, z)
            moved = True
        else:
            f_bad = mid
    return f_ok, moved


@kernel()
def margin(code, row, options, labels, reach):  # type: ignore[no-untyped-def]
    """Margin of the condition ``code`` (:data:`CONDITIONS`, not ``load``) at a row.

    ``options`` in the order of :data:`OPTIONS`; ``labels`` the region codes of the
    resolving grid, ``reach`` the cells :func:`tdesign.kernels.labels.distances_to` searches.
    """
    t_min, t_max = options[0], options[1]
    if code <= 2:
        t = row[4 + code]
        return min(t - t_min, t_max - t)
    if code == 3:
        return row[22]  # the lowest eigenvalue of K
    if code == 4:
        n = labels.shape[0]
        cell = options[9]
        two_pi = 2.0 * np.pi
        rows = np.empty(1, dtype=np.int64)
        cols = np.empty(1, dtype=np.int64)
        theta = (row[2] + np.pi) % two_pi - np.pi
        phi = (row[3] + np.pi) % two_pi - np.pi
        rows[0] = int(np.floor((((theta + np.pi) % two_pi - np.pi) + np.pi) / cell)) % n
        cols[0] = int(np.floor((((phi + np.pi) % two_pi - np.pi) + np.pi) / cell)) % n
        dist = np.empty(1)
        distances_to(labels, rows, cols, _NARROW, reach, dist)
        return options[8] - dist[0] * cell
    if code == 5:
        return min(row[35], row[36]) - options[2]
    if code == 6:
        return row[5] - options[3]
    if code == 7:
        return row[40] - options[4]
    if code == 9:
        return options[5] - np.hypot(row[0] - options[6], row[1] - options[7])
    return np.nan


@kernel(inline=True)
def _level_margin(p, z0, f0, level, ratio, code, options, labels, reach, row):  # type: ignore[no-untyped-def]
    """Margin ``code`` at ``level`` reached from ``z0`` at ``f0`` (-1 where the branch is not)."""
    if not step(p, z0, f0, level, ratio, STEP_DEPTH, row):
        return -1.0
    return margin(code, row, options, labels, reach)


@kernel()
def boundary_root(p, z0, f0, f_bad, ratio, code, options, labels, reach, xtol, rtol, out):  # type: ignore[no-untyped-def]
    """Where condition ``code`` crosses zero between ``z0`` at ``f0`` and ``f_bad`` [N].

    ``g(F)``: the margin at ``F`` reached from ``z0``, ``-1`` where no step reaches
    it. Returns ``(status, root)``: status 0 with the root of :func:`tdesign.roots.brentq`
    (``xtol``, ``rtol``, 100 iterations; the same steps) and its row in ``out``; 1 when
    ``g(f0) >= 0 > g(f_bad)`` fails (no sign change on the branch); 2 a NaN margin; 3 no
    convergence; 4 no step reaches the root.
    """
    row = np.empty(N_FIELDS)
    f_ok = f0
    g_ok = _level_margin(p, z0, f0, f_ok, ratio, code, options, labels, reach, row)
    g_bad = _level_margin(p, z0, f0, f_bad, ratio, code, options, labels, reach, row)
    if not (g_ok >= 0.0 > g_bad):
        return 1, np.nan
    # Brent's method as tdesign.roots.brentq runs it
    root = f_ok
    done = g_ok == 0
    state = np.empty(8)
    brent.start(f_ok, f_bad, g_ok, g_bad, state)
    for _ in range(100):
        if done:
            break
        done, root = brent.advance(state, xtol, rtol)
        if not done:
            state[4] = _level_margin(p, z0, f0, root, ratio, code, options, labels, reach, row)
            if state[4] != state[4]:
                return 2, np.nan
    if not done:
        return 3, np.nan
    if not step(p, z0, f0, root, ratio, STEP_DEPTH, out):
        return 4, np.nan
    return 0, root
