"""Certified indeterminate poses: Krawczyk boxes, the count of Z as a theorem of the run."""

from __future__ import annotations

import numpy as np
import pytest

from tdesign.certified.enclosure import ParamBox
from tdesign.certified.indeterminate import certify_indeterminate, krawczyk
from tdesign.design import BUILTIN_DESIGNS, Design
from tdesign.regions import indeterminate_poses
from tdesign.statics import cramer_numerators

UNSEEN = [Design(name="u1", b0=0.06, b1=0.045, h0=0.035, h1=0.022, l0=0.031, mass=0.1, t_min=0.0, t_max=50.0),
          Design(name="u2", b0=0.09, b1=0.03, h0=0.05, h1=0.04, l0=0.015, mass=0.3, t_min=2.0, t_max=80.0),
          Design(name="u3", b0=0.04, b1=0.07, h0=0.02, h1=0.05, l0=0.045, mass=0.02, t_min=0.5, t_max=30.0)]


def _certify(design: Design) -> object:
    poses = [(z.theta, z.phi) for z in indeterminate_poses(design)]
    return certify_indeterminate(ParamBox.from_design(design), poses), poses


@pytest.mark.parametrize("design", [BUILTIN_DESIGNS["fig1a"], BUILTIN_DESIGNS["fig5"], *UNSEEN],
                         ids=lambda d: d.name)
def test_the_certified_count_equals_the_floating_point_count_in_tiny_boxes(design: Design) -> None:
    cert, poses = _certify(design)
    assert cert.proven  # the rest of the torus is proven free of Z
    assert cert.count == len(poses)
    assert np.all(cert.widths_rad <= 1e-10)
    if design.name in ("fig1a", "fig5"):
        assert cert.count == 8
    # every floating-point pose lies in (or within 1e-9 rad of) its own tight box
    centres = cert.centres_rad()
    for theta, phi in poses:
        d = np.hypot(np.angle(np.exp(1j * (centres[:, 0] - theta))), np.angle(np.exp(1j * (centres[:, 1] - phi))))
        assert d.min() < 1e-9


def test_the_residuals_vanish_at_the_tight_boxes_in_50_digits() -> None:
    design = BUILTIN_DESIGNS["fig1a"]
    cert, _ = _certify(design)
    th, ph = cert.centres_rad().T
    numer, det = cramer_numerators(design, th, ph)
    assert np.abs(det).max() < 1e-12
    assert np.abs(numer).max() < 1e-9 * design.mass * design.g
    # Q* = (0, -pi/2) lies in exactly one tight box (angles in units of pi)
    assert sum(bool(b[0] <= 0.0 <= b[1] and b[2] <= -0.5 <= b[3]) for b in cert.tight) == 1


def test_a_missing_candidate_leaves_the_count_unproven() -> None:
    design = BUILTIN_DESIGNS["fig5"]
    poses = [(z.theta, z.phi) for z in indeterminate_poses(design)]
    cert = certify_indeterminate(ParamBox.from_design(design), poses[1:], max_level=8)
    assert cert.count == len(poses) - 1
    assert not cert.proven


def test_krawczyk_refuses_a_box_without_a_zero_and_a_box_with_two() -> None:
    box = ParamBox.from_design(BUILTIN_DESIGNS["fig1a"])
    # far from Z
    lo, hi = np.array([[0.3], [0.3]]), np.array([[0.31], [0.31]])
    for j in range(3):
        assert not krawczyk(lo, hi, j, box)[0][0]
    # a box around Q* and (0, pi/2) both (phi/pi from -0.6 to 0.6)
    lo, hi = np.array([[-0.01], [-0.6]]), np.array([[0.01], [0.6]])
    for j in range(3):
        assert not krawczyk(lo, hi, j, box)[0][0]
