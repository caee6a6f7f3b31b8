"""``.. tdesign-cli::``: the command-line reference, generated from the typer app.

Each command gets a section titled with its command line and its ``--help`` text as
click renders it (plain text, the same as on a terminal), so the reference cannot drift
from the code.
"""

from __future__ import annotations

from typing import Any

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.application import Sphinx
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles
from typer.main import get_command

from tdesign.cli import app


def _context(command: Any, name: str, parent: Any = None) -> Any:
    # typer carries its own copy of click: build the context with the command's own class
    return command.context_class(command, info_name=name, parent=parent, terminal_width=88, max_content_width=88)


def rst_lines() -> list[str]:
    """The reference as reStructuredText lines: the top-level help, then one section a command."""
    group = get_command(app)
    root_ctx = _context(group, "tdesign")
    lines = ["``tdesign``", "-" * 11, "", ".. code-block:: text", ""]
    lines += ["   " + line for line in group.get_help(root_ctx).splitlines()]
    lines.append("")
    for name in group.list_commands(root_ctx):
        command = group.get_command(root_ctx, name)
        if command is None:  # pragma: no cover - listed commands exist
            continue
        title = f"``tdesign {name}``"
        lines += [f".. _cli-{name}:", "", title, "-" * len(title), "", ".. code-block:: text", ""]
        lines += ["   " + line if line else "" for line in command.get_help(_context(command, name, root_ctx)).splitlines()]
        lines.append("")
    return lines


class CliReference(SphinxDirective):
    """Insert the generated command-line reference."""

    has_content = False

    def run(self) -> list[nodes.Node]:
        container = nodes.section()
        container.document = self.state.document
        nested_parse_with_titles(self.state, StringList(rst_lines(), source="tdesign-cli"), container)
        return list(container.children)


def setup(app_: Sphinx) -> dict[str, Any]:
    app_.add_directive("tdesign-cli", CliReference)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
