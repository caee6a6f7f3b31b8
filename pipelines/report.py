"""The report: one page walking through the paper's §3-5 and beyond, from the tables.

    python pipelines/report.py [--reports reports] [--out reports/report.md]

Every number comes from a CSV under reports/tables/ (or reports/bench.csv); every figure is
linked relatively (figures/*.png). Nothing is computed here.
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path
from typing import Any

import pandas as pd

from tdesign.io import atomic_open, read_table


def _read(path: Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """A table and its provenance (the ``PATH.meta.json`` sidecar)."""
    return read_table(path, keep_default_na=False)


def _cell(value: object, column: str = "") -> str:
    if isinstance(value, bool):
        if column == "pass":
            return "pass" if value else "**FAIL**"
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value).replace("|", "\\|")


def _short(value: object) -> object:
    """A number stored as text (mixed-type columns) shown with 6 significant digits."""
    if isinstance(value, str) and value not in ("True", "False"):
        try:
            return f"{float(value):.6g}"
        except ValueError:
            return value
    return value


def _table(frame: pd.DataFrame, columns: list[str] | None = None) -> str:
    cols = columns or list(frame.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in frame.iterrows():
        lines.append("| " + " | ".join(_cell(row[c], c) for c in cols) + " |")
    return "\n".join(lines)


def _figure(name: str, caption: str) -> str:
    return f"![{caption}](figures/{name}.png)\n\n*{caption}* ([PDF](figures/{name}.pdf))"


def _claims(frame: pd.DataFrame, section: int) -> str:
    part = frame[frame["section"] == section]
    return _table(part, ["quantity", "paper", "ours", "tolerance", "pass"])


#: A constraint met by less than this share of its limit is reported as nearly binding.
NEAR_LIMIT = 0.05


def _optimisation_account(
    frame: pd.DataFrame, meta: dict[str, Any], analysis: pd.DataFrame | None,
    front: pd.DataFrame | None = None, runs: list[dict[str, Any]] | None = None,
) -> list[str]:
    """Prose on the optimum, every number read from ``optimise_best.csv``,
    ``optimise_analysis.csv`` and ``optimise_front.csv`` (``runs``: the ``pareto_runs`` of
    the front's provenance, the level of every run)."""
    import json

    cols = [c for c in ("fig5", "optimum", "congruent") if c in frame.columns]
    row = {str(r["metric"]): tuple(str(r[c]) for c in cols) for _, r in frame.iterrows()}

    def num(metric: str, which: int) -> float:
        return float(row[metric][which])

    spec = meta.get("spec", {})
    if isinstance(spec, str):  # provenance of a file written before the sidecar
        spec = json.loads(spec)
    env = spec.get("envelope", {})
    bounds = ", ".join(f"{k} in [{v['min']:g}, {v['max']:g}] m" for k, v in spec.get("params", {}).items())
    derived = ", ".join(f"{k} in [{v['min']:g}, {v['max']:g}] m" for k, v in spec.get("derived", {}).items())
    cons = ", ".join(f"{k} = {v:g}" for k, v in spec.get("constraints", {}).items())
    geometry = ", ".join(f"{k} = {float(row[k][1]):.4g}" for k in ("b0", "b1", "h0", "l0", "h1"))
    pareto = spec.get("pareto")
    out = [
        f"*The question.* For fig5's reach and payload (overall height h0 + l0 + h1 = "
        f"{env.get('height', 0):g} m exactly, bases at most {env.get('width_max', 0):g} m wide, "
        f"{spec.get('mass', 0):g} kg, tensions within [{spec.get('t_min', 0):g}, {spec.get('t_max', 0):g}] N, "
        f"f_min = {spec.get('f_min', 0):g} N, delta = {spec.get('delta', 0):g} m, cable_min = "
        f"{spec.get('cable_min', 0):g} m), which shape gives the widest stiffness range M at P? "
        f"`tdesign optimise examples/optimise.toml` searches {bounds} (h1 = height - h0 - l0, "
        f"kept within {derived or 'no bounds'}), subject to {cons or 'no constraint'} (seed "
        f"{spec.get('seed')}, grid {spec.get('grid')}).",
        "",
        f"*The answer.* The optimum ({geometry} m; `reports/optimum.toml`, which `tdesign evaluate` "
        f"accepts) reaches M = {num('modulation_range', 1):.4g} against {num('modulation_range', 0):.4g} "
        f"for fig5 ({num('modulation_range', 1) / num('modulation_range', 0):.3g}-fold), with k_perp "
        f"at F_max {num('k_perp_max', 1):.4g} N/m against fig5's {num('k_perp_max', 0):.4g} N/m and at "
        f"F_lo {num('k_perp_lo', 1):.4g} against {num('k_perp_lo', 0):.4g} N/m. F_max is set by "
        f"{row['f_max_limit'][1]} and F_lo by {row['f_lo_limit'][1]}.",
    ]
    if pareto and front is not None and len(front) >= 2:
        second = str(pareto["objective"])
        lo, hi = front.iloc[0], front.iloc[-1]
        ks = sorted(front[second].astype(float))
        gap = max(b - a for a, b in itertools.pairwise(ks)) / max(ks[-1] - ks[0], 1e-300)
        if isinstance(pareto["levels"], list):
            how = f"{second} >= each of {', '.join(f'{v:g}' for v in pareto['levels'])}"
        else:
            eps = [float(r["epsilon"]) for r in runs or () if r["maximise"] == "modulation_range"
                   and float(r["epsilon"]) > 0.0]
            how = (f"{second} >= a level, for {len(eps)} levels ({', '.join(f'{v:.5g}' for v in eps)}) "
                   f"placed one by one in the widest gap of the front so far, between the optimum "
                   f"of M and the design with the largest {second} found,")
        out += ["", f"*The trade-off.* Maximising M subject to {how} gives a front of {len(front)} "
                f"non-dominated designs (`tables/optimise_front.csv`; the widest gap between "
                f"neighbours is {100 * gap:.0f} % of its {second} span): from M = "
                f"{float(lo['modulation_range']):.4g} at {second} = {float(lo[second]):.4g} to M = "
                f"{float(hi['modulation_range']):.4g} at {float(hi[second]):.4g}; every design of it "
                f"beats fig5 in both (M {num('modulation_range', 0):.4g}, {second} "
                f"{num(second, 0):.4g})."
                if min(front["modulation_range"].astype(float)) > num("modulation_range", 0)
                and min(front[second].astype(float)) >= num(second, 0) else
                f"*The trade-off.* The front has {len(front)} non-dominated designs, from M = "
                f"{float(lo['modulation_range']):.4g} at {second} = {float(lo[second]):.4g} to M = "
                f"{float(hi['modulation_range']):.4g} at {float(hi[second]):.4g}."]
    if analysis is not None:
        a = analysis[analysis["design"] == "optimum"]
        binding = a[(a["binding"].astype(str) == "True") & a["kind"].isin(
            ["bound", "derived", "envelope", "constraint", "modulation"])]
        slack = a[(a["binding"].astype(str) != "True") & a["kind"].isin(["constraint", "modulation",
                                                                         "envelope"])]
        words = "; ".join(f"{r['key']} ({r['name']} = {float(r['value']):.4g})" for _, r in binding.iterrows())
        close = slack["margin"].astype(float).abs() < NEAR_LIMIT * slack["limit"].astype(float).abs()

        def listed(rows: pd.DataFrame) -> str:
            return "; ".join(f"{r['key']} by {float(r['margin']):.3g}" for _, r in rows.iterrows()) or "nothing"

        out += ["", f"*What binds.* At the optimum: {words or 'nothing'}. Met within "
                f"{100 * NEAR_LIMIT:g} % of the limit: {listed(slack[close])}. Met with room to spare: "
                f"{listed(slack[~close])}."]
        fo = a[a["kind"] == "first_order"]
        if len(fo):
            r0 = fo.iloc[0]
            out += ["", (f"*Is it a maximum?* Yes to first order: the residual of the first-order "
                         f"conditions is {float(r0['value']):.3g} (at most {float(r0['limit']):g}), the "
                         f"optimum held by {r0['detail'] or 'nothing (interior)'}.")
                    if str(r0["binding"]) == "True" else
                    (f"*Is it a maximum?* Not shown: the residual of the first-order conditions is "
                     f"{float(r0['value']):.3g} (more than {float(r0['limit']):g}; `converged: false`), "
                     "so this is the best design the budget found, not a proven maximum.")]
        sens = a[a["kind"] == "sensitivity"]
        m = sens[sens["key"] == "modulation_range"].copy()
        if len(m):
            out += ["", _sensitivity_words(m, sens, a[a["kind"] == "switch"])]
        pinned = a[a["pinned"].astype(str) == "True"]
        if len(pinned):
            items = []
            for _, r in pinned.iterrows():
                s_ = m[m["name"] == r["name"]]["value"] if len(m) else pd.Series(dtype=float)
                text = f"{r['name']} on {r['key']} = {float(r['limit']):.4g} m"
                if len(s_):
                    v = float(s_.iloc[0])
                    if (v > 0) == (r["side"] == "max"):
                        text += (f", where M still rises towards the bound (d ln M / d ln {r['name']} = "
                                 f"{v:+.2f}): the bound, not the physics, stops the optimum, and "
                                 f"widening {r['key']} would give more M"
                                 + (" (it is the designer's envelope, so that is the answer)"
                                    if str(r["key"]).startswith("envelope.") else ""))
                    else:
                        text += (f", where M falls towards the bound (d ln M / d ln {r['name']} = "
                                 f"{v:+.2f}): the bound does not limit M, the small budget left the "
                                 "optimum there")
                items.append(text)
            out += ["", f"*Pinned to bounds* (`pinned_to_bounds` in the JSON): {'; '.join(items)}."]
        else:
            out += ["", "*Pinned to bounds*: none; the optimum is interior to its search box."]
    if "congruent" in cols and row["modulation_range"][2]:
        cg = ", ".join(f"{k} = {float(row[k][2]):.4g}" for k in ("b0", "h0", "l0"))
        out += ["", f"*Congruent against free triangles.* The same problem with b1 = b0 and h1 = h0 "
                f"(b0 and l0 searched, h0 = h1 = (height - l0) / 2) gives {cg} m and M = "
                f"{num('modulation_range', 2):.4g} (k_perp_max {num('k_perp_max', 2):.4g} N/m); "
                + (f"freeing the triangles gives {num('modulation_range', 1) / num('modulation_range', 2):.3g} "
                   "times that range."
                   if num("modulation_range", 1) >= num("modulation_range", 2) else
                   f"the free search ends {num('modulation_range', 2) / num('modulation_range', 1):.3g} times "
                   "below it although every congruent design is a point of its space: with four searched "
                   "lengths and the same small budget, the budget, not the shape, decides this comparison.")]
    return out


#: What each condition that ends a branch is, in words (the service account).
_LIMIT_WORDS = {
    "drift": "the drift allowance delta", "f_min": "the smallest controlled force f_min",
    "t_central": "the central cable's tension bound t_max", "t_left": "t_max on the left cable",
    "t_right": "the bounds on the right cable", "cable_length": "the shortest lateral cable cable_min",
    "stability": "the loss of stability", "region": "the edge of the narrow region",
    "branch_end": "the fold of the branch", "k_floor": "the stiffness floor k_floor",
    "load": "the capacity margin load",
}


def _service_section(reports: Path) -> list[str]:
    """The designer's question with service conditions, every number read from
    ``optimise_service.csv`` and ``optimise_service_front.csv`` (pipelines/optimise_service.py)."""
    import json

    tables = reports / "tables"
    path = tables / "optimise_service.csv"
    if not path.is_file():
        return []
    frame, meta = _read(path)
    val = {str(r["metric"]): (str(r["fig5"]), str(r["optimum"])) for _, r in frame.iterrows()}

    def num(metric: str, which: int) -> float:
        return float(val[metric][which])

    spec = meta.get("spec", {})
    if isinstance(spec, str):
        spec = json.loads(spec)
    k_floor, load = float(spec.get("k_floor", 0.0)), float(spec.get("load", 0.0))
    env = spec.get("envelope", {})
    geometry = ", ".join(f"{k} = {1e3 * num(k, 1):.4g}" for k in ("b0", "b1", "h0", "l0", "h1"))

    def words(which: int) -> str:
        return (f"k_perp from {num('k_perp_lo', which):.4g} N/m at F_lo = {num('f_lo', which):.4g} N "
                f"(set by {_LIMIT_WORDS.get(val['f_lo_limit'][which], val['f_lo_limit'][which])}) to "
                f"{num('k_perp_max', which):.4g} N/m at F_max = {num('f_max', which):.4g} N (set by "
                f"{_LIMIT_WORDS.get(val['f_max_limit'][which], val['f_max_limit'][which])}), M = "
                f"{num('modulation_range', which):.4g}")

    converged = val["converged"][1] == "True"
    residual = num("first_order_residual", 1) if val["first_order_residual"][1] else float("nan")
    held = val["held_by"][1] or "nothing"
    out = [
        "### The designer's question, with service conditions", "",
        f"The same envelope (height {env.get('height', 0):g} m, bases at most "
        f"{env.get('width_max', 0):g} m, {spec.get('mass', 0):g} kg, tensions within "
        f"[{spec.get('t_min', 0):g}, {spec.get('t_max', 0):g}] N, delta = {spec.get('delta', 0):g} m, "
        f"cable_min = {spec.get('cable_min', 0):g} m), now with the conditions a user states: "
        f"k_perp at least k_floor = {k_floor:g} N/m along the whole range (a 0.5 N disturbance "
        f"then moves P at most {0.5 / k_floor * 1e3:.3g} mm) and a capacity margin at least "
        f"load = {load:g} N at every stiffness of the range (`examples/optimise_service.toml`, "
        f"`pipelines/optimise_service.py`). Without them M is the force range in disguise: the "
        f"default optimum above reaches the cap (t_max - m g) r / (r + 1) / f_min with a soft end "
        f"nobody could use.",
        "",
        f"*The range.* fig5 under these conditions: {words(0)}. The optimum ({geometry} mm; "
        f"`reports/optimum_service.toml`): {words(1)}.",
        "",
        f"*What holds it.* F_lo is set by {_LIMIT_WORDS.get(val['f_lo_limit'][1], val['f_lo_limit'][1])} "
        f"and F_max by {_LIMIT_WORDS.get(val['f_max_limit'][1], val['f_max_limit'][1])}; the capacity "
        f"margin is {num('capacity_lo', 1):.3g} N at F_lo and {num('capacity_max', 1):.3g} N at F_max "
        f"(load {load:g} N), the shortest lateral cable along the branch (elastic equilibria) "
        f"{1e3 * num('cable_length_min', 1):.4g} mm, {1e3 * num('cable_margin', 1):.3g} mm above "
        f"cable_min. At the soft end the stiffness at P has eigenvalues {num('kp_max_lo', 1):.4g} and "
        f"{num('kp_min_lo', 1):.4g} N/m (ratio {num('stiffness_ratio_lo', 1):.3g}): a 1 N force moves P "
        f"by up to {1e3 * num('displacement_lo', 1):.3g} mm (fig5: {1e3 * num('displacement_lo', 0):.3g} mm). "
        + (f"The first-order check holds (residual {residual:.3g} <= 0.05), held by {held}."
           if converged else
           f"The first-order check does not hold within the spec's budget (`converged: false`, residual "
           f"{residual:.3g} > 0.05; limits in the minimiser: {held}): this is the best design "
           f"found in {val['evaluations'][1]} evaluations, not a proven maximum."),
    ]
    front_path = tables / "optimise_service_front.csv"
    if front_path.is_file():
        front, _ = _read(front_path)
        if len(front) >= 2:
            front = front.sort_values("k_perp_max")
            lo, hi = front.iloc[0], front.iloc[-1]
            out += ["", f"*The trade-off under the same conditions.* The front of M against k_perp at "
                    f"F_max has {len(front)} non-dominated designs (`tables/optimise_service_front.csv`), "
                    f"from M = {float(lo['modulation_range']):.4g} at {float(lo['k_perp_max']):.4g} N/m "
                    f"to M = {float(hi['modulation_range']):.4g} at {float(hi['k_perp_max']):.4g} N/m."]
    show = frame.map(_short)
    out += ["", _table(show), ""]
    if (reports / "figures" / "optimise_service.png").is_file():
        out += [_figure("optimise_service", "Along the range, F_lo to F_max: the capacity margin "
                        "(left) and the drift of P (middle) against k_perp [N/m] for fig5 and the "
                        "optimum under the same conditions (dotted: k_floor, dashed: load and delta); "
                        "right: M against k_perp at F_max on the front."), ""]
    return out


#: Spec keys behind the conditions that end a modulation branch (f_max_limit / f_lo_limit).
_LIMIT_KEYS = {"cable_length": "cable_min", "t_central": "t_max", "t_left": "t_max",
               "t_right": "t_min", "f_min": "f_min", "drift": "delta"}


def _sensitivity_words(m: pd.DataFrame, sens: pd.DataFrame, switches: pd.DataFrame) -> str:
    """The sensitivities of M at the optimum in words, from the ``sensitivity`` and
    ``switch`` rows of ``optimise_analysis.csv`` (scheme and step per parameter, the
    limits that switch within the steps, kinks)."""
    m = m.assign(size=m["value"].astype(float).abs()).sort_values("size", ascending=False)

    def split(param: str, key: str) -> float:
        r = sens[(sens["name"] == param) & (sens["key"] == key)]
        return float(r["value"].iloc[0]) if len(r) else float("nan")

    parts = [f"{r['name']} {float(r['value']):+.2f} ({r['side']}, h = {float(r['limit']):g}; "
             f"k_perp_max {split(r['name'], 'k_perp_max'):+.2f}, k_perp_lo "
             f"{split(r['name'], 'k_perp_lo'):+.2f})" for _, r in m.iterrows()]
    text = ("*Sensitivities* d ln M / d ln p at the optimum, by differences in ln p at p (1 +- h): "
            "per parameter the largest h of 0.01, 0.001, 0.0001 at which neither side switches a "
            "limit of the modulation (which condition sets F_max or F_lo), central where both sides "
            "keep them, one-sided where one side switches at every step; since M = k_perp_max / "
            f"k_perp_lo, each is the difference of the two in brackets: {'; '.join(parts)}.")
    top = m.iloc[0]
    text += (f" The largest rate: M changes by about {float(top['value']):+.2g} % per 1 % of "
             f"{top['name']}, measured within +-{100 * float(top['limit']):g} % of it.")
    kinks = []
    for _, r in m.iterrows():
        if str(r["binding"]) == "True" and r["side"] == "central":
            continue
        own = switches[switches["name"] == r["name"]]
        words = f"{r['name']} (left and right derivatives differ"
        if len(own):
            sw = own.loc[own["limit"].astype(float).idxmin()]
            to = str(sw["detail"]).split("->")[-1].strip()
            words += f"; it sits within {100 * float(sw['limit']):g} % of the switch to {to}"
            if str(sw["binding"]) == "True":
                words += f": {float(r['value']):+.3g} on its side, {float(sw['value']):+.3g} beyond"
        kinks.append(words + ")")
    if len(switches):
        items, held = [], []
        for _, sw in switches.iterrows():
            grow = "longer" if sw["side"] == "up" else "shorter"
            frm, to = (x.strip() for x in str(sw["detail"]).split("->"))
            beyond = (f", beyond which d ln M / d ln {sw['name']} = {float(sw['value']):+.3g}"
                      if str(sw["binding"]) == "True" else "")
            items.append(f"a {100 * float(sw['limit']):g} % {grow} {sw['name']} switches "
                         f"{sw['key']} from {frm} to {to}{beyond}")
            v = m[m["name"] == sw["name"]]["value"]
            if len(v) and (float(v.iloc[0]) > 0) == (sw["side"] == "up") and to in _LIMIT_KEYS:
                held.append(f"{sw['name']} ({to}, i.e. {_LIMIT_KEYS[to]})")
        text += f" Limits within the steps: {'; '.join(items)}."
        if held:
            text += (" M still rises towards these switches in " + ", ".join(held) + ": the optimum "
                     "is held there by the limit that takes over F_max, not by a smooth maximum, so "
                     "its rates hold only on the optimum's side of it.")
    if kinks:
        text += " Not smooth at the optimum: " + ", ".join(kinks) + "."
    return text


def _stiffness_account(s5: pd.DataFrame) -> list[str]:
    """Why the paper's eigenvalues and the stiffness felt at P differ, with the numbers."""

    def value(quantity: str, t_left: float) -> float:
        row = s5[(s5["quantity"] == quantity) & (s5["t_left"] == t_left)]
        return float(row["computed"].iloc[0])

    k2 = (value("k2", 20.0), value("k2", 100.0))
    kp = (value("k_perp", 20.0), value("k_perp", 100.0))
    return [
        f"*Eigenvalues against the stiffness felt at P.* The paper's k1 >= k2 >= k3 are the "
        f"eigenvalues of K in (x, y, theta), a matrix that mixes N/m (translation), N "
        f"(coupling) and N m/rad (rotation). Its eigenvalues change with the unit of length, so "
        f"k2's rise from {k2[0]:.5g} to {k2[1]:.5g} N/m ({k2[1] / k2[0]:.3g}-fold) is a property "
        "of the metre as much as of the joint: in millimetres the same rise is about 2.1-fold. "
        "The stiffness felt at P with the rotation free, K_P = K_tt - K_t0 K_00^-1 K_0t, is in "
        "N/m in any unit; perpendicular to the central cable it rises from "
        f"{kp[0]:.5g} to {kp[1]:.5g} N/m, {kp[1] / kp[0]:.3g}-fold. Both come from the same K: "
        "the eigenvalues reproduce the paper, and the stiffness at P (k_perp) is the design "
        "figure used everywhere else in this report (modulation, sweep, optimisation).",
    ]


def _loads_section(reports: Path) -> list[str]:
    """Loads at P (tdesign.wrench): capacity maps and the capacity along fig5's modulation branch.

    Every number is read from ``capacity.csv`` and ``capacity_branch_fig5.csv``; empty
    when they have not been made.
    """
    tables = reports / "tables"
    if not (tables / "capacity.csv").is_file():
        return []
    cap, cap_meta = _read(tables / "capacity.csv")
    rows = {str(r["design"]): r for _, r in cap.iterrows()}
    out = ["## Beyond the paper: loads at P", "",
           "The capacity margin of a pose is the largest external force at P, in any direction, that "
           "tensions within [t_min, t_max] balance besides the weight (closed form where the wrench "
           "matrix is regular, a Clarabel second-order cone program where it is singular; "
           f"`tdesign capacity DESIGN`; {cap_meta.get('method', '')}).", ""]
    for name in rows:
        out += [_figure(f"capacity_{name}", f"Capacity margin of {name} over its static workspace in "
                        "(theta, phi) and in (x, y) (better assembly branch); narrow region outlined."), ""]
    out += [_table(cap, ["design", "weight_n", "capacity_median", "capacity_max", "capacity_narrow_median",
                         "capacity_narrow_max"]), ""]
    branch_path = tables / "capacity_branch_fig5.csv"
    if branch_path.is_file():
        br, _ = _read(branch_path)
        top = br.loc[br["capacity"].idxmax()]
        lo, hi = br.iloc[0], br.iloc[-1]
        half = br[br["capacity"] >= top["capacity"] / 2]["k_perp"].max()
        out += [_figure("capacity_branch", "Capacity margin of fig5 against k_perp along its modulation "
                        "branch, F_lo to F_max (`tables/capacity_branch_fig5.csv`)."), "",
                f"Along fig5's modulation branch the capacity is {lo['capacity']:.3g} N at F_lo "
                f"(k_perp {lo['k_perp']:.4g} N/m), at most {top['capacity']:.3g} N (k_perp "
                f"{top['k_perp']:.4g} N/m), still half of that up to k_perp {half:.4g} N/m, and "
                f"{hi['capacity']:.3g} N at F_max (k_perp {hi['k_perp']:.4g} N/m), where the central "
                f"tension reaches {hi['t_central']:.4g} N.", ""]
    fig1a, fig5 = rows.get("fig1a"), rows.get("fig5")
    if fig1a is not None and fig5 is not None:
        out += [f"*For a designer.* The narrow region, where the stiffness is tunable, is the weak part "
                f"of the workspace: its median pose resists {fig1a['capacity_narrow_median']:.3g} N "
                f"(fig1a) and {fig5['capacity_narrow_median']:.3g} N (fig5), "
                f"{100 * fig1a['capacity_narrow_median'] / fig1a['weight_n']:.0f} % and "
                f"{100 * fig5['capacity_narrow_median'] / fig5['weight_n']:.0f} % of the payload's weight, "
                f"against {fig1a['capacity_median']:.3g} N and {fig5['capacity_median']:.3g} N over the "
                "whole static workspace, because it hugs the parallel singularity. Stiffening by a "
                "common scale-up of the lateral forces does not buy load capacity: the top of the "
                "modulation range leaves no tension margin, so a joint that must take an external "
                "force rho should be tuned only up to the stiffness where its capacity curve crosses rho.",
                ""]
    return out


def _certified_section(reports: Path) -> list[str]:
    """Proven bounds of the workspace areas (tdesign.certified) beside the grid estimates."""
    path = reports / "tables" / "certified.csv"
    if not path.is_file():
        return []
    cert, meta = _read(path)
    out = ["## Beyond the paper: a certified static workspace", "",
           "Interval analysis proves boxes of poses feasible or infeasible as a whole: mean-value "
           "enclosures of det W and of the smooth tension conditions, with cosine and sine enclosed by "
           "Taylor forms of our own (pi itself enclosed between two floats), every operation rounded "
           "outwards, branch and prune on the torus, and on the last level proven inner and outer "
           "polygons of each undecided box. The inner bound is the area proven feasible, the outer "
           "bound the area not proven infeasible. A grid estimate comes with its own discretisation "
           "error (boundary cells times the cell area) and is checked against the bounds widened by it.",
           "",
           "The narrow region is cut at the indeterminate poses, each enclosed in a certified box "
           "(a Krawczyk test proves exactly one point of Z in it, the rest of the torus is proven free "
           "of Z, so the count below is a theorem of the run). Its inner bound joins boxes proven "
           "feasible that are connected to Q* after the cut; its outer bound everything that could be.",
           "",
           "The robust rows hold for every build with each length within the tolerance. Two different "
           "sets are bounded there: the robust workspace (poses feasible for every build) between "
           "inner_rad2 (proven feasible for every build) and outer_rad2 (not proven infeasible for "
           "some build), and the union over the builds (poses feasible for some build), whose outer "
           "bound is union_outer_rad2. The gap between inner_rad2 and outer_rad2 is what remains "
           "undecided about the robust workspace itself; the union is the larger set a build may reach "
           f"(`tdesign workspace DESIGN --certified --tol NAME=HW`; {meta.get('method', '')}).",
           "",
           _table(cert, ["design", "case", "grid", "tolerance_m", "region", "inner_rad2", "outer_rad2",
                         "relative_gap", "union_outer_rad2", "estimate_rad2", "error_rad2",
                         "within_widened_bounds"]), ""]
    z_path = reports / "tables" / "certified_indeterminate.csv"
    if z_path.is_file():
        z, _ = _read(z_path)
        out += ["Indeterminate poses: the proven count of Z beside the floating-point count of "
                "`tdesign.regions`, and the widest certified box.", "",
                _table(z, ["design", "count", "count_proven", "floating_point_count", "max_box_width_rad"]), ""]
    if (reports / "figures" / "certified.png").is_file():
        out += [_figure("certified", "Certified workspace: boxes proven inside, undecided boxes, and "
                        "the grid workspace's outline."), ""]
    s_path = reports / "tables" / "certified_stack.csv"
    if s_path.is_file():
        st, s_meta = _read(s_path)
        cert_row = st[st["case"] == "certified"].iloc[0]
        target = float(s_meta.get("precision", "nan"))
        met = float(cert_row["relative_gap"]) <= target
        out += ["### A certified arm: the share of a two-module stack's 4-torus", "",
                "The same enclosures per module, with the upper module's weight turned by theta_1 and the "
                "moment it puts on module 1 enclosed on every box: module 2 is decided on boxes of "
                "(theta_1, theta_2, phi_2), module 1 gives on boxes of (theta_1, phi_1) a proven inner "
                "interval of moments (every moment in it is held at every pose of the box) and an outer "
                "one (no moment outside it is held anywhere there), and a 4-D box is proven feasible when "
                "module 2 is and its moment lies in the inner interval. Where module 2 is undecided on a "
                "box, the centred form of each of its constraints about the box's centre decides it again "
                "on parts of the box, bisected up to the resolution's fourth number of times; module 1 is "
                "decided on parts of its boxes (its last two numbers, along theta_1 and phi_1), each part "
                "against the moment of the whole box. inner_fraction is the share of the "
                "4-torus proven feasible, outer_fraction the share not proven infeasible; the reference "
                "and the grid shares must lie within them, a grid's widened by its boundary cells' share "
                f"(error). Target gap {target:g}: "
                + ("met (the time target, under 60 s on 2 cores, is checked in `bench.csv`)." if met else
                   "not met within the work budget; the level "
                   "rows show the gap and the work (boxes enclosed x 20 + pairs counted + parts) of each "
                   "refinement level (wall times in `bench.csv`).")
                + f" ({s_meta.get('method', '')}; `tdesign workspace s2 --certified --precision P`).", "",
                _table(st, ["stack", "case", "grid", "resolution", "share", "error", "inner_fraction",
                            "outer_fraction", "relative_gap", "within_widened_bounds", "work"]), ""]
    return out


def _stack_stiffness_section(reports: Path) -> list[str]:
    """Stacks (tdesign.stack.modulation): the tip stiffness along the modulation and the
    trade-off of N = 1, 2, 3 at one height, every number from ``stack_stiffness.csv``."""
    path = reports / "tables" / "stack_stiffness.csv"
    if not path.is_file():
        return []
    tab, meta = _read(path)
    rows = {str(r["stack"]): r for _, r in tab.iterrows()}
    out = ["### The stiffness at the tip", "",
           "Modules stacked in series (`tdesign.stack`): module k stands on body k-1 as the single "
           "module stands on the ground. Elastically every body has its own pose, 3N unknowns; the "
           "stiffness at the tip is K_tip = C_tt^-1, C = K^-1 and C_tt its block of the tip's (x, y), "
           "every other coordinate free, with eigenvalues k_tip_max >= k_tip_min [N/m] (for N = 1 this "
           "is K_P). The narrow branch starts every module at its own narrow equilibrium and solves "
           "the stack from there. Along the modulation every module pulls t_left = F, t_right = F / 2 "
           "and every condition is checked in every module; the tip must stay within 1 mm of its place "
           "at F_max. cable_min is 5 mm scaled with each module's height against fig5's (the model's "
           "similarity: 5/N mm for fig5-N). The load is the largest extra tip mass the arm carries at "
           f"F_lo with every condition holding ({meta.get('method', '')}; `tables/stack_stiffness.csv`, "
           "`tdesign modulation s2`, `tdesign stiffness s2 --forces 20,10,20,10`).", "",
           _table(tab, ["stack", "n_modules", "height_m", "total_mass_kg", "cable_min_m", "f_lo", "f_max",
                        "f_lo_limit", "f_max_limit", "limiting_module", "k_tip_min_lo", "k_tip_min_max",
                        "tip_range", "k_tip_min_peak", "f_at_k_tip_min_peak", "k_tip_max_at_f_max",
                        "tip_x_at_f_max", "tip_y_at_f_max", "payload_at_f_lo_kg", "payload_limit"]), ""]
    if (reports / "figures" / "stack_tip_stiffness.png").is_file():
        out += [_figure("stack_tip_stiffness", "Tip stiffness along the modulation of s2 and fig5-3: "
                        "k_tip_min (solid, thick from F_lo to F_max) and k_tip_max (dashed, right axis) "
                        "against the level F."), ""]
    if (reports / "figures" / "stack_arms.png").is_file():
        out += [_figure("stack_arms", "fig5, fig5-2, fig5-3 and s2 drawn at F_max (every module's "
                        "triangles, lateral cables blue, central cables dashed); red: where a 5 N force in "
                        "any direction moves the tip (magnified), dashed at F_lo, solid at F_max."), ""]
    one, s2, three = rows.get("fig5"), rows.get("s2"), rows.get("fig5-3")
    ok = [r for r in rows.values() if r["status"] == "ok"]
    if one is not None and s2 is not None and three is not None and len(ok) == len(rows):
        mod_path = reports / "tables" / "modulation_fig5.csv"
        single = ""
        if mod_path.is_file():
            m = _read(mod_path)[0].iloc[0]
            single = (f" (the single module's M = {float(m['modulation_range']):.3g} is the same ratio taken "
                      "perpendicular to the central cable; k_tip_min is the softest direction)")
        s5_path = reports / "tables" / "section5_stiffness.csv"
        moment = ""
        if s5_path.is_file():
            s5 = _read(s5_path)[0]
            kt = s5[s5["quantity"] == "k_theta"].sort_values("t_left")
            if len(kt) >= 2:
                lo_kt, hi_kt = float(kt["computed"].iloc[0]), float(kt["computed"].iloc[-1])
                verb = "falls" if hi_kt < lo_kt else "rises"
                moment = (f" (fig5's moment stiffness with P free, k_theta, {verb} from {lo_kt:.3g} to "
                          f"{hi_kt:.3g} N m/rad between the paper's force sets, `tables/section5_stiffness.csv`)")
        stacked = [r for r in (s2, three) if r["tip_range"] < 1.0]
        follows = "follows" if s2["k_tip_max_at_f_max"] > s2["k_tip_max_lo"] else "does not follow"
        out += [f"*The tip stiffness along the modulation.* A single module stiffens as F rises: fig5's "
                f"k_tip_min goes from {one['k_tip_min_lo']:.4g} N/m at F_lo to {one['k_tip_min_max']:.4g} N/m "
                f"at F_max, a range of {one['tip_range']:.3g}{single}. "
                + (("A stack does not: " if len(stacked) == 2 else "In a stack: ")
                   + f"s2's k_tip_min peaks at {s2['k_tip_min_peak']:.4g} N/m near F = "
                   f"{s2['f_at_k_tip_min_peak']:.3g} N, and over the stretch where its tip stays within "
                   f"1 mm (F from {s2['f_lo']:.4g} to {s2['f_max']:.4g} N) it goes from "
                   f"{s2['k_tip_min_lo']:.4g} to {s2['k_tip_min_max']:.4g} N/m, a range of "
                   f"{s2['tip_range']:.3g}; fig5-3 peaks at {three['k_tip_min_peak']:.4g} N/m near "
                   f"F = {three['f_at_k_tip_min_peak']:.3g} N and its range is {three['tip_range']:.3g}. ")
                + ("The tip's softest direction is no longer a module's own perpendicular one but the "
                   "rotation of the lower bodies seen through their lever arm to the tip, and a module's "
                   f"moment stiffness does not grow with its lateral forces{moment}. "
                   if stacked else "")
                + f"The stiffest direction {follows} F (s2's k_tip_max from {s2['k_tip_max_lo']:.4g} to "
                f"{s2['k_tip_max_at_f_max']:.4g} N/m)"
                + (". So in an arm a common scale-up of the lateral forces tunes the tip in its stiff "
                   "direction only; the soft one is set by the geometry." if stacked else "."), ""]
    two = rows.get("fig5-2")
    if one is not None and two is not None and three is not None and len(ok) == len(rows):
        trio = (one, two, three)
        softer = all(b["k_tip_min_max"] < a["k_tip_min_max"] for a, b in itertools.pairwise(trio))
        by_drift = all(str(r["f_lo_limit"]) == "drift" for r in trio)
        limits = {(str(r["f_max_limit"]), int(r["limiting_module"])) for r in trio}
        top = (f" ({limits.pop()[0]} of module 1 sets F_max in every case)"
               if len(limits) == 1 and next(iter(limits))[1] == 1 else "")
        cable = any("cable_length" in (str(r["f_lo_limit"]), str(r["f_max_limit"])) for r in rows.values())
        out += ["*N = 1, 2, 3 at one height.* fig5, fig5-2 and fig5-3 have the same height "
                f"({one['height_m']:.3g} m) and mass ({one['total_mass_kg']:.3g} kg). "
                + ("Splitting it into more, smaller modules softens the tip: " if softer else "")
                + "k_tip_min at F_max is " + ", ".join(f"{r['k_tip_min_max']:.4g}" for r in trio)
                + " N/m and k_tip_max " + ", ".join(f"{r['k_tip_max_at_f_max']:.4g}" for r in trio)
                + " N/m for N = 1, 2, 3. F_lo" + (", where the tip's drift reaches 1 mm," if by_drift else "")
                + " is "
                + ", ".join(f"{r['f_lo']:.4g}" for r in trio) + " N against F_max "
                + ", ".join(f"{r['f_max']:.4g}" for r in trio) + f" N{top}. The load: the extra tip mass "
                "carried at F_lo is " + ", ".join(f"{r['payload_at_f_lo_kg']:.3g}" for r in trio)
                + " kg, limited by " + ", ".join(f"{r['payload_limit']}" for r in trio) + ". More modules "
                "buy reach and dexterity (the workspace part of this section) at the price of tip "
                "stiffness and load"
                + ("." if cable else "; cable_min binds at no end of any stack (the limit columns), so how "
                   "it is scaled does not move these numbers."), ""]
    return out


#: The rows of the robust optimum's comparison table the report shows (all are in the CSV).
_ROBUST_ROWS = ("b0", "b1", "h0", "l0", "h1", "robust_value", "modulation_range", "k_perp_lo",
                "k_perp_max", "f_max", "f_max_limit", "cable_length_min", "narrow_joint_fraction",
                "narrow_theta_span", "feasible")


def _cable_limited(reports: Path, rob: pd.DataFrame) -> str:
    """How many builds of each design in the tolerance study have F_max set by the cable length."""
    parts = []
    for name in rob["design"]:
        path = reports / "tables" / f"robustness_{name}_samples.csv"
        if path.is_file():
            samples = _read(path)[0]
            share = float((samples["f_max_limit"].astype(str) == "cable_length").mean())
            parts.append(f"{100 * share:.0f} % for {name}")
    return f" In the study, F_max is set by the cable length in {', '.join(parts)}." if parts else ""


def _robust_optimum_account(reports: Path, rob: pd.DataFrame) -> list[str]:
    """The robust optimum against the nominal one (pipelines/robust_optimise.py), in words from
    the optimiser's own samples and from the tolerance study's rows of both designs."""
    path = reports / "tables" / "optimise_robust.csv"
    if not path.is_file():
        return []
    cmp, meta = _read(path)
    value = cmp.set_index("metric")
    robust = meta.get("spec", {}).get("robust", {})
    samples, quantile = robust.get("samples", ""), float(robust.get("quantile", 0.1))
    p10_nom, p10_rob = (float(value.loc["robust_value", c]) for c in ("nominal_optimum", "robust_optimum"))
    m_nom, m_rob = (float(value.loc["modulation_range", c]) for c in ("nominal_optimum", "robust_optimum"))
    geometry = ", ".join(f"{n} {1e3 * float(value.loc[n, 'nominal_optimum']):.2f} -> "
                         f"{1e3 * float(value.loc[n, 'robust_optimum']):.2f} mm"
                         for n in ("b0", "b1", "h0", "l0", "h1"))
    out = ["### The robust optimum", "",
           f"The same problem, with the objective replaced by p{100 * quantile:g} of M over {samples} "
           "builds within the same tolerances (common random numbers: every candidate gets the same "
           "deviations), started from the nominal optimum (`examples/optimise_robust.toml`, "
           "`pipelines/robust_optimise.py`).", "",
           _table(cmp[cmp["metric"].isin(_ROBUST_ROWS)].map(_short),
                  ["metric", "nominal_optimum", "robust_optimum", "difference"]), "",
           f"- On the optimiser's {samples} builds, p{100 * quantile:g} of M rises from {p10_nom:.4g} "
           f"(nominal optimum) to {p10_rob:.4g} (robust optimum), {100 * (p10_rob / p10_nom - 1):+.1f} %; "
           f"the nominal M goes from {m_nom:.4g} to {m_rob:.4g} ({100 * (m_rob / m_nom - 1):+.1f} %), "
           "the price of robustness. Geometry: " + geometry + "."]
    cable_min = meta.get("spec", {}).get("cable_min")
    if cable_min is not None:
        c_nom, c_rob = (1e3 * float(value.loc["cable_length_min", c])
                        for c in ("nominal_optimum", "robust_optimum"))
        out.append(f"- Why: the nominal optimum's shortest lateral cable along its branch (elastic "
                   f"equilibria, the central cable stretched) is {c_nom:.4f} mm, "
                   f"{1e3 * (c_nom - 1e3 * float(cable_min)):.1f} um above the {1e3 * float(cable_min):g} mm "
                   "limit, so builds a fraction of a millimetre off lose part of the branch; the robust "
                   f"optimum's is {c_rob:.4f} mm ({1e3 * (c_rob - 1e3 * float(cable_min)):.1f} um above)."
                   + _cable_limited(reports, rob))
    by_design = rob.set_index("design")
    names = [meta.get("start", {}).get("name"), meta.get("design", {}).get("name")]
    if all(n in by_design.index for n in names):
        nom, rbs = (by_design.loc[n] for n in names)
        out.append(f"- On the {int(rbs['samples'])} builds of the study above (other samples, same "
                   f"tolerances), p10 of M is {float(nom['M_p10_crn']):.4g} for {names[0]} and "
                   f"{float(rbs['M_p10_crn']):.4g} for {names[1]} "
                   f"({100 * (float(rbs['M_p10_crn']) / float(nom['M_p10_crn']) - 1):+.1f} %); its worst 5 % "
                   f"keep {100 * float(rbs['M_p5']) / float(rbs['M_nominal']):.0f} % of its M, against "
                   f"{100 * float(nom['M_p5']) / float(nom['M_nominal']):.0f} % for the nominal optimum.")
    return [*out, ""]


def _robustness_section(reports: Path) -> list[str]:
    """Manufacturing tolerances (tdesign.robustness): survival of the narrow region and of M."""
    path = reports / "tables" / "robustness.csv"
    if not path.is_file():
        return []
    rob, meta = _read(path)
    out = ["## Beyond the paper: will it survive the prototype?", "",
           "Each design is evaluated on scrambled-Sobol samples of its build tolerances (every length "
           "+-0.1 mm, payload +-5 g): the probability that the narrow region exists, that the "
           "modulation is admissible, that M keeps at least half its nominal value, the quantiles of "
           "M, and the parameter with the largest first-order sensitivity index "
           f"(`tdesign robustness DESIGN --tol ...`; {meta.get('method', '')}).", "",
           _table(rob, ["design", "samples", "failed", "p_narrow_region", "p_modulation_ok",
                        "p_keep_half_M", "M_nominal", "M_p5", "M_p10_crn", "M_p50", "M_p95",
                        "most_influential_M", "S_M", "most_influential_narrow"]), ""]
    for _, r in rob.iterrows():
        spread = (float(r["M_p95"]) - float(r["M_p5"])) / float(r["M_nominal"])
        low = float(r["M_p5"]) / float(r["M_nominal"])
        fragile = float(r["p_narrow_region"]) < 0.95 or float(r["p_keep_half_M"]) < 0.95 or low < 0.75
        out.append(f"- {r['design']}: the narrow region survives in {100 * float(r['p_narrow_region']):.0f} % "
                   f"of the builds, M keeps half its value in {100 * float(r['p_keep_half_M']):.0f} %, "
                   f"and M's 5-95 % spread is {100 * spread:.0f} % of nominal, mostly from "
                   f"{r['most_influential_M']} (index {float(r['S_M']):.2f}); its worst 5 % of builds "
                   f"keep {100 * low:.0f} % of M: "
                   + ("fragile at the low end." if fragile else "not fragile."))
    out.append("")
    out += _robust_optimum_account(reports, rob)
    if (reports / "figures" / "robustness.png").is_file():
        out += [_figure("robustness", "Distributions of the narrow share and of M under the build "
                        "tolerances, and the sensitivities."), ""]
    return out


def _stack_workspace_section(reports: Path) -> list[str]:
    """Reach and dexterity of stacks (tables/stack_workspace.csv, stack_reference.csv): the
    workspace paragraphs of "Beyond the paper: an arm of stacked joints"."""
    path = reports / "tables" / "stack_workspace.csv"
    if not path.is_file():
        return []
    table, meta = _read(path)
    rows = {str(r["stack"]): r for _, r in table.iterrows()}
    out = ["## Beyond the paper: an arm of stacked joints", "",
           "A stack puts modules in series: module k sits on body k-1 exactly as the single module "
           "sits on the ground, and carries the weight of every body above it as a force and a moment "
           "(`tdesign workspace STACK`, `tdesign pose STACK --theta a,b --phi c,d`). A pose is feasible "
           "when every module's tensions are within its bounds; the joint space is the 2N-torus.", "",
           "### Reach and dexterity", ""]
    ref_path = reports / "tables" / "stack_reference.csv"
    if ref_path.is_file():
        ref, _ = _read(ref_path)
        out += ["s2 (fig5 on fig5, body masses 0.02 and 0.05 kg) against the model guide's reference "
                "for the feasible share of its 4-torus. The grid at 40^4 hits poses where module 2 is "
                "aligned with its load and both lateral tensions are 0 to 1e-15 N: rounding decides "
                "them, and the band (every bound tightened, then loosened, by 1e-9 t_max) shows how "
                "much of the count rests on such ties; the reference lies in it:", "",
                _table(ref, ["grid", "reference", "computed", "relative_difference", "rounding_band_low",
                             "rounding_band_high", "reference_in_band"]), ""]
    one = [rows[k] for k in ("fig5", "fig5-2", "fig5-3") if k in rows]
    if len(one) == 3:
        f1, f2, f3 = one
        out += [
            f"At one height ({f1['height_m']:.3g} m) and one mass ({f1['total_mass_kg']:.3g} kg), fig5 as one "
            f"module, split over two (fig5-2) and over three (fig5-3): the share of the joint space that "
            f"holds its own weight falls from {f1['joint_fraction']:.4g} (N = 1) to {f2['joint_fraction']:.4g} "
            f"(N = 2) and {f3['joint_fraction']:.4g} (N = 3, interval {f3['joint_fraction_ci_low']:.4g} to "
            f"{f3['joint_fraction_ci_high']:.4g}), since every module must hold at once. The tip's workspace "
            f"is {f1['tip_area_m2']:.3g} +- {f1['tip_area_error_m2']:.1g} m^2, "
            f"{f2['tip_area_m2']:.3g} +- {f2['tip_area_error_m2']:.1g} m^2 and "
            f"{f3['tip_area_m2']:.3g} +- {f3['tip_area_error_m2']:.1g} m^2 "
            f"({f2['tip_area_m2'] / f1['tip_area_m2']:.3g} and {f3['tip_area_m2'] / f1['tip_area_m2']:.3g} times "
            f"the single module's), and the dexterity: the median span of tip orientations "
            f"over the reached cells is {f1['median_orientation_range_rad']:.3g} rad for one module (at most two "
            f"assembly branches per point), {f2['median_orientation_range_rad']:.3g} rad for two and "
            f"{f3['median_orientation_range_rad']:.3g} rad for three.",
            "",
            "The areas are estimates: a cell counts when a feasible configuration puts the tip there (two "
            "modules: at the cell centre, over module 1's joint grid; three: a scrambled Sobol sample), and the "
            "error adds half the boundary cells' area to the change from half the sample. The three-module "
            "map is the coarsest (its error is the largest share of its area): more Sobol points narrow it "
            "(`--samples`).",
            "",
        ]
    shown = table[["stack", "n_modules", "height_m", "total_mass_kg", "joint_fraction", "joint_fraction_ci_low",
                   "joint_fraction_ci_high", "method", "tip_area_m2", "tip_area_error_m2",
                   "median_orientation_range_rad", "limited_by_module_1", "limited_by_module_2",
                   "limited_by_module_3"]]
    out += [_table(shown), "", f"(`tables/stack_workspace.csv`; {meta.get('method', '')})", ""]
    for name, caption in (("stack_tip_s2", "Tip workspace of s2: reached cells coloured by the span of tip "
                           "orientations; outlined, the cells reached only near a singular configuration "
                           "(a module's det W = 0, or its serial alignment)."),
                          ("stack_tip_fig5-3", "Tip workspace of fig5-3 (three modules, fig5's height), "
                           "from Sobol points; same colours.")):
        if (reports / "figures" / f"{name}.png").is_file():
            out += [_figure(name, caption), ""]
    return out


def build(reports: Path) -> str:
    """The Markdown text of the report from the files under ``reports``."""
    tables = reports / "tables"
    repro, repro_meta = _read(tables / "reproduction.csv")
    s5, s5_meta = _read(tables / "section5_stiffness.csv")
    ws, ws_meta = _read(tables / "workspace_metrics.csv")
    poly, poly_meta = _read(tables / "polynomials.csv")
    mod, mod_meta = _read(tables / "modulation_fig5.csv")
    n_pass = int(repro["pass"].astype(bool).sum())
    version = repro_meta.get("tdesign_version", "?")
    out = [
        "# Reproduction of \"Kinetostatic Analysis of a Class of Planar 2-DOF Tensegrity "
        "Manipulators\" (§3-5)",
        "",
        f"Generated by `make report` (tdesign {version}) from the tables in `tables/`; "
        "do not edit by hand. Each figure and table is one script under `pipelines/`; "
        "`make report` reruns only those whose script or library code changed.",
        "",
        f"**{n_pass} of {len(repro)} checked claims of the paper are reproduced** "
        "(`tables/reproduction.csv`; `tests/test_report.py` fails if one is not).",
        "",
        "## §3 Singularities",
        "",
        _figure("fig2a", "Fig 2a: parallel (red) and serial (black) singularities of the "
                "fig1a design in (theta, phi); the torus seams are cut, never crossed."),
        "",
        _figure("fig2b", "Fig 2b: the same in (x, y); the serial singularities are the "
                "circles about C0 of radii |l0 - h1| and l0 + h1."),
        "",
        "Exact Cartesian equations (half-angle substitution and resultant, factored over "
        "the rationals; `tables/polynomials.csv`, `tdesign polynomial fig1a --curve "
        "parallel`):",
        "",
        _table(poly, ["design", "curve", "factor_degrees", "multiplicities", "n_terms",
                      "degree_in_u", "squared"]),
        "",
        "`squared`: a lateral cable length was squared away, so the zero set also holds "
        "the mirror curve t_i = -t_max (hence degree 26).",
        "",
        _claims(repro, 3),
        "",
        "## §4 Static workspace",
        "",
        _figure("fig3a", "Fig 3a: static workspace of fig1a (green) in (theta, phi) with "
                "the parallel singularity (red) and t_central = 0 (dotted blue), t_left = 0 "
                "(cyan), t_right = 0 (solid blue)."),
        "",
        _figure("fig3b", "Fig 3b: the same in (x, y), with the serial circles (black)."),
        "",
        _figure("fig4", "Fig 4: the double check: the static workspace by scanning theta "
                "and phi (left, one point per feasible pose) beside the traced curve pieces "
                "that bound it (right)."),
        "",
        "Workspace figures of both designs (`tables/workspace_metrics.csv`, "
        "`tdesign workspace fig1a --grid 1200`):",
        "",
        _table(ws.T.reset_index().set_axis(["quantity", *ws["design"]], axis=1).iloc[1:]),
        "",
        "Regions are taken after cutting the grid at the indeterminate poses (det W = 0 and "
        "every Cramer numerator zero, where pieces of the workspace touch at a point): the "
        "narrow region is the components that reach Q* = (0, -pi/2), the rest is suspended. "
        "`n_major_components`: components (joined across both seams, after the cut) above 1 % "
        "of the workspace area; fig1a's large region is two mirror halves touching only at the "
        "indeterminate pose (pi, -pi/2). `narrow_antagonistic_share`: the share of narrow poses "
        "with both lateral attachments above the base (a description, not the definition; "
        "the large region also holds antagonistic pockets).",
        "",
        _claims(repro, 4),
        "",
        "## §5 Stiffness modulation (congruent design)",
        "",
        _figure("fig5", "Fig 5: static workspace of the fig5 design in (x, y), the narrow "
                "region dark green, with the two §5 equilibria (elastic central cable). "
                "Right: zoom; the small dots are the same angles with a rigid central cable "
                "(the elastic stretch moves P by tens of micrometres)."),
        "",
        "The paper's §5 table beside ours, and beside it the stiffness felt at P against the "
        "values of an independent implementation (`source` = model; "
        "`tables/section5_stiffness.csv`, `tdesign stiffness fig5 --forces 20,10 --forces "
        "100,50`):",
        "",
        _table(s5, ["t_left", "t_right", "source", "quantity", "unit", "reference", "computed",
                    "relative_difference", "tolerance", "pass"]),
        "",
        *_stiffness_account(s5),
        "",
        _claims(repro, 5),
        "",
        "## Beyond the paper: how far the stiffness can be tuned",
        "",
        _figure("modulation", "Stiffness felt at P perpendicular to the central cable, "
                "k_perp(F) (solid; the paper's eigenvalue k2 dashed), and drift |P(F) - P(F_max)| "
                "of fig5 along t_left = F, t_right = F / 2 (the paper's ratio), the stretch "
                "[F_lo, F_max] where P stays within delta shaded; right: P(F) in the narrow "
                "region; red crosses: the paper's two force sets."),
        "",
        "Along the branch every condition is checked: tensions within their bounds, a stable "
        "equilibrium, its angles in the narrow region, both lateral cables at least cable_min "
        "long, F at least f_min; F_max is the largest level where all hold, F_lo the smallest "
        "with the drift within delta and all holding up to F_max, and each end names the "
        "condition that sets it. M = k_perp(F_max) / k_perp(F_lo); M_eig is the same ratio of "
        "the paper's eigenvalue, shown for comparison only (it depends on the length unit).",
        "",
        _table(mod, ["design", "ratio", "delta", "cable_min", "f_min", "f_lo", "f_max",
                     "f_lo_limit", "f_max_limit", "k_perp_lo", "k_perp_max", "modulation_range",
                     "k2_lo", "k2_max", "modulation_range_eig"]),
        "",
        "(`tables/modulation_fig5.csv`, `tdesign modulation fig5`)",
        "",
    ]
    out += _loads_section(reports)
    out += _certified_section(reports)
    out += _robustness_section(reports)
    out += _stack_workspace_section(reports)
    out += _stack_stiffness_section(reports)
    best = tables / "optimise_best.csv"
    if best.is_file():
        frame, best_meta = _read(best)
        shown = frame.map(_short)
        analysis_path = tables / "optimise_analysis.csv"
        analysis = _read(analysis_path)[0] if analysis_path.is_file() else None
        front_path = tables / "optimise_front.csv"
        front, front_meta = _read(front_path) if front_path.is_file() else (None, {})
        out += ["## Optimisation at the designer's scale", "",
                *_optimisation_account(frame, best_meta, analysis, front,
                                       front_meta.get("pareto_runs")), "", _table(shown), ""]
        if (reports / "figures" / "optimise.png").is_file():
            out += [_figure("optimise", "Convergence of the search (left), the searched "
                            "geometry coloured by M (middle) and M against k_perp at F_max (right): "
                            "every feasible evaluation grey, the non-dominated front, fig5 (diamond) "
                            "and the optimum (star); inset: the front alone, dotted lines: the levels."), ""]
        if (reports / "figures" / "optimum_workspace.png").is_file():
            out += [_figure("optimum_workspace", "Static workspaces in (x, y), same scale: fig5 "
                            "(left), the optimum (middle) and the congruent optimum (right); "
                            "narrow region dark green."), ""]
        out += _service_section(reports)
    else:
        out += ["## Optimisation", "", "Not run yet (`pipelines/optimise.py` has not "
                "produced `tables/optimise_best.csv`).", ""]
    bench = reports / "bench.csv"
    if bench.is_file():
        frame, _ = _read(bench)
        out += ["## Timings", "", "From `make bench` (`bench.csv`):", "", _table(frame), ""]
    out += ["## How each output was computed", ""]
    for name, meta in (("reproduction.csv", repro_meta), ("section5_stiffness.csv", s5_meta),
                       ("workspace_metrics.csv", ws_meta), ("polynomials.csv", poly_meta),
                       ("modulation_fig5.csv", mod_meta)):
        out.append(f"- `tables/{name}`: {meta.get('method', '')}")
    out += [
        "- figures: `python pipelines/<fig2|fig3|fig4|fig5|modulation>.py` (see each "
        "script's docstring for its grid and resolution options)",
        "",
    ]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reports", type=Path, default=Path("reports"))
    parser.add_argument("--out", type=Path, default=Path("reports/report.md"))
    args = parser.parse_args(argv)
    text = build(args.reports)
    with atomic_open(args.out) as fh:
        fh.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
