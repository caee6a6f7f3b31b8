"""One function per job, for notebooks and scripts: what each ``tdesign`` command computes.

Every function takes a design as a :class:`~tdesign.design.Design`, a built-in name
(``"fig1a"``, ``"fig5"``) or the path of a TOML design file, and returns the library's
own result object; nothing is printed and no file is written unless asked for. The
functions are re-exported at the top level (``tdesign.static_workspace``, ...) and
imported only when first used, so ``import tdesign`` stays fast.

=====================  =====================================  ==========================
command                function                               returns
=====================  =====================================  ==========================
``tdesign pose``       :func:`pose`                           :class:`PoseReport` (a dict)
``tdesign workspace``  :func:`static_workspace`               ``WorkspaceSummary``
``tdesign curves``     :func:`trace_curves`                   ``CurveSet``
``tdesign polynomial`` :func:`implicit_polynomial`            ``ImplicitPolynomial``
``tdesign stiffness``  :func:`stiffness`                      ``pandas.DataFrame``
``tdesign modulation`` :func:`modulation_range`               ``ModulationResult``
``tdesign capacity``   :func:`capacity_map`                   ``CapacityMap``
``workspace --certif`` :func:`certified_workspace`            ``CertifiedSummary``
(same, of a stack)     :func:`certified_stack_workspace`      ``CertifiedStack``
``tdesign evaluate``   :func:`evaluate`                       ``pandas.Series``
``tdesign sweep``      :func:`sweep_designs`                  ``pandas.DataFrame``
``tdesign optimise``   :func:`optimise_design`                ``OptimiseResult``
``tdesign robustness`` :func:`robustness_study`               ``RobustnessStudy``
=====================  =====================================  ==========================

Every result shows itself in a few lines (``repr``; an HTML table in a notebook), and
the ones with a figure draw it with ``result.plot(ax=None)``, which returns the axes:
:class:`~tdesign.workspace.WorkspaceSummary`, :class:`~tdesign.curves.CurveSet`,
:class:`~tdesign.modulation.ModulationResult`, :class:`~tdesign.wrench.maps.CapacityMap`,
:class:`~tdesign.certified.CertifiedSummary`, :class:`~tdesign.optimise.OptimiseResult` and
:class:`~tdesign.robustness.RobustnessStudy`.
Tables come back as pandas objects: :func:`stiffness`, :func:`sweep_designs`,
``PoseReport.tension_table``, :func:`evaluate` (a Series), ``OptimiseResult.history_frame()``,
``OptimiseResult.comparison()``, ``RobustnessStudy.table``, ``.statistics_frame()`` and
``.sensitivity_frame()``.

The names differ from the command names where a module of the package already has
that name (``tdesign.workspace``, ``tdesign.curves``, ``tdesign.modulation``,
``tdesign.sweep``, ``tdesign.optimise``): a function and a submodule cannot share an
attribute of the package.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tdesign.design import Design, load_design
from tdesign.display import Shown

if TYPE_CHECKING:
    import pandas as pd

    from tdesign.algebra import ImplicitPolynomial
    from tdesign.certified import CertifiedSummary
    from tdesign.certified.stack import CertifiedStack
    from tdesign.curves import CurveSet
    from tdesign.modulation import ModulationResult
    from tdesign.optimise import OptimiseResult, OptimiseSpec
    from tdesign.robustness import RobustnessSpec, RobustnessStudy
    from tdesign.stack import Stack
    from tdesign.sweep import SweepSpec
    from tdesign.workspace import WorkspaceSummary
    from tdesign.wrench.maps import CapacityMap

__all__ = [
    "STIFFNESS_COLUMNS",
    "PoseReport",
    "as_design",
    "capacity_map",
    "certified_stack_workspace",
    "certified_workspace",
    "evaluate",
    "implicit_polynomial",
    "modulation_range",
    "optimise_design",
    "pose",
    "robustness_study",
    "static_workspace",
    "stiffness",
    "sweep_designs",
    "trace_curves",
]

DesignLike = Design | str | Path


def as_design(design: DesignLike) -> Design:
    """A :class:`~tdesign.design.Design` from a design, a built-in name or a TOML file.

    Examples
    --------
    >>> import tdesign
    >>> tdesign.as_design("fig5").l0
    0.01
    """
    return design if isinstance(design, Design) else load_design(design)


class PoseReport(Shown, dict[str, Any]):
    """The statics of one pose (:func:`pose`): the dict ``tdesign pose --json`` prints, shown in a few lines.

    Keys as before (``P``, ``tensions``, ``feasible``, ...); :attr:`tension_table` is
    the tensions as a table beside the design's bounds.
    """

    __slots__ = ("design",)

    def __init__(self, data: dict[str, Any], design: Design) -> None:
        super().__init__(data)
        self.design = design

    @property
    def tension_table(self) -> pd.DataFrame:
        """One row per cable (``central``, ``left``, ``right``): ``tension`` [N], the bounds
        ``t_min``, ``t_max`` [N] and ``within_bounds``."""
        import pandas as pd

        t = self["tensions"]
        d = self.design
        values = [float(t["t_central"]), float(t["t_left"]), float(t["t_right"])]
        return pd.DataFrame(
            {"tension": values, "t_min": d.t_min, "t_max": d.t_max,
             "within_bounds": [d.t_min <= v <= d.t_max for v in values]},
            index=pd.Index(["central", "left", "right"], name="cable"),
        )


def pose(design: DesignLike, theta: float, phi: float) -> PoseReport:
    """Statics of one pose (``tdesign pose``).

    Parameters
    ----------
    design : Design, str or Path
    theta : float
        Platform orientation [rad].
    phi : float
        Central cable angle [rad].

    Returns
    -------
    PoseReport
        A dict: ``P``, ``C1``, ``A1``, ``B1`` [m], ``det_w`` [m], ``singular``, ``tensions``
        [N] with ``tension_source`` (``cramer`` or ``lp``), ``feasible`` and ``region``;
        ``.tension_table`` the tensions as a DataFrame.

    Examples
    --------
    >>> import math, tdesign
    >>> r = tdesign.pose("fig5", 0.0, -math.pi / 2)
    >>> r["feasible"], r["singular"]
    (True, True)
    >>> list(r.tension_table.index)
    ['central', 'left', 'right']
    """
    from tdesign.workspace import pose_report

    d = as_design(design)
    return PoseReport(pose_report(d, float(theta), float(phi)), d)


def static_workspace(design: DesignLike, grid: int = 400, method: str = "auto") -> WorkspaceSummary:
    """Static workspace on a ``grid x grid`` torus of angles and in (x, y) (``tdesign workspace``).

    Parameters
    ----------
    design : Design, str or Path
    grid : int
        Cells per axis [1].
    method : {"auto", "closed-form", "lp"}
        ``auto``: closed-form tensions, an LP at the singular poses; ``lp``: an LP per pose.

    Returns
    -------
    WorkspaceSummary
        ``to_dict()`` gives the areas, fractions, components and regions.

    Examples
    --------
    >>> import tdesign
    >>> summary = tdesign.static_workspace("fig5", grid=100)
    >>> 0.0 < summary.to_dict()["joint_fraction"] < 1.0
    True
    """
    from tdesign.workspace import summarize

    return summarize(as_design(design), int(grid), method)


def trace_curves(design: DesignLike, resolution: int = 720) -> CurveSet:
    """Parallel and serial singularities and the six tension boundaries (``tdesign curves``).

    Parameters
    ----------
    design : Design, str or Path
    resolution : int
        Grid nodes per angle of the tracing [1].

    Returns
    -------
    CurveSet
        Polylines in (theta, phi) [rad] and (x, y) [m]; ``to_frame()`` is the CSV table.
    """
    from tdesign.curves import trace_curves as trace

    return trace(as_design(design), int(resolution))


def implicit_polynomial(design: DesignLike, curve: str = "parallel") -> ImplicitPolynomial:
    """Exact implicit polynomial in (x, y) of a curve, factored (``tdesign polynomial``).

    Parameters
    ----------
    design : Design, str or Path
    curve : str
        ``"parallel"`` (det W = 0) or ``"t_<central|left|right>_<min|max>"``.

    Returns
    -------
    ImplicitPolynomial
        Its ``factors`` with degree and multiplicity; ``degree`` the total degree.
    """
    from tdesign.algebra import implicit_polynomial as eliminate

    return eliminate(as_design(design), curve)


def stiffness(
    design: DesignLike,
    forces: Sequence[tuple[float, float]] | tuple[float, float],
    rigid: bool = False,
) -> pd.DataFrame:
    """Every equilibrium under the lateral forces, with its stiffness (``tdesign stiffness``).

    Parameters
    ----------
    design : Design, str or Path
    forces : (float, float) or sequence of them
        Lateral forces ``(t_left, t_right)`` [N], one pair or several.
    rigid : bool
        Rigid central cable instead of the linear spring.

    Returns
    -------
    pandas.DataFrame
        One row per force pair and equilibrium, the columns of the CLI's CSV: pose
        ``x, y`` [m], ``theta, phi`` [rad], tensions [N], ``region`` (of the rigid-cable
        static workspace on a 1200 grid), ``stable``, ``stable_force_control``, the
        paper's eigenvalues ``k1, k2, k3`` with their eigenvectors, the stiffness felt at
        P ``kp_max, kp_min, k_perp`` [N/m] and ``k_theta`` [N m/rad], and ``admissible``.

    Examples
    --------
    >>> import tdesign
    >>> table = tdesign.stiffness("fig5", (20.0, 10.0))
    >>> paper = table[(table["region"] == "narrow") & table["stable"]].iloc[0]
    >>> print(f"P = ({paper['x']:.4f}, {paper['y']:.4f}) m, k_perp = {paper['k_perp']:.0f} N/m")
    P = (0.0226, 0.1049) m, k_perp = 2396 N/m
    """
    import numpy as np
    import pandas as pd

    from tdesign.kinetostatics import equilibria
    from tdesign.regions import REGION_NAMES
    from tdesign.workspace import classify_poses, design_regions

    d = as_design(design)
    one = len(forces) == 2 and not isinstance(forces[0], tuple | list)
    pairs: list[tuple[float, float]] = [forces] if one else list(forces)  # type: ignore[list-item, arg-type]
    region_grid = design_regions(d)[1]
    rows: list[dict[str, Any]] = []
    for left, right in pairs:
        found = equilibria(d, float(left), float(right), rigid=rigid)
        if not found:
            continue
        th = np.array([e.theta for e in found])
        ph = np.array([e.phi for e in found])
        codes = region_grid.region_of(th, ph, classify_poses(d, th, ph))
        for e, code in zip(found, codes, strict=True):
            rows.append({**e.to_dict(), "region": REGION_NAMES[int(code)], "admissible": e.admissible(d)})
    return pd.DataFrame(rows, columns=None if rows else list(STIFFNESS_COLUMNS))


#: The columns of :func:`stiffness` that matter most (the CLI prints these; an empty table has them).
STIFFNESS_COLUMNS: tuple[str, ...] = (
    "t_left", "t_right", "region", "stable", "stable_force_control", "x", "y", "theta", "phi",
    "t_central", "k1", "k2", "k3", "kp_max", "kp_min", "k_perp", "k_theta", "admissible",
)


def modulation_range(
    design: DesignLike, ratio: float = 2.0, delta: float = 1e-3, **options: Any
) -> ModulationResult:
    """Stiffness modulation range of the narrow region (``tdesign modulation``).

    Parameters
    ----------
    design : Design, str or Path
    ratio : float
        Force ratio ``t_left / t_right`` [1].
    delta : float
        Allowed drift of P between ``F_lo`` and ``F_max`` [m].
    **options
        Further options of :func:`tdesign.modulation.modulation`.

    Returns
    -------
    ModulationResult
        ``F_lo``, ``F_max`` [N], the limit that set each, the drift [m] and the
        modulation range; ``to_dict()`` gives the record.
    """
    from tdesign.modulation import modulation

    return modulation(as_design(design), ratio=float(ratio), delta=float(delta), **options)


def evaluate(
    design: DesignLike,
    grid: int = 300,
    metrics: tuple[str, ...] = ("workspace", "modulation"),
    **options: Any,
) -> pd.Series:
    """Figures of merit of one design, the row a sweep writes (``tdesign evaluate``).

    Parameters
    ----------
    design : Design, str or Path
    grid : int
        Workspace cells per axis [1].
    metrics : tuple of {"workspace", "modulation"}
        Groups to compute.
    **options
        Further options of :func:`tdesign.metrics.evaluate` (``ratio``, ``delta``, ...).

    Returns
    -------
    pandas.Series
        The flat record (finite numbers and the ``modulation_status`` string), indexed by
        metric name (object dtype: each value keeps its type); ``record["f_max"]`` reads
        as from the dict this returned before, ``record.to_dict()`` gives that dict.

    Examples
    --------
    >>> import tdesign
    >>> record = tdesign.evaluate("fig5", grid=60, metrics=("workspace",))
    >>> bool(record["joint_fraction"] > 0)
    True
    """
    import pandas as pd

    from tdesign.metrics import evaluate as evaluate_design

    record = evaluate_design(as_design(design), grid=int(grid), metrics=metrics, **options)
    return pd.Series(record, dtype=object, name=as_design(design).name)


def capacity_map(design: DesignLike, grid: int = 300, method: str = "auto") -> CapacityMap:
    """Capacity margin over the static workspace, in (theta, phi) and in (x, y) (``tdesign capacity``).

    Parameters
    ----------
    design : Design, str or Path
    grid : int
        Cells per axis of the torus grid and of the plane grid [1].
    method : {"auto", "closed-form", "lp"}

    Returns
    -------
    CapacityMap
        ``joint`` and ``plane`` maps of the largest force radius resisted at P [N];
        ``.plot(space="joint" or "cartesian")`` draws one.
    """
    from tdesign.wrench.maps import capacity_map as build

    return build(as_design(design), int(grid), method)


def certified_workspace(
    design: DesignLike, precision: float = 1e-3, tolerances: Mapping[str, float] | None = None
) -> CertifiedSummary:
    """Proven bounds of the static workspace's area and of the narrow region's (``workspace --certified``).

    Parameters
    ----------
    design : Design, str or Path
    precision : float
        Target relative gap ``(outer - inner) / inner`` of the joint area [1].
    tolerances : mapping of str to float, optional
        Half-widths of design fields [m, kg, N]: bounds valid for every design within them.

    Returns
    -------
    CertifiedSummary
        ``to_dict()`` gives the bounds [rad^2]; ``.plot()`` draws the boxes.
    """
    from tdesign.certified import certified_workspace as certify

    return certify(as_design(design), precision=float(precision), tolerances=tolerances)


def certified_stack_workspace(stack: Stack | str | Path, precision: float = 5e-2,
                              work: float | None = None) -> CertifiedStack:
    """Proven inner and outer bounds of a stack's feasible share (``workspace STACK --certified``).

    Parameters
    ----------
    stack : Stack, str or Path
        One or two modules.
    precision : float
        Target relative gap ``(outer - inner) / inner`` [1].
    work : float, optional
        Work budget of the refinement (boxes enclosed and pairs counted, see
        :func:`tdesign.certified.stack.certified_stack`; its default for s2 stops after the
        2048 x 2048 x 512 level).

    Returns
    -------
    CertifiedStack
        ``inner_fraction``, ``outer_fraction`` (shares of the 2N-torus), ``relative_gap``,
        ``history`` (bounds and time per level), ``to_dict()``.

    Examples
    --------
    >>> import tdesign
    >>> c = tdesign.certified_stack_workspace("s2", precision=0.9, work=1e6)
    >>> c.inner_fraction <= 0.01982 <= c.outer_fraction
    True
    """
    from tdesign.certified.stack import certified_stack
    from tdesign.stack.jobs import as_stack

    return certified_stack(as_stack(stack), precision, work)


def _sweep_spec(spec: SweepSpec | Mapping[str, Any] | str | Path) -> tuple[SweepSpec, Path | None]:
    from tdesign.spec import read_spec
    from tdesign.sweep import SweepSpec, parse_spec, spec_from_mapping

    if isinstance(spec, SweepSpec):
        return spec, None
    if isinstance(spec, Mapping):
        return spec_from_mapping(spec), None
    path = Path(spec)
    return parse_spec(read_spec(path), source=str(path)), path


def sweep_designs(
    spec: SweepSpec | Mapping[str, Any] | str | Path,
    out: str | Path | None = None,
    workers: int | None = 1,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> pd.DataFrame:
    """Evaluate a family of designs or stacks, and write the table if asked (``tdesign sweep``).

    Parameters
    ----------
    spec : SweepSpec, mapping, str or Path
        A sweep specification: the object, the mapping of a TOML table, or a TOML file
        (a design or stack file named as ``base`` is looked for beside it; a stack base
        sweeps stacks, :mod:`tdesign.stack.metrics`).
    out : str or Path, optional
        The CSV to write; its folder is created if missing (``tdesign sweep --out``, in a
        shell, refuses a missing folder instead, to catch a typo); the journal ``OUT.journal``
        lives beside it while it runs. ``None``: nothing is kept on disk (the run uses a
        temporary folder), the table is only returned.
    workers : int, optional
        Local processes (``None``: every core; ``1``: this process).
    resume : bool
        Continue the journal an interrupted run left.
    progress : callable, optional
        ``progress(done, total)`` after every finished chunk.

    Returns
    -------
    pandas.DataFrame
        The table as written (one row per design).

    Examples
    --------
    >>> import tdesign
    >>> spec = {"base": "fig5", "grid": 40, "metrics": ["workspace"], "params": {"l0": [0.01, 0.02]}}
    >>> tdesign.sweep_designs(spec)["l0"].tolist()
    [0.01, 0.02]
    """
    from pathlib import Path

    import pandas as pd

    from tdesign.spec import spec_system
    from tdesign.sweep import plan
    from tdesign.sweep_run import run_sweep

    the_spec, path = _sweep_spec(spec)
    the_plan = plan(the_spec, spec_system(the_spec.base, path))
    if out is None:
        import tempfile

        with tempfile.TemporaryDirectory(prefix="tdesign-sweep-") as tmp:
            table = Path(tmp) / "sweep.csv"
            run_sweep(the_plan, table, workers=workers, resume=False, progress=progress)
            return pd.read_csv(table)
    Path(out).parent.mkdir(parents=True, exist_ok=True)  # as the other writers of the API do
    run_sweep(the_plan, out, workers=workers, resume=resume, progress=progress)
    return pd.read_csv(out)


def optimise_design(
    spec: OptimiseSpec | Mapping[str, Any] | str | Path,
    workers: int = 1,
    seed: int | None = None,
    progress: Callable[[dict[str, Any]], None] | None = None,
) -> OptimiseResult:
    """Search the geometry for the best design of a specification (``tdesign optimise``).

    Parameters
    ----------
    spec : OptimiseSpec, mapping, str or Path
        An optimisation specification: the object, the mapping of a TOML table, or a
        TOML file (a design file named as ``base`` is looked for beside it).
    workers : int
        Processes per generation; the result does not depend on it.
    seed : int, optional
        Overrides the specification's seed.
    progress : callable, optional
        Called after every generation with a dict (see :func:`tdesign.optimise.optimise`).

    Returns
    -------
    OptimiseResult
        ``best_design``, ``value``, the history of every evaluation and the base's figures.
    """
    from tdesign.optimise import OptimiseSpec, optimise, parse_spec, spec_from_mapping
    from tdesign.spec import read_spec, spec_base

    path: Path | None = None
    if isinstance(spec, OptimiseSpec):
        the_spec = spec
    elif isinstance(spec, Mapping):
        the_spec = spec_from_mapping(spec)
    else:
        path = Path(spec)
        the_spec = parse_spec(read_spec(path), source=str(path))
    return optimise(the_spec, spec_base(the_spec.base, path), workers=workers, seed=seed, progress=progress)


def robustness_study(
    design: DesignLike,
    spec: RobustnessSpec | Mapping[str, Any] | str | Path,
    out: str | Path | None = None,
    workers: int | None = 1,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> RobustnessStudy:
    """A design's metrics under manufacturing tolerances (``tdesign robustness``).

    Parameters
    ----------
    design : Design, str or Path
        The nominal design.
    spec : RobustnessSpec, mapping, str or Path
        The study: the object, the mapping of a TOML table (``samples``, ``seed``, ``grid``,
        ``metrics``, ``keep``, ``tolerance`` = ``{field: halfwidth}`` or
        ``{field: {sigma = ...}}``, in SI units or with a unit) or a TOML file.
    out : str or Path, optional
        The per-sample CSV to write (its folder is created if missing; the journal
        ``OUT.journal`` lives beside it while it runs). ``None``: nothing is kept on disk.
    workers : int, optional
        Local processes (``None``: every core; ``1``: this process); the result does not
        depend on it.
    resume : bool
        Continue the journal an interrupted run left.
    progress : callable, optional
        ``progress(done, total)`` after every finished chunk.

    Returns
    -------
    RobustnessStudy
        ``probabilities``, ``statistics_frame()``, ``sensitivity_frame()``, the per-sample
        ``table`` and ``plot(ax=None, metric=None, kind="histogram")``.

    Examples
    --------
    >>> import tdesign
    >>> spec = {"samples": 8, "grid": 40, "metrics": ["workspace"], "tolerance": {"l0": 1e-4}}
    >>> study = tdesign.robustness_study("fig5", spec)
    >>> study.samples, study.failed
    (8, 0)
    """
    import tempfile

    import pandas as pd

    from tdesign.metrics import evaluate
    from tdesign.robustness import RobustnessSpec, parse_spec, robustness_plan, spec_from_mapping, study_result
    from tdesign.spec import read_spec
    from tdesign.sweep_run import run_sweep

    if isinstance(spec, RobustnessSpec):
        the_spec = spec
    elif isinstance(spec, Mapping):
        the_spec = spec_from_mapping(spec)
    else:
        the_spec = parse_spec(read_spec(Path(spec)), source=str(spec))
    nominal = as_design(design)
    the_plan = robustness_plan(the_spec, nominal)
    record = evaluate(nominal, grid=the_spec.grid, metrics=the_spec.metrics, ratio=the_spec.ratio,
                      delta=the_spec.delta, cable_min=the_spec.cable_min, f_min=the_spec.f_min,
                      k_floor=the_spec.k_floor, load=the_spec.load)
    if out is None:
        with tempfile.TemporaryDirectory(prefix="tdesign-robustness-") as tmp:
            table = Path(tmp) / "robustness.csv"
            run_sweep(the_plan, table, workers=workers, resume=False, progress=progress)
            frame = pd.read_csv(table, keep_default_na=False)
    else:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        run_sweep(the_plan, out, workers=workers, resume=resume, progress=progress)
        frame = pd.read_csv(out, keep_default_na=False)
    return study_result(the_spec, nominal, record, frame)
