"""tdesign: kinetostatic design of planar 2-DOF tensegrity manipulators.

The top level holds the design type, the built-in designs and one function per job
(see :mod:`tdesign.api`); each is imported on first use, so ``import tdesign`` is fast.

>>> import tdesign
>>> d = tdesign.load_design("fig5", ["l0=0.02"])
>>> d.l0, d.name
(0.02, 'fig5')
>>> sorted(tdesign.BUILTIN_DESIGNS)
['fig1a', 'fig5']
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

#: The public API: name -> module that defines it. A new job is one line here, a function
#: with a numpydoc docstring (units in brackets, a short example) in that module, and its
#: name in docs/api.rst (tests/test_api.py checks all three).
_API: dict[str, str] = {
    # designs
    "Design": "tdesign.design",
    "DesignError": "tdesign.design",
    "BUILTIN_DESIGNS": "tdesign.design",
    "DESIGN_FIELDS": "tdesign.design",
    "load_design": "tdesign.design",
    "InputError": "tdesign.errors",
    "as_design": "tdesign.api",
    # stacks: serial arms of modules
    "Stack": "tdesign.stack",
    "BUILTIN_STACKS": "tdesign.stack",
    "stack_workspace": "tdesign.stack.jobs",  # workspace STACK
    "stack_pose_statics": "tdesign.stack.jobs",  # pose STACK
    "certified_stack_workspace": "tdesign.api",  # workspace STACK --certified
    # one function per job (the CLI command in brackets)
    "pose": "tdesign.api",  # pose
    "static_workspace": "tdesign.api",  # workspace
    "trace_curves": "tdesign.api",  # curves
    "implicit_polynomial": "tdesign.api",  # polynomial
    "stiffness": "tdesign.api",  # stiffness
    "modulation_range": "tdesign.api",  # modulation
    "evaluate": "tdesign.api",  # evaluate
    "sweep_designs": "tdesign.api",  # sweep
    "optimise_design": "tdesign.api",  # optimise
    "capacity_map": "tdesign.api",  # capacity
    "certified_workspace": "tdesign.api",  # workspace --certified
    "robustness_study": "tdesign.api",  # robustness
    "PoseReport": "tdesign.api",
}

__all__ = ["__version__", *_API]


def __getattr__(name: str) -> Any:
    if name == "__version__":  # looked up on first use: the metadata lookup is slow
        from tdesign.version import __version__ as version

        globals()[name] = version
        return version
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'tdesign' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_API, "__version__"})


if TYPE_CHECKING:  # pragma: no cover - for type checkers and IDEs only (redundant aliases re-export)
    __version__: str
    from tdesign.api import PoseReport as PoseReport
    from tdesign.api import as_design as as_design
    from tdesign.api import capacity_map as capacity_map
    from tdesign.api import certified_stack_workspace as certified_stack_workspace
    from tdesign.api import certified_workspace as certified_workspace
    from tdesign.api import evaluate as evaluate
    from tdesign.api import implicit_polynomial as implicit_polynomial
    from tdesign.api import modulation_range as modulation_range
    from tdesign.api import optimise_design as optimise_design
    from tdesign.api import pose as pose
    from tdesign.api import robustness_study as robustness_study
    from tdesign.api import static_workspace as static_workspace
    from tdesign.api import stiffness as stiffness
    from tdesign.api import sweep_designs as sweep_designs
    from tdesign.api import trace_curves as trace_curves
    from tdesign.design import BUILTIN_DESIGNS as BUILTIN_DESIGNS
    from tdesign.design import DESIGN_FIELDS as DESIGN_FIELDS
    from tdesign.design import Design as Design
    from tdesign.design import DesignError as DesignError
    from tdesign.design import load_design as load_design
    from tdesign.errors import InputError as InputError
    from tdesign.stack import BUILTIN_STACKS as BUILTIN_STACKS
    from tdesign.stack import Stack as Stack
    from tdesign.stack.jobs import stack_pose_statics as stack_pose_statics
    from tdesign.stack.jobs import stack_workspace as stack_workspace
