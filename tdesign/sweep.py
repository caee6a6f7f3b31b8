"""Sweep specifications: parse, validate and expand into a list of designs or stacks (pure).

A sweep is a TOML table::

    base = "fig5"                 # a built-in design or stack name, a design or stack file
    grid = 300                    # workspace cells per axis (default 300; 64 for a stack)
    metrics = ["workspace", "modulation"]
    congruent = true              # optional: b1 = b0 and h1 = h0 in every design
    samples = 50                  # optional: seeded Latin hypercube instead of a full grid
    seed = 1
    ratio = 2.0                   # optional: modulation force ratio [1]
    delta = 1e-3                  # optional: modulation drift allowance [m]
    wrench = "fx=-0.1:0.1,fy=-0.1:0.1"  # optional, capacity group: a wrench box at P [N, N, N m]
    # or force_disc = 0.1         # every force at P up to 0.1 N

    [params]
    l0 = {min = 0.005, max = 0.03, num = 6}   # a range: num points from min to max
    h1 = [0.04, 0.06]                        # a list of values

Without ``samples`` the designs are the full grid of every parameter's values, the
first parameter varying slowest. With ``samples = N`` they are ``N`` points of
:class:`scipy.stats.qmc.LatinHypercube` (seeded by ``seed``, default 0): a range
parameter takes the continuous value ``min + u (max - min)`` (``num`` is ignored), a
list parameter the element ``floor(u * len)``.

A stack as ``base`` (a built-in stack such as ``s2`` or a file with ``[[module]]`` tables)
sweeps stacks: a parameter is spelled as in ``--set`` for a stack, ``module.2.l0`` for one
module (from 1 at the base) and a plain ``l0`` for every module; the metric groups are the
stack's (:mod:`tdesign.stack.metrics`: ``workspace``, ``modulation``, ``stiffness``); where a
plain name and a module's own name are both swept, the module's own wins. Only for a stack:
``tip_cells`` and ``tip_grid`` (the tip map, as ``tdesign evaluate STACK --tip-cells
--tip-grid``), ``sobol_samples`` and ``scrambles`` (the estimate of ``N >= 3``, as
``--samples --scrambles``), ``forces`` (the ``stiffness`` group's lateral forces, left and
right per module, base first [N], as ``tdesign stiffness STACK --forces``). With
``congruent`` a swept ``b0`` (``h0``) drags ``b1`` (``h1``) of the same module, or of every
module for a plain name.

On the command line ``--param l0=0.005:0.03:6`` (min:max:num; ``min:max`` with
``samples``) and ``--param
h1=0.04,0.06`` (a list; one value is a list of one) add to or replace the spec's
parameters. Every mistake raises :class:`~tdesign.errors.InputError` naming the key.

Nothing here reads files: :func:`parse_spec` takes the TOML text, and resolving
``base`` to a :class:`~tdesign.design.Design` or :class:`~tdesign.stack.Stack` is the
caller's job (:func:`tdesign.spec.spec_system`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from tdesign.design import DESIGN_FIELDS, Design
from tdesign.errors import InputError
from tdesign.limits import check_designs, check_grid
from tdesign.metrics import check_metrics
from tdesign.spec import check_keys, common_keys, integer, load_toml, number, replace_named
from tdesign.stack.model import Stack, StackError, split_field
from tdesign.version import __version__
from tdesign.wrench.sets import WrenchSet

__all__ = [
    "SWEEPABLE",
    "Param",
    "SweepPlan",
    "SweepSpec",
    "apply_cli_params",
    "parse_param",
    "parse_spec",
    "plan",
]

#: Design fields a sweep may vary (every numeric field).
SWEEPABLE: tuple[str, ...] = tuple(f for f in DESIGN_FIELDS if f != "name")

_TOP_KEYS = (
    "base", "grid", "metrics", "params", "congruent", "samples", "seed", "ratio", "delta",
    "cable_min", "f_min", "k_floor", "load", "wrench", "force_disc",
    "tip_cells", "tip_grid", "sobol_samples", "scrambles", "forces",
)
#: Spec keys of a stack base only, with the stack command's option of the same meaning.
_STACK_KEYS = ("tip_cells", "tip_grid", "sobol_samples", "scrambles", "forces")
#: Default 2N-torus grid of a stack base (``tdesign evaluate STACK``'s).
STACK_GRID = 64
_TIED = {"b1": "b0", "h1": "h0"}


@dataclass(frozen=True)
class Param:
    """One swept parameter: a list of ``values`` or a range ``[low, high]`` of ``num`` points."""

    name: str
    values: tuple[float, ...] | None = None
    low: float = 0.0
    high: float = 0.0
    num: int | None = None

    @property
    def is_range(self) -> bool:
        """True for a ``{min, max, num}`` range, False for a list."""
        return self.values is None

    def grid_values(self) -> tuple[float, ...]:
        """The values of a full-grid sweep (``num`` evenly spaced points for a range)."""
        if self.values is not None:
            return self.values
        if self.num is None:
            raise InputError(f"params.{self.name}", "a range needs num for a full grid")
        if self.num == 1:
            return (self.low,)
        width, last = self.high - self.low, self.num - 1
        pts = [self.low + width * i / last for i in range(self.num)]
        pts[-1] = self.high
        return tuple(pts)

    def from_unit(self, u: float) -> float:
        """The value at a Latin-hypercube coordinate ``u`` in ``[0, 1)``."""
        if self.values is not None:
            return self.values[min(len(self.values) - 1, int(u * len(self.values)))]
        return self.low + u * (self.high - self.low)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep specification (see the module docstring)."""

    base: str = "fig5"
    params: tuple[Param, ...] = ()
    grid: int = 300
    metrics: tuple[str, ...] = ("workspace", "modulation")
    congruent: bool = False
    samples: int | None = None
    seed: int = 0
    ratio: float = 2.0
    delta: float = 1e-3
    cable_min: float = 5e-3
    f_min: float = 1.0
    wrench: WrenchSet | None = None
    k_floor: float = 0.0
    load: float = 0.0
    #: Whether ``grid`` was given (a stack base's default grid is :data:`STACK_GRID`, not 300).
    grid_set: bool = False
    # a stack base only (None: the defaults of tdesign evaluate STACK)
    tip_cells: int | None = None
    tip_grid: int | None = None
    sobol_samples: int | None = None
    scrambles: int | None = None
    forces: tuple[float, ...] | None = None

    def param_names(self) -> tuple[str, ...]:
        """Names of the swept parameters, in spec order."""
        return tuple(p.name for p in self.params)


def _metric_groups(metrics: Iterable[str]) -> tuple[str, ...]:
    """A design's or a stack's metric groups, in canonical order (which base takes which is
    checked by :func:`plan`)."""
    chosen = list(metrics)
    if "stiffness" not in chosen:
        return check_metrics(chosen)
    others = [m for m in chosen if m != "stiffness"]
    return (check_metrics(others) if others else ()) + ("stiffness",)


def _field(name: str, key: str) -> str:
    """The design field a parameter name sweeps (``module.K.FIELD`` sweeps ``FIELD``)."""
    try:
        field_name = split_field(name)[1]
    except StackError as exc:
        raise InputError(key, str(exc).split(": ", 1)[-1]) from None
    if field_name not in SWEEPABLE:
        raise InputError(key, f"unknown parameter (sweepable: {', '.join(SWEEPABLE)}; "
                         "for a stack also module.K.FIELD)")
    return field_name


def _param(name: str, value: Any) -> Param:
    key = f"params.{name}"
    field_name = _field(name, key)
    if isinstance(value, str | list | dict):  # values with a unit ("10 mm") in SI
        from tdesign.units import si_entry

        value = si_entry(field_name, value, key)
    if isinstance(value, list):
        if not value:
            raise InputError(key, "empty list of values")
        return Param(name, values=tuple(number(f"{key}[{i}]", v) for i, v in enumerate(value)))
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - {"min", "max", "num"})
        if unknown:
            raise InputError(f"{key}.{unknown[0]}", "unknown range key (use min, max, num)")
        for need in ("min", "max"):
            if need not in value:
                raise InputError(key, f"a range needs {need}")
        low, high = number(f"{key}.min", value["min"]), number(f"{key}.max", value["max"])
        num = integer(f"{key}.num", value["num"], 1) if "num" in value else None
        if num is not None:
            check_designs(f"{key}.num", num)
        if low > high:
            raise InputError(key, f"empty range: min = {low!r} exceeds max = {high!r}")
        if low == high and num is not None and num > 1:
            raise InputError(key, f"empty range: min = max = {low!r} with num = {num}")
        return Param(name, low=low, high=high, num=num)
    if isinstance(value, int | float) and not isinstance(value, bool):
        return Param(name, values=(number(key, value),))
    raise InputError(key, f"expected a list or a {{min, max, num}} table, got {value!r}")


def _check(spec: SweepSpec) -> SweepSpec:
    if not spec.params:
        raise InputError("params", "no parameter to sweep")
    names = spec.param_names()
    if spec.congruent:
        tied = [n for n in names if split_field(n)[1] in _TIED]
        if tied:
            raise InputError(
                f"params.{tied[0]}", f"congruent = true ties it to {_TIED[split_field(tied[0])[1]]}; sweep that"
            )
    check_grid("grid", spec.grid)
    if spec.samples is None:
        count = 1.0
        for p in spec.params:
            if p.is_range and p.num is None:
                p.grid_values()  # raises: a range needs num for a full grid
            count *= float(p.num or 1) if p.values is None else len(p.values)
        check_designs("params", count)
    else:
        check_designs("samples", spec.samples)
    return spec


def parse_spec(text: str, source: str = "spec") -> SweepSpec:
    """Parse and validate the TOML text of a sweep specification.

    Raises
    ------
    InputError
        Bad TOML, an unknown top-level key or parameter, an empty range or list,
        ``min > max``, ``num < 1``, a bad value type; the message names the key.
    """
    return spec_from_mapping(load_toml(text, source))


def spec_from_mapping(data: Mapping[str, Any]) -> SweepSpec:
    """Validate a parsed specification table (see :func:`parse_spec`)."""
    check_keys(data, _TOP_KEYS)
    kw = common_keys(data)
    if "metrics" in data:
        m = data["metrics"]
        if not isinstance(m, list) or not all(isinstance(x, str) for x in m):
            raise InputError("metrics", f"must be a list of names, got {m!r}")
        kw["metrics"] = _metric_groups(m)
    if "samples" in data:
        kw["samples"] = integer("samples", data["samples"], 1)
    kw["grid_set"] = "grid" in data
    for key in _STACK_KEYS[:-1]:
        if key in data:
            kw[key] = integer(key, data[key], 1)
    if "forces" in data:
        kw["forces"] = _forces(data["forces"], "forces")
    params = data.get("params", {})
    if not isinstance(params, Mapping):
        raise InputError("params", "must be a table of parameters")
    kw["params"] = tuple(_param(str(k), v) for k, v in params.items())
    spec = SweepSpec(**kw)
    return _check(spec) if spec.params else spec


def _forces(value: Any, key: str) -> tuple[float, ...]:
    """A list of forces [N] (their count and signs are checked against the stack by :func:`plan`)."""
    if isinstance(value, str):
        try:
            value = [float(v) for v in value.split(",")]
        except ValueError:
            raise InputError(key, f"expected numbers F1L,F1R,F2L,... in N, got {value!r}") from None
    if not isinstance(value, list) or not value:
        raise InputError(key, f"expected a list of forces [N] (left, right per module), got {value!r}")
    return tuple(number(f"{key}[{i}]", v) for i, v in enumerate(value))


def _number(name: str, text: str, key: str) -> float:
    """A CLI number of parameter ``name`` [SI]: plain, or with a unit (``10mm``)."""
    try:
        return float(text)
    except ValueError:
        field_name = name.rpartition(".")[2]
        if field_name not in SWEEPABLE:
            raise
        from tdesign.units import to_si

        return float(to_si(field_name, text, key=key))


def parse_param(item: str) -> Param:
    """Parse a CLI ``NAME=MIN:MAX:NUM`` or ``NAME=MIN:MAX`` (range) or ``NAME=V1,V2,...`` (list)."""
    name, sep, raw = item.partition("=")
    name, raw = name.strip(), raw.strip()
    if not sep or not name or not raw:
        raise InputError(f"--param {item}", "expected NAME=MIN:MAX:NUM or NAME=V1,V2,...")
    key = f"--param {name}"
    try:
        if ":" in raw:
            parts = raw.split(":")
            if len(parts) not in (2, 3):
                raise InputError(key, f"a range is MIN:MAX:NUM (or MIN:MAX with samples), got {raw!r}")
            value: Any = {"min": _number(name, parts[0], key), "max": _number(name, parts[1], key)}
            if len(parts) == 3:
                num_f = float(parts[2])
                if not math.isfinite(num_f) or num_f != int(num_f):
                    raise InputError(key, f"num must be an integer, got {parts[2]!r}")
                value["num"] = int(num_f)
        else:
            value = [_number(name, v, key) for v in raw.split(",")]
    except InputError:
        raise
    except (ValueError, OverflowError):
        raise InputError(key, f"expected numbers, got {raw!r}") from None
    try:
        return _param(name, value)
    except InputError as exc:
        raise InputError(key, str(exc).split(": ", 1)[1]) from None


def apply_cli_params(spec: SweepSpec, items: Iterable[str], **overrides: Any) -> SweepSpec:
    """The spec with CLI ``--param`` items (replacing same-named ones) and other overrides.

    ``overrides`` are spec fields (``base``, ``grid``, ``samples``, ``seed``,
    ``metrics``, ``congruent``, ``cable_min``, ``f_min``, ``k_floor``, ``load``, ``forces``);
    ``None`` values are ignored.
    """
    params = replace_named(spec.params, (parse_param(item) for item in items))
    changes = {k: v for k, v in overrides.items() if v is not None}
    if "metrics" in changes:
        changes["metrics"] = _metric_groups(changes["metrics"])
    if "grid" in changes:
        changes["grid"] = integer("grid", changes["grid"], 2)
        changes["grid_set"] = True
    if "forces" in changes:
        changes["forces"] = _forces(changes["forces"], "--forces")
    if "samples" in changes:
        changes["samples"] = integer("samples", changes["samples"], 1)
    if {"cable_min", "f_min", "k_floor", "load"} & set(changes):
        from tdesign.modulation import check_options

        check_options(spec.ratio, spec.delta, changes.get("cable_min", spec.cable_min),
                      changes.get("f_min", spec.f_min), changes.get("k_floor", spec.k_floor),
                      changes.get("load", spec.load))
    return _check(replace(spec, params=params, **changes))


@dataclass(frozen=True)
class SweepPlan:
    """A spec expanded against its resolved base design or stack: what a runner executes.

    ``points[i]`` holds the fields of design ``i`` that differ from ``base`` (the swept
    parameters and, for congruent sweeps, the tied ``b1`` and ``h1``); for a stack base
    they are spelled ``module.K.FIELD`` or ``FIELD`` (every module). ``spec`` has its
    stack settings resolved (grid, tip map, Sobol sizes) when ``base`` is a stack.
    """

    spec: SweepSpec
    base: Design | Stack
    columns: tuple[str, ...]
    points: tuple[dict[str, float], ...] = field(repr=False)

    @property
    def n(self) -> int:
        """Number of designs."""
        return len(self.points)

    @property
    def is_stack(self) -> bool:
        """True when the base, and so every point, is a stack."""
        return isinstance(self.base, Stack)

    def system(self, index: int) -> Design | Stack:
        """Design or stack ``index`` (raises :class:`~tdesign.design.DesignError` when invalid)."""
        name = f"{self.base.name}-{index}"
        if isinstance(self.base, Stack):
            changed = self.base.replace_fields(self.points[index])
            return Stack(changed.modules, name=name)
        return self.base.replace(name=name, **self.points[index])

    def design(self, index: int) -> Design:
        """Design ``index`` of a design base (raises :class:`~tdesign.design.DesignError` when invalid)."""
        if isinstance(self.base, Stack):
            raise TypeError("a stack sweep has stacks: use system()")
        return self.base.replace(name=f"{self.base.name}-{index}", **self.points[index])

    def stack_options(self) -> dict[str, Any]:
        """The keyword arguments of :func:`tdesign.stack.metrics.stack_evaluation` a stack base's
        spec sets: ``tip_cells``, ``tip_grid``, ``samples``, ``scrambles``, ``forces``."""
        s = self.spec
        if not self.is_stack or s.tip_grid is None or s.sobol_samples is None or s.scrambles is None:
            raise ValueError("not the plan of a stack base (its settings are resolved by plan())")
        return {"tip_cells": s.tip_cells, "tip_grid": s.tip_grid, "samples": s.sobol_samples,
                "scrambles": s.scrambles, "forces": None if s.forces is None else list(s.forces)}

    def canonical(self) -> dict[str, Any]:
        """What determines every output row: designs, metrics, grid, options and version."""
        stack = {"stack": self.stack_options()} if self.is_stack else {}
        return {
            "tdesign_version": __version__,
            "base": self.base.to_dict(),
            "columns": list(self.columns),
            "points": [[p[c] for c in self.columns] for p in self.points],
            "metrics": list(self.spec.metrics),
            "grid": self.spec.grid,
            "ratio": self.spec.ratio,
            "delta": self.spec.delta,
            "cable_min": self.spec.cable_min,
            "f_min": self.spec.f_min,
            **({} if self.spec.wrench is None else {"wrench": self.spec.wrench.label()}),
            **{k: v for k, v in (("k_floor", self.spec.k_floor), ("load", self.spec.load)) if v > 0.0},
            **stack,
        }

    def digest(self) -> str:
        """sha256 of :meth:`canonical` as compact JSON (floats as exact reprs)."""
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _unit_samples(n_dims: int, samples: int, seed: int) -> Sequence[Sequence[float]]:
    from scipy.stats import qmc

    sampler = qmc.LatinHypercube(d=n_dims, seed=seed)
    return [[float(v) for v in row] for row in sampler.random(samples)]


def _stack_spec(spec: SweepSpec, stack: Stack) -> SweepSpec:
    """``spec`` checked against a stack base, with its stack settings resolved (before any work)."""
    from tdesign.stack.metrics import check_stack_forces, check_stack_metrics
    from tdesign.stack.tip import DEFAULT_TIP_GRID, MAX_TIP_CELLS
    from tdesign.stack.workspace import DEFAULT_SAMPLES, DEFAULT_SCRAMBLES, check_stack_grid

    groups = check_stack_metrics(spec.metrics)
    for key, value in (("wrench", spec.wrench), ("k_floor", spec.k_floor or None), ("load", spec.load or None)):
        if value is not None:
            raise InputError(key, "not available for a stack base (a single module's option)")
    n = stack.n_modules
    for p in spec.params:
        try:
            split_field(p.name, n)
        except StackError as exc:
            raise InputError(f"params.{p.name}", str(exc).split(": ", 1)[-1]) from None
    grid = spec.grid if spec.grid_set else STACK_GRID
    samples = DEFAULT_SAMPLES if spec.sobol_samples is None else spec.sobol_samples
    scrambles = DEFAULT_SCRAMBLES if spec.scrambles is None else spec.scrambles
    if n >= 3:
        if samples < 2 or samples & (samples - 1):
            raise InputError("sobol_samples", f"must be a power of two of at least 2, got {samples}")
        if scrambles < 2:
            raise InputError("scrambles", f"must be at least 2 (the confidence interval needs two), got {scrambles}")
    check_stack_grid("grid", stack, grid, samples, scrambles)
    if spec.tip_cells is not None and not 4 <= spec.tip_cells <= MAX_TIP_CELLS:
        raise InputError("tip_cells", f"must be in 4..{MAX_TIP_CELLS}, got {spec.tip_cells}")
    if spec.tip_grid is not None and n != 2:
        raise InputError("tip_grid", "only for a two-module stack (module 1's joint grid of its tip map)")
    tip_grid = DEFAULT_TIP_GRID if spec.tip_grid is None else spec.tip_grid
    if not 2 <= tip_grid <= 4096:
        raise InputError("tip_grid", f"must be in 2..4096, got {tip_grid}")
    if "stiffness" in groups and spec.forces is None:
        raise InputError("forces", f"the stiffness group needs {2 * n} lateral forces (left, right per module, "
                         "base first) [N]")
    if spec.forces is not None:
        if "stiffness" not in groups:
            raise InputError("forces", "only with the stiffness metric group")
        check_stack_forces(spec.forces, n)
    return replace(spec, grid=grid, tip_grid=tip_grid, sobol_samples=samples, scrambles=scrambles)


def _tied_columns(names: tuple[str, ...], base: Design | Stack) -> dict[str, str | float]:
    """Congruent sweeps: each tied column and the swept name it copies (or, for a design base,
    the base's value when the source is not swept)."""
    if isinstance(base, Design):
        return {tied: source if source in names else float(getattr(base, source))
                for tied, source in _TIED.items()}
    out: dict[str, str | float] = {}
    for name in names:
        for tied, source in _TIED.items():
            if split_field(name)[1] == source:
                out[name[: len(name) - len(source)] + tied] = name
    return out


def plan(spec: SweepSpec, base: Design | Stack) -> SweepPlan:
    """Expand ``spec`` into the designs (or stacks) of the sweep, in index order.

    Parameters
    ----------
    spec : SweepSpec
    base : Design or Stack
        The resolved ``spec.base``; every point is ``base`` with the point's fields.

    Raises
    ------
    InputError
        No parameter; ``module.K.FIELD`` with a design base, or ``K`` outside the stack's
        ``1..N``; a metric group, option or size a stack base does not take.
    """
    if not spec.params:
        raise InputError("params", "no parameter to sweep")
    names = spec.param_names()
    if isinstance(base, Stack):
        spec = _stack_spec(spec, base)
    else:
        for p in spec.params:
            if p.name.startswith("module."):
                raise InputError(f"params.{p.name}", f"module.K.FIELD needs a stack base; {base.name!r} is a "
                                 "single design")
        if "stiffness" in spec.metrics:
            raise InputError("metrics", "stiffness is a stack's metric group (tdesign stiffness DESIGN gives a "
                             "single module's); the base is a single design")
        given = [k for k in _STACK_KEYS if getattr(spec, k) is not None]
        if given:
            raise InputError(given[0], "only for a stack base")
    rows: list[dict[str, float]]
    if spec.samples is None:
        grids = [p.grid_values() for p in spec.params]
        rows = [dict(zip(names, combo, strict=True)) for combo in itertools.product(*grids)]
    else:
        units = _unit_samples(len(names), spec.samples, spec.seed)
        rows = [
            {p.name: p.from_unit(u) for p, u in zip(spec.params, row, strict=True)}
            for row in units
        ]
    columns = names
    if spec.congruent:
        tied = _tied_columns(names, base)
        columns = names + tuple(t for t in tied if t not in names)
        for row in rows:
            for column, source in tied.items():
                row[column] = row[source] if isinstance(source, str) else source
    return SweepPlan(spec=spec, base=base, columns=columns, points=tuple(rows))
