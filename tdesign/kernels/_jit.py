"""The one decorator of every kernel: numba ``njit`` with the project's options."""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Callable
from typing import Any

import numba


def _skip_blas_probe() -> None:
    """Load numba's array functions without the BLAS probe that imports all of ``scipy.linalg``.

    numba imports ``numba.np.arraymath`` when the first kernel runs, and that module asks
    whether BLAS is there by importing ``scipy.linalg`` (0.15-0.3 s, more than every kernel
    a one-shot command loads). No kernel here calls BLAS; scipy is a dependency, so the
    probe's answer is known. The real probe is put back at once: a kernel that did use
    BLAS would import ``scipy.linalg`` when it is compiled, as before.
    """
    if "numba.np.arraymath" in sys.modules or importlib.util.find_spec("scipy") is None:
        return
    import numba.np.linalg as linalg

    probe = getattr(linalg, "ensure_blas", None)
    if probe is None:  # pragma: no cover - another numba: leave it alone
        return
    linalg.ensure_blas = lambda: None
    try:
        import numba.np.arraymath as arraymath
    finally:
        linalg.ensure_blas = probe
    arraymath.ensure_blas = probe  # type: ignore[attr-defined]


_skip_blas_probe()


def kernel(*, parallel: bool = False, inline: bool = False) -> Callable[[Callable[..., Any]], Any]:
    """Compile a function with numba: cached on disk, numpy's float error model, no GIL.

    Parameters
    ----------
    parallel : bool
        Compile ``prange`` loops to threads.
    inline : bool
        Inline into the calling kernels (small per-pose helpers).
    """
    return numba.njit(
        cache=True, error_model="numpy", nogil=True, parallel=parallel,
        inline="always" if inline else "never",
    )
