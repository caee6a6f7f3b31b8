"""Stack files and overrides: ``[[module]]`` tables in base-to-tip order.

A stack file is a TOML file with an optional ``name`` and an array of ``[[module]]`` tables.
Each table takes ``base`` (a built-in design name or a design file, relative to the stack
file's folder) and/or design fields, ``mass`` among them (the body the module carries, kg);
fields left out come from ``base``, else from the defaults of a design file::

    name = "two-fig5"
    [[module]]
    base = "fig5"
    mass = 0.02
    [[module]]
    base = "fig5"
    l0 = 0.012
    mass = 0.05

Overrides: ``module.K.FIELD=VALUE`` changes module ``K`` (from 1 at the base), a plain
``FIELD=VALUE`` every module, ``name=...`` the stack's name. Values are parsed exactly as
a design's (:func:`tdesign.design.parse_overrides`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from tdesign.design import (
    BUILTIN_DESIGNS,
    Design,
    DesignError,
    design_from_mapping,
    load_design,
    parse_overrides,
    read_toml,
)
from tdesign.stack.model import BUILTIN_STACKS, Stack, StackError, split_field

__all__ = ["is_stack_file", "load_stack", "load_system", "stack_from_mapping"]


def is_stack_file(path: str | Path) -> bool:
    """True for a readable TOML file with a ``module`` array (a stack, not a design)."""
    p = Path(path)
    if not p.is_file():
        return False
    try:
        values = read_toml(p)
    except DesignError:
        return False
    return "module" in values


def _module(k: int, table: Any, folder: Path | None) -> Design:
    where = f"module.{k}"
    if not isinstance(table, Mapping):
        raise StackError(where, "must be a table of design fields")
    values = dict(table)
    base_name = values.pop("base", None)
    base: Design | None = None
    if base_name is not None:
        if not isinstance(base_name, str) or not base_name:
            raise StackError(f"{where}.base", "must be a built-in design name or a design file")
        ref = base_name
        if base_name not in BUILTIN_DESIGNS and folder is not None and not Path(base_name).is_absolute():
            ref = str(folder / base_name)
        try:
            base = load_design(ref)
        except DesignError as exc:
            raise StackError(f"{where}.base", str(exc)) from None
    nested = [key for key, v in values.items() if isinstance(v, dict | list)]
    if nested:
        raise StackError(f"{where}.{nested[0]}", "module tables are flat: no tables or arrays")
    try:
        design = design_from_mapping(values, base=base)
    except DesignError as exc:
        raise StackError(f"{where}.{exc.field}", str(exc).split(": ", 1)[-1]) from None
    if "name" not in values and base is None:
        design = design.replace(name=f"module{k}")
    return design


def stack_from_mapping(values: Mapping[str, Any], folder: Path | None = None, default_name: str = "stack") -> Stack:
    """Build a stack from the parsed TOML of a stack file.

    Parameters
    ----------
    values : mapping
        ``name`` (optional) and ``module``, a list of tables (see the module docstring).
    folder : Path, optional
        Where relative ``base`` design files are looked for.
    default_name : str
        The stack's name when ``values`` has none.
    """
    unknown = sorted(set(values) - {"name", "module"})
    if unknown:
        raise StackError(unknown[0], "unknown key of a stack file (known: name, module)")
    modules = values.get("module")
    if not isinstance(modules, list) or not modules:
        raise StackError("module", "a stack file needs at least one [[module]] table")
    name = values.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise StackError("name", "must be a non-empty string")
    return Stack(tuple(_module(k, t, folder) for k, t in enumerate(modules, start=1)), name=name)


def _apply_overrides(stack: Stack, overrides: Iterable[str]) -> Stack:
    per_module: dict[int, list[str]] = {}
    every: list[str] = []
    name: str | None = None
    n = stack.n_modules
    for item in overrides:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise StackError(item or "--set", "expected KEY=VALUE or module.K.KEY=VALUE")
        if key == "name":
            name = raw.strip()
            continue
        k, field = split_field(key, n)
        if k is not None:
            per_module.setdefault(k, []).append(f"{field}={raw}")
        else:
            every.append(item)
    mods = list(stack.modules)
    for k in range(1, n + 1):
        items = every + per_module.get(k, [])
        if not items:
            continue
        try:
            changes = parse_overrides(items)
            mods[k - 1] = mods[k - 1].replace(**changes)
        except DesignError as exc:
            raise StackError(f"module.{k}.{exc.field}", str(exc).split(": ", 1)[-1]) from None
    out = Stack(tuple(mods), name=stack.name if name is None else name)
    return out


def load_stack(spec: str | Path, overrides: Iterable[str] = ()) -> Stack:
    """Resolve a built-in stack name or a stack file, then apply overrides.

    Parameters
    ----------
    spec : str or Path
        A key of :data:`~tdesign.stack.model.BUILTIN_STACKS` or the path of a stack file.
    overrides : iterable of str
        ``module.K.FIELD=VALUE`` (one module), ``FIELD=VALUE`` (every module) or ``name=...``.

    Raises
    ------
    StackError
        Unknown name, unreadable file, bad TOML, unknown key or invalid value; the field
        names the module (``module.2.l0``).
    """
    text = str(spec)
    if text in BUILTIN_STACKS:
        stack = BUILTIN_STACKS[text]
    else:
        path = Path(text)
        if not path.is_file():
            known = ", ".join(BUILTIN_STACKS)
            raise StackError("stack", f"{text!r} is neither a built-in stack ({known}) nor a file")
        values = read_toml(path)
        if "module" not in values:
            raise StackError(str(path), "not a stack file: it has no [[module]] tables")
        stack = stack_from_mapping(values, folder=path.parent, default_name=path.stem)
    items = list(overrides)
    return _apply_overrides(stack, items) if items else stack


def load_system(spec: str | Path, overrides: Iterable[str] = ()) -> Design | Stack:
    """A design or a stack, whichever ``spec`` names (built-in name or file).

    A file with ``[[module]]`` tables, or a built-in stack name, gives a :class:`Stack`;
    anything else is loaded as a design by :func:`tdesign.design.load_design`.
    """
    text = str(spec)
    if text in BUILTIN_STACKS or (text not in BUILTIN_DESIGNS and is_stack_file(text)):
        return load_stack(text, overrides)
    return load_design(text, overrides)
