"""A stack: N modules in series, each the single module of :mod:`tdesign.design` (the model
guide, "Stacks").

Module ``k = 1..N`` joins body ``k-1`` (body 0 is the ground) to body ``k``; in body ``k-1``'s
frame it is exactly the single module, with its own fields. Each module's ``mass`` is the mass
of the body it carries, lumped at its output point ``P_k`` (the tip's includes the payload);
``g`` is shared. A :class:`Stack` is a frozen tuple of :class:`~tdesign.design.Design`; a
one-module stack is its design. Nothing here reads files (see :mod:`tdesign.stack.files`).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from tdesign.design import BUILTIN_DESIGNS, Design, DesignError

__all__ = ["BUILTIN_STACKS", "MAX_MODULES", "Stack", "StackError", "scaled", "split_field"]

#: Most modules in a stack (the joint space is the 2N-torus).
MAX_MODULES = 16


class StackError(DesignError):
    """An invalid stack, stack file or override; ``field`` names the module and field
    (``module.2.l0``)."""


@dataclass(frozen=True)
class Stack:
    """A serial arm of modules, listed from the base (module 1) to the tip (module N).

    Parameters
    ----------
    modules : sequence of Design
        The modules in base-to-tip order; module ``k``'s ``mass`` is body ``k``'s [kg] and
        every module has the same ``g`` [m/s^2].
    name : str
        Label used in reports and file metadata.
    """

    modules: tuple[Design, ...]
    name: str = "stack"

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise StackError("name", "must be a non-empty string")
        modules = tuple(self.modules) if isinstance(self.modules, Sequence) else self.modules
        if not isinstance(modules, tuple) or not modules:
            raise StackError("module", "a stack needs at least one module")
        if len(modules) > MAX_MODULES:
            raise StackError("module", f"at most {MAX_MODULES} modules, got {len(modules)}")
        for k, d in enumerate(modules, start=1):
            if not isinstance(d, Design):
                raise StackError(f"module.{k}", f"must be a Design, got {type(d).__name__}")
        g = modules[0].g
        for k, d in enumerate(modules[1:], start=2):
            if d.g != g:
                raise StackError(f"module.{k}.g", f"every module shares g; module 1 has {g:g}, got {d.g:g}")
        object.__setattr__(self, "modules", modules)

    @classmethod
    def of(cls, design: Design) -> Stack:
        """The one-module stack of a design (same name)."""
        return cls((design,), name=design.name)

    def __len__(self) -> int:
        return len(self.modules)

    def __iter__(self) -> Iterator[Design]:
        return iter(self.modules)

    @property
    def n_modules(self) -> int:
        """Number of modules ``N``."""
        return len(self.modules)

    @property
    def g(self) -> float:
        """Gravitational acceleration shared by the modules [m/s^2]."""
        return self.modules[0].g

    @property
    def masses(self) -> tuple[float, ...]:
        """Body masses ``m_1..m_N`` [kg] (the tip's includes the payload)."""
        return tuple(d.mass for d in self.modules)

    @property
    def total_mass(self) -> float:
        """Sum of the body masses [kg]."""
        return float(sum(self.masses))

    @property
    def height(self) -> float:
        """Overall height of the arm stretched straight up, ``sum (h0 + l0 + h1)`` [m]."""
        return float(sum(d.h0 + d.l0 + d.h1 for d in self.modules))

    def module(self, k: int) -> Design:
        """Module ``k``, counted from 1 at the base."""
        if not 1 <= k <= len(self.modules):
            raise StackError("module", f"index {k} is outside 1..{len(self.modules)}")
        return self.modules[k - 1]

    def replace_module(self, k: int, **changes: Any) -> Stack:
        """A validated copy with fields of module ``k`` (from 1) changed."""
        old = self.module(k)
        try:
            new = old.replace(**changes)
        except DesignError as exc:
            raise StackError(f"module.{k}.{exc.field}", str(exc).split(": ", 1)[-1]) from None
        mods = list(self.modules)
        mods[k - 1] = new
        return Stack(tuple(mods), name=self.name)

    def replace_fields(self, changes: Mapping[str, Any]) -> Stack:
        """A validated copy with fields changed: ``"module.K.FIELD"`` in module ``K`` (from 1),
        a plain ``"FIELD"`` in every module (the spelling of ``--set`` for a stack); where
        both name a module's field, the module's own key wins.

        Raises
        ------
        StackError
            A bad key, a module index outside ``1..N`` or an invalid value; the field names
            the module (``module.2.l0``).
        """
        per_module: list[dict[str, Any]] = [{} for _ in self.modules]
        every: dict[str, Any] = {}
        for key, value in changes.items():
            k, name = split_field(key, self.n_modules)
            (every if k is None else per_module[k - 1])[name] = value
        mods = list(self.modules)
        for k, own in enumerate(per_module, start=1):
            fields = {**every, **own}
            if not fields:
                continue
            try:
                mods[k - 1] = mods[k - 1].replace(**fields)
            except DesignError as exc:
                raise StackError(f"module.{k}.{exc.field}", str(exc).split(": ", 1)[-1]) from None
        return Stack(tuple(mods), name=self.name)

    def to_dict(self) -> dict[str, Any]:
        """Name and every module's fields, base to tip (the TOML layout of a stack file)."""
        return {"name": self.name, "module": [d.to_dict() for d in self.modules]}


def split_field(key: str, n_modules: int | None = None) -> tuple[int | None, str]:
    """``"module.K.FIELD"`` as ``(K, FIELD)``, a plain ``"FIELD"`` as ``(None, FIELD)``.

    ``K`` must be an integer from 1 (and at most ``n_modules`` when given); the field
    itself is checked by whoever uses it.

    Raises
    ------
    StackError
        ``module.`` without ``K.FIELD``, a non-integer ``K`` or one out of range.
    """
    if not key.startswith("module."):
        return None, key
    index, dot, name = key[len("module."):].partition(".")
    if not dot or not name or not index:
        raise StackError(key, "expected module.K.FIELD")
    top = "" if n_modules is None else f" in 1..{n_modules}"
    try:
        k = int(index)
    except ValueError:
        raise StackError(key, f"module index must be an integer{top}, got {index!r}") from None
    if k < 1 or (n_modules is not None and k > n_modules):
        raise StackError(key, f"module index must be{top or ' at least 1'}, got {k}")
    return k, name


def scaled(design: Design, factor: float, **changes: Any) -> Design:
    """``design`` with every length times ``factor`` and both cable stiffnesses divided by it.

    The exact similarity of the model guide ("Stiffness modulation"): forces, tensions and
    angles are unchanged, every stiffness at P scales by ``1 / factor`` (a cable of the same
    section and a ``factor`` times the length is ``1 / factor`` times as stiff).
    """
    lengths = {f: getattr(design, f) * factor for f in ("b0", "b1", "h0", "h1", "l0")}
    stiff = {f: getattr(design, f) / factor for f in ("k_central", "k_lateral")}
    return design.replace(**{**lengths, **stiff, **changes})


def _split(design: Design, n: int, name: str) -> Stack:
    module = scaled(design, 1.0 / n, mass=design.mass / n)
    return Stack(tuple(module.replace(name=f"{name}.{k}") for k in range(1, n + 1)), name=name)


def _builtin_stacks() -> dict[str, Stack]:
    fig5 = BUILTIN_DESIGNS["fig5"]
    return {
        "s2": Stack(
            (fig5.replace(name="s2.1", mass=0.02), fig5.replace(name="s2.2", mass=0.05)), name="s2"
        ),
        "fig5-2": _split(fig5, 2, "fig5-2"),
        "fig5-3": _split(fig5, 3, "fig5-3"),
    }


#: Built-in stacks. ``s2``: fig5 on fig5, body masses 0.02 kg and 0.05 kg. ``fig5-2`` and
#: ``fig5-3``: fig5's height and mass split over 2 and 3 modules (each fig5 scaled by 1/N
#: with :func:`scaled`, body masses 0.05/N kg), for comparing arms of one height.
BUILTIN_STACKS: dict[str, Stack] = _builtin_stacks()
