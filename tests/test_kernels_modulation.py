"""The modulation on the compiled kernels gives the numbers of the pure-Python path."""

from __future__ import annotations

import math

import numpy as np
import pytest
from legacy import PythonBranch, equilibria_numpy, refine_equilibrium_numpy
from scipy.optimize import brentq as scipy_brentq

import tdesign.modulation as mod
import tdesign.roots
from tdesign.design import BUILTIN_DESIGNS, Design


def perturbed(base: Design, count: int, seed: int) -> list[Design]:
    """Designs within +-25 % of ``base`` in every length and in the mass."""
    rng = np.random.default_rng(seed)
    out = []
    for k in range(count):
        f = rng.uniform(0.75, 1.25, 6)
        out.append(base.replace(name=f"{base.name}_{k}", b0=base.b0 * f[0], b1=base.b1 * f[1],
                                h0=base.h0 * f[2], h1=base.h1 * f[3], l0=base.l0 * f[4],
                                mass=base.mass * f[5]))
    return out


DESIGNS = [BUILTIN_DESIGNS["fig5"], BUILTIN_DESIGNS["fig1a"],
           *perturbed(BUILTIN_DESIGNS["fig5"], 12, 3), *perturbed(BUILTIN_DESIGNS["fig1a"], 8, 4)]


class NumpyBranch(PythonBranch):
    """The continuation in Python on the numpy Newton."""

    newton = staticmethod(refine_equilibrium_numpy)


def pure_python(design: Design, monkeypatch: pytest.MonkeyPatch) -> mod.ModulationResult:
    with monkeypatch.context() as m:
        m.setattr(mod, "equilibria", equilibria_numpy)
        m.setattr(mod, "_Branch", NumpyBranch)
        m.setattr(tdesign.roots, "brentq", scipy_brentq)
        return mod.modulation(design)


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: d.name)
def test_f_lo_f_max_and_m_are_those_of_the_numpy_newton(design: Design, monkeypatch: pytest.MonkeyPatch) -> None:
    new = mod.modulation(design)
    old = pure_python(design, monkeypatch)
    assert (new.status, new.f_lo_limit, new.f_max_limit) == (old.status, old.f_lo_limit, old.f_max_limit)
    for name in ("f_lo", "f_max", "modulation_range", "modulation_range_eig", "k_perp_lo", "k_perp_max"):
        a, b = getattr(new, name), getattr(old, name)
        assert (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, rel=1e-9, abs=0.0), name


def test_most_perturbed_designs_modulate() -> None:
    # guard: the comparison above must cover designs with a result, not only failures
    assert sum(mod.modulation(d).ok for d in DESIGNS) >= 15
