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

from tdesign.stack.elastic import StackEquilibrium, narrow_equilibrium, stack_equilibria, stiffness_table
from tdesign.stack.files import is_stack_file, load_stack, load_system, stack_from_mapping
from tdesign.stack.frames import StackPose, module_loads, stack_pose
from tdesign.stack.model import BUILTIN_STACKS, MAX_MODULES, Stack, StackError, scaled
from tdesign.stack.modulation import StackModulationResult, stack_modulation, tip_payload

__all__ = [
    "BUILTIN_STACKS",
    "MAX_MODULES",
    "Stack",
    "StackEquilibrium",
    "StackError",
    "StackModulationResult",
    "StackPose",
    "is_stack_file",
    "load_stack",
    "load_system",
    "module_loads",
    "narrow_equilibrium",
    "scaled",
    "stack_equilibria",
    "stack_from_mapping",
    "stack_modulation",
    "stack_pose",
    "stiffness_table",
    "tip_payload",
]
