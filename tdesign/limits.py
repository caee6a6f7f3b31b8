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
    "CAPACITY_BYTES_PER_CELL",
    "CSV_BYTES_PER_CELL",
    "CSV_FILE_BYTES_PER_CELL",
    "CURVE_BYTES_PER_NODE",
    "MAX_DESIGNS",
    "MAX_SECONDS",
    "MIN_PRECISION",
    "WORKSPACE_BYTES_PER_CELL",
    "WORKSPACE_SECONDS_PER_CELL",
    "WRENCH_BYTES_PER_CELL",
    "available_memory",
    "bytes_per_cell",
    "check_designs",
    "check_disk",
    "check_evaluations",
    "check_grid",
    "check_precision",
    "check_resolution",
    "check_samples",
    "metrics_bytes_per_cell",
]

# Peak memory per torus cell [bytes]: the slope of the peak resident memory between grids
# 800 and 1600 of fig5 (0.64 and 2.56 million cells; the ~200 MB of the interpreter and
# its libraries are the intercept), measured with ``/usr/bin/time -f %M`` on the commands
# as they are. They must follow the code when it changes.

#: A workspace classification: the compiled kernels with one-byte states and block-wise
#: regions peak at 818 MB for grid 8000 and 3.76 GB for grid 20000, about 9.4 bytes a cell.
WORKSPACE_BYTES_PER_CELL = 10
#: A wrench-feasible workspace (``--wrench``, ``--force-disc``): 298 MB at 800, 618 MB at
#: 1600, 167 bytes a cell.
WRENCH_BYTES_PER_CELL = 170
#: A capacity map (``capacity``, the ``capacity`` metric group): 242 MB at 800, 412 MB at
#: 1600, 89 bytes a cell.
CAPACITY_BYTES_PER_CELL = 90
#: A per-cell CSV table on top of the computation (``workspace --csv``, ``capacity --csv``):
#: the frame and its text, 481 MB at 800, 1093 MB at 1600 (workspace), 318 bytes a cell.
CSV_BYTES_PER_CELL = 320
#: The per-cell CSV on disk: 125 bytes a cell (workspace, 10 columns; capacity, 7 columns: 77).
CSV_FILE_BYTES_PER_CELL = 125
#: Wall time of a workspace classification per torus cell [s].
WORKSPACE_SECONDS_PER_CELL = 1e-6
#: Peak memory of the curve tracer per grid node [bytes].
CURVE_BYTES_PER_NODE = 270
#: Designs in one sweep, samples of one tolerance study, evaluations of one optimisation:
#: the plan, its journal and its table grow with each (about 1 kB).
MAX_DESIGNS = 1_000_000
#: Longest single computation accepted [s].
MAX_SECONDS = 24 * 3600.0
#: Smallest relative gap a certified workspace may be asked for: the bounds are sums of up
#: to millions of box areas in double precision, whose rounding alone is about 1e-12 of
#: the area.
MIN_PRECISION = 1e-12


def bytes_per_cell(wrench: bool = False, capacity: bool = False, csv: bool = False) -> int:
    """Peak memory of one torus cell [bytes] for a computation with these parts."""
    per = WORKSPACE_BYTES_PER_CELL
    if capacity:
        per = max(per, CAPACITY_BYTES_PER_CELL)
    if wrench:
        per = max(per, WRENCH_BYTES_PER_CELL)
    return per + (CSV_BYTES_PER_CELL if csv else 0)


def metrics_bytes_per_cell(metrics: object, wrench: object = None) -> int:
    """Peak memory of one cell of :func:`tdesign.metrics.evaluate` with these metric groups."""
    groups = tuple(metrics) if isinstance(metrics, tuple | list) else ()
    capacity = "capacity" in groups
    return bytes_per_cell(wrench=capacity and wrench is not None, capacity=capacity)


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


def check_grid(
    key: str, grid: int, copies: int = 1, per_cell: int = WORKSPACE_BYTES_PER_CELL
) -> int:
    """Refuse a workspace grid whose ``copies`` (parallel workers) would not fit or not end.

    Parameters
    ----------
    key : str
        The option or spec key, for the message (``--grid``).
    grid : int
        Cells per axis of the torus grid.
    copies : int
        Classifications running at once (local workers).
    per_cell : int
        Peak memory a cell costs in this computation [bytes] (:func:`bytes_per_cell`).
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
    per = f"{per_cell} bytes a cell" + (f", {copies} workers" if copies > 1 else "")
    _check_memory(key, cells * per_cell * max(1, copies), f"grid {grid}, {per}")
    return grid


def check_disk(key: str, path: object, nbytes: float) -> None:
    """Refuse an output of about ``nbytes`` that the free space of its folder cannot hold."""
    import shutil

    text = str(path)
    if text == "-":
        return
    folder = Path(os.path.realpath(text)).parent
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return  # the output check reports a missing folder
    if nbytes > free:
        raise InputError(key, f"would be about {_size(nbytes)}, more than the {_size(free)} free in {folder}")


def check_resolution(key: str, resolution: int) -> int:
    """Refuse a curve-tracing resolution (nodes per angle) that would not fit in memory."""
    nodes = float(resolution) ** 2
    _check_memory(key, nodes * CURVE_BYTES_PER_NODE, f"resolution {resolution}, {CURVE_BYTES_PER_NODE} bytes a node")
    return resolution


def check_samples(key: str, samples: float) -> int:
    """Refuse a tolerance study of more than :data:`MAX_DESIGNS` samples."""
    if samples > MAX_DESIGNS:
        raise InputError(
            key,
            f"{samples:.3g} samples exceed the limit of {MAX_DESIGNS} a study (each is a design of "
            "the sweep: about 1 kB in the plan and its journal); split the study",
        )
    return int(samples)


def check_evaluations(key: str, evaluations: float, what: str) -> int:
    """Refuse an optimisation whose budget of ``evaluations`` exceeds :data:`MAX_DESIGNS`."""
    if evaluations > MAX_DESIGNS:
        raise InputError(
            key,
            f"{what} gives up to {evaluations:.3g} evaluations, more than the limit of "
            f"{MAX_DESIGNS} (each is a design's metrics, the history about 1 kB an evaluation)",
        )
    return int(evaluations)


def check_precision(key: str, precision: float) -> float:
    """Refuse a certified precision outside ``[MIN_PRECISION, 1)``."""
    if not (MIN_PRECISION <= precision < 1.0):
        raise InputError(
            key,
            f"must be in [{MIN_PRECISION:g}, 1), got {precision!r} (below {MIN_PRECISION:g} the "
            "rounding of the bounds themselves exceeds the gap)",
        )
    return float(precision)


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
