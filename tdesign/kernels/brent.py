"""One iteration of Brent's method (scipy's ``brentq.c``), for Python and compiled callers.

The state of the bracket is a float vector ``(xpre, xcur, xblk, fpre, fcur, fblk, spre,
scur)`` (:func:`start`); :func:`advance` takes it to the next point to evaluate, or says
the root is found. :func:`tdesign.roots.brentq` drives it with a Python function, the
modulation's kernels (:mod:`tdesign.kernels.continuation`) with a compiled one.
"""

from __future__ import annotations

import numpy as np

from tdesign.kernels._jit import kernel

#: Entries of the state vector.
STATE: tuple[str, ...] = ("xpre", "xcur", "xblk", "fpre", "fcur", "fblk", "spre", "scur")


@kernel(inline=True)
def start(a, b, fa, fb, state):  # type: ignore[no-untyped-def]
    """The state of the bracket ``[a, b]`` with ``f(a) = fa``, ``f(b) = fb`` of opposite signs."""
    state[0], state[1], state[2] = a, b, 0.0
    state[3], state[4], state[5] = fa, fb, 0.0
    state[6], state[7] = 0.0, 0.0


@kernel()
def advance(state, xtol, rtol):  # type: ignore[no-untyped-def]
    """One step: ``(True, root)`` when the root is within ``xtol + rtol |x|``; else
    ``(False, x)`` with the next point to evaluate (put ``f(x)`` into ``state[4]``)."""
    xpre, xcur, xblk, fpre, fcur, fblk, spre, scur = (
        state[0], state[1], state[2], state[3], state[4], state[5], state[6], state[7])
    if fpre != 0 and fcur != 0 and np.copysign(1.0, fpre) != np.copysign(1.0, fcur):
        xblk, fblk = xpre, fpre
        spre = scur = xcur - xpre
    if abs(fblk) < abs(fcur):
        xpre, xcur, xblk = xcur, xblk, xcur
        fpre, fcur, fblk = fcur, fblk, fcur
    delta = (xtol + rtol * abs(xcur)) / 2
    sbis = (xblk - xcur) / 2
    if fcur == 0 or abs(sbis) < delta:
        return True, xcur
    if abs(spre) > delta and abs(fcur) < abs(fpre):
        if xpre == xblk:
            stry = -fcur * (xcur - xpre) / (fcur - fpre)  # interpolate
        else:
            dpre = (fpre - fcur) / (xpre - xcur)  # extrapolate
            dblk = (fblk - fcur) / (xblk - xcur)
            stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
        if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):
            spre, scur = scur, stry  # good short step
        else:
            spre = scur = sbis
    else:
        spre = scur = sbis
    xpre, fpre = xcur, fcur
    xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
    state[0], state[1], state[2], state[3], state[4], state[5], state[6], state[7] = (
        xpre, xcur, xblk, fpre, fcur, fblk, spre, scur)
    return False, xcur
