"""``result.plot(ax=None)``: each draws its result's data on one axes and returns it."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

import tdesign
from tdesign.certified.branch import INSIDE, UNDECIDED
from tdesign.errors import InputError


@pytest.fixture(autouse=True)
def _close() -> Iterator[None]:
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def workspace() -> Any:
    return tdesign.static_workspace("fig5", grid=60)


def _lines(ax: Any, prefix: str) -> list[Any]:
    return [line for line in ax.get_lines() if line.get_label().startswith(prefix)]


def test_workspace_plot_draws_the_regions_and_every_indeterminate_pose(workspace: Any) -> None:
    ax = workspace.plot()
    images = ax.get_images()
    assert len(images) == 2  # static workspace, narrow region
    feasible = np.asarray(images[0].get_array())[..., 3] > 0  # alpha of the fill, indexed [phi, theta]
    assert np.array_equal(feasible, workspace.grid.feasible.T)
    narrow = np.asarray(images[1].get_array())[..., 3] > 0
    assert np.array_equal(narrow, workspace.regions.narrow.T)
    (marks,) = _lines(ax, "indeterminate")
    assert np.allclose(marks.get_xdata(), [z.theta for z in workspace.regions.poses])
    assert not marks.get_clip_on()  # poses on the frame (theta = pi) are drawn whole
    assert "theta" in ax.get_xlabel()


def test_workspace_plot_in_the_plane_on_a_given_axes(workspace: Any) -> None:
    _fig, ax = plt.subplots()
    assert workspace.plot(ax, space="cartesian") is ax
    assert ax.get_xlabel() == "x [m]"
    (marks,) = _lines(ax, "indeterminate")
    assert np.allclose(marks.get_ydata(), [z.y for z in workspace.regions.poses])
    lo, hi = ax.get_ylim()
    assert lo < min(marks.get_ydata())
    assert hi > max(marks.get_ydata())
    with pytest.raises(InputError, match="space"):
        workspace.plot(space="polar")


def test_curves_plot_draws_every_kind_with_its_points() -> None:
    curves = tdesign.trace_curves("fig5", resolution=90)
    ax = curves.plot()
    for kind in {p.kind for p in curves.polylines}:
        drawn = _lines(ax, f"_{kind}")
        assert drawn, kind
        xs = np.concatenate([line.get_xdata() for line in drawn])
        want = curves.separated(kind, "joint")[0]
        assert np.array_equal(np.sort(xs[np.isfinite(xs)]), np.sort(want[np.isfinite(want)]))
    styles = {line.get_linestyle() for line in _lines(ax, "_t_central_max")}
    assert styles == {"--"}
    assert {line.get_linestyle() for line in _lines(ax, "_t_central_min")} == {"-"}
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "parallel singularity" in texts
    assert any("t_{max}" in t for t in texts)


def test_modulation_plot_draws_the_branch_and_both_ends() -> None:
    m = tdesign.modulation_range("fig5")
    ax = m.plot()
    branch, lo, top = ax.get_lines()[:3]
    assert np.array_equal(branch.get_xdata(), m.curve_f)
    assert np.array_equal(branch.get_ydata(), m.curve_k_perp)
    assert (lo.get_xdata()[0], lo.get_ydata()[0]) == (m.f_lo, m.k_perp_lo)
    assert (top.get_xdata()[0], top.get_ydata()[0]) == (m.f_max, m.k_perp_max)
    assert "[N/m]" in ax.get_ylabel()
    assert f"{m.modulation_range:.4g}" in ax.get_title()


def test_capacity_plot_colours_the_map_in_both_spaces() -> None:
    cmap = tdesign.capacity_map("fig5", grid=30)
    ax = cmap.plot()
    image = ax.get_images()[0].get_array()
    assert np.array_equal(image.mask, ~cmap.grid.feasible.T)
    assert np.allclose(image.compressed(), cmap.joint.T[cmap.grid.feasible.T])
    ax2 = cmap.plot(space="cartesian")
    assert np.allclose(ax2.get_images()[0].get_array().compressed(), cmap.plane.T[cmap.plane_feasible.T])
    assert ax2.figure.axes[-1].get_ylabel() == "capacity margin [N]"  # the colour bar


def test_certified_plot_draws_every_proven_and_undecided_box() -> None:
    cert = tdesign.certified_workspace("fig5", precision=0.3)
    ax = cert.plot()
    inside, undecided = ax.collections[:2]
    boxes = cert.workspace.boxes
    assert len(inside.get_paths()) == int((boxes.status == INSIDE).sum())
    assert len(undecided.get_paths()) == int((boxes.status == UNDECIDED).sum())


def test_optimise_plot_draws_every_evaluation_and_the_base() -> None:
    result = tdesign.optimise_design({
        "base": "fig5", "grid": 600, "objective": "joint_fraction", "seed": 2,
        "params": {"l0": {"min": 0.008, "max": 0.012}}, "search": {"popsize": 2, "maxiter": 1, "polish": False},
    })
    ax = result.plot()
    points = sum(len(c.get_offsets()) for c in ax.collections)
    assert points == len(result.history)
    base = [line for line in ax.get_lines() if line.get_label().startswith("base")]
    assert base
    assert base[0].get_ydata()[0] == pytest.approx(result.base_value)


def test_a_result_without_a_figure_says_so(workspace: Any) -> None:
    from tdesign.plots.results import plot_result

    with pytest.raises(TypeError, match="no figure"):
        plot_result(workspace.grid)


ROBUSTNESS_SPEC = {"samples": 8, "grid": 40, "metrics": ["workspace", "modulation"],
                   "tolerance": {"l0": 1e-4, "mass": {"sigma": 2e-3}}}


@pytest.fixture(scope="module")
def study() -> Any:
    return tdesign.robustness_study("fig5", ROBUSTNESS_SPEC)


def test_robustness_plot_counts_every_sample_and_marks_the_nominal(study: Any, tmp_path: Any) -> None:
    ax = study.plot()
    counts = sum(patch.get_height() for patch in ax.patches)
    assert counts == study.samples - study.failed  # every sample that did not fail, once
    assert ax.get_xlabel().startswith("narrow share")  # the first key metric
    nominal = _lines(ax, "nominal")
    assert nominal[0].get_xdata()[0] == study.nominal_record["narrow_joint_fraction"]
    ax = study.plot(metric="modulation_range")
    stats = study.summary["statistics"]["modulation_range"]
    xs = sorted(float(line.get_xdata()[0]) for line in ax.get_lines())
    assert xs == sorted([stats["nominal"], stats["p5"], stats["p50"], stats["p95"]])
    ax.figure.savefig(tmp_path / "robustness.png")
    assert (tmp_path / "robustness.png").stat().st_size > 0


def test_robustness_sensitivity_plot_draws_one_bar_per_field_and_metric(study: Any) -> None:
    _, given = plt.subplots()
    ax = study.plot(given, kind="sensitivity", metric="modulation_range")
    assert ax is given
    heights = [patch.get_height() for patch in ax.patches]
    first = study.summary["statistics"]["modulation_range"]["first_order"]
    assert heights == [first["l0"], first["mass"]]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["l0", "mass"]
    ax = study.plot(kind="sensitivity")
    assert len(ax.patches) == 2 * 3  # two fields x the three key metrics


def test_robustness_plot_refuses_a_metric_it_has_not_and_an_unknown_kind(study: Any) -> None:
    with pytest.raises(InputError, match="no distribution of 'f_maxx'"):
        study.plot(metric="f_maxx")
    with pytest.raises(InputError, match="kind"):
        study.plot(kind="violin")


def test_stack_workspace_plot_draws_the_tip_map() -> None:
    w = tdesign.stack_workspace("s2", grid=16, tip_cells=20, tip_grid=16)
    ax = w.plot()
    image = ax.get_images()[0]
    assert image.get_array().shape == (20, 20)
    assert int((~image.get_array().mask).sum()) == int(w.tip.reached.sum())
    assert ax.get_xlabel() == "x [m]"


def test_the_core_does_not_import_the_plotting_layer() -> None:
    """Results know the plotting layer by name only (tdesign.display.PLOT_MODULE): computing
    a workspace loads neither tdesign.plots nor matplotlib; its first .plot() does."""
    import subprocess
    import sys

    code = (
        "import sys, tdesign\n"
        "w = tdesign.static_workspace('fig5', grid=20)\n"
        "print(sorted(m for m in sys.modules if m.startswith(('tdesign.plots', 'matplotlib.pyplot'))))\n"
        "import matplotlib; matplotlib.use('Agg')\n"
        "w.plot()\n"
        "print('tdesign.plots.results' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[:2] == ["[]", "True"]
