"""Manufacturing tolerances: an uncertainty model over design fields, its samples and a
robust figure of merit (pure, no I/O).

A tolerance table maps design fields to their scatter about the nominal design::

    [tolerance]
    l0 = 1e-4                 # uniform in nominal +- 0.1 mm
    b0 = {halfwidth = 1e-4}   # the same, spelled out
    mass = {sigma = 2e-3}     # normal about the nominal, standard deviation 2 g

Any numeric design field may appear (``b0``, ``b1``, ``h0``, ``h1``, ``l0``, ``mass``,
``k_central``, ...), in the field's unit ([m], [kg], [N/m], [N]). On the command line
``--tol l0=1e-4`` is a uniform halfwidth and ``--tol mass=sigma:2e-3`` a normal.

Samples
    ``N`` points of a scrambled Sobol sequence (:class:`scipy.stats.qmc.Sobol`, seeded),
    one dimension per tolerance in table order. The first ``N`` points of the
    ``2^ceil(log2 N)``-point sequence are taken, so a larger ``N`` extends a smaller one
    and scipy's balance warning never fires. A unit coordinate ``u`` becomes the
    deviation ``(2u - 1) * halfwidth`` (uniform) or ``sigma * Phi^-1(u)`` (normal); the
    sample is ``nominal + deviation``. The deviations do not depend on the nominal
    design, so the same samples applied to two designs are common random numbers.

A sample can make a design invalid (a negative length): it is a failed sample, never an
exception here; :func:`perturbed_designs` returns the :class:`~tdesign.design.DesignError`
in its place.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from tdesign.design import DESIGN_FIELDS, Design, DesignError
from tdesign.errors import InputError
from tdesign.spec import number, replace_named

__all__ = [
    "TOLERANCEABLE",
    "RobustObjective",
    "RobustValue",
    "Tolerance",
    "apply_cli_tolerances",
    "check_table",
    "deviations",
    "parse_tolerance",
    "parse_tolerance_table",
    "perturbed_designs",
    "perturbed_points",
    "unit_samples",
]

FloatArray = npt.NDArray[np.float64]

#: Design fields a tolerance may scatter (every numeric field).
TOLERANCEABLE: tuple[str, ...] = tuple(f for f in DESIGN_FIELDS if f != "name")

# Unit coordinates are kept this far inside (0, 1) before the normal's inverse CDF.
_U_EPS = 1e-12


@dataclass(frozen=True)
class Tolerance:
    """The scatter of one design field about its nominal value.

    Parameters
    ----------
    name : str
        A design field (:data:`TOLERANCEABLE`).
    halfwidth : float
        Uniform in ``nominal +- halfwidth`` [unit of the field]; ignored when ``sigma``
        is given.
    sigma : float, optional
        Standard deviation of a normal about the nominal value [unit of the field].
    """

    name: str
    halfwidth: float = 0.0
    sigma: float | None = None

    @property
    def distribution(self) -> str:
        """``"uniform"`` or ``"normal"``."""
        return "uniform" if self.sigma is None else "normal"

    def to_dict(self) -> dict[str, float | str]:
        """``{"distribution": ..., "halfwidth" | "sigma": ...}``."""
        if self.sigma is None:
            return {"distribution": "uniform", "halfwidth": self.halfwidth}
        return {"distribution": "normal", "sigma": self.sigma}


def _width(key: str, value: Any) -> float:
    out = number(key, value)
    if out < 0.0:
        raise InputError(key, f"must be non-negative, got {value!r}")
    return out


def parse_tolerance(name: str, value: Any, key: str | None = None) -> Tolerance:
    """One tolerance from its table entry: a halfwidth, ``{halfwidth = H}`` or ``{sigma = S}``.

    Raises
    ------
    InputError
        An unknown field, a negative or non-finite width, a bad type; naming ``key``
        (default ``tolerance.NAME``).
    """
    key = key or f"tolerance.{name}"
    if name not in TOLERANCEABLE:
        raise InputError(key, f"unknown design field (known: {', '.join(TOLERANCEABLE)})")
    if isinstance(value, str | dict):  # widths with a unit ("0.1 mm") in SI
        from tdesign.units import si_entry

        value = si_entry(name, value, key)
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - {"halfwidth", "sigma"})
        if unknown:
            raise InputError(f"{key}.{unknown[0]}", "unknown key (use halfwidth or sigma)")
        if len(value) != 1:
            raise InputError(key, "give exactly one of halfwidth and sigma")
        if "sigma" in value:
            return Tolerance(name, sigma=_width(f"{key}.sigma", value["sigma"]))
        return Tolerance(name, halfwidth=_width(f"{key}.halfwidth", value["halfwidth"]))
    if isinstance(value, int | float) and not isinstance(value, bool):
        return Tolerance(name, halfwidth=_width(key, value))
    raise InputError(key, f"expected a halfwidth or a {{halfwidth}} / {{sigma}} table, got {value!r}")


def parse_tolerance_table(table: Any, key: str = "tolerance") -> tuple[Tolerance, ...]:
    """The tolerances of a ``[tolerance]`` table, in table order (see the module docstring)."""
    if not isinstance(table, Mapping):
        raise InputError(key, "must be a table of design fields")
    return tuple(parse_tolerance(str(k), v, f"{key}.{k}") for k, v in table.items())


def _parse_cli(item: str) -> Tolerance:
    name, sep, raw = item.partition("=")
    name, raw = name.strip(), raw.strip()
    if not sep or not name or not raw:
        raise InputError(f"--tol {item}", "expected NAME=HALFWIDTH or NAME=sigma:SIGMA")
    key = f"--tol {name}"
    kind, colon, text = raw.partition(":")
    if colon and kind.strip() not in ("sigma", "halfwidth"):
        raise InputError(key, f"expected HALFWIDTH or sigma:SIGMA, got {raw!r}")
    text = text if colon else raw
    try:
        from tdesign.units import to_si

        width = float(to_si(name, text, key=key)) if name in TOLERANCEABLE else float(text)
    except InputError:
        raise
    except ValueError:
        raise InputError(key, f"expected a number, got {text.strip()!r}") from None
    value: Any = {kind.strip(): width} if colon else width
    return parse_tolerance(name, value, key)


def apply_cli_tolerances(
    table: Sequence[Tolerance], items: Iterable[str]
) -> tuple[Tolerance, ...]:
    """``table`` with CLI ``--tol`` items: a same-named entry is replaced in place, a new one
    appended."""
    return replace_named(table, (_parse_cli(item) for item in items))


def check_table(table: Sequence[Tolerance]) -> tuple[Tolerance, ...]:
    """Refuse an empty table and a field given twice."""
    if not table:
        raise InputError("tolerance", "no tolerance given (a [tolerance] table or --tol NAME=HALFWIDTH)")
    names = [t.name for t in table]
    twice = [n for i, n in enumerate(names) if n in names[:i]]
    if twice:
        raise InputError(f"tolerance.{twice[0]}", "given twice")
    return tuple(table)


def unit_samples(n_dims: int, samples: int, seed: int) -> FloatArray:
    """The first ``samples`` points of a scrambled, seeded Sobol sequence, shape ``(samples, n_dims)``.

    Drawn as ``2^ceil(log2 samples)`` points (the sequence's balanced size) and cut, so
    the points of a smaller ``samples`` are a prefix of those of a larger one.
    """
    from scipy.stats import qmc

    if n_dims < 1 or samples < 1:
        raise InputError("samples", f"need at least one sample and one tolerance, got {samples} x {n_dims}")
    sampler = qmc.Sobol(d=n_dims, scramble=True, rng=np.random.default_rng(seed))
    m = max(0, math.ceil(math.log2(samples)))
    return np.asarray(sampler.random_base2(m)[:samples], dtype=float)


def deviations(table: Sequence[Tolerance], units: FloatArray) -> FloatArray:
    """Deviations from the nominal design for unit samples, shape ``(samples, len(table))``
    [unit of each field].

    Uniform ``(2u - 1) * halfwidth``, normal ``sigma * Phi^-1(u)``. A zero width gives a
    deviation of exactly ``0.0``.
    """
    from scipy.special import ndtri

    u = np.asarray(units, dtype=float)
    if u.ndim != 2 or u.shape[1] != len(table):
        raise ValueError(f"units of shape {u.shape} do not match {len(table)} tolerances")
    out = np.empty_like(u)
    for j, tol in enumerate(table):  # one column per tolerance, vectorised over samples
        if tol.sigma is None:
            out[:, j] = (2.0 * u[:, j] - 1.0) * tol.halfwidth
        else:
            out[:, j] = tol.sigma * ndtri(np.clip(u[:, j], _U_EPS, 1.0 - _U_EPS))
    return out


def perturbed_points(
    nominal: Design, table: Sequence[Tolerance], dev: FloatArray
) -> tuple[dict[str, float], ...]:
    """The toleranced fields of every sample: ``{name: nominal + deviation}``, one per row of ``dev``."""
    base = np.array([float(getattr(nominal, t.name)) for t in table])
    values = base[None, :] + np.asarray(dev, dtype=float)
    names = [t.name for t in table]
    return tuple({n: float(v) for n, v in zip(names, row, strict=True)} for row in values)


def perturbed_designs(
    nominal: Design, points: Sequence[Mapping[str, float]]
) -> list[Design | DesignError]:
    """Each sample as a design named ``NOMINAL-i``, or the :class:`DesignError` it raises."""
    out: list[Design | DesignError] = []
    for i, point in enumerate(points):
        try:
            out.append(nominal.replace(name=f"{nominal.name}-{i}", **point))
        except DesignError as exc:
            out.append(exc)
    return out


@dataclass(frozen=True)
class RobustValue:
    """A robust figure of merit of one design: the quantile and what it came from.

    Attributes
    ----------
    value : float
        The ``quantile`` of the metric over the samples [unit of the metric].
    values : tuple of float
        The metric of every sample, in sample order (``failed_value`` where it failed).
    failed : int
        Samples that were invalid designs.
    """

    value: float
    values: tuple[float, ...]
    failed: int


@dataclass(frozen=True)
class RobustObjective:
    """The ``quantile`` of ``metric`` under a tolerance table, with common random numbers.

    The deviations are drawn once (``samples`` Sobol points of ``seed``) and the same
    deviations are added to every candidate design, so two candidates differ only by
    their nominal values: the objective is a deterministic, piecewise smooth function
    of the design and an optimisation run is reproducible.

    Contract of :meth:`evaluate`: for a valid nominal design it returns a finite
    :class:`RobustValue`. A sample that is an invalid design counts as
    ``failed_value`` (default ``0.0``, the metrics' value of a failed modulation:
    worst for the larger-is-better figures). A metric whose record is not finite, or an
    unexpected error inside the metrics, raises: the optimiser's per-candidate error
    handling decides. The quantile is numpy's linear interpolation between order
    statistics (``numpy.quantile``), so p10 of 32 samples weighs the 4th and 5th
    smallest.

    Parameters
    ----------
    table : tuple of Tolerance
    metric : str
        A numeric key of :func:`tdesign.metrics.metric_names` (e.g. ``"modulation_range"``).
    quantile : float
        In ``(0, 1)``, e.g. ``0.1`` for the 10th percentile.
    samples : int
    seed : int
    failed_value : float
    """

    table: tuple[Tolerance, ...]
    metric: str = "modulation_range"
    quantile: float = 0.1
    samples: int = 32
    seed: int = 0
    failed_value: float = 0.0

    def __post_init__(self) -> None:
        from tdesign.metrics import metric_names

        check_table(self.table)
        if self.metric not in metric_names(("workspace", "modulation")):
            raise InputError("robust.metric", f"unknown metric {self.metric!r}")
        if not 0.0 < self.quantile < 1.0:
            raise InputError("robust.quantile", f"must be in (0, 1), got {self.quantile!r}")
        if self.samples < 1:
            raise InputError("robust.samples", f"must be at least 1, got {self.samples}")

    @property
    def group(self) -> str:
        """The metric group that computes :attr:`metric`."""
        from tdesign.metrics import METRIC_GROUPS

        return next(g for g, keys in METRIC_GROUPS.items() if self.metric in keys)

    def deviations(self) -> FloatArray:
        """The common random numbers: deviations of shape ``(samples, len(table))``."""
        return deviations(self.table, unit_samples(len(self.table), self.samples, self.seed))

    def evaluate(
        self,
        design: Design,
        grid: int = 300,
        ratio: float = 2.0,
        delta: float = 1e-3,
        cable_min: float = 5e-3,
        f_min: float = 1.0,
        k_floor: float = 0.0,
        load: float = 0.0,
    ) -> RobustValue:
        """Evaluate every perturbed sample of ``design`` in this process (not the nominal
        design itself: the caller has its record).

        The options are those of :func:`tdesign.metrics.evaluate` (grid [cells per
        axis], ratio [-], delta [m], cable_min [m], f_min [N], the service conditions
        k_floor [N/m] and load [N]); only the metric group of
        :attr:`metric` is computed.
        """
        from tdesign.metrics import evaluate

        points = perturbed_points(design, self.table, self.deviations())
        values: list[float] = []
        failed = 0
        for sample in perturbed_designs(design, points):
            if isinstance(sample, DesignError):
                failed += 1
                values.append(float(self.failed_value))
                continue
            record = evaluate(sample, grid=grid, metrics=(self.group,), ratio=ratio, delta=delta,
                              cable_min=cable_min, f_min=f_min, k_floor=k_floor, load=load)
            values.append(float(record[self.metric]))
        value = float(np.quantile(np.asarray(values), self.quantile))
        return RobustValue(value, tuple(values), failed)
