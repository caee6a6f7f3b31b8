"""The one decorator of every kernel: numba ``njit`` with the project's options."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba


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
