"""How many digits a table prints, and which values print as 0: the one digit policy.

Every CSV tdesign writes goes through :func:`tdesign.io.write_csv`, which formats its
numbers here, so that a table prints the digits that are the same on every machine and
nothing else. The policy, per kind of column:

* **Integers, booleans and text** are printed as they are (counts, flags, names).
* **Floats** are printed with :data:`SIGNIFICANT` (10) significant digits, a column
  named in :data:`COLUMN_DIGITS` with its own number. Why 10: the kernels are compiled
  without fast-math (no reassociation, no fused multiply-add), and numba's code for
  this CPU, its generic x86-64 code, one thread and two give the same bits (measured on
  the report's tables). What does differ between machines is a math library rounding a
  last bit differently: numpy's AVX-512 loops of ``exp``, ``log``, ``arctan2``,
  ``power`` against its AVX2 and baseline ones (the report does without them, see the
  Makefile), or another C library. Such a last bit moved the report's tables by at most 1.5e-14
  relative (numpy's loops swapped) and the committed optimisation history by 1.5e-12
  (another machine; root finders stop at 1e-12 relative, :mod:`tdesign.modulation`).
  Ten digits keep two decades above that and still show every digit a reader can use:
  the model's inputs have 4 digits, the paper's references 3-5. A value that falls on
  a rounding boundary can still flip in its 10th digit; ``make check-report`` shows it.
* **Round-off zeros**: a float whose magnitude is below :data:`ZERO_RELATIVE` (1e-11)
  times the largest magnitude of its column prints as ``0``. A capacity margin that is
  exactly 0 in exact arithmetic comes out as 3.0e-15 N on one machine and 3.0e-15 N
  with other digits on another; both are zero at the column's scale (0.1 N). In a
  column of text and numbers (a table with one metric per row, such as the optimum's
  comparison) the scale is the largest number of the row instead, since the rows hold
  different quantities. ``-0`` prints as ``0``.

A pipeline needs to do nothing to get this: it hands its frame to
:func:`tdesign.io.write_csv`. A column that needs fewer digits (the output of a
solver with a looser tolerance) is named in :data:`COLUMN_DIGITS` with the reason;
a pipeline that formats numbers into text itself (a table of sentences) uses
:func:`format_number` with the same policy, and :func:`format_residual` for a residual
that is checked against a tolerance.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "COLUMN_DIGITS",
    "PRINTED_RTOL",
    "RESIDUAL_FLOOR",
    "SIGNIFICANT",
    "ZERO_RELATIVE",
    "format_number",
    "format_residual",
    "stable_frame",
]

#: Significant digits of a float in a table [1] (see the module's notes for why).
SIGNIFICANT = 10
#: Largest relative difference between a float and its printed value: half a unit in the
#: last printed digit [1]. What a reader of a table (or a test) can rely on.
PRINTED_RTOL = 0.5 * 10.0 ** (1 - SIGNIFICANT)
#: A float below this times its column's (or row's) largest magnitude is round-off: printed 0 [1].
ZERO_RELATIVE = 1e-11
#: Columns printed with another number of significant digits, and why. Empty: every
#: table's floats are stable to :data:`SIGNIFICANT` digits as measured; a solver with a
#: looser tolerance adds its columns here (``{"column": (digits, "reason")}``).
COLUMN_DIGITS: dict[str, tuple[int, str]] = {}
#: Residuals far below their tolerance print as an upper bound: ``< RESIDUAL_FLOOR * tol``.
RESIDUAL_FLOOR = 1e-3


def _is_float(value: Any) -> bool:
    return isinstance(value, float | np.floating) and not isinstance(value, bool)


def format_number(value: float, digits: int = SIGNIFICANT, scale: float | None = None) -> str:
    """``value`` with ``digits`` significant digits; ``0`` when it is round-off at ``scale``.

    Parameters
    ----------
    value : float
    digits : int
        Significant digits [1].
    scale : float, optional
        The magnitude of the quantities ``value`` is compared with (its column's
        largest); ``value`` below ``ZERO_RELATIVE * scale`` prints as ``0``. Default:
        ``abs(value)`` (never zeroed).

    Examples
    --------
    >>> format_number(-65.66282042015)
    '-65.66282042'
    >>> format_number(3.0267e-15, scale=0.105)
    '0'
    >>> format_number(-0.0)
    '0'
    """
    v = float(value)
    if not math.isfinite(v):
        return repr(v)  # the writer refuses these before formatting; kept explicit
    limit = ZERO_RELATIVE * (abs(v) if scale is None else float(scale))
    if v == 0.0 or abs(v) < limit:
        return "0"
    return f"{v:.{int(digits)}g}"


def format_residual(value: float, tolerance: float) -> str:
    """A residual checked against ``tolerance``: 3 digits, or ``< bound`` when it is round-off.

    A residual below ``RESIDUAL_FLOOR * tolerance`` is the arithmetic's round-off, whose
    digits differ between machines; it prints as the bound it is under (``< 1e-15``),
    which is the same everywhere. A larger residual prints with 3 significant digits.

    Examples
    --------
    >>> format_residual(1.387779e-17, 1e-12)
    '< 1e-15'
    >>> format_residual(2.5e-13, 1e-12)
    '2.5e-13'
    """
    v, tol = abs(float(value)), float(tolerance)
    floor = RESIDUAL_FLOOR * tol
    if v < floor:
        return f"< {floor:.0e}".replace("e-0", "e-").replace("e+0", "e+")
    return f"{v:.3g}"


def stable_frame(frame: pd.DataFrame, digits: Mapping[str, int] | None = None) -> pd.DataFrame:
    """The table with every float formatted by the policy (text), other cells as they are.

    Parameters
    ----------
    frame : pandas.DataFrame
    digits : mapping, optional
        Significant digits per column, over :data:`COLUMN_DIGITS` and :data:`SIGNIFICANT`.

    Returns
    -------
    pandas.DataFrame
        Same columns and rows; float cells are strings, which ``pandas.read_csv`` reads
        back as numbers.
    """
    import pandas as pd

    own = dict(digits or {})

    def n_of(name: Any) -> int:
        if name in own:
            return int(own[name])
        if name in COLUMN_DIGITS:
            return COLUMN_DIGITS[name][0]
        return SIGNIFICANT

    out = frame.copy()
    mixed = [c for c in frame.columns if frame[c].dtype == object]
    row_scale = np.zeros(len(frame))
    for c in mixed:
        mags = np.array([abs(float(v)) if _is_float(v) and math.isfinite(v) else 0.0 for v in frame[c]])
        row_scale = np.maximum(row_scale, mags) if len(mags) else row_scale
    for c in frame.columns:
        col = frame[c]
        if pd.api.types.is_float_dtype(col.dtype):
            values = col.to_numpy(dtype=float)
            finite = values[np.isfinite(values)]
            scale = float(np.abs(finite).max()) if finite.size else 0.0
            out[c] = pd.Series(
                [format_number(v, n_of(c), scale) for v in values], index=frame.index, dtype=object
            )
        elif c in mixed:
            out[c] = pd.Series(
                [format_number(v, n_of(c), s) if _is_float(v) else v
                 for v, s in zip(col, row_scale, strict=True)],
                index=frame.index, dtype=object,
            )
    return out
