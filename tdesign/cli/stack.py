"""The stack side of ``tdesign designs``, ``workspace``, ``pose`` and ``evaluate``.

A command that takes DESIGN loads it with :func:`tdesign.stack.load_system`; when that
gives a :class:`~tdesign.stack.Stack` the command hands over to a function here. Stack
options are checked, and sizes refused, before any work.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Any

import typer

from tdesign.cli._common import Outputs, parse_angle
from tdesign.cli._progress import spinner
from tdesign.design import Design
from tdesign.errors import InputError
from tdesign.stack import Stack, load_system

__all__ = [
    "SamplesOpt",
    "ScramblesOpt",
    "TipCellsOpt",
    "TipGridOpt",
    "designs_lines",
    "evaluate_stack",
    "is_stack_arg",
    "only_for_stacks",
    "parse_angles",
    "pose_stack",
    "resolve_system",
    "workspace_stack",
]

SamplesOpt = Annotated[int | None, typer.Option(
    "--samples", help="A stack of 3+ modules: Sobol points per scramble (a power of two).", metavar="N")]
ScramblesOpt = Annotated[int | None, typer.Option(
    "--scrambles", help="A stack of 3+ modules: independent Sobol scrambles (the interval's sample).")]
TipCellsOpt = Annotated[int | None, typer.Option(
    "--tip-cells", help="A stack: cells per axis of the tip map (default 200; 64 for 3+ modules; "
    "--grid for one module).")]
TipGridOpt = Annotated[int | None, typer.Option(
    "--tip-grid", help="A two-module stack: module 1's joint grid of the tip map (default 256).")]


def is_stack_arg(design: str) -> bool:
    """True when DESIGN names a built-in stack or a stack file (``[[module]]`` tables)."""
    from tdesign.stack import BUILTIN_STACKS, is_stack_file

    return design in BUILTIN_STACKS or is_stack_file(design)


def only_for_stacks(options: dict[str, Any]) -> None:
    """Refuse the stack options given with a plain design."""
    for option, value in options.items():
        if value is not None:
            raise InputError(option, "only for a stack (a built-in stack or a file with [[module]] tables)")


def resolve_system(design: str, sets: list[str] | None) -> Design | Stack:
    """A design or a stack from a built-in name or a file, with ``--set`` overrides."""
    return load_system(design, sets or ())


def parse_angles(text: str, option: str, count: int) -> list[float]:
    """``count`` comma-separated angles [rad] (numbers or expressions in pi), module 1 first."""
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != count:
        raise InputError(option, f"needs {count} comma-separated angles (one per module), got {len(parts)}")
    return [parse_angle(p, option) for p in parts]


def designs_lines() -> list[str]:
    """The built-in stacks, one line each, for ``tdesign designs``."""
    from tdesign.stack import BUILTIN_STACKS

    lines = ["", "built-in stacks (modules base to tip; body masses kg; height m = sum of h0 + l0 + h1):"]
    for name, stack in BUILTIN_STACKS.items():
        mods = ", ".join(f"{d.name} (l0 {d.l0:g}, mass {d.mass:g})" for d in stack.modules)
        lines.append(f"{name:8s} N={stack.n_modules}  height {stack.height:g}  total mass {stack.total_mass:g}  "
                     f"modules: {mods}")
    return lines


def _unsupported(options: dict[str, Any], what: str) -> None:
    for option, value in options.items():
        if value not in (None, False, [], ()):
            raise InputError(option, f"not available for a stack ({what})")


def _check_sizes(stack: Stack, grid: int, samples: int | None, scrambles: int | None,
                 tip_cells: int | None, tip_grid: int | None) -> tuple[int, int]:
    from tdesign.stack.tip import MAX_TIP_CELLS
    from tdesign.stack.workspace import DEFAULT_SAMPLES, DEFAULT_SCRAMBLES, check_stack_grid

    n_samples = DEFAULT_SAMPLES if samples is None else samples
    n_scrambles = DEFAULT_SCRAMBLES if scrambles is None else scrambles
    check_stack_grid("--grid", stack, grid, n_samples, n_scrambles)
    if tip_cells is not None and not 4 <= tip_cells <= MAX_TIP_CELLS:
        raise InputError("--tip-cells", f"must be in 4..{MAX_TIP_CELLS}, got {tip_cells}")
    if tip_grid is not None:
        if not 2 <= tip_grid <= 4096:
            raise InputError("--tip-grid", f"must be in 2..4096, got {tip_grid}")
        if stack.n_modules != 2:
            raise InputError("--tip-grid", "only for a two-module stack")
    return n_samples, n_scrambles


def _summary(stack: Stack, grid: int, method: str, samples: int, scrambles: int, tip_cells: int | None,
             tip_grid: int | None, quiet: bool) -> tuple[Any, Any, dict[str, Any]]:
    from tdesign.stack.tip import DEFAULT_TIP_GRID, tip_cells_for, tip_samples, tip_workspace
    from tdesign.stack.workspace import joint_workspace

    what = f"{grid}^{2 * stack.n_modules} grid" if stack.n_modules <= 2 else f"{scrambles} x {samples} Sobol points"
    with spinner(f"workspace {stack.name}: {stack.n_modules} modules, {what}", quiet):
        joint = joint_workspace(stack, grid, method, samples=samples, scrambles=scrambles)
    with spinner(f"workspace {stack.name}: tip map", quiet):
        tip = tip_workspace(stack, tip_cells_for(stack, grid, tip_cells),
                            grid=DEFAULT_TIP_GRID if tip_grid is None else tip_grid,
                            samples=tip_samples(samples, scrambles))
    return joint, tip, {**joint.to_dict(), **tip.to_dict()}


def workspace_stack(stack: Stack, design_arg: str, grid: int, method: str, json_path: Path | None,
                    plot_path: Path | None, samples: int | None, scrambles: int | None, tip_cells: int | None,
                    tip_grid: int | None, quiet: bool, unsupported: dict[str, Any],
                    certified: float | None = None) -> None:
    """``tdesign workspace STACK``: the share of the 2N-torus, per module what it limits, the tip map.

    ``certified``: the target relative gap of ``--certified`` (proven bounds of the share,
    :func:`tdesign.certified.stack.certified_stack`; one or two modules), or None.
    """
    from tdesign.io import provenance, write_figure, write_json

    start = time.perf_counter()
    out = Outputs([("--json", json_path), ("--plot", plot_path)], [design_arg])
    _unsupported(unsupported, "workspace of a stack: --json, --plot, --grid, --samples, --tip-cells, --certified")
    if method not in ("auto", "closed-form"):
        raise InputError("--method", f"a stack takes auto or closed-form, got {method!r}")
    if certified is not None:
        from tdesign.certified import check_precision
        from tdesign.limits import check_precision as precision_limit

        precision_limit("--precision", certified)
        check_precision(certified)
        if stack.n_modules > 2:
            raise InputError("--certified", f"proven bounds need one or two modules, got {stack.n_modules}")
    n_samples, n_scrambles = _check_sizes(stack, grid, samples, scrambles, tip_cells, tip_grid)
    joint, tip, data = _summary(stack, grid, method, n_samples, n_scrambles, tip_cells, tip_grid, quiet)
    cert = None
    if certified is not None:
        from tdesign.certified.stack import certified_stack

        with spinner(f"workspace {stack.name}: certifying the share to {certified:g}", quiet):
            cert = certified_stack(stack, certified)
        data.update(cert.to_dict())
    meta = provenance(stack, method, grid=grid)
    if plot_path is not None:
        from tdesign.plots.stack import plot_tip_workspace

        write_figure(plot_path, plot_tip_workspace(tip), meta)
    data["seconds"] = time.perf_counter() - start
    if json_path is not None:
        write_json(json_path, {**meta, **data})
    _echo_workspace(out, joint, tip, data)
    if cert is not None:
        res = "x".join(str(r) for r in cert.resolution) or "single-module boxes"
        out.echo(f"  certified: share of the {2 * stack.n_modules}-torus in [{cert.inner_fraction:.6f}, "
                 f"{cert.outer_fraction:.6f}] (gap {cert.relative_gap:.2e}), boxes {res}, "
                 f"{cert.seconds:.2f} s")
        if not cert.relative_gap <= cert.precision:
            typer.echo(
                f"certified: stopped short of --precision {cert.precision:g} at a gap of {cert.relative_gap:.3g} "
                "(the certifier's work budget); the bounds above hold, the target was not met", err=True,
            )
            raise typer.Exit(3)


def _echo_workspace(out: Outputs, joint: Any, tip: Any, data: dict[str, Any]) -> None:
    stack = joint.stack
    if joint.method == "grid":
        how = f"grid {joint.resolution}^{2 * stack.n_modules} (cell centres)"
        share = f"joint fraction {joint.joint_fraction:.5f}"
        if joint.rounding_band is not None:
            share += f" (rounding band {joint.rounding_band[0]:.5f}..{joint.rounding_band[1]:.5f})"
    else:
        how = f"{joint.scrambles} scrambles x {joint.resolution} Sobol points"
        share = (f"joint fraction {joint.joint_fraction:.5f}, 95% interval "
                 f"[{joint.ci_low:.5f}, {joint.ci_high:.5f}]")
    out.echo(f"{stack.name}: {stack.n_modules} modules, {how}: {share}")
    for k, (lim, alone) in enumerate(zip(joint.module_limits, joint.module_alone, strict=True), start=1):
        out.echo(f"  module {k}: out of bounds on {lim:.5f} of the torus ({alone:.5f} it alone)")
    median = data["median_orientation_range_rad"]
    out.echo(f"  tip workspace: area {tip.area:.4e} +- {tip.area_error:.1e} m^2 ({tip.method}, "
             f"{tip.x.size}x{tip.x.size} cells of {tip.x[1] - tip.x[0]:.2e} m), median orientation span "
             f"{'n/a' if median is None else f'{median:.3f} rad'}, singular cells: "
             f"{data['tip_parallel_cells']} parallel, {data['tip_serial_cells']} serial")


def pose_stack(stack: Stack, design_arg: str, theta: str, phi: str, json_path: Path | None) -> None:
    """``tdesign pose STACK --theta a,b,... --phi c,d,...``: every module's statics at one pose."""
    from tdesign.io import provenance, write_json
    from tdesign.stack.statics import pose_report

    out = Outputs([("--json", json_path)], [design_arg])
    n = stack.n_modules
    th = parse_angles(theta, "--theta", n)
    ph = parse_angles(phi, "--phi", n)
    report = pose_report(stack, th, ph)
    if json_path is not None:
        write_json(json_path, {**report, **provenance(stack, "auto")})
    out.echo(f"stack {stack.name}: {n} modules  tip = ({report['tip'][0]:.6g}, {report['tip'][1]:.6g}) m, "
             f"orientation {report['tip_orientation']:.6g} rad")
    for m in report["modules"]:
        t = m["tensions"]
        out.echo(
            f"  module {m['module']}: theta {m['theta']:.6g}  phi {m['phi']:.6g}  load ({m['load']['f_x']:.4g} N, "
            f"{m['load']['f_y']:.4g} N, {m['load']['m_z']:.4g} N m)  tensions [N] ({m['tension_source']}) "
            f"{t['t_central']:.6g}, {t['t_left']:.6g}, {t['t_right']:.6g}  feasible {m['feasible']}"
        )
    out.echo(f"feasible: {report['feasible']}   limited by module {report['limiting_module']}, "
             f"{report['limiting_cable']} cable")


def _default_groups(forces: str | None) -> tuple[str, ...]:
    """Every group of a stack; the stiffness group only when forces are given."""
    from tdesign.stack.metrics import STACK_METRIC_GROUPS

    return tuple(g for g in STACK_METRIC_GROUPS if g != "stiffness" or forces is not None)


def evaluate_stack(stack: Stack, design_arg: str, grid: int, json_path: Path | None, samples: int | None,
                   scrambles: int | None, quiet: bool, unsupported: dict[str, Any],
                   metrics: tuple[str, ...] | None = None, tip_cells: int | None = None,
                   tip_grid: int | None = None, modulation: dict[str, float] | None = None,
                   forces: str | None = None) -> None:
    """``tdesign evaluate STACK``: the stack's figures of merit, the row of a stack sweep
    (:func:`tdesign.stack.metrics.stack_evaluation`); the JSON adds the results behind them."""
    from tdesign.io import provenance, write_json
    from tdesign.stack.metrics import check_stack_metrics, stack_evaluation
    from tdesign.stack.tip import DEFAULT_TIP_GRID

    out = Outputs([("--json", json_path)], [design_arg])
    _unsupported(unsupported, "evaluate of a stack: --metrics workspace,modulation,stiffness, --grid, --samples, "
                 "--scrambles, --tip-cells, --tip-grid, --forces, --ratio, --delta, --cable-min, --f-min, --json")
    groups = check_stack_metrics(metrics or _default_groups(forces), "--metrics")
    if "stiffness" in groups and forces is None:
        raise InputError("--forces", f"the stiffness group needs {2 * stack.n_modules} lateral forces "
                         f"(left, right per module), e.g. --forces {','.join(['20,10'] * stack.n_modules)}")
    if forces is not None and "stiffness" not in groups:
        raise InputError("--forces", "only with the stiffness metric group")
    case = None
    if forces is not None:
        from tdesign.cli.stack_elastic import parse_stack_forces

        case = parse_stack_forces([forces], stack.n_modules)[0]
    n_samples, n_scrambles = _check_sizes(stack, grid, samples, scrambles, tip_cells, tip_grid)
    options = modulation or {}
    what = f"{grid}^{2 * stack.n_modules} grid" if stack.n_modules <= 2 else f"{n_scrambles} x {n_samples} Sobol points"
    with spinner(f"evaluate {stack.name}: {stack.n_modules} modules, {what}, {', '.join(groups)}", quiet):
        ev = stack_evaluation(stack, grid, groups, samples=n_samples, scrambles=n_scrambles, tip_cells=tip_cells,
                              tip_grid=DEFAULT_TIP_GRID if tip_grid is None else tip_grid, forces=case, **options)
    details: dict[str, Any] = {}
    if ev.joint is not None and ev.tip is not None:
        details.update({**ev.joint.to_dict(), **ev.tip.to_dict()})
    if ev.modulation is not None:
        details["modulation"] = ev.modulation.to_dict()
    if ev.equilibrium is not None:
        details["equilibrium"] = ev.equilibrium.to_dict()
    head = {"stack": stack.name, "n_modules": stack.n_modules}
    if json_path is not None:
        write_json(json_path, {**provenance(stack, "auto", grid=grid, metrics=list(groups), forces=case, **options),
                               **details, **head, **ev.record})
    for key, value in {**head, **ev.record}.items():
        out.echo(f"{key:30s} {value:.10g}" if isinstance(value, float) else f"{key:30s} {value}")
