"""A chapter's table: a code cell's table, numbered and captioned by the Markdown that shows it.

A table of a chapter is a code cell that makes it (and does not show it) and a Markdown cell
that shows it inside a ``table`` directive, by an ``{eval}`` of the name the code gave it::

    steps_a = display.step_table(signals)           <- a code cell: the table, not shown

    ```{table} Part A: each set-point step ...      <- a Markdown cell: the caption, the name,
    :name: tbl-report-a                                and the table as its one line
    {eval}`steps_a`
    ```

jupyterlab-myst numbers that directive ("Table 3:") and resolves ``{numref}`` to it, with the
table that the ``{eval}`` renders in its body; the caption's words stay in the Markdown, where the
chapter's sentences are. For the built book, this extension lets the ``table`` directive's body
be such an ``{eval}``: the expression is evaluated in the chapter's kernel (as the role would be),
its Markdown output rendered, and the one table in it becomes the directive's table, with its
number, caption and name. Any other body is docutils' own ``table`` directive.

Anything else is an error of the directive (so ``-W`` fails the build): an expression that
cannot be evaluated, or whose output is not exactly one table.
"""

from __future__ import annotations

import re

from docutils import nodes
from docutils.parsers.rst.directives.tables import RSTTable

#: A body that is one ``{eval}`` role and nothing else: its expression.
_EVAL = re.compile(r"\{eval\}`([^`]+)`")


class EvalTable(RSTTable):
    """docutils' ``table``, whose body may be the ``{eval}`` of a table the chapter's code made."""

    def run(self) -> list[nodes.Node]:
        found = _EVAL.fullmatch("\n".join(self.content).strip())
        if found is None:
            return super().run()
        from myst_nb.core.variables import RetrievalError, render_variable_outputs
        from myst_nb.ext.eval import retrieve_eval_data

        document = self.state.document
        try:
            data = retrieve_eval_data(document, found.group(1))
        except RetrievalError as exc:
            raise self.error(f"table {found.group(0)}: {exc}") from None
        source, _ = self.state_machine.get_source_and_line(self.lineno)
        shown = render_variable_outputs(data, document, self.lineno, source, inline=False)
        tables = [t for node in shown for t in node.findall(nodes.table)]
        if len(tables) != 1:
            raise self.error(f"table {found.group(0)}: its output holds {len(tables)} tables, not one")
        table_node = tables[0]
        if table_node.parent is not None:
            table_node.parent.remove(table_node)
        title, messages = self.make_title()
        table_node["classes"] += self.options.get("class", [])
        if "align" in self.options:
            table_node["align"] = self.options["align"]
        self.add_name(table_node)
        if title:
            table_node.insert(0, title)
        return [table_node, *messages]


def setup(app):
    """Sphinx entry point."""
    app.add_directive("table", EvalTable, override=True)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
