"""The chapters' front matter: read by JupyterLab, removed before Sphinx reads the page.

A chapter's first Markdown cell starts with a YAML front matter block::

    ---
    numbering:
      enumerator: "3.%s"
    ---

jupyterlab-myst reads it and numbers the chapter's equations 3.1, 3.2, ... as the built book
does (Sphinx numbers them by the chapter's place in ``_toc.yml``). myst-nb does not know front
matter in a notebook cell and would show it as text, so this extension removes the block from
the source before the page is parsed. It also checks that the enumerator is the chapter's
number in the table of contents, so the two renderers cannot drift apart: a mismatch is a
build warning (and ``-W`` makes it an error). Only the chapters of the numbered parts of
``_toc.yml`` have a number; the root page and the student's report (a part that is not
numbered: ``book/_ext/handin.py`` numbers it on its own, from 1) have none, and no front matter.
"""

from __future__ import annotations

import json
import re

import yaml
from sphinx.util import logging

logger = logging.getLogger(__name__)

_BLOCK = re.compile(r"\A---[ \t]*\n(.*?)\n---[ \t]*(?:\n|\Z)", re.S)


def _chapter_numbers(app) -> dict[str, int]:
    """Docname → chapter number, for the chapters in the numbered parts of the table of contents.

    The chapters are numbered on from one numbered part to the next (``use_multitoc_numbering``);
    a page in a part that is not numbered (the student's report) has no chapter number, and like
    the root page it needs no front matter.
    """
    site_map = getattr(app.config, "external_site_map", None)
    if site_map is None:
        return {}
    numbers: dict[str, int] = {}
    for tree in site_map.root.subtrees:
        if tree.numbered:
            for doc in tree.files():
                numbers[doc] = len(numbers) + 1
    return numbers


def strip_front_matter(app, docname: str, source: list[str]) -> None:
    """Remove the front matter of a notebook's first Markdown cell and check its numbering."""
    if not str(app.env.doc2path(docname)).endswith(".ipynb"):
        return
    nb = json.loads(source[0])
    cell = next((c for c in nb.get("cells", []) if c.get("cell_type") == "markdown"), None)
    if cell is None:
        return
    text = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
    match = _BLOCK.match(text)
    number = _chapter_numbers(app).get(docname)
    if match is None:
        if number is not None:
            logger.warning(f"{docname}: the first cell has no front matter with numbering: "
                           f"enumerator: \"{number}.%s\" (JupyterLab would number its equations 1, 2, ...)")
        return
    meta = yaml.safe_load(match.group(1)) or {}
    enumerator = (meta.get("numbering") or {}).get("enumerator")
    expected = None if number is None else f"{number}.%s"
    if enumerator != expected:
        logger.warning(f"{docname}: front matter numbering enumerator is {enumerator!r}, "
                       f"but the chapter is number {number} in _toc.yml (expected {expected!r})")
    cell["source"] = text[match.end():]
    source[0] = json.dumps(nb)


def setup(app):
    """Sphinx entry point."""
    app.connect("source-read", strip_front_matter)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
