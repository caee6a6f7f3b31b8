"""Stacks: serial arms of N modules (the model guide, "Stacks").

:mod:`~tdesign.stack.model` holds the :class:`Stack` type and the built-in stacks,
:mod:`~tdesign.stack.files` reads stack files and overrides, :mod:`~tdesign.stack.frames`
composes the modules' frames and the load each module carries, :mod:`~tdesign.stack.elastic`
holds the elastic equilibria, ``K`` and the stiffness at the tip, and
:mod:`~tdesign.stack.modulation` the stiffness modulation of a stack. Every module's statics and
kinetostatics are the single module's (:mod:`tdesign.statics`, :mod:`tdesign.kernels`),
called with its own load.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from tdesign.stack.files import is_stack_file, load_stack, load_system, stack_from_mapping
from tdesign.stack.frames import StackPose, module_loads, stack_pose
from tdesign.stack.model import BUILTIN_STACKS, MAX_MODULES, Stack, StackError, scaled
from tdesign.stack.statics import StackStatics, classify_stack_poses, module_feasibility, module_tensions, stack_statics
from tdesign.stack.tip import TipWorkspace, tip_workspace
from tdesign.stack.workspace import StackWorkspace, joint_workspace

if TYPE_CHECKING:
    from tdesign.stack.elastic import StackEquilibrium, narrow_equilibrium, stack_equilibria, stiffness_table
    from tdesign.stack.modulation import StackModulationResult, stack_modulation, tip_payload

#: Names of the elastic and modulation parts, imported on first use (they pull in the
#: kinetostatics and the regions, which the frames and files of a stack do not need).
_LAZY = {
    "StackEquilibrium": "tdesign.stack.elastic",
    "narrow_equilibrium": "tdesign.stack.elastic",
    "stack_equilibria": "tdesign.stack.elastic",
    "stiffness_table": "tdesign.stack.elastic",
    "StackModulationResult": "tdesign.stack.modulation",
    "stack_modulation": "tdesign.stack.modulation",
    "tip_payload": "tdesign.stack.modulation",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'tdesign.stack' has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(module), name)


__all__ = [
    "BUILTIN_STACKS",
    "MAX_MODULES",
    "Stack",
    "StackEquilibrium",
    "StackError",
    "StackModulationResult",
    "StackPose",
    "StackStatics",
    "StackWorkspace",
    "TipWorkspace",
    "classify_stack_poses",
    "is_stack_file",
    "joint_workspace",
    "load_stack",
    "load_system",
    "module_feasibility",
    "module_loads",
    "module_tensions",
    "narrow_equilibrium",
    "scaled",
    "stack_equilibria",
    "stack_from_mapping",
    "stack_modulation",
    "stack_pose",
    "stack_statics",
    "stiffness_table",
    "tip_payload",
    "tip_workspace",
]
