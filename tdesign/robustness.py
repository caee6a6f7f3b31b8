"""Tolerance studies: a design's metrics under manufacturing scatter, run as a sweep.

A study is a nominal design, a tolerance table (:mod:`tdesign.tolerance`) and the sweep
options. :func:`robustness_plan` turns it into a :class:`~tdesign.sweep.SweepPlan` whose
points are the perturbed designs, so the sweep runner (:func:`tdesign.sweep_run.run_sweep`:
processes or Dask, journal, resume, progress) evaluates them, one CSV row per sample.
:func:`summarize_study` reads those rows back into the summary: per metric the nominal
value, mean, p5, p50, p95 and the sensitivities (:mod:`tdesign.sensitivity`), and the
probabilities that the narrow region exists, that the modulation status is ``"ok"`` and
that ``M`` stays above ``keep`` times its nominal value.

A specification file holds the same as the command line::

    samples = 256
    seed = 0
    grid = 300
    metrics = ["workspace", "modulation"]
    keep = 0.5

    [tolerance]
    l0 = 1e-4
    mass = {sigma = 2e-3}

Probabilities are over every sample, a failed sample (an invalid design, an error in
the metrics) counting as a loss; the statistics of a metric are over the samples that
did not fail. :func:`study_result` wraps the rows and the summary in a
:class:`RobustnessStudy`, the result type of :func:`tdesign.robustness_study` (a short
``repr``, the tables as DataFrames, ``plot``). Nothing here reads or writes files.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from tdesign.design import Design
from tdesign.display import Plotted
from tdesign.errors import InputError
from tdesign.metrics import check_metrics, metric_names
from tdesign.sensitivity import most_influential, sensitivities
from tdesign.spec import check_keys, common_keys, integer, load_toml, positive
from tdesign.sweep import SweepPlan, SweepSpec
from tdesign.tolerance import (
    Tolerance,
    apply_cli_tolerances,
    check_table,
    deviations,
    parse_tolerance_table,
    perturbed_points,
    unit_samples,
)

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "PERCENTILES",
    "RobustnessSpec",
    "RobustnessStudy",
    "apply_cli",
    "parse_spec",
    "robustness_plan",
    "spec_from_mapping",
    "study_result",
    "summarize_study",
]

#: Percentiles of every metric in the summary [%].
PERCENTILES: tuple[int, ...] = (5, 50, 95)

_TOP_KEYS = ("samples", "seed", "grid", "metrics", "keep", "ratio", "delta", "cable_min", "f_min",
             "k_floor", "load", "tolerance")


@dataclass(frozen=True)
class RobustnessSpec:
    """A validated tolerance study (see the module docstring).

    ``keep`` is the fraction of the nominal modulation range ``M`` a sample must exceed
    to count as keeping it [-].
    """

    tolerances: tuple[Tolerance, ...] = ()
    samples: int = 128
    seed: int = 0
    grid: int = 300
    metrics: tuple[str, ...] = ("workspace", "modulation")
    keep: float = 0.5
    ratio: float = 2.0
    delta: float = 1e-3
    cable_min: float = 5e-3
    f_min: float = 1.0
    k_floor: float = 0.0
    load: float = 0.0


def _check_keep(key: str, value: Any) -> float:
    keep = positive(key, value)
    if keep > 1.0:
        raise InputError(key, f"must be in (0, 1], got {value!r}")
    return keep


def parse_spec(text: str, source: str = "spec") -> RobustnessSpec:
    """Parse and validate a study's TOML text; every mistake names its key."""
    return spec_from_mapping(load_toml(text, source))


def spec_from_mapping(data: Mapping[str, Any]) -> RobustnessSpec:
    """Validate a parsed study table (see :func:`parse_spec`); every mistake names its key."""
    check_keys(data, _TOP_KEYS)
    kw: dict[str, Any] = common_keys(data)
    if "samples" in data:
        kw["samples"] = integer("samples", data["samples"], 1)
    if "metrics" in data:
        m = data["metrics"]
        if not isinstance(m, list) or not all(isinstance(x, str) for x in m):
            raise InputError("metrics", f"must be a list of names, got {m!r}")
        kw["metrics"] = check_metrics(m)
    if "keep" in data:
        kw["keep"] = _check_keep("keep", data["keep"])
    if "tolerance" in data:
        kw["tolerances"] = parse_tolerance_table(data["tolerance"])
    return RobustnessSpec(**kw)


def apply_cli(spec: RobustnessSpec, tols: Sequence[str], **overrides: Any) -> RobustnessSpec:
    """The spec with ``--tol`` items and the other options (``None`` ignored), validated.

    Raises
    ------
    InputError
        No tolerance at all, a field given twice, bad samples, grid, keep or metrics; the
        message names the option.
    """
    from tdesign.modulation import check_options

    changes = {k: v for k, v in overrides.items() if v is not None}
    if "samples" in changes:
        changes["samples"] = integer("--samples", changes["samples"], 1)
    if "seed" in changes:
        changes["seed"] = integer("--seed", changes["seed"], 0)
    if "grid" in changes:
        changes["grid"] = integer("--grid", changes["grid"], 2)
    if "keep" in changes:
        changes["keep"] = _check_keep("--keep", changes["keep"])
    if "metrics" in changes:
        changes["metrics"] = check_metrics(changes["metrics"])
    out = replace(spec, tolerances=check_table(apply_cli_tolerances(spec.tolerances, tols)), **changes)
    check_options(out.ratio, out.delta, out.cable_min, out.f_min, out.k_floor, out.load)
    return out


def robustness_plan(spec: RobustnessSpec, nominal: Design) -> SweepPlan:
    """The sweep of ``spec.samples`` perturbed designs of ``nominal``, one point per sample.

    ``points[i]`` holds the toleranced fields of sample ``i``; the plan's columns are the
    tolerance names in table order. The plan is what a plain sweep of the same designs
    would run (same digest), so the journal, resume and the CSV are the sweep's own.
    """
    table = check_table(spec.tolerances)
    units = unit_samples(len(table), spec.samples, spec.seed)
    points = perturbed_points(nominal, table, deviations(table, units))
    sweep_spec = SweepSpec(
        base=nominal.name, grid=spec.grid, metrics=spec.metrics, samples=spec.samples,
        seed=spec.seed, ratio=spec.ratio, delta=spec.delta, cable_min=spec.cable_min,
        f_min=spec.f_min, k_floor=spec.k_floor, load=spec.load,
    )
    return SweepPlan(spec=sweep_spec, base=nominal, columns=tuple(t.name for t in table),
                     points=points)


def _stats(values: np.ndarray[Any, Any], nominal: float) -> dict[str, float | None]:
    out: dict[str, float | None] = {"nominal": nominal, "mean": None}
    out.update({f"p{p}": None for p in PERCENTILES})
    if values.size:
        out["mean"] = float(values.mean())
        for p, q in zip(PERCENTILES, np.percentile(values, PERCENTILES), strict=True):
            out[f"p{p}"] = float(q)
    return out


def summarize_study(
    spec: RobustnessSpec,
    nominal_record: Mapping[str, Any],
    table: Mapping[str, Sequence[Any]],
) -> dict[str, Any]:
    """The summary of a finished study.

    Parameters
    ----------
    spec : RobustnessSpec
    nominal_record : mapping
        :func:`tdesign.metrics.evaluate` of the nominal design with the spec's options.
    table : mapping of column name to sequence
        The study's rows by column (the sweep CSV read back with empty cells kept as
        ``""``): the tolerance columns, the metrics and ``error``.

    Returns
    -------
    dict
        ``samples``, ``failed``, ``probabilities`` (``narrow_region``, ``modulation_ok``,
        ``keep``; ``None`` when its metric group was not computed or, for ``keep``, the
        nominal modulation failed), ``statistics`` (per numeric metric: ``nominal``,
        ``mean``, ``p5``, ``p50``, ``p95``, ``first_order`` and ``spearman`` per
        parameter, ``most_influential``) and ``most_influential`` for ``narrow_region``
        (on ``narrow_joint_fraction``) and ``modulation_range``.
    """
    names = [t.name for t in spec.tolerances]
    error = np.asarray([str(e) for e in table["error"]])
    ok = error == ""
    n = int(error.size)
    params = {k: np.asarray(table[k], dtype=float)[ok] for k in names}
    numeric = [k for k in metric_names(spec.metrics)
               if isinstance(nominal_record[k], int | float) and not isinstance(nominal_record[k], bool)]

    metrics: dict[str, Any] = {}
    for key in numeric:
        values = np.asarray(np.asarray(table[key])[ok], dtype=float)
        sens = sensitivities(params, values)
        metrics[key] = {**_stats(values, float(nominal_record[key])), **sens,
                        "most_influential": most_influential(sens["first_order"], names)}

    def share(mask: np.ndarray[Any, Any]) -> float:
        return float(np.count_nonzero(mask & ok) / n) if n else 0.0

    probabilities: dict[str, float | None] = {"narrow_region": None, "modulation_ok": None, "keep": None}
    if "workspace" in spec.metrics:
        narrow = np.zeros(n, dtype=bool)
        narrow[ok] = np.asarray(np.asarray(table["narrow_joint_fraction"])[ok], dtype=float) > 0.0
        probabilities["narrow_region"] = share(narrow)
    if "modulation" in spec.metrics:
        status_ok = np.asarray([str(s) == "ok" for s in table["modulation_status"]])
        probabilities["modulation_ok"] = share(status_ok)
        m_nominal = float(nominal_record["modulation_range"])
        if nominal_record["modulation_status"] == "ok" and m_nominal > 0.0:
            m = np.zeros(n)
            m[ok] = np.asarray(np.asarray(table["modulation_range"])[ok], dtype=float)
            probabilities["keep"] = share(status_ok & (m > spec.keep * m_nominal))
    influential = {
        "narrow_region": metrics.get("narrow_joint_fraction", {}).get("most_influential"),
        "modulation_range": metrics.get("modulation_range", {}).get("most_influential"),
    }
    return {
        "samples": n,
        "failed": int(n - np.count_nonzero(ok)),
        "keep": spec.keep,
        "probabilities": probabilities,
        "most_influential": influential,
        "statistics": metrics,
    }


@dataclass(frozen=True, repr=False, eq=False)
class RobustnessStudy(Plotted):
    """A finished tolerance study of one design (:func:`tdesign.robustness_study`).

    Attributes
    ----------
    spec : RobustnessSpec
        The study: tolerances, samples, seed, grid, metrics, ``keep``.
    design : Design
        The nominal design.
    nominal_record : mapping
        :func:`tdesign.metrics.evaluate` of the nominal design.
    table : pandas.DataFrame
        One row per sample: the toleranced fields [SI], the metrics and ``error`` (empty
        when the sample did not fail; a failed sample's metrics are empty strings).
    summary : dict
        :func:`summarize_study` of the rows.

    ``plot(ax=None, metric=None, kind="histogram")`` draws the distribution of one metric
    (the first of narrow share, ``M``, ``k_perp_max`` ... the study has, when ``metric``
    is ``None``) with its nominal value and p5 / p50 / p95, or with
    ``kind="sensitivity"`` the first-order index of every toleranced field on the key
    metrics; it returns the axes.
    """

    spec: RobustnessSpec
    design: Design
    nominal_record: Mapping[str, Any]
    table: pd.DataFrame
    summary: dict[str, Any]

    @property
    def samples(self) -> int:
        """Samples drawn [1]."""
        return int(self.summary["samples"])

    @property
    def failed(self) -> int:
        """Samples whose design was invalid or whose metrics failed [1]."""
        return int(self.summary["failed"])

    @property
    def probabilities(self) -> dict[str, float | None]:
        """``narrow_region``, ``modulation_ok`` and ``keep`` over every sample [-] (``None``: not computed)."""
        return dict(self.summary["probabilities"])

    @property
    def parameters(self) -> tuple[str, ...]:
        """The toleranced fields, in table order."""
        return tuple(t.name for t in self.spec.tolerances)

    def statistics_frame(self) -> pd.DataFrame:
        """One row per numeric metric: ``nominal``, ``mean``, ``p5``, ``p50``, ``p95`` (the
        metric's unit) and ``most_influential`` (the field with the largest first-order index)."""
        import pandas as pd

        columns = ["nominal", "mean", *(f"p{p}" for p in PERCENTILES), "most_influential"]
        stats = self.summary["statistics"]
        return pd.DataFrame([[stats[k][c] for c in columns] for k in stats], columns=columns,
                            index=pd.Index(list(stats), name="metric"))

    def sensitivity_frame(self, index: str = "first_order") -> pd.DataFrame:
        """The sensitivity of every metric (rows) to every toleranced field (columns) [-].

        Parameters
        ----------
        index : {"first_order", "spearman"}
            The first-order (Sobol) index or Spearman's rank correlation (:mod:`tdesign.sensitivity`).
        """
        import pandas as pd

        if index not in ("first_order", "spearman"):
            raise InputError("index", f"must be 'first_order' or 'spearman', got {index!r}")
        stats = self.summary["statistics"]
        return pd.DataFrame([[stats[k][index][p] for p in self.parameters] for k in stats],
                            columns=list(self.parameters), index=pd.Index(list(stats), name="metric"))

    def to_dict(self) -> dict[str, Any]:
        """The summary, as ``tdesign robustness --json`` writes it (without the provenance)."""
        return {"nominal_record": dict(self.nominal_record), **self.summary}


def study_result(
    spec: RobustnessSpec, nominal: Design, nominal_record: Mapping[str, Any], table: pd.DataFrame,
) -> RobustnessStudy:
    """The :class:`RobustnessStudy` of finished rows (``table``: the sweep CSV read with
    ``keep_default_na=False``) and the nominal design's record."""
    summary = summarize_study(spec, nominal_record, {c: table[c].tolist() for c in table.columns})
    return RobustnessStudy(spec=spec, design=nominal, nominal_record=nominal_record, table=table,
                           summary=summary)
