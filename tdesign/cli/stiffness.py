"""``tdesign stiffness`` and ``tdesign modulation`` (elastic kinetostatics, paper §5)."""

from __future__ import annotations

import math
from typing import Annotated

import typer

from tdesign.cli._common import (
    CableMinOpt,
    CsvOpt,
    DesignArg,
    FMinOpt,
    JsonOpt,
    Kind,
    Outputs,
    PlotOpt,
    SetOpt,
    check_modulation_options,
    cli_errors,
    command,
    resolve_design,
    table_lines,
)
from tdesign.cli._progress import QuietOpt, spinner
from tdesign.errors import InputError

__all__ = ["parse_forces", "register"]

ForcesOpt = Annotated[
    list[str] | None,
    typer.Option(
        "--forces",
        help="Lateral forces LEFT,RIGHT [N] (repeatable), e.g. --forces 20,10; for a stack of N "
        "modules 2N forces per case, base first, e.g. --forces 20,10,20,10.",
        metavar="LEFT,RIGHT",
    ),
]

def parse_forces(items: list[str] | None) -> list[tuple[float, float]]:
    """Parse ``LEFT,RIGHT`` strings into pairs of finite, non-negative cable forces [N]."""
    if not items:
        raise InputError("--forces", "give at least one LEFT,RIGHT pair, e.g. --forces 20,10")
    out = []
    for item in items:
        parts = item.split(",")
        if len(parts) != 2:
            raise InputError("--forces", f"expected LEFT,RIGHT in N, got {item!r}")
        try:
            left, right = float(parts[0]), float(parts[1])
        except ValueError:
            raise InputError("--forces", f"expected two numbers LEFT,RIGHT, got {item!r}") from None
        if not (math.isfinite(left) and math.isfinite(right)):
            raise InputError("--forces", f"forces must be finite, got {item!r}")
        if left < 0.0 or right < 0.0:
            raise InputError("--forces", f"cable forces pull: they must be >= 0 N, got {item!r}")
        out.append((left, right))
    return out


def stiffness(
    design: DesignArg,
    forces: ForcesOpt = None,
    rigid: Annotated[
        bool, typer.Option("--rigid", help="Rigid central cable (paper §4) instead of a spring.")
    ] = False,
    sets: SetOpt = None,
    csv_path: CsvOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Every equilibrium under given lateral forces, with its stiffness.

    For a stack (DESIGN a built-in stack or a stack file), each --forces is one case of 2N
    forces F1L,F1R,F2L,F2R,... (module order, base first): one row per case, the
    equilibrium with every module on its narrow branch, the tip (tip_x, tip_y, tip_theta),
    the eigenvalues k_tip_max >= k_tip_min of the tip's stiffness (N/m, every other
    coordinate free), both stability flags and every module's tensions and angles.

    One row per force pair and equilibrium: pose x, y (m), theta, phi (rad), central
    tension (N), region (of the rigid-cable static workspace on a 1200 grid), stability
    with held free lengths and with pure force sources, the paper's eigenvalues
    k1 >= k2 >= k3 of K (N/m; the rotational one in N m, unit-dependent) with
    eigenvectors in (x, y, theta), and the stiffness felt at P with the rotation free:
    kp_max >= kp_min, k_perp perpendicular to the central cable (N/m) and k_theta
    (N m/rad). With --rigid, K is the same formula with the design's k_central at the
    rigid equilibrium.
    """
    with cli_errors():
        from tdesign.cli.stack_elastic import is_stack, stiffness_of_stack

        if is_stack(design):
            return stiffness_of_stack(design, forces, sets, csv_path, quiet, rigid)
        out = Outputs([("--csv", csv_path)], [design])
        pairs = parse_forces(forces)
        d = resolve_design(design, sets)
        from tdesign.api import STIFFNESS_COLUMNS
        from tdesign.api import stiffness as table_of

        with spinner(f"stiffness {d.name}: equilibria of {len(pairs)} force pair(s)", quiet):
            frame = table_of(d, pairs, rigid=rigid)
        rows = frame.to_dict("records")
        model = "rigid central cable" if rigid else "elastic central cable"
        if csv_path is not None:
            from tdesign.io import provenance, write_csv

            method = "multi-start Newton; rigid" if rigid else "multi-start Newton; elastic"
            write_csv(csv_path, frame, meta=provenance(d, method, forces=pairs))
        out.echo(
            f"design {d.name}, {model}: {len(rows)} equilibria for {len(pairs)} force pair(s)"
        )
        for line in table_lines(STIFFNESS_COLUMNS, rows):
            out.echo(line)
        if csv_path is not None:
            out.echo(f"wrote {csv_path}")


KFloorOpt = Annotated[
    float,
    typer.Option("--k-floor", help="Service condition: smallest k_perp kept along the branch "
                 "[N/m] (a force d at P moves it at most d / k_floor); 0 = off."),
]
LoadOpt = Annotated[
    float,
    typer.Option("--load", help="Service condition: capacity margin kept along the branch [N] "
                 "(any force this large at P, besides the weight, stays balanced); 0 = off."),
]


def modulation(
    design: DesignArg,
    ratio: Annotated[
        float, typer.Option("--ratio", help="Force ratio t_left / t_right [1].")
    ] = 2.0,
    delta: Annotated[
        float, typer.Option("--delta", help="Allowed drift of P from its place at F_max [m].")
    ] = 1e-3,
    cable_min: CableMinOpt = 5e-3,
    f_min: FMinOpt = 1.0,
    k_floor: KFloorOpt = 0.0,
    load: LoadOpt = 0.0,
    sets: SetOpt = None,
    json_path: JsonOpt = None,
    plot_path: PlotOpt = None,
    quiet: QuietOpt = False,
) -> None:
    """Stiffness modulation range: F_lo, F_max, drift, k_perp at both ends, M and M_eig.

    M = k_perp(F_max) / k_perp(F_lo) with k_perp the stiffness felt at P perpendicular to
    the central cable (N/m); M_eig is the same ratio of the paper's eigenvalue k2. Each
    end names the condition that sets it. At both ends: the Cartesian stiffness at P
    (eigenvalues, ratio), the displacement under a unit force, the capacity margin and the
    shortest lateral cable, all of the elastic equilibrium.

    For a stack: every module on its narrow branch at t_left = F, t_right = F / ratio,
    every condition checked in every module (--cable-min applies to each module as given),
    the tip within --delta; reports k_tip_min and k_tip_max at both ends and the tip's
    range k_tip_min(F_max) / k_tip_min(F_lo). The service conditions (--k-floor, --load)
    are those of one module and are refused for a stack.
    """
    with cli_errors():
        check_modulation_options(ratio, delta, cable_min, f_min, k_floor, load)
        from tdesign.cli.stack_elastic import is_stack, modulation_of_stack

        if is_stack(design):
            if k_floor > 0 or load > 0:
                from tdesign.errors import InputError

                raise InputError("--k-floor" if k_floor > 0 else "--load",
                                 "the service conditions are defined for one module, not yet for a stack")
            return modulation_of_stack(design, ratio, delta, cable_min, f_min, sets, json_path, plot_path, quiet)
        out = Outputs([("--json", json_path), ("--plot", plot_path)], [design])
        d = resolve_design(design, sets)
        from tdesign.modulation import modulation as analyse

        with spinner(f"modulation {d.name}: following the narrow branch", quiet):
            result = analyse(d, ratio=ratio, delta=delta, cable_min=cable_min, f_min=f_min,
                             k_floor=k_floor, load=load)
        if plot_path is not None and not result.ok:
            raise InputError("--plot", f"nothing to plot: status {result.status}")
        meta = {"design": d.name, "ratio": ratio, "delta": delta, "k_floor": k_floor, "load": load}
        if json_path is not None:
            from tdesign.io import provenance, write_json

            summary = {
                k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in result.to_dict(curve=result.ok).items()
            }
            write_json(json_path, {**summary, **provenance(d, "continuation + brentq")})
        if plot_path is not None:
            from tdesign.io import provenance, write_figure
            from tdesign.plots.paper import modulation_overview
            from tdesign.workspace import cartesian_workspace

            sel = (result.curve_f >= result.f_lo) & (result.curve_f <= result.f_max)
            cx, cy = float(result.curve_x[sel].mean()), float(result.curve_y[sel].mean())
            half = max(2.5e-3, 1.5 * float(result.curve_drift.max()))
            window = cartesian_workspace(d, 300, window=((cx - half, cx + half), (cy - half, cy + half)))
            fig = modulation_overview(result, window, k_central=d.k_central)
            write_figure(plot_path, fig, meta={**meta, **provenance(method="modulation")})
        service = "".join((f"  k_floor {k_floor:g} N/m" if k_floor > 0 else "",
                           f"  load {load:g} N" if load > 0 else ""))
        out.echo(f"design {d.name}  ratio {ratio:g}  delta {delta:g} m{service}  status: {result.status}")
        if result.ok:
            out.echo(
                f"F_lo  = {result.f_lo:.6g} N  (limit: {result.f_lo_limit})  "
                f"k_perp = {result.k_perp_lo:.6g} N/m  k2 = {result.k2_lo:.6g} (eigenvalue of K, mixed units)  "
                f"P = ({result.p_lo[0]:.6g}, {result.p_lo[1]:.6g}) m"
            )
            out.echo(
                f"F_max = {result.f_max:.6g} N  (limit: {result.f_max_limit})  "
                f"k_perp = {result.k_perp_max:.6g} N/m  k2 = {result.k2_max:.6g} (eigenvalue of K, mixed units)  "
                f"P = ({result.p_max[0]:.6g}, {result.p_max[1]:.6g}) m"
            )
            out.echo(
                f"drift = {result.drift:.6g} m   M = {result.modulation_range:.6g}   "
                f"M_eig = {result.modulation_range_eig:.6g}"
            )
            for end, name in (("lo", "F_lo "), ("max", "F_max")):
                kp_min, kp_max = getattr(result, f"kp_min_{end}"), getattr(result, f"kp_max_{end}")
                out.echo(
                    f"at {name}: K_P eigenvalues {kp_max:.6g}, {kp_min:.6g} N/m (ratio "
                    f"{kp_max / kp_min:.4g}); a 1 N force moves P up to {1e3 / kp_min:.4g} mm; "
                    f"capacity margin {getattr(result, f'capacity_{end}'):.4g} N; shortest lateral "
                    f"cable {1e3 * getattr(result, f'cable_length_{end}'):.4f} mm"
                )
            out.echo(
                f"shortest lateral cable along the branch {1e3 * result.cable_length_min:.4f} mm "
                f"(margin {1e3 * result.cable_margin:.4f} mm to cable_min {1e3 * result.cable_min:g} mm)"
            )
        else:
            out.echo(result.reason)
        for path in (json_path, plot_path):
            if path is not None:
                out.echo(f"wrote {path}")


def register(app: typer.Typer) -> None:
    """Add the commands of this module to ``app``."""
    command(app, stiffness, inputs=["design"], outputs={"csv_path": Kind.CSV})
    command(app, modulation, inputs=["design"], outputs={"json_path": Kind.FILE, "plot_path": Kind.FIGURE})
