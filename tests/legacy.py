"""The numpy implementations that the compiled kernels replaced, kept as references.

Used by the tests (the kernels must give the same feasible sets and solutions) and by
``pipelines/bench.py`` (speed-ups measured side by side in one run). Not part of the package.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.design import Design
from tdesign.geometry import FloatArray, inverse_trig
from tdesign.lp import feasibility
from tdesign.workspace import _condition_scale, grid_axis

_CHUNK_ELEMENTS = 1 << 15


def _buffers(shape: tuple[int, ...]) -> tuple[FloatArray, npt.NDArray[np.bool_]]:
    size = int(np.prod(shape))
    have = _buffers.__dict__.get("floats")
    if have is None or have.shape[1] < size:
        _buffers.__dict__["floats"] = np.empty((9, size))
        _buffers.__dict__["bools"] = np.empty(size, dtype=bool)
    floats = _buffers.__dict__["floats"][:, :size].reshape(9, *shape)
    return floats, _buffers.__dict__["bools"][:size].reshape(shape)


def _grid_kernel_into(
    design: Design,
    ct: FloatArray,
    st: FloatArray,
    cp: FloatArray,
    sp: FloatArray,
    ok: npt.NDArray[np.bool_],
    well: npt.NDArray[np.bool_],
) -> None:
    """Closed-form feasibility from ``cos/sin`` of theta and phi, written into ``ok`` and ``well``.

    Cramer's rule on unnormalised cable vectors ``v_i = fixed_i - moving_i``: with
    ``s_i = t_i / L_i`` the balance is ``[v_i; r_i x v_i] s = (0, m g, 0)``, solved with the
    2x2 minors of the force-x and moment rows; ``t_i = L_i s_i`` (``L_0 = l0``). ``well``
    marks poses whose ``W`` is well conditioned (:data:`CONDITION_THRESHOLD`).

    ``ct, st`` and ``cp, sp`` broadcast to the shape of ``ok``: ``(m, 1)`` theta rows and
    ``(1, n)`` phi columns on a grid, so phi-only and theta-only terms are computed once per
    row or column; every per-pose operation writes into per-thread scratch buffers.
    """
    b0h, b1h = design.b0 / 2.0, design.b1 / 2.0
    h0, h1, l0, mg = design.h0, design.h1, design.l0, design.weight
    lo, hi = design.t_min, design.t_max
    v0x, v0y = -l0 * cp, -l0 * sp
    vy_phi = -h0 - l0 * sp
    bc, bs = b1h * ct, b1h * st
    buf, flag = _buffers(ok.shape)
    v1x, v1y, v2x, v2y, m1, m2, m0, w1, w2 = buf
    np.add(-b0h - l0 * cp, h1 * st + bc, out=v1x)
    np.add(b0h - l0 * cp, h1 * st - bc, out=v2x)
    np.add(vy_phi, bs - h1 * ct, out=v1y)
    np.subtract(vy_phi, bs + h1 * ct, out=v2y)
    np.multiply(bs, v1x, out=m1)
    np.multiply(bc, v1y, out=w1)
    np.subtract(m1, w1, out=m1)
    np.multiply(bc, v2y, out=m2)
    np.multiply(bs, v2x, out=w1)
    np.subtract(m2, w1, out=m2)
    np.multiply((-h1 * l0) * ct, cp, out=m0)
    np.multiply((-h1 * l0) * st, sp, out=w1)
    np.add(m0, w1, out=m0)
    # minor0 -> w1, minor1 -> m2, minor2 -> m1 (order matters: each input used before reuse)
    np.multiply(v1x, m2, out=w1)
    np.multiply(v2x, m1, out=w2)
    np.subtract(w1, w2, out=w1)
    np.multiply(v0x, m2, out=m2)
    np.multiply(v2x, m0, out=w2)
    np.subtract(m2, w2, out=m2)
    np.multiply(v0x, m1, out=m1)
    np.multiply(v1x, m0, out=w2)
    np.subtract(m1, w2, out=m1)
    # det -> m0
    np.multiply(v1y, m2, out=m0)
    np.multiply(v0y, w1, out=w2)
    np.subtract(m0, w2, out=m0)
    np.multiply(v2y, m1, out=w2)
    np.subtract(m0, w2, out=m0)
    # cable lengths -> v1x, v2x
    for vx, vy in ((v1x, v1y), (v2x, v2y)):
        np.multiply(vx, vx, out=vx)
        np.multiply(vy, vy, out=vy)
        np.add(vx, vy, out=vx)
        np.sqrt(vx, out=vx)
    np.multiply(v1x, v2x, out=w2)
    np.multiply(w2, _condition_scale(design) * l0, out=w2)
    np.abs(m0, out=v1y)
    np.greater(v1y, w2, out=well)
    with np.errstate(divide="ignore", invalid="ignore"):
        np.divide(mg, m0, out=m0)
        np.multiply(w1, m0, out=w1)
        np.multiply(w1, -l0, out=w1)  # t0
        np.multiply(m2, m0, out=m2)
        np.multiply(m2, v1x, out=m2)  # t1
        np.multiply(m1, m0, out=m1)
        np.multiply(m1, v2x, out=m1)
        np.negative(m1, out=m1)  # t2
    np.greater_equal(w1, lo, out=ok)
    for t, bound, cmp in ((w1, hi, np.less_equal), (m2, lo, np.greater_equal),
                          (m2, hi, np.less_equal), (m1, lo, np.greater_equal),
                          (m1, hi, np.less_equal)):
        cmp(t, bound, out=flag)
        np.logical_and(ok, flag, out=ok)



def classify_grid_numpy(design: Design, n: int, method: str = "auto") -> npt.NDArray[np.bool_]:
    """The old ``classify_grid(...).feasible``: numpy kernel in chunks, mirror, LP."""
    axis = grid_axis(n)
    ct, st = np.cos(axis)[:, None], np.sin(axis)[:, None]
    cp, sp = np.cos(axis)[None, :], np.sin(axis)[None, :]
    feasible = np.empty((n, n), dtype=bool)
    lp_needed = np.zeros((n, n), dtype=bool)
    mirror = n % 2 == 0
    first_row = n // 2 if mirror else 0
    rows_per_chunk = max(1, _CHUNK_ELEMENTS // n)
    for i in range(first_row, n, rows_per_chunk):
        rows = slice(i, min(n, i + rows_per_chunk))
        _grid_kernel_into(design, ct[rows], st[rows], cp, sp, feasible[rows], lp_needed[rows])
        if method == "auto":
            np.logical_not(lp_needed[rows], out=lp_needed[rows])
        else:
            lp_needed[rows] = False
    if mirror:
        half = n // 2
        cols = (half - 1 - np.arange(n)) % n
        for arr in (feasible, lp_needed):
            arr[:half] = arr[half:][::-1][:, cols]
    idx = np.nonzero(lp_needed)
    if idx[0].size:
        feasible[idx] = feasibility(design, axis[idx[0]], axis[idx[1]]).feasible
    return feasible


def classify_trig_numpy(
    design: Design, ct: FloatArray, st: FloatArray, cp: FloatArray, sp: FloatArray, method: str
) -> npt.NDArray[np.bool_]:
    """The old ``_classify_chunks`` on flat cosines and sines (one chunk after another)."""
    size = ct.size
    feasible = np.zeros(size, dtype=bool)
    lp_needed = np.zeros(size, dtype=bool)
    finite = np.isfinite(ct) & np.isfinite(cp)
    for i in range(0, size, _CHUNK_ELEMENTS):
        part = slice(i, min(size, i + _CHUNK_ELEMENTS))
        well = np.empty((1, part.stop - part.start), dtype=bool)
        _grid_kernel_into(design, ct[None, part], st[None, part], cp[None, part], sp[None, part],
                          feasible[None, part], well)
        if method == "auto":
            lp_needed[part] = ~well[0] & finite[part]
    feasible &= finite
    idx = np.nonzero(lp_needed)[0]
    if idx.size:
        feasible[idx] = feasibility(design, np.arctan2(st[idx], ct[idx]), np.arctan2(sp[idx], cp[idx])).feasible
    return feasible


def cartesian_numpy(design: Design, n: int, method: str = "auto") -> dict[str, Any]:
    """The old ``cartesian_workspace`` on its default window: ``feasible``, ``narrow``, ``reachable``."""
    radius = design.l0 + design.h1
    (x0, x1), (y0, y1) = (-radius, radius), (design.h0 - radius, design.h0 + radius)
    x = np.asarray(x0 + (np.arange(n) + 0.5) * ((x1 - x0) / n), dtype=float)
    y = np.asarray(y0 + (np.arange(n) + 0.5) * ((y1 - y0) / n), dtype=float)
    half = n // 2
    ct, st, cp, sp, valid = inverse_trig(design, x[half:, None], y[None, :])
    inside = np.flatnonzero(valid)
    flat = [a.reshape(-1)[inside] for a in (ct, st, cp, sp)]
    ok_flat = np.zeros(valid.size, dtype=bool)
    ok_flat[inside] = classify_trig_numpy(design, *flat, method)
    ok = ok_flat.reshape(valid.shape)
    with np.errstate(invalid="ignore"):
        antag = y[None, :, None] > (design.b1 / 2.0) * np.abs(st)

    def mirrored(right: Any) -> npt.NDArray[np.bool_]:
        full = np.empty((n, n), dtype=bool)
        full[half:] = right
        full[:half] = full[::-1][:half]
        return full

    return {"feasible": mirrored(ok.any(axis=-1)), "narrow": mirrored((ok & antag).any(axis=-1)),
            "reachable": mirrored(valid.any(axis=-1))}
