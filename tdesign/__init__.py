"""tdesign: kinetostatic design of planar 2-DOF tensegrity manipulators."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("tdesign")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
