"""Numeric curves on the torus: on the zero sets, cut at the seams, flagged correctly."""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.curves import BOUNDARY_KINDS, KINDS, CurveSet, boundary_function, trace_curves
from tdesign.design import Design
from tdesign.errors import InputError
from tdesign.geometry import wrap_angle
from tdesign.statics import tensions

RESOLUTION = 360
STEP = 2 * np.pi / RESOLUTION


@pytest.fixture(scope="module")
def fig1a_curves() -> CurveSet:
    from tdesign.design import BUILTIN_DESIGNS

    return trace_curves(BUILTIN_DESIGNS["fig1a"], RESOLUTION)


@pytest.fixture(scope="module")
def fig5_curves() -> CurveSet:
    from tdesign.design import BUILTIN_DESIGNS

    return trace_curves(BUILTIN_DESIGNS["fig5"], RESOLUTION)


def _scale(design: Design, kind: str) -> float:
    g = np.linspace(-np.pi, np.pi, 181)
    th, ph = np.meshgrid(g, g, indexing="ij")
    return float(np.max(np.abs(boundary_function(design, kind, th, ph))))


@pytest.mark.parametrize("which", ["fig1a", "fig5"])
@pytest.mark.parametrize("kind", [k for k in KINDS if k != "serial"])
def test_curve_points_are_zeros_of_the_smooth_function(
    which: str, kind: str, fig1a_curves: CurveSet, fig5_curves: CurveSet
) -> None:
    curves = fig1a_curves if which == "fig1a" else fig5_curves
    pieces = curves.by_kind(kind)
    assert pieces
    th = np.concatenate([p.theta for p in pieces])
    ph = np.concatenate([p.phi for p in pieces])
    f = boundary_function(curves.design, kind, th, ph)
    # |f| relative to the function's scale on the torus; 1e-6 is the tracer's own cut-off,
    # the typical point is at rounding level.
    rel = np.abs(f) / _scale(curves.design, kind)
    np.testing.assert_array_less(rel, 1e-6)
    assert np.median(rel) < 1e-10


def test_serial_lines_cover_both_lines_across_the_seams(fig1a_curves: CurveSet) -> None:
    pieces = fig1a_curves.by_kind("serial")
    length = sum(float(np.sum(np.hypot(np.diff(p.theta), np.diff(p.phi)))) for p in pieces)
    # phi = theta +- pi/2 on the torus: two closed lines of length 2 pi sqrt(2) each.
    np.testing.assert_allclose(length, 4 * np.pi * np.sqrt(2), rtol=1e-9)


def test_serial_lines_are_exact(fig1a_curves: CurveSet, fig1a: Design) -> None:
    pieces = fig1a_curves.by_kind("serial")
    th = np.concatenate([p.theta for p in pieces])
    ph = np.concatenate([p.phi for p in pieces])
    offset = np.abs(wrap_angle(ph - th))
    np.testing.assert_allclose(offset, np.pi / 2, rtol=0, atol=1e-12)
    x = np.concatenate([p.x for p in pieces])
    y = np.concatenate([p.y for p in pieces])
    radius = np.hypot(x, y - fig1a.h0)
    on_circle = np.minimum(np.abs(radius - (fig1a.l0 + fig1a.h1)), np.abs(radius - abs(fig1a.l0 - fig1a.h1)))
    np.testing.assert_allclose(on_circle, 0.0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("which", ["fig1a", "fig5"])
def test_no_segment_spans_the_torus(which: str, fig1a_curves: CurveSet, fig5_curves: CurveSet) -> None:
    curves = fig1a_curves if which == "fig1a" else fig5_curves
    for p in curves.polylines:
        assert np.all(np.abs(p.theta) <= np.pi)
        assert np.all(np.abs(p.phi) <= np.pi)
        steps = np.hypot(np.diff(p.theta), np.diff(p.phi))
        # Marching squares steps are at most a cell diagonal.
        assert np.max(steps) < 2 * STEP


def _seam_ends(curves: CurveSet, kind: str, axis: str) -> tuple[np.ndarray, np.ndarray]:
    plus, minus = [], []
    for p in curves.by_kind(kind):
        a, b = (p.theta, p.phi) if axis == "theta" else (p.phi, p.theta)
        for k in (0, -1):
            if a[k] == np.pi:
                plus.append(b[k])
            elif a[k] == -np.pi:
                minus.append(b[k])
    return np.sort(plus), np.sort(minus)


@pytest.mark.parametrize("kind", ["parallel", "t_right_max", "t_central_min"])
@pytest.mark.parametrize("axis", ["theta", "phi"])
def test_fig1a_curves_cross_the_seams_without_gaps(fig1a_curves: CurveSet, kind: str, axis: str) -> None:
    """A curve that exits at +pi continues at -pi, at the same value of the other angle."""
    plus, minus = _seam_ends(fig1a_curves, kind, axis)
    assert plus.size == minus.size
    np.testing.assert_allclose(plus, minus, rtol=0, atol=1e-9)


def test_fig1a_large_region_wraps_across_theta_seam(fig1a_curves: CurveSet) -> None:
    # The large lower component reaches theta = +-pi: its bounding curves cross the seam.
    crossing = [
        p
        for p in fig1a_curves.polylines
        if p.bounds_workspace and p.kind != "serial" and np.any(np.abs(p.theta) == np.pi)
    ]
    assert crossing


@pytest.mark.parametrize("which", ["fig1a", "fig5"])
def test_bounding_tension_pieces_keep_the_other_tensions_in_bounds(
    which: str, fig1a_curves: CurveSet, fig5_curves: CurveSet
) -> None:
    curves = fig1a_curves if which == "fig1a" else fig5_curves
    d = curves.design
    tol = 1e-6 * d.t_max
    for kind in BOUNDARY_KINDS:
        i = ("central", "left", "right").index(kind.split("_")[1])
        others = [j for j in range(3) if j != i]
        for p in curves.by_kind(kind):
            t = tensions(d, p.theta, p.phi)[1:-1][:, others]  # interior points
            if p.bounds_workspace:
                within = (t >= d.t_min - tol) & (t <= d.t_max + tol)
                assert np.all(within)
            else:
                # Not a single interior point clearly inside (margin tol) the bounds.
                clearly = (t >= d.t_min + tol) & (t <= d.t_max - tol)
                assert not np.any(np.all(clearly, axis=1))


def test_frame_has_one_row_per_point_and_no_nan(fig1a_curves: CurveSet) -> None:
    frame = fig1a_curves.to_frame()
    assert list(frame.columns) == ["kind", "curve", "bounds_workspace", "point", "theta", "phi", "x", "y"]
    assert len(frame) == sum(len(p) for p in fig1a_curves.polylines)
    assert set(frame["kind"]) == set(KINDS)
    assert np.isfinite(frame[["theta", "phi", "x", "y"]].to_numpy()).all()


def test_separated_has_nan_between_polylines(fig1a_curves: CurveSet) -> None:
    a, b = fig1a_curves.separated("parallel", "cartesian")
    n = len(fig1a_curves.by_kind("parallel"))
    assert int(np.isnan(a).sum()) == n
    assert int(np.isnan(b).sum()) == n


def test_unknown_kind_and_tiny_resolution_are_refused(fig1a: Design) -> None:
    with pytest.raises(InputError, match="unknown curve kind"):
        trace_curves(fig1a, 64, kinds=("nonsense",))
    with pytest.raises(InputError, match="resolution"):
        trace_curves(fig1a, 8)
