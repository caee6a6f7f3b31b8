"""Tables and figure (beyond the paper): the designer's question at fig5's envelope, with service conditions.

    python pipelines/optimise_service.py [--spec examples/optimise_service.toml] [--workers 2]
        [--table reports/tables/optimise_service.csv]
        [--front reports/tables/optimise_service_front.csv]
        [--branch reports/tables/optimise_service_branch.csv]
        [--design reports/optimum_service.toml] [--out-dir reports/figures]

Runs the spec (fig5's envelope, payload and actuators; k_perp at least k_floor and a
capacity margin at least load along the whole range; M against k_perp_max by an
epsilon-constraint sweep) and writes

- ``optimise_service.csv``: metric, fig5 and optimum values under the service conditions:
  the range as k_perp from F_lo to F_max [N/m], both ends' limits, the capacity margin
  [N], the shortest lateral cable and its margin [m], the Cartesian stiffness at P at both
  ends and the displacement under a unit force, the first-order check (converged, its
  residual and what holds the optimum), evaluations;
- ``optimise_service_front.csv``: the non-dominated designs in (M, k_perp_max);
- ``optimise_service_branch.csv``: along the branch of fig5 and of the optimum (``design``
  column) from F_lo to F_max: level [N], k_perp [N/m], capacity margin [N], drift [m],
  shortest lateral cable [m];
- ``optimum_service.toml``: the optimum as a design file;
- ``optimise_service.png``/``.pdf``: capacity and drift against k_perp along both branches
  (the range from its floor to its top), and the front of M against k_perp_max.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import pandas as pd

from tdesign.design import Design, load_design
from tdesign.io import atomic_open, provenance, write_csv, write_figure
from tdesign.modulation import ModulationResult, modulation
from tdesign.optimise import OptimiseResult, design_toml, optimise, parse_spec
from tdesign.plots.style import COLORS, new_figure

ROOT = Path(__file__).resolve().parents[1]

#: Rows of the comparison table: (metric, unit, how it is read from a modulation result).
_ROWS: tuple[tuple[str, str], ...] = (
    ("modulation_range", "1"), ("k_perp_lo", "N/m"), ("k_perp_max", "N/m"), ("f_lo", "N"),
    ("f_max", "N"), ("f_lo_limit", ""), ("f_max_limit", ""), ("drift", "m"),
    ("capacity_lo", "N"), ("capacity_max", "N"), ("cable_length_min", "m"), ("cable_margin", "m"),
    ("kp_max_lo", "N/m"), ("kp_min_lo", "N/m"), ("kp_max_max", "N/m"), ("kp_min_max", "N/m"),
    ("stiffness_ratio_lo", "1"), ("stiffness_ratio_max", "1"), ("displacement_lo", "m/N"),
    ("displacement_max", "m/N"),
)


def _service(design: Design, result: OptimiseResult) -> ModulationResult:
    spec = result.spec
    return modulation(design, spec.ratio, spec.delta, cable_min=spec.cable_min, f_min=spec.f_min,
                      k_floor=spec.k_floor, load=spec.load)


def service_table(result: OptimiseResult, base: ModulationResult, best: ModulationResult) -> pd.DataFrame:
    """``metric, unit, fig5, optimum``: geometry, the service figures of both designs and the
    optimiser's own account (converged, residual, what holds the optimum, evaluations)."""
    rows: list[dict[str, Any]] = [
        {"metric": n, "unit": "m", "fig5": getattr(result.base_design, n),
         "optimum": getattr(result.best_design, n)} for n in ("b0", "b1", "h0", "l0", "h1")]
    for name, unit in _ROWS:
        rows.append({"metric": name, "unit": unit, "fig5": getattr(base, name), "optimum": getattr(best, name)})
    fo = result.first_order
    rows += [
        {"metric": "feasible", "unit": "", "fig5": result.base_feasible, "optimum": result.best_feasible},
        {"metric": "converged", "unit": "", "fig5": "", "optimum": "" if fo is None else fo.converged},
        {"metric": "first_order_residual", "unit": "1", "fig5": "",
         "optimum": "" if fo is None else fo.residual},
        {"metric": "held_by", "unit": "", "fig5": "", "optimum": "" if fo is None else "; ".join(fo.holding)},
        {"metric": "evaluations", "unit": "", "fig5": "", "optimum": len(result.history)},
        {"metric": "front_size", "unit": "", "fig5": "", "optimum": len(result.front)},
    ]
    return pd.DataFrame(rows).astype({"fig5": object, "optimum": object})


def branch_table(branches: dict[str, ModulationResult]) -> pd.DataFrame:
    """The curve samples from F_lo to F_max of each design's branch."""
    frames = []
    for name, r in branches.items():
        sel = (r.curve_f >= r.f_lo * (1 - 1e-12)) & (r.curve_f <= r.f_max * (1 + 1e-12))
        frames.append(pd.DataFrame({
            "design": name, "f": r.curve_f[sel], "k_perp": r.curve_k_perp[sel],
            "capacity": r.curve_capacity[sel], "drift": r.curve_drift[sel],
            "cable_length": r.curve_cable_length[sel]}))
    return pd.concat(frames, ignore_index=True)


def service_figure(result: OptimiseResult, branches: dict[str, ModulationResult]) -> Any:
    """Capacity and drift against k_perp along the branches; M against k_perp_max on the front."""
    spec = result.spec
    fig, (ax_c, ax_d, ax_f) = new_figure(3, width=4.3, height=3.8)
    colors = {"fig5": COLORS["pose"], "optimum": COLORS["narrow"]}
    for name, r in branches.items():
        sel = (r.curve_f >= r.f_lo * (1 - 1e-12)) & (r.curve_f <= r.f_max * (1 + 1e-12))
        k = r.curve_k_perp[sel]
        label = f"{name}: M = {r.modulation_range:.3g}"
        ax_c.plot(k, r.curve_capacity[sel], color=colors[name], lw=1.8, label=label)
        ax_d.plot(k, 1e3 * r.curve_drift[sel], color=colors[name], lw=1.8, label=label)
    for ax in (ax_c, ax_d):
        ax.set_xscale("log")
        ax.set_xlabel(r"$k_\perp$ at P along the range, $F_{lo}$ to $F_{max}$ [N/m]")
        ax.grid(True, which="both", alpha=0.3, lw=0.5)
        if spec.k_floor > 0:
            ax.axvline(spec.k_floor, color="0.3", ls=":", lw=1.0)
            ax.annotate(f"k_floor {spec.k_floor:g} N/m", (spec.k_floor, 0.02), xycoords=("data", "axes fraction"),
                        fontsize=7, color="0.3", rotation=0, xytext=(3, 0), textcoords="offset points")
    if spec.load > 0:
        ax_c.axhline(spec.load, color="0.3", ls="--", lw=1.0)
        ax_c.annotate(f"load {spec.load:g} N", (0.02, spec.load), xycoords=("axes fraction", "data"),
                      fontsize=7, color="0.3", xytext=(0, 3), textcoords="offset points")
    ax_c.set_ylabel("capacity margin at P [N]")
    ax_c.set_ylim(bottom=0.0)
    ax_c.set_title("load the pose still carries", fontsize=9)
    ax_c.legend(fontsize=7, loc="center left")
    ax_d.axhline(1e3 * spec.delta, color="0.3", ls="--", lw=1.0)
    ax_d.set_ylabel(r"drift $|P(F) - P(F_{max})|$ [mm]")
    ax_d.set_ylim(bottom=0.0)
    ax_d.set_title("drift of P along the range", fontsize=9)
    front = pd.DataFrame(result.front)
    if len(front):
        front = front.sort_values("k_perp_max")
        ax_f.step(front["k_perp_max"], front["modulation_range"], where="post", color=COLORS["narrow"], lw=1.2)
        ax_f.plot(front["k_perp_max"], front["modulation_range"], "o", color=COLORS["narrow"], ms=4,
                  label="front (non-dominated)")
    base = branches["fig5"]
    ax_f.plot([base.k_perp_max], [base.modulation_range], "s", color=COLORS["pose"], ms=6, label="fig5")
    best = branches["optimum"]
    ax_f.plot([best.k_perp_max], [best.modulation_range], "*", color="red", mec="k", ms=12, label="optimum")
    ax_f.set_xlabel(r"$k_\perp$ at $F_{max}$ [N/m]")
    ax_f.set_ylabel("modulation range M [1]")
    ax_f.set_title("M against the top stiffness, same conditions", fontsize=9)
    ax_f.grid(True, alpha=0.3, lw=0.5)
    ax_f.legend(fontsize=7, loc="center left")
    fig.suptitle(f"fig5's envelope with k_perp >= {spec.k_floor:g} N/m and a capacity margin >= "
                 f"{spec.load:g} N along the range", fontsize=10)
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spec", type=Path, default=ROOT / "examples" / "optimise_service.toml")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--table", type=Path, default=Path("reports/tables/optimise_service.csv"))
    parser.add_argument("--front", type=Path, default=Path("reports/tables/optimise_service_front.csv"))
    parser.add_argument("--branch", type=Path, default=Path("reports/tables/optimise_service_branch.csv"))
    parser.add_argument("--design", type=Path, default=Path("reports/optimum_service.toml"))
    parser.add_argument("--out-dir", type=Path, default=Path("reports/figures"))
    args = parser.parse_args(argv)
    spec = parse_spec(args.spec.read_text(encoding="utf-8"), source=str(args.spec))
    base = load_design(spec.base)

    def progress(event: dict[str, Any]) -> None:
        print(f"optimise_service: run {event['run']} {event['stage']} {event['generation']} "
              f"evals {event['evaluations']} best {event['best']['objective']:.6g}", flush=True)

    result = optimise(spec, base, workers=args.workers, progress=progress)
    branches = {"fig5": _service(result.base_design, result), "optimum": _service(result.best_design, result)}
    meta = provenance(result.best_design, spec.method, spec=spec.to_dict(), spec_sha256=spec.digest(),
                      seed=result.seed)
    write_csv(args.table, service_table(result, branches["fig5"], branches["optimum"]), meta)
    columns = list(result.history[0])
    write_csv(args.front, pd.DataFrame(result.front, columns=columns), meta)
    write_csv(args.branch, branch_table(branches), meta)
    with atomic_open(args.design) as fh:
        fh.write(design_toml(result.best_design, (
            f"pipelines/optimise_service.py {args.spec.name}: M = {result.value:.6g} with k_floor "
            f"{spec.k_floor:g} N/m and load {spec.load:g} N (base {base.name}: {result.base_value:.6g})",
            f"spec_sha256 {spec.digest()}, seed {result.seed}",
        )))
    fig = service_figure(result, branches)
    for ext in ("png", "pdf"):
        write_figure(args.out_dir / f"optimise_service.{ext}", fig, meta)
    fo = result.first_order
    print(f"M {result.base_value:.6g} (fig5) -> {result.value:.6g}, converged "
          f"{None if fo is None else fo.converged} in {len(result.history)} evaluations, "
          f"{result.seconds:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
