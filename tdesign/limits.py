"""Size limits: every size parameter checked against an estimate of memory and time.

One place for the estimates. A grid, resolution, number of points or of samples is
refused before any work starts, with a one-line :class:`~tdesign.errors.InputError`
that states the limit and why. The per-cell figures are measured on the classifier
and the curve tracer as they are (peak resident memory and wall time, 2 cores) and must
follow them when those change.
"""

from __future__ import annotations

import os
from pathlib import Path

from tdesign.errors import InputError

__all__ = [
    "CURVE_BYTES_PER_NODE",
    "MAX_DESIGNS",
    "MAX_SECONDS",
    "WORKSPACE_BYTES_PER_CELL",
    "WORKSPACE_SECONDS_PER_CELL",
    "available_memory",
    "check_designs",
    "check_grid",
    "check_resolution",
]

#: Peak memory of a workspace classification per torus cell [bytes]: the compiled kernels
#: with one-byte states and block-wise regions peak at 818 MB for grid 8000 and 3.76 GB for
#: grid 20000 (``make bench``), about 9.4 bytes a cell.
WORKSPACE_BYTES_PER_CELL = 10
#: Wall time of a workspace classification per torus cell [s].
WORKSPACE_SECONDS_PER_CELL = 1e-6
#: Peak memory of the curve tracer per grid node [bytes].
CURVE_BYTES_PER_NODE = 270
#: Designs in one sweep: the plan, its journal and its table grow with each (about 1 kB).
MAX_DESIGNS = 1_000_000
#: Longest single computation accepted [s].
MAX_SECONDS = 24 * 3600.0


def available_memory() -> int:
    """Memory the system can give this process now [bytes] (MemAvailable, else physical)."""
    try:
        for line in Path("/proc/meminfo").read_text(encoding="ascii").splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError):  # pragma: no cover - not POSIX
        return 1 << 40


def _size(nbytes: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes / 1e3:.3g} kB"


def _duration(seconds: float) -> str:
    return f"{seconds / 3600:.3g} h" if seconds >= 3600 else f"{seconds:.3g} s"


def _check_memory(key: str, need: float, what: str) -> None:
    have = available_memory()
    if need > have:
        raise InputError(key, f"needs about {_size(need)} of memory ({what}), more than the {_size(have)} available")


def check_grid(key: str, grid: int, copies: int = 1) -> int:
    """Refuse a workspace grid whose ``copies`` (parallel workers) would not fit or not end.

    Parameters
    ----------
    key : str
        The option or spec key, for the message (``--grid``).
    grid : int
        Cells per axis of the torus grid.
    copies : int
        Classifications running at once (local workers).
    """
    if grid < 2:
        raise InputError(key, f"must be at least 2, got {grid}")
    cells = float(grid) ** 2
    seconds = cells * WORKSPACE_SECONDS_PER_CELL
    if seconds > MAX_SECONDS:
        raise InputError(
            key,
            f"grid {grid} would take about {_duration(seconds)} "
            f"({WORKSPACE_SECONDS_PER_CELL * 1e6:g} us a cell), more than the {_duration(MAX_SECONDS)} limit",
        )
    per = f"{WORKSPACE_BYTES_PER_CELL} bytes a cell" + (f", {copies} workers" if copies > 1 else "")
    _check_memory(key, cells * WORKSPACE_BYTES_PER_CELL * max(1, copies), f"grid {grid}, {per}")
    return grid


def check_resolution(key: str, resolution: int) -> int:
    """Refuse a curve-tracing resolution (nodes per angle) that would not fit in memory."""
    nodes = float(resolution) ** 2
    _check_memory(key, nodes * CURVE_BYTES_PER_NODE, f"resolution {resolution}, {CURVE_BYTES_PER_NODE} bytes a node")
    return resolution


def check_designs(key: str, designs: float) -> int:
    """Refuse a sweep of more than :data:`MAX_DESIGNS` designs (counted before expansion)."""
    if designs > MAX_DESIGNS:
        count = f"{designs:.3g}" if designs >= 1e15 else f"{int(designs)}"
        raise InputError(
            key,
            f"{count} designs exceed the limit of {MAX_DESIGNS} a sweep (the plan and its "
            "journal hold about 1 kB a design); split the sweep",
        )
    return int(designs)
