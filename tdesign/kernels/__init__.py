"""Compiled numerical core (numba): one kernel per formula, on plain floats and arrays.

The kernels know nothing of :class:`tdesign.design.Design`: a design comes in as the flat
parameter vector of :func:`design_params`. The checked, batch-first wrappers live in the
modules that own each concept (:mod:`tdesign.workspace`, :mod:`tdesign.kinetostatics`);
tests compare every kernel with a slow, obvious version.

Kernels are compiled on first use and cached on disk (``cache=True``), so a fresh
install compiles each once. Parallel kernels (``prange`` over grid rows) come with a
serial twin that is used when one kernel thread is asked for (:func:`limit_threads`),
as the sweep workers do: they share the cores between processes instead.
"""

from __future__ import annotations

import os
import sys

import numpy as np

from tdesign.geometry import FloatArray

__all__ = ["PARAMS", "design_params", "kernel_threads", "kernels_cached", "limit_threads"]

#: Order of the entries of :func:`design_params`.
PARAMS: tuple[str, ...] = (
    "b0", "b1", "h0", "h1", "l0", "weight", "t_min", "t_max", "k_central", "k_lateral",
)


_PARAMS_CACHE: dict[int, tuple[object, FloatArray]] = {}


def design_params(design: object) -> FloatArray:
    """The design as the flat float vector the kernels take, in the order of :data:`PARAMS`.

    Read-only and cached per design object (designs are frozen; the cache holds the design,
    so its ``id`` stays its own).
    """
    hit = _PARAMS_CACHE.get(id(design))
    if hit is not None and hit[0] is design:
        return hit[1]
    out = np.array([float(getattr(design, name)) for name in PARAMS], dtype=float)
    out.flags.writeable = False
    if len(_PARAMS_CACHE) >= 256:
        _PARAMS_CACHE.clear()
    _PARAMS_CACHE[id(design)] = (design, out)
    return out


def limit_threads(n: int) -> None:
    """Run the compiled kernels of this thread on at most ``n`` threads.

    Sets ``NUMBA_NUM_THREADS`` when numba is not imported yet (a fresh worker process),
    else :func:`numba.set_num_threads` for the calling thread.
    """
    n = max(1, int(n))
    if "numba" not in sys.modules:
        os.environ["NUMBA_NUM_THREADS"] = str(n)
        return
    import numba

    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]


def kernel_threads() -> int:
    """Threads the parallel kernels of the calling thread use."""
    import numba

    return int(numba.get_num_threads())


def kernels_cached() -> bool:
    """True when the grid kernel has been compiled and cached on disk (numba's index file).

    False on a fresh install or with a new ``NUMBA_CACHE_DIR``: the first grid then
    compiles the kernels it needs (about a minute for all of them).
    """
    from tdesign.kernels import grid as kg

    cache = getattr(getattr(kg.grid_rows_serial, "_cache", None), "_cache_file", None)
    path = getattr(cache, "_index_path", None)  # numba's own name of the cache index
    from pathlib import Path

    return path is None or Path(path).exists()
