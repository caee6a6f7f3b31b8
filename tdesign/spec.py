"""Validation shared by the TOML specifications of sweeps and optimisations.

Each helper checks one value and raises :class:`~tdesign.errors.InputError` naming the
key; :func:`common_keys` reads the keys both specifications share.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

from tdesign.errors import InputError

if TYPE_CHECKING:
    from tdesign.design import Design
    from tdesign.stack import Stack

__all__ = [
    "boolean",
    "check_keys",
    "common_keys",
    "integer",
    "load_toml",
    "number",
    "positive",
    "read_spec",
    "replace_named",
    "spec_base",
    "wrench_keys",
]


class _Named(Protocol):
    @property
    def name(self) -> str: ...


T = TypeVar("T", bound=_Named)


def replace_named(items: Iterable[T], new: Iterable[T]) -> tuple[T, ...]:
    """``items`` with each of ``new`` in place of the item of the same ``name``, or appended."""
    out = list(items)
    for item in new:
        at = [i for i, old in enumerate(out) if old.name == item.name]
        if at:
            out[at[0]] = item
        else:
            out.append(item)
    return tuple(out)


def number(key: str, value: Any) -> float:
    """A finite number (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(key, f"must be a number, got {value!r}")
    if not math.isfinite(value):
        raise InputError(key, f"must be finite, got {value!r}")
    return float(value)


def positive(key: str, value: Any) -> float:
    """A finite number > 0."""
    out = number(key, value)
    if out <= 0.0:
        raise InputError(key, f"must be positive, got {value!r}")
    return out


def integer(key: str, value: Any, minimum: int) -> int:
    """An integer (not a bool) of at least ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise InputError(key, f"must be an integer, got {value!r}")
    if value < minimum:
        raise InputError(key, f"must be at least {minimum}, got {value}")
    return int(value)


def boolean(key: str, value: Any) -> bool:
    """``true`` or ``false``."""
    if not isinstance(value, bool):
        raise InputError(key, f"must be true or false, got {value!r}")
    return value


def load_toml(text: str, source: str) -> dict[str, Any]:
    """Parse TOML text; bad TOML (nested too deeply included) is an :class:`InputError` naming ``source``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(source, f"bad TOML: {exc}") from None
    except RecursionError:
        raise InputError(source, "bad TOML: nested too deeply") from None


def check_keys(data: Mapping[str, Any], known: Iterable[str]) -> None:
    """Refuse the first key of ``data`` not in ``known``."""
    allowed = tuple(known)
    unknown = [k for k in data if k not in allowed]
    if unknown:
        raise InputError(unknown[0], f"unknown key (known: {', '.join(allowed)})")


def wrench_keys(data: Mapping[str, Any]) -> dict[str, Any]:
    """``wrench = "fx=A:B,fy=C:D[,mz=E:F]"`` or ``force_disc = RHO`` as ``{"wrench": WrenchSet}``."""
    from tdesign.wrench.sets import parse_box, parse_disc

    if "wrench" in data and "force_disc" in data:
        raise InputError("wrench", "give wrench or force_disc, not both")
    if "wrench" in data:
        if not isinstance(data["wrench"], str):
            raise InputError("wrench", f"must be a string like \"fx=-1:1,fy=-1:1\", got {data['wrench']!r}")
        return {"wrench": parse_box(data["wrench"])}
    if "force_disc" in data:
        return {"wrench": parse_disc(number("force_disc", data["force_disc"]))}
    return {}


def common_keys(data: Mapping[str, Any]) -> dict[str, Any]:
    """The validated keys both specifications share: base, grid, ratio, delta, cable_min,
    f_min, k_floor, load, seed, congruent and the wrench set (:func:`wrench_keys`)."""
    kw: dict[str, Any] = {}
    if "base" in data:
        if not isinstance(data["base"], str) or not data["base"]:
            raise InputError("base", "must be a design name or file")
        kw["base"] = data["base"]
    if "grid" in data:
        from tdesign.limits import check_grid

        kw["grid"] = check_grid("grid", integer("grid", data["grid"], 2))
    for key in ("ratio", "delta", "f_min"):
        if key in data:
            kw[key] = positive(key, data[key])
    if "cable_min" in data:
        length = number("cable_min", data["cable_min"])
        if length < 0.0:
            raise InputError("cable_min", f"must be non-negative, got {length!r}")
        kw["cable_min"] = length
    for key in ("k_floor", "load"):  # service conditions of the modulation, 0 = off
        if key in data:
            value = number(key, data[key])
            if value < 0.0:
                raise InputError(key, f"must be non-negative, got {value!r}")
            kw[key] = value
    if "seed" in data:
        kw["seed"] = integer("seed", data["seed"], 0)
    if "congruent" in data:
        kw["congruent"] = boolean("congruent", data["congruent"])
    kw.update(wrench_keys(data))
    return kw


#: Largest specification file read [bytes]: a spec is a page of TOML, not a data file.
MAX_SPEC_BYTES = 1 << 20


def read_spec(path: Path) -> str:
    """Text of a TOML specification file (a FIFO too); a missing, binary, folder or oversized
    (over :data:`MAX_SPEC_BYTES`, ``/dev/zero``) file is an :class:`InputError`."""
    try:
        with Path(path).open("rb") as fh:
            data = fh.read(MAX_SPEC_BYTES + 1)
    except FileNotFoundError:
        raise InputError(str(path), "no such specification file") from None
    except IsADirectoryError:
        raise InputError(str(path), "is a directory, not a specification file") from None
    except OSError as exc:
        raise InputError(str(path), f"cannot be read: {exc.strerror or exc}") from None
    if len(data) > MAX_SPEC_BYTES:
        raise InputError(str(path), f"larger than {MAX_SPEC_BYTES >> 20} MB: not a specification file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(str(path), "not a text file") from None


def spec_base(base: str, spec_path: Path | None) -> Design:
    """The base design of a specification: a built-in name, or a design file taken relative
    to the specification's folder when it exists there (else as given)."""
    from tdesign.design import BUILTIN_DESIGNS, load_design
    from tdesign.io import printable

    ref: str | Path = base
    if base not in BUILTIN_DESIGNS and spec_path is not None and not Path(base).is_absolute():
        beside = spec_path.parent / base
        if beside.is_file():
            ref = beside
    design = load_design(ref)
    return design if design.name.isprintable() else design.replace(name=printable(design.name))


def spec_system(base: str, spec_path: Path | None) -> Design | Stack:
    """The base of a sweep: a design as :func:`spec_base` gives it, or a stack (a built-in
    stack name, or a file with ``[[module]]`` tables, relative to the specification's folder
    when it exists there)."""
    from tdesign.io import printable
    from tdesign.stack import BUILTIN_STACKS, Stack, is_stack_file, load_stack

    if base in BUILTIN_STACKS:
        return BUILTIN_STACKS[base]
    ref: Path = Path(base)
    if spec_path is not None and not ref.is_absolute() and (spec_path.parent / base).is_file():
        ref = spec_path.parent / base
    if not is_stack_file(ref):
        return spec_base(base, spec_path)
    stack = load_stack(ref)
    return stack if stack.name.isprintable() else Stack(stack.modules, name=printable(stack.name))
