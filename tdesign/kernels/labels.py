"""Connected components of a mask on the torus, from its runs (no label image).

A row's *runs* are its maximal stretches of set cells. Two runs of neighbouring rows
(row 0 and row n-1 included: the theta seam) touch when they share a column; the first
and the last run of a row touch when they reach column 0 and column m-1 (the phi seam).
Union-find over the runs gives the components with memory in the number of runs, not of
cells, so masks of 20000 x 20000 cells are labelled in a few hundred megabytes.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from tdesign.kernels._jit import kernel


@kernel(inline=True)
def _count_row(mask, counts, i):  # type: ignore[no-untyped-def]
    c = 0
    prev = False
    for j in range(mask.shape[1]):
        cur = mask[i, j]
        if cur and not prev:
            c += 1
        prev = cur
    counts[i] = c


@kernel(parallel=True)
def row_runs(mask, counts):  # type: ignore[no-untyped-def]
    """Runs per row, in parallel (a separate function from its serial twin for the cache)."""
    for i in prange(mask.shape[0]):
        _count_row(mask, counts, i)


@kernel()
def row_runs_serial(mask, counts):  # type: ignore[no-untyped-def]
    """Runs per row."""
    for i in range(mask.shape[0]):
        _count_row(mask, counts, i)


@kernel(inline=True)
def _fill_row(mask, offsets, start, stop, i):  # type: ignore[no-untyped-def]
    k = offsets[i]
    prev = False
    for j in range(mask.shape[1]):
        cur = mask[i, j]
        if cur and not prev:
            start[k] = j
        elif prev and not cur:
            stop[k] = j
            k += 1
        prev = cur
    if prev:
        stop[k] = mask.shape[1]


@kernel(parallel=True)
def fill_runs(mask, offsets, start, stop):  # type: ignore[no-untyped-def]
    """``[start, stop)`` of every run, row by row from ``offsets``, in parallel."""
    for i in prange(mask.shape[0]):
        _fill_row(mask, offsets, start, stop, i)


@kernel()
def fill_runs_serial(mask, offsets, start, stop):  # type: ignore[no-untyped-def]
    """``[start, stop)`` of every run, row by row from ``offsets``."""
    for i in range(mask.shape[0]):
        _fill_row(mask, offsets, start, stop, i)


@kernel(inline=True)
def _find(parent, a):  # type: ignore[no-untyped-def]
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@kernel(inline=True)
def _union(parent, a, b):  # type: ignore[no-untyped-def]
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra < rb:
        parent[rb] = ra
    elif rb < ra:
        parent[ra] = rb


@kernel()
def _join_rows(parent, offsets, start, stop, i, j):  # type: ignore[no-untyped-def]
    a, a_end = offsets[i], offsets[i + 1]
    b, b_end = offsets[j], offsets[j + 1]
    while a < a_end and b < b_end:
        if start[a] < stop[b] and start[b] < stop[a]:
            _union(parent, a, b)
        if stop[a] < stop[b]:
            a += 1
        else:
            b += 1


@kernel()
def components_of_runs(offsets, start, stop, width):  # type: ignore[no-untyped-def]
    """Component of every run, numbered 0.. in the order of their first run (row-major)."""
    n = offsets.size - 1
    runs = start.size
    parent = np.arange(runs)
    for i in range(n):
        if i > 0:
            _join_rows(parent, offsets, start, stop, i, i - 1)
        elif n > 1:
            _join_rows(parent, offsets, start, stop, 0, n - 1)
        first, last = offsets[i], offsets[i + 1] - 1
        if last > first and start[first] == 0 and stop[last] == width:
            _union(parent, first, last)
    comp = np.empty(runs, dtype=np.int64)
    count = 0
    for r in range(runs):
        root = _find(parent, r)
        if root == r:
            comp[r] = count
            count += 1
        else:
            comp[r] = comp[root]  # a root precedes its members (unions keep the smaller)
    return comp, count


@kernel()
def run_stats(offsets, start, stop, comp, count, weight, width):  # type: ignore[no-untyped-def]
    """Cells, cells with ``weight`` set, and first cell (row-major) of every component."""
    cells = np.zeros(count, dtype=np.int64)
    weighted = np.zeros(count, dtype=np.int64)
    first = np.full(count, -1, dtype=np.int64)
    for i in range(offsets.size - 1):
        for r in range(offsets[i], offsets[i + 1]):
            c = comp[r]
            cells[c] += stop[r] - start[r]
            for j in range(start[r], stop[r]):
                weighted[c] += weight[i, j]
            if first[c] < 0:
                first[c] = i * width + start[r]
    return cells, weighted, first


@kernel()
def circular_arcs(comp, lo, hi, count, n):  # type: ignore[no-untyped-def]
    """Shortest arc covering the cells ``[lo, hi)`` of each component on a circle of ``n``.

    ``comp``, ``lo``, ``hi`` sorted by ``(comp, lo)``. Returns ``(first, empty)``: the cell
    after the longest circular gap and that gap's length (0: the whole circle); the first
    longest gap after the lowest occupied cell wins ties.
    """
    first_out = np.zeros(count, dtype=np.int64)
    gap_out = np.zeros(count, dtype=np.int64)
    k = 0
    total = comp.size
    while k < total:
        c = comp[k]
        lowest = lo[k]
        cover = hi[k]
        best_gap = -1
        best_first = lowest
        k += 1
        while k < total and comp[k] == c:
            if lo[k] > cover:
                gap = lo[k] - cover
                if gap > best_gap:
                    best_gap = gap
                    best_first = lo[k]
            cover = max(cover, hi[k])
            k += 1
        wrap = lowest + n - cover
        if wrap > best_gap:
            best_gap = wrap
            best_first = lowest
        first_out[c] = best_first
        gap_out[c] = best_gap
    return first_out, gap_out


@kernel()
def label_runs(labels):  # type: ignore[no-untyped-def]
    """Runs of equal non-zero labels, row by row: ``(offsets, start, stop, comp)``.

    ``comp`` is the label minus one; ``offsets[i]:offsets[i+1]`` are the runs of row ``i``.
    """
    n, m = labels.shape
    offsets = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        c = 0
        prev = 0
        for j in range(m):
            cur = labels[i, j]
            if cur != 0 and cur != prev:
                c += 1
            prev = cur
        offsets[i + 1] = offsets[i] + c
    total = offsets[n]
    start = np.empty(total, dtype=np.int64)
    stop = np.empty(total, dtype=np.int64)
    comp = np.empty(total, dtype=np.int64)
    for i in range(n):
        k = offsets[i] - 1
        prev = 0
        for j in range(m):
            cur = labels[i, j]
            if cur != prev:
                if prev != 0:
                    stop[k] = j
                if cur != 0:
                    k += 1
                    start[k] = j
                    comp[k] = cur - 1
            prev = cur
        if prev != 0:
            stop[k] = m
    return offsets, start, stop, comp


@kernel()
def paint(offsets, start, stop, comp, out):  # type: ignore[no-untyped-def]
    """The label image of runs: ``comp + 1`` on every run, ``0`` elsewhere."""
    for i in range(offsets.size - 1):
        for j in range(out.shape[1]):
            out[i, j] = 0
        for r in range(offsets[i], offsets[i + 1]):
            for j in range(start[r], stop[r]):
                out[i, j] = comp[r] + 1


@kernel()
def torus_runs(mask):  # type: ignore[no-untyped-def]
    """Runs of ``mask`` and their components on the torus: ``(offsets, start, stop, comp, count)``.

    Components are numbered ``0..count-1`` by their first cell (row-major).
    """
    counts = np.empty(mask.shape[0], dtype=np.int64)
    row_runs_serial(mask, counts)
    offsets = np.zeros(mask.shape[0] + 1, dtype=np.int64)
    for i in range(mask.shape[0]):
        offsets[i + 1] = offsets[i] + counts[i]
    start = np.empty(offsets[-1], dtype=np.int64)
    stop = np.empty(offsets[-1], dtype=np.int64)
    fill_runs_serial(mask, offsets, start, stop)
    comp, count = components_of_runs(offsets, start, stop, mask.shape[1])
    return offsets, start, stop, comp, count


@kernel()
def nearest_labels(labels, rows, cols, reach, none, fallback, out):  # type: ignore[no-untyped-def]
    """Label of the nearest cell (centre distance, on the torus) that is not ``none``.

    For the cells ``(rows[k], cols[k])``: the cell's own label unless it is ``none``; else
    that of the nearest cell within ``reach`` cells (the first in row-major order of the
    window among equally near ones), else ``fallback``.
    """
    n, m = labels.shape
    for k in range(rows.size):
        i, j = rows[k], cols[k]
        own = labels[i, j]
        if own != none:
            out[k] = own
            continue
        best = reach * reach + 1
        found = fallback
        for di in range(-reach, reach + 1):
            for dj in range(-reach, reach + 1):
                d2 = di * di + dj * dj
                if d2 < best:
                    v = labels[(i + di) % n, (j + dj) % m]
                    if v != none:
                        best = d2
                        found = v
        out[k] = found


@kernel()
def disc_codes(theta, phi, ok, centres, codes, radius, out):  # type: ignore[no-untyped-def]
    """``out[k] = codes[c]`` where pose ``k`` is ``ok`` and within ``radius`` of ``centres[c]``.

    Distances on the flat torus, ``hypot(|wrap(d theta)|, |wrap(d phi)|)`` [rad]; a later
    centre wins over an earlier one.
    """
    for k in range(theta.size):
        if not ok[k]:
            continue
        for c in range(centres.shape[0]):
            dt = _torus_gap(theta[k], centres[c, 0])
            if dt > radius:  # then hypot(dt, dp) >= dt > radius too: skip the rest
                continue
            dp = _torus_gap(phi[k], centres[c, 1])
            if np.hypot(dt, dp) <= radius:
                out[k] = codes[c]


@kernel(inline=True)
def _torus_gap(a, b):  # type: ignore[no-untyped-def]
    """``|wrap(a - b)|`` [rad], with ``wrap(x) = (x + pi) % 2 pi - pi``; the remainder is
    skipped where it is the identity (the same result, bit for bit)."""
    two_pi = 2.0 * np.pi
    x = a - b + np.pi
    if x < 0.0 or x >= two_pi or x != x:
        x = x % two_pi
    return abs(x - np.pi)


@kernel()
def distances_to(labels, rows, cols, target, reach, out):  # type: ignore[no-untyped-def]
    """Distance in cells from ``(rows[k], cols[k])`` to the nearest cell labelled ``target``.

    On the torus, between cell centres; ``0`` on such a cell, ``inf`` beyond ``reach`` cells.
    """
    n, m = labels.shape
    for k in range(rows.size):
        i, j = rows[k], cols[k]
        if labels[i, j] == target:
            out[k] = 0.0
            continue
        best = reach * reach + 1
        for di in range(-reach, reach + 1):
            for dj in range(-reach, reach + 1):
                d2 = di * di + dj * dj
                if d2 < best and labels[(i + di) % n, (j + dj) % m] == target:
                    best = d2
        out[k] = np.sqrt(float(best)) if best <= reach * reach else np.inf
