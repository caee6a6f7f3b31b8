"""``tdesign designs`` and ``tdesign pose``."""

from __future__ import annotations

from typing import Annotated, Any

import typer

from tdesign.cli._common import (
    DesignArg,
    JsonOpt,
    Kind,
    Outputs,
    SetOpt,
    cli_errors,
    command,
    parse_angle,
    resolve_design,
)

__all__ = ["register"]


def designs() -> None:
    """List the built-in designs as a table (lengths m, mass kg, tensions N, stiffness N/m)."""
    from tdesign.design import BUILTIN_DESIGNS, DESIGN_FIELDS

    cells = [
        [str(v) if isinstance(v, str) else f"{v:g}" for v in d.to_dict().values()]
        for d in BUILTIN_DESIGNS.values()
    ]
    widths = [max(len(f), *(len(row[i]) for row in cells)) for i, f in enumerate(DESIGN_FIELDS)]
    typer.echo("  ".join(f.ljust(w) for f, w in zip(DESIGN_FIELDS, widths, strict=True)))
    for row in cells:
        typer.echo("  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)).rstrip())


def _clean(value: float, scale: float) -> float:
    """``value``, or 0 when it is round-off: below 1e-12 of ``scale`` (the design's size)."""
    return 0.0 if abs(value) <= 1e-12 * scale else value


def pose(
    design: DesignArg,
    theta: Annotated[
        str,
        typer.Option("--theta", help="Platform orientation [rad]: a number or an expression in pi.", metavar="ANGLE"),
    ],
    phi: Annotated[
        str,
        typer.Option("--phi", help="Central cable angle [rad], e.g. -pi/2 (platform hanging).", metavar="ANGLE"),
    ],
    sets: SetOpt = None,
    json_path: JsonOpt = None,
) -> None:
    """Statics of one pose: P, attachment points, det W, tensions, feasibility, region."""
    with cli_errors():
        from tdesign.workspace import pose_report

        out = Outputs([("--json", json_path)], [design])
        theta_rad, phi_rad = parse_angle(theta, "--theta"), parse_angle(phi, "--phi")
        d = resolve_design(design, sets)
        report: dict[str, Any] = pose_report(d, theta_rad, phi_rad)
        if json_path is not None:
            from tdesign.io import provenance, write_json

            write_json(json_path, {**report, **provenance(d, report["tension_source"])})
        t = report["tensions"]
        size = max(d.b0, d.b1, d.h0, d.h1, d.l0)  # lengths [m]; det W is a length too
        force = max(d.weight, d.t_max)  # [N]
        out.echo(f"design {d.name}  theta = {theta_rad:.6g} rad  phi = {phi_rad:.6g} rad")
        for key in ("P", "C1", "A1", "B1"):
            x, y = (_clean(v, size) for v in report[key])
            out.echo(f"{key} = ({x:.6g}, {y:.6g}) m")
        out.echo(f"det W = {_clean(report['det_w'], size):.6g} m   singular: {report['singular']}")
        central, left, right = (_clean(t[k], force) for k in ("t_central", "t_left", "t_right"))
        out.echo(
            f"tensions [N] ({report['tension_source']}): central {central:.6g}, "
            f"left {left:.6g}, right {right:.6g}"
        )
        out.echo(
            f"feasible: {report['feasible']}   region: {report['region']} "
            f"(component on a {report['region_grid']} grid)"
        )


def register(app: typer.Typer) -> None:
    """Add the commands of this module to ``app``."""
    command(app, designs)
    command(app, pose, inputs=["design"], outputs={"json_path": Kind.FILE})
