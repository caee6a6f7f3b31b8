"""Sweep specifications (pure) and the runner: expansion, refusal by name, journal, resume."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tdesign.design import Design
from tdesign.errors import InputError
from tdesign.sweep import SweepPlan, apply_cli_params, parse_param, parse_spec, plan
from tdesign.sweep_run import journal_path, read_journal, run_sweep

SPEC = """
base = "fig5"
grid = 40
metrics = ["workspace"]

[params]
l0 = {min = 0.005, max = 0.03, num = 6}
h1 = [0.04, 0.06]
"""


def test_full_grid_expands_first_parameter_slowest(fig5: Design) -> None:
    p = plan(parse_spec(SPEC), fig5)
    assert p.columns == ("l0", "h1")
    assert p.n == 12
    assert p.points[0] == {"l0": 0.005, "h1": 0.04}
    assert p.points[1] == {"l0": 0.005, "h1": 0.06}
    assert [pt["l0"] for pt in p.points[::2]] == pytest.approx(
        [0.005, 0.01, 0.015, 0.02, 0.025, 0.03], rel=0.0, abs=1e-15
    )
    assert p.points[-1] == {"l0": 0.03, "h1": 0.06}  # end points exact


def test_latin_hypercube_is_seeded_stratified_and_within_ranges(fig5: Design) -> None:
    spec = parse_spec(
        SPEC.replace("[params]", "samples = 10\nseed = 3\n[params]")
        + "k_lateral = {min = 5000.0, max = 9000.0}\n"
    )
    a, b = plan(spec, fig5), plan(spec, fig5)
    assert a.points == b.points
    assert a.n == 10
    l0 = sorted(pt["l0"] for pt in a.points)
    # one sample per tenth of the range
    assert [int((v - 0.005) / 0.0025) for v in l0] == list(range(10))
    assert {pt["h1"] for pt in a.points} <= {0.04, 0.06}
    assert all(5000.0 <= pt["k_lateral"] <= 9000.0 for pt in a.points)
    other = plan(apply_cli_params(spec, [], seed=4), fig5)
    assert other.points != a.points


def test_congruent_ties_b1_and_h1_to_the_fixed_triangle(fig5: Design) -> None:
    spec = parse_spec('congruent = true\n[params]\nb0 = [0.06, 0.07]\nh0 = [0.05]\n')
    p = plan(spec, fig5)
    assert p.columns == ("b0", "h0", "b1", "h1")
    for pt in p.points:
        d = p.design(0).replace(**pt)
        assert d.congruent
    with pytest.raises(InputError, match=r"params\.h1"):
        parse_spec("congruent = true\n[params]\nh1 = [0.05]\n")


def test_cli_params_add_and_replace(fig5: Design) -> None:
    spec = apply_cli_params(parse_spec(SPEC), ["h1=0.05", "mass=0.01:0.03:3"], grid=50)
    p = plan(spec, fig5)
    assert p.columns == ("l0", "h1", "mass")
    assert p.n == 6 * 1 * 3
    assert spec.grid == 50
    assert parse_param("l0=0.005:0.03:6").num == 6
    assert parse_param("h1=0.04,0.06").values == (0.04, 0.06)


@pytest.mark.parametrize(
    ("text", "field"),
    [
        ("[params]\nlength = [1.0]\n", "params.length"),
        ("[params]\nl0 = []\n", "params.l0"),
        ("[params]\nl0 = {min = 0.03, max = 0.01, num = 3}\n", "params.l0"),
        ("[params]\nl0 = {min = 0.01, max = 0.03, num = 0}\n", "params.l0.num"),
        ("[params]\nl0 = {min = 0.01, max = 0.03}\n", "params.l0"),
        ("[params]\nl0 = {min = 0.01, max = 0.01, num = 4}\n", "params.l0"),
        ("[params]\nl0 = {min = 0.01, max = 0.03, step = 3}\n", "params.l0.step"),
        ('[params]\nl0 = ["a"]\n', "params.l0[0]"),
        ("gird = 100\n[params]\nl0 = [0.01]\n", "gird"),
        ('metrics = ["speed"]\n[params]\nl0 = [0.01]\n', "metrics"),
        ("grid = 1\n[params]\nl0 = [0.01]\n", "grid"),
        ("[params\nl0 = [0.01]\n", "spec"),
    ],
)
def test_bad_specs_are_refused_by_name(text: str, field: str) -> None:
    with pytest.raises(InputError) as info:
        parse_spec(text)
    assert info.value.field == field


@pytest.mark.parametrize(
    ("item", "field"),
    [("l0", "--param l0"), ("l0=1:2:3:4", "--param l0"), ("zz=1,2", "--param zz"),
     ("l0=2:1:3", "--param l0"), ("l0=a,b", "--param l0")],
)
def test_bad_cli_params_are_refused_by_name(item: str, field: str) -> None:
    with pytest.raises(InputError) as info:
        parse_param(item)
    assert info.value.field == field


def test_digest_follows_designs_grid_and_metrics(fig5: Design) -> None:
    spec = parse_spec(SPEC)
    digest = plan(spec, fig5).digest()
    assert plan(parse_spec(SPEC), fig5).digest() == digest
    assert plan(apply_cli_params(spec, [], grid=41), fig5).digest() != digest
    assert plan(apply_cli_params(spec, ["h1=0.04,0.061"]), fig5).digest() != digest
    assert plan(apply_cli_params(spec, [], metrics=["modulation"]), fig5).digest() != digest
    assert plan(spec, fig5.replace(mass=0.06)).digest() != digest


def _small_plan(fig5: Design, extra: str = "") -> SweepPlan:
    return plan(apply_cli_params(parse_spec(SPEC), [extra] if extra else []), fig5)


def test_run_in_process_writes_rows_in_index_order_with_error_rows(
    fig5: Design, tmp_path: Path
) -> None:
    p = _small_plan(fig5, "h1=0.05,-0.01")
    out = tmp_path / "s.csv"
    outcome = run_sweep(p, out, workers=1)
    assert outcome.designs == 12
    assert outcome.errors == 6
    assert not journal_path(out).exists()
    import pandas as pd

    frame = pd.read_csv(out, keep_default_na=False)
    assert frame["index"].tolist() == list(range(12))
    bad = frame[frame["h1"] < 0]
    assert len(bad) == 6
    assert all("h1" in e and "positive" in e for e in bad["error"])
    assert (bad["joint_fraction"] == "").all()
    good = frame[frame["h1"] > 0]
    assert (good["error"] == "").all()
    assert good["joint_fraction"].astype(float).between(0.0, 1.0).all()


def test_interrupted_run_resumes_to_identical_bytes(fig5: Design, tmp_path: Path) -> None:
    p = _small_plan(fig5)
    reference = tmp_path / "ref.csv"
    run_sweep(p, reference, workers=1)

    out = tmp_path / "s.csv"
    calls = []

    def stop_after_some(done: int, total: int) -> None:
        calls.append(done)
        if done >= 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(p, out, workers=1, progress=stop_after_some)
    journal = journal_path(out)
    saved = read_journal(journal).rows
    assert 3 <= len(saved) < p.n
    with journal.open("a", encoding="utf-8") as fh:
        fh.write('{"index": 11, "joint_fr')  # a torn last line, as after kill -9

    with pytest.raises(InputError, match="--resume"):
        run_sweep(p, out, workers=1)
    changed = plan(apply_cli_params(parse_spec(SPEC), [], grid=41), fig5)
    with pytest.raises(InputError, match="changed"):
        run_sweep(changed, out, workers=1, resume=True)

    outcome = run_sweep(p, out, workers=1, resume=True)
    assert outcome.resumed == len(saved)
    assert outcome.computed == p.n - len(saved)
    assert out.read_bytes() == reference.read_bytes()
    assert not journal.exists()


def test_journal_rows_round_trip_floats_exactly(fig5: Design, tmp_path: Path) -> None:
    p = _small_plan(fig5)
    out = tmp_path / "s.csv"

    def stop(done: int, total: int) -> None:
        if done >= 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(p, out, workers=1, progress=stop)
    lines = journal_path(out).read_text(encoding="utf-8").splitlines()
    header = json.loads(lines[0])
    assert header["sha256"] == p.digest()
    from tdesign.metrics import evaluate

    row = json.loads(lines[1])
    design = fig5.replace(**p.points[row["index"]])
    expected = evaluate(design, grid=40, metrics=["workspace"])
    assert {k: row[k] for k in expected} == expected


def test_a_stack_base_sweeps_one_module_or_every_module() -> None:
    from tdesign.stack import BUILTIN_STACKS

    s2 = BUILTIN_STACKS["s2"]
    spec = parse_spec('base = "s2"\nmetrics = ["workspace"]\n[params]\n"module.2.l0" = [0.008, 0.012]\n'
                      'mass = ["30 g"]\n')
    p = plan(spec, s2)
    assert p.is_stack
    assert p.spec.grid == 64  # a stack's default grid, not a single module's 300
    assert p.columns == ("module.2.l0", "mass")
    stack = p.system(1)
    assert stack.name == "s2-1"
    assert [m.l0 for m in stack.modules] == [s2.modules[0].l0, 0.012]
    assert [m.mass for m in stack.modules] == [0.03, 0.03]  # in SI, in every module
    assert p.stack_options() == {"tip_cells": None, "tip_grid": 256, "samples": 1 << 18, "scrambles": 8,
                                 "forces": None}
    with pytest.raises(TypeError):
        p.design(0)
    other = plan(parse_spec('base = "s2"\ntip_cells = 40\nmetrics = ["workspace"]\n[params]\n'
                            '"module.2.l0" = [0.008, 0.012]\nmass = ["30 g"]\n'), s2)
    assert other.digest() != p.digest()  # the tip map is part of what a row means


def test_congruent_stack_sweep_ties_each_swept_triangle_in_its_own_module() -> None:
    from tdesign.stack import BUILTIN_STACKS

    spec = parse_spec('base = "s2"\ncongruent = true\n[params]\n"module.1.b0" = [0.07]\nh0 = [0.05]\n')
    p = plan(spec, BUILTIN_STACKS["s2"])
    assert p.columns == ("module.1.b0", "h0", "module.1.b1", "h1")
    stack = p.system(0)
    assert (stack.modules[0].b0, stack.modules[0].b1) == (0.07, 0.07)
    assert stack.modules[1].b1 == BUILTIN_STACKS["s2"].modules[1].b1
    assert all(m.h1 == m.h0 == 0.05 for m in stack.modules)
    with pytest.raises(InputError, match=r"params.module.2.h1: congruent"):
        parse_spec('base = "s2"\ncongruent = true\n[params]\n"module.2.h1" = [0.05]\n')


@pytest.mark.parametrize(("text", "field"), [
    ('[params]\n"module.3.l0" = [0.01]\n', "params.module.3.l0"),
    ('[params]\n"module.1.l0" = [0.01]\nmodule = 1\n', "params.module"),
    ('wrench = "fx=-0.1:0.1"\n[params]\nl0 = [0.01]\n', "wrench"),
    ('load = 0.1\n[params]\nl0 = [0.01]\n', "load"),
    ('metrics = ["capacity"]\n[params]\nl0 = [0.01]\n', "metrics"),
    ('scrambles = 1\n[params]\nl0 = [0.01]\n', "scrambles"),
    ('tip_cells = 2\n[params]\nl0 = [0.01]\n', "tip_cells"),
    ('tip_grid = 32\nscrambles = 4\n[params]\nl0 = [0.01]\n', "tip_grid"),
])
def test_a_stack_base_refuses_what_it_does_not_take_by_name(text: str, field: str) -> None:
    from tdesign.stack import BUILTIN_STACKS

    stack = BUILTIN_STACKS["fig5-3"] if "scrambles" in text else BUILTIN_STACKS["s2"]
    with pytest.raises(InputError) as info:
        plan(parse_spec('base = "s2"\n' + text), stack)
    assert info.value.field == field


def test_the_stack_example_plans_the_sweep_its_comment_describes() -> None:
    from tdesign.spec import spec_system

    path = Path(__file__).resolve().parents[1] / "examples" / "sweep_stack.toml"
    spec = parse_spec(path.read_text(encoding="utf-8"), str(path))
    p = plan(spec, spec_system(spec.base, path))
    assert p.is_stack
    assert p.columns == ("module.2.l0", "module.2.mass")
    assert p.n == 8
    assert p.spec.metrics == ("workspace", "modulation", "stiffness")
    assert p.stack_options()["forces"] == [40.0, 20.0, 40.0, 20.0]
    assert p.system(7).modules[1].mass == 0.08
