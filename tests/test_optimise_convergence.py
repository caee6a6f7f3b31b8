"""The first-order check of an optimum (tdesign.optimise.convergence) and how the search uses it."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from tdesign.optimise.convergence import STATIONARY_TOL, first_order, stationarity


def _v(*xs: float) -> np.ndarray[Any, np.dtype[np.float64]]:
    return np.array(xs, dtype=float)


def test_an_interior_stationary_point_has_no_residual() -> None:
    assert stationarity([_v(0.0, 0.0)], [])[0] == pytest.approx(0.0, abs=1e-12)


def test_a_free_slope_is_the_residual() -> None:
    residual, r, _, _ = stationarity([_v(0.3, -0.1)], [])
    assert residual == pytest.approx(0.3)
    assert r == pytest.approx([0.3, -0.1])


def test_a_bound_blocks_only_its_own_outward_direction() -> None:
    # p0 at its upper bound: a rise along +p0 is blocked, a rise along -p0 is not
    assert stationarity([_v(0.3, 0.0)], [_v(1.0, 0.0)])[0] == pytest.approx(0.0, abs=1e-9)
    assert stationarity([_v(-0.3, 0.0)], [_v(1.0, 0.0)])[0] == pytest.approx(0.3, rel=1e-6)


def test_a_kink_blocks_when_the_far_side_falls() -> None:
    # m rises up to a switch of the modulation's ends and falls beyond it: a maximum
    assert stationarity([_v(1.0, 0.0), _v(-2.0, 0.0)], [])[0] == pytest.approx(0.0, abs=1e-9)
    # ... but not in a direction both pieces rise along
    assert stationarity([_v(1.0, 0.5), _v(-2.0, 0.5)], [])[0] == pytest.approx(0.5, rel=1e-6)


def test_a_derived_bound_blocks_its_own_combination_only() -> None:
    # h1 = H - h0 - l0 at its minimum: raising h0 and l0 together is blocked, trading one
    # for the other (h1 held) is not
    normal = _v(1.0, 0.5)  # h0 and l0 in ln p, l0 half of h0
    assert stationarity([_v(1.0, 0.5)], [normal])[0] == pytest.approx(0.0, abs=1e-9)
    residual, r, _, _ = stationarity([_v(1.0, 1.0)], [normal])
    assert residual > 0.1
    # what is left is along the bound (the simplex row is a weighted penalty: ~1e-6 accurate)
    assert float(r @ normal) == pytest.approx(0.0, abs=1e-5)


def _scheme(slope: float | None, switches: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    return {"value": {"modulation_range": slope}, "step": 0.01, "switches": switches or []}


def _switch(side: str, beyond: float | None) -> dict[str, Any]:
    return {"side": side, "step": 0.01, "limit": "f_lo_limit", "from": "f_min", "to": "drift",
            "slope": None if beyond is None else {"modulation_range": beyond}}


def test_first_order_names_what_holds_the_optimum() -> None:
    detail = {"a": _scheme(0.01), "b": _scheme(0.8, [_switch("up", -5.0)]), "c": _scheme(0.4)}
    fo = first_order("modulation_range", ("a", "b", "c"), detail, [],
                     lambda n, side, h: "params.c.max" if n == "c" else "")
    assert fo.converged
    assert fo.residual <= STATIONARY_TOL
    assert fo.holding == ["f_lo_limit: f_min -> drift", "params.c.max"]
    assert fo.params["b"] == {"slope": 0.8, "side": "up", "blocked_by": ""}
    assert fo.to_dict()["converged"] is True


def test_first_order_says_so_when_a_parameter_still_improves() -> None:
    detail = {"a": _scheme(0.2), "b": _scheme(0.8, [_switch("up", -5.0)])}
    fo = first_order("modulation_range", ("a", "b"), detail, [], lambda n, side, h: "")
    assert not fo.converged
    assert fo.residual == pytest.approx(0.2, rel=1e-6)
    assert fo.direction["a"] == pytest.approx(0.2, rel=1e-6)


def test_an_undefined_slope_is_never_converged() -> None:
    fo = first_order("modulation_range", ("a",), {"a": _scheme(None)}, [], lambda n, side, h: "")
    assert not fo.converged
