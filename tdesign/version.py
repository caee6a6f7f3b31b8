"""The installed package's version (``tdesign.__version__``), read once from its metadata.

A module of its own at the bottom of the package, so that the modules that stamp the
version into their outputs (provenance, sweep and optimisation digests, journals) import
it downward instead of from the package's face.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

__all__ = ["__version__"]


def _package_version() -> str:
    try:
        return version("tdesign")
    except PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "0.0.0+unknown"


#: The version of the installed distribution ("0.0.0+unknown" from a bare source tree).
__version__: str = _package_version()
