"""Sphinx configuration of the tdesign documentation (``make docs``).

Builds offline: no intersphinx, no remote images; the gallery scripts run at build time
with small grids. Warnings are errors (``-W --keep-going`` in the Makefile).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

import tdesign  # noqa: E402


def _module_pages(out: Path) -> None:
    """One page per library module (``docs/modules/NAME.rst``, generated, not committed).

    Each page is the module's docstring and an autosummary of the functions and classes it
    defines and lists in ``__all__``; a new module appears on its own.
    """
    import importlib
    import inspect
    import pkgutil

    out.mkdir(exist_ok=True)
    for stale in out.glob("*.rst"):
        stale.unlink()
    skip = ("tdesign.cli", "tdesign.plots", "tdesign.__main__", "tdesign.api")
    for info in pkgutil.walk_packages(tdesign.__path__, "tdesign."):
        name = info.name
        if name.startswith(skip):
            continue
        module = importlib.import_module(name)
        members = [m for m in getattr(module, "__all__", ()) if hasattr(module, m)]
        own = [m for m in members if getattr(getattr(module, m), "__module__", None) == name]
        functions = [m for m in own if inspect.isfunction(getattr(module, m))]
        classes = [m for m in own if inspect.isclass(getattr(module, m))]
        lines = [name, "=" * len(name), "", f".. automodule:: {name}", "", f".. currentmodule:: {name}", ""]
        for title, items in (("Functions", functions), ("Classes", classes)):
            if items:
                lines += [f".. rubric:: {title}", "", ".. autosummary::", "   :toctree: ../generated/", ""]
                lines += [f"   {item}" for item in items] + [""]
        (out / f"{name}.rst").write_text("\n".join(lines), encoding="utf-8")


_module_pages(HERE / "modules")

project = "tdesign"
author = "the tdesign authors"
copyright = "the tdesign authors"  # noqa: A001
release = version = tdesign.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.doctest",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "cli_reference",
]

exclude_patterns = ["_build", "**.ipynb_checkpoints", "generated/*.examples"]
templates_path = ["_templates"]
html_theme = "alabaster"
html_static_path: list[str] = []
html_theme_options = {"description": "Planar 2-DOF tensegrity manipulators", "fixed_sidebar": True}

autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

sphinx_gallery_conf = {
    "examples_dirs": [str(HERE.parent / "examples" / "gallery")],
    "gallery_dirs": ["gallery"],
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "within_subsection_order": "FileNameSortKey",
    "reset_modules": ("matplotlib",),
    "show_memory": False,
    "backreferences_dir": None,
}
