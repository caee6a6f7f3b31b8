"""The stack type, its files and overrides, its frames and the load of each module."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.geometry import forward
from tdesign.stack import (
    BUILTIN_STACKS,
    Stack,
    StackError,
    load_stack,
    load_system,
    module_loads,
    stack_pose,
)
from tdesign.statics import gravity_wrench

FIG5 = BUILTIN_DESIGNS["fig5"]
FIG1A = BUILTIN_DESIGNS["fig1a"]


def _three() -> Stack:
    return Stack(
        (FIG1A.replace(mass=0.03), FIG5.replace(l0=0.02, b1=0.07, mass=0.02), FIG1A.replace(h1=0.025, mass=0.04)),
        name="three",
    )


def test_s2_is_fig5_on_fig5_with_the_stated_masses() -> None:
    s2 = BUILTIN_STACKS["s2"]
    assert s2.n_modules == 2
    assert s2.masses == (0.02, 0.05)
    for d in s2:
        assert {k: v for k, v in d.to_dict().items() if k not in ("name", "mass")} == {
            k: v for k, v in FIG5.to_dict().items() if k not in ("name", "mass")
        }


def test_one_module_load_is_the_single_module_gravity_wrench() -> None:
    rng = np.random.default_rng(0)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 50, 1))
    loads = module_loads(Stack.of(FIG5), th, ph)
    assert loads.shape == (50, 1, 3)
    np.testing.assert_array_equal(loads[:, 0, :], np.broadcast_to(gravity_wrench(FIG5), (50, 3)) + 0.0)
    pose = stack_pose(Stack.of(FIG5), th, ph)
    np.testing.assert_array_equal(pose.tip, forward(FIG5, th[:, 0], ph[:, 0]))


def _slow_pose(stack: Stack, th: np.ndarray, ph: np.ndarray) -> tuple[list[np.ndarray], list[float]]:
    """Bodies one by one with rotation matrices: an obvious version of the composition."""
    origin, angle = np.zeros(2), 0.0
    points, angles = [], []
    for k, d in enumerate(stack.modules):
        rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        origin = origin + rot @ forward(d, th[k], ph[k])
        angle += th[k]
        points.append(origin)
        angles.append(angle)
    return points, angles


def test_loads_match_an_obvious_per_body_sum_at_random_poses() -> None:
    stack = _three()
    rng = np.random.default_rng(1)
    th, ph = rng.uniform(-np.pi, np.pi, (2, 200, 3))
    loads = module_loads(stack, th, ph)
    pose = stack_pose(stack, th, ph)
    g = stack.g
    for n in range(200):
        points, angles = _slow_pose(stack, th[n], ph[n])
        np.testing.assert_allclose(pose.position[n], np.array(points), rtol=0, atol=1e-15)
        for k in range(3):
            before = angles[k - 1] if k else 0.0
            force = np.array([0.0, -g * sum(stack.masses[k:])])
            rot_back = np.array([[math.cos(before), math.sin(before)], [-math.sin(before), math.cos(before)]])
            moment = sum(
                (points[j][0] - points[k][0]) * (-stack.masses[j] * g) for j in range(k + 1, 3)
            )
            expected = np.array([*(rot_back @ force), moment])
            np.testing.assert_allclose(loads[n, k], expected, rtol=0, atol=1e-15)


def test_a_stack_file_takes_bases_overrides_and_relative_design_files(tmp_path) -> None:
    (tmp_path / "mine.toml").write_text('b0 = 0.07\nh1 = 0.05\n', encoding="utf-8")
    (tmp_path / "arm.toml").write_text(
        'name = "arm"\n[[module]]\nbase = "fig5"\nmass = 0.02\n'
        '[[module]]\nbase = "mine.toml"\nl0 = 0.012\nmass = 0.05\n',
        encoding="utf-8",
    )
    stack = load_stack(tmp_path / "arm.toml")
    assert stack.name == "arm"
    assert stack.module(1) == FIG5.replace(mass=0.02)
    assert stack.module(2).b0 == 0.07
    assert stack.module(2).h1 == 0.05
    assert stack.module(2).l0 == 0.012
    assert stack.module(2).b1 == Design().b1  # the design file's missing keys take the defaults
    changed = load_stack(tmp_path / "arm.toml", ["module.2.l0=0.02", "t_max=150"])
    assert changed.module(2).l0 == 0.02
    assert changed.module(1).l0 == FIG5.l0
    assert changed.module(1).t_max == 150.0
    assert changed.module(2).t_max == 150.0
    assert isinstance(load_system(tmp_path / "arm.toml"), Stack)
    assert load_system("fig5") is FIG5
    assert isinstance(load_system("s2"), Stack)


@pytest.mark.parametrize(
    ("text", "overrides", "field"),
    [
        ('[[module]]\nbase = "fig5"\nl0 = -1\n', (), "module.1.l0"),
        ('[[module]]\nbase = "fig5"\n[[module]]\nbogus = 1\n', (), "module.2.bogus"),
        ('[[module]]\nbase = "nothere"\n', (), "module.1.base"),
        ('[[module]]\nbase = "fig5"\n', ("module.3.l0=0.01",), "module.3.l0"),
        ('[[module]]\nbase = "fig5"\n', ("module.1.l0=abc",), "module.1.l0"),
        ('[[module]]\nbase = "fig5"\n[[module]]\nbase = "fig5"\ng = 9.8\n', (), "module.2.g"),
        ('name = "x"\nextra = 1\n[[module]]\nbase = "fig5"\n', (), "extra"),
        ('module = []\n', (), "module"),
    ],
)
def test_bad_stack_files_name_the_module_and_field(tmp_path, text, overrides, field) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(StackError) as info:
        load_stack(path, overrides)
    assert info.value.field == field
    assert "\n" not in str(info.value)


def test_split_stacks_keep_fig5s_height_mass_and_forces() -> None:
    for n in (2, 3):
        stack = BUILTIN_STACKS[f"fig5-{n}"]
        assert stack.n_modules == n
        assert stack.height == pytest.approx(FIG5.h0 + FIG5.l0 + FIG5.h1, rel=1e-15)
        assert stack.total_mass == pytest.approx(FIG5.mass, rel=1e-15)
        for d in stack:
            assert d.k_lateral == pytest.approx(FIG5.k_lateral * n, rel=1e-15)
            assert (d.t_min, d.t_max) == (FIG5.t_min, FIG5.t_max)
