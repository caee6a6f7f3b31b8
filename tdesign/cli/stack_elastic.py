"""``tdesign stiffness STACK`` and ``tdesign modulation STACK``: the commands' stack forms.

The single-module commands (:mod:`tdesign.cli.stiffness`) hand a stack over to these.
"""

from __future__ import annotations

import math
from pathlib import Path

from tdesign.cli._common import Outputs, table_lines
from tdesign.cli._progress import spinner
from tdesign.design import BUILTIN_DESIGNS
from tdesign.errors import InputError
from tdesign.stack import BUILTIN_STACKS, Stack, StackError, is_stack_file, load_system

__all__ = ["is_stack", "modulation_of_stack", "parse_stack_forces", "stiffness_of_stack"]


def is_stack(spec: str) -> bool:
    """True when :func:`tdesign.stack.load_system` reads ``spec`` as a stack: a built-in
    stack, or a stack file that is not the name of a built-in design."""
    return spec in BUILTIN_STACKS or (spec not in BUILTIN_DESIGNS and is_stack_file(spec))


def _load(spec: str, sets: list[str] | None) -> Stack:
    try:
        system = load_system(spec, sets or ())
    except StackError as exc:
        raise InputError(exc.field, str(exc).split(": ", 1)[-1]) from None
    if not isinstance(system, Stack):
        raise InputError("stack", f"{spec!r} is a design, not a stack")
    return system


def parse_stack_forces(items: list[str] | None, n_modules: int) -> list[tuple[float, ...]]:
    """Parse ``F1L,F1R,F2L,F2R,...`` strings (``2N`` non-negative finite forces each) [N]."""
    example = ",".join(["20,10"] * n_modules)
    if not items:
        raise InputError("--forces", f"give at least one case of {2 * n_modules} forces, e.g. --forces {example}")
    out = []
    for item in items:
        parts = item.split(",")
        if len(parts) != 2 * n_modules:
            raise InputError("--forces", f"a stack of {n_modules} modules needs {2 * n_modules} forces "
                             f"(left, right per module, base first), got {len(parts)} in {item!r}")
        try:
            values = tuple(float(p) for p in parts)
        except ValueError:
            raise InputError("--forces", f"expected numbers in N, got {item!r}") from None
        if not all(math.isfinite(v) for v in values):
            raise InputError("--forces", f"forces must be finite, got {item!r}")
        if any(v < 0.0 for v in values):
            raise InputError("--forces", f"lateral forces are cable tensions, never negative, got {item!r}")
        out.append(values)
    return out


def stiffness_of_stack(
    spec: str, forces: list[str] | None, sets: list[str] | None, csv_path: Path | None, quiet: bool,
    rigid: bool,
) -> None:
    """``tdesign stiffness STACK``: the narrow equilibrium of every case, its tip stiffness."""
    out = Outputs([("--csv", csv_path)], [spec])
    if rigid:
        raise InputError("--rigid", "is for a single module; a stack's equilibria are elastic")
    stack = _load(spec, sets)
    cases = parse_stack_forces(forces, stack.n_modules)
    from tdesign.stack.elastic import NoNarrowEquilibrium, stiffness_table

    with spinner(f"stiffness {stack.name}: narrow equilibria of {len(cases)} case(s)", quiet):
        try:
            frame = stiffness_table(stack, cases)
        except NoNarrowEquilibrium as exc:
            raise InputError("--forces", str(exc)) from None
    if csv_path is not None:
        from tdesign.io import provenance, write_csv

        write_csv(csv_path, frame, meta=provenance(stack, "narrow branch: module seeds, Newton, "
                                                   "continuation in the coupling; elastic", forces=cases))
    out.echo(f"stack {stack.name} ({stack.n_modules} modules), elastic: narrow equilibrium of "
             f"{len(cases)} case(s)")
    cols = ["case", "tip_x", "tip_y", "tip_theta", "k_tip_max", "k_tip_min", "stable", "stable_force_control",
            *(f"t_central_{k}" for k in range(1, stack.n_modules + 1))]

    for line in table_lines(cols, frame.to_dict("records")):
        out.echo(line)
    if csv_path is not None:
        out.echo(f"wrote {csv_path}")


def modulation_of_stack(
    spec: str, ratio: float, delta: float, cable_min: float, f_min: float, sets: list[str] | None,
    json_path: Path | None, plot_path: Path | None, quiet: bool,
) -> None:
    """``tdesign modulation STACK``: every module at ``ratio``, ``cable_min`` for every module."""
    out = Outputs([("--json", json_path), ("--plot", plot_path)], [spec])
    stack = _load(spec, sets)
    from tdesign.stack.modulation import stack_modulation

    with spinner(f"modulation {stack.name}: following the stack's narrow branch", quiet):
        result = stack_modulation(stack, ratio=ratio, delta=delta, cable_min=cable_min, f_min=f_min)
    if plot_path is not None and not result.ok:
        raise InputError("--plot", f"nothing to plot: status {result.status}")
    if json_path is not None:
        from tdesign.io import provenance, write_json

        summary = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                   for k, v in result.to_dict(curve=result.ok).items()}
        write_json(json_path, {**summary, "stack": stack.name, "n_modules": stack.n_modules,
                               **provenance(stack, "continuation + brentq on the stack")})
    if plot_path is not None:
        from tdesign.io import provenance, write_figure
        from tdesign.plots.stack import tip_stiffness_curves

        fig = tip_stiffness_curves({stack.name: result})
        write_figure(plot_path, fig, meta={"stack": stack.name, **provenance(method="stack modulation")})
    out.echo(f"stack {stack.name} ({stack.n_modules} modules)  ratio {ratio:g}  delta {delta:g} m  "
             f"cable_min {cable_min:g} m in every module  status: {result.status}")
    if result.ok:
        for end, f, limit, module, kmin, kmax, tip in (
            ("F_lo ", result.f_lo, result.f_lo_limit, result.f_lo_module, result.k_tip_min_lo,
             result.k_tip_max_lo, result.tip_lo),
            ("F_max", result.f_max, result.f_max_limit, result.f_max_module, result.k_tip_min_max,
             result.k_tip_max_max, result.tip_max),
        ):
            where = f" of module {module}" if module else ""
            out.echo(f"{end} = {f:.6g} N  (limit: {limit}{where})  k_tip_min = {kmin:.6g} N/m  "
                     f"k_tip_max = {kmax:.6g} N/m  tip = ({tip[0]:.6g}, {tip[1]:.6g}) m")
        out.echo(f"drift = {result.drift:.6g} m   tip range k_tip_min(F_max)/k_tip_min(F_lo) = "
                 f"{result.tip_range:.6g}")
    else:
        out.echo(result.reason)
    for path in (json_path, plot_path):
        if path is not None:
            out.echo(f"wrote {path}")
