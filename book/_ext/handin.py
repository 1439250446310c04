"""The hand-in report's page (``book/12_report``): its own numbers, its sections still to write, print.

The report is a document of its own inside the book: a student hands it in, and it reads as
"1 Introduction", "Fig. 1", "(1)", not as the book's last chapter ("12.1", "Fig. 12.1"). So
``_toc.yml`` lists it in a part that is not numbered, and this extension numbers it on its
own, the same way in the built page and so in the printed PDF (which is printed from it):

- its sections 1, 2, ... (subsections 4.1, ...), its title left unnumbered;
- its figures, tables and labelled equations 1, 2, ... each (no chapter prefix).

The page is named by the configuration value ``handin_report`` (``_config.yml``).

A section the student has still to write shows, in its place, an admonition with the class
``unwritten`` (what the section should answer). At the end of the build this extension lists
those sections, so the build says what is left; once a student replaces the box with text,
the section prints as written.

It also adds the book's print stylesheet (``book/_ext/static/print.css``, for print media
only: a browser's own "Print" of any page, and ``make pdf``, print the page's content without
the sidebars, buttons, code cells or solutions), and records on the report's page the lab file
the build read (``<meta name="labkit-lab-file">``), so that ``make pdf`` can tell when the book
was built from another lab than the one it is asked to print.
"""

from __future__ import annotations

import html
import re
from pathlib import Path

from docutils import nodes
from sphinx import addnodes
from sphinx.transforms import SphinxTransform
from sphinx.util import logging

logger = logging.getLogger(__name__)

#: The class of the admonition that stands in for a section not written yet.
UNWRITTEN = "unwritten"
#: The print stylesheet's folder (an html_static_path of the build).
STATIC = Path(__file__).resolve().parent / "static"


def _number_sections(toc: nodes.Node, prefix: tuple[int, ...], secnums: dict[str, tuple[int, ...]]) -> None:
    """Number the sections of a page's local table of contents (a bullet list), depth first."""
    n = 0
    for item in toc.children:
        if not isinstance(item, nodes.list_item):
            continue
        n += 1
        number = (*prefix, n)
        for sub in item.children:
            if isinstance(sub, addnodes.compact_paragraph) and sub.children:
                reference = sub[0]
                reference["secnumber"] = list(number)
                secnums[reference["anchorname"]] = number
            elif isinstance(sub, nodes.bullet_list):
                _number_sections(sub, number, secnums)


def _figtype(env, node: nodes.Node) -> str | None:
    """The kind of a numbered node (figure, table, displaymath, code-block), as Sphinx finds it."""
    for domain in env.domains.values():
        figtype = domain.get_enumerable_node_type(node)
        if domain.name == "std" and not domain.get_numfig_title(node):
            continue  # an uncaptioned figure or table is not numbered
        if figtype:
            return figtype
    return None


def number_on_its_own(app, env) -> list[str]:
    """Give the report page its own section, figure, table and equation numbers (env-get-updated)."""
    doc = app.config.handin_report
    if not doc or doc not in env.tocs:
        return []
    secnums: dict[str, tuple[int, ...]] = {}
    toc = env.tocs[doc]
    # the first item is the page's title (left unnumbered); its sub-list holds the sections
    for item in (c for c in toc.children if isinstance(c, nodes.list_item)):
        for sub in item.children:
            if isinstance(sub, nodes.bullet_list):
                _number_sections(sub, (), secnums)
    env.toc_secnumbers[doc] = secnums
    counters: dict[str, int] = {}
    fignumbers: dict[str, dict[str, tuple[int, ...]]] = {}
    for node in env.get_doctree(doc).findall(nodes.Element):
        figtype = _figtype(env, node)
        if figtype and figtype != "section" and node["ids"]:
            counters[figtype] = counters.get(figtype, 0) + 1
            fignumbers.setdefault(figtype, {})[node["ids"][0]] = (counters[figtype],)
    env.toc_fignumbers[doc] = fignumbers
    return [doc]


def unwritten_sections(env, doc: str) -> list[str]:
    """The report's sections that still show the box of what to write, as "number title"."""
    if doc not in env.all_docs:
        return []
    secnums = env.toc_secnumbers.get(doc, {})
    found = []
    for box in env.get_doctree(doc).findall(nodes.admonition):
        if UNWRITTEN not in box["classes"]:
            continue
        section = box.parent
        while section is not None and not isinstance(section, nodes.section):
            section = section.parent
        if section is None:
            found.append("(before the first section)")
            continue
        number = secnums.get("#" + section["ids"][0], ())
        title = section.next_node(nodes.title).astext()
        parent = section.parent
        if len(number) > 1 and isinstance(parent, nodes.section):  # a subsection: "6.2 Part A: Discussion"
            title = f"{parent.next_node(nodes.title).astext()}: {title}"
        found.append(" ".join(filter(None, (".".join(map(str, number)), title))))
    return found


def report_unwritten(app, exception) -> None:
    """At the end of a build, say which of the report's sections are still to write (build-finished)."""
    doc = app.config.handin_report
    if exception is not None or not doc or doc not in app.env.all_docs:
        return
    left = unwritten_sections(app.env, doc)
    source = app.env.doc2path(doc)
    # "note: " lines are shown by book/_ext/build.py, which keeps the rest of Sphinx's output in its log
    if left:
        logger.info(f"note: report {doc}: {len(left)} section(s) still to write: {'; '.join(left)} "
                    f"(replace each 'To write' box in {Path(source).name} with your own text)")
    else:
        logger.info(f"note: report {doc}: every section is written")


#: A displayed equation that carries its own number (``\\tag{3}``, :func:`labkit.display.numbered`).
_TAG = re.compile(r"\\tag\{[^{}]*\}")


class TaggedEquations(SphinxTransform):
    """Pass a displayed equation that carries its own ``\\tag`` to MathJax as it is.

    Sphinx wraps a displayed equation of several lines in ``\\begin{split}``, where MathJax
    allows no ``\\tag``; such an equation is numbered by the chapter itself (in both renderers),
    so it is given to MathJax whole, between ``\\[`` and ``\\]``.
    """

    default_priority = 500

    def apply(self, **kwargs) -> None:
        for node in self.document.findall(nodes.math_block):
            text = node.astext()
            if node.get("nowrap") or not _TAG.search(text):
                continue
            node["nowrap"] = True
            node.children = []
            node += nodes.Text(f"\\[{text}\\]")


def add_print_style(app) -> None:
    """Serve the print stylesheet with the book and load it on every page, for print media (builder-inited)."""
    if app.builder.format == "html":
        app.config.html_static_path.append(str(STATIC))
        app.add_css_file("print.css", media="print")


def lab_file_meta(app, pagename, templatename, context, doctree) -> None:
    """Record on the report's page the lab file this build read (html-page-context)."""
    if pagename != app.config.handin_report:
        return
    from labkit.config import config_path

    lab = html.escape(str(config_path().resolve()), quote=True)
    context["metatags"] = context.get("metatags", "") + f'\n<meta name="labkit-lab-file" content="{lab}" />'


def setup(app):
    """Sphinx entry point."""
    app.add_config_value("handin_report", "", "env", types=[str])
    # after the table-of-contents collector has numbered every page (it listens at the default 500)
    app.connect("env-get-updated", number_on_its_own, priority=900)
    app.connect("build-finished", report_unwritten)
    app.connect("builder-inited", add_print_style)
    app.connect("html-page-context", lab_file_meta)
    app.add_transform(TaggedEquations)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
