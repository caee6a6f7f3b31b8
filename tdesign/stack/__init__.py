"""Stacks: serial arms of N modules (the model guide, "Stacks").

:mod:`~tdesign.stack.model` holds the :class:`Stack` type and the built-in stacks,
:mod:`~tdesign.stack.files` reads stack files and overrides, :mod:`~tdesign.stack.frames`
composes the modules' frames and the load each module carries. Every module's statics and
kinetostatics are the single module's (:mod:`tdesign.statics`, :mod:`tdesign.kernels`),
called with its own load.
"""

from __future__ import annotations

from tdesign.stack.files import is_stack_file, load_stack, load_system, stack_from_mapping
from tdesign.stack.frames import StackPose, module_loads, stack_pose
from tdesign.stack.model import BUILTIN_STACKS, MAX_MODULES, Stack, StackError, scaled
from tdesign.stack.statics import StackStatics, classify_stack_poses, module_feasibility, module_tensions, stack_statics
from tdesign.stack.tip import TipWorkspace, tip_workspace
from tdesign.stack.workspace import StackWorkspace, joint_workspace

__all__ = [
    "BUILTIN_STACKS",
    "MAX_MODULES",
    "Stack",
    "StackError",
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
    "scaled",
    "stack_from_mapping",
    "stack_pose",
    "stack_statics",
    "tip_workspace",
]
