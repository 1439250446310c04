"""Check a lab, and the book's chapters, before the book is built: ``python -m labkit.tools.preflight``.

``make book`` runs this first, so that a mistake in the lab file stops the build within a few
seconds with one line, instead of as a failure of every chapter. Two checks:

1. **The lab.** The lab the book will be built from (``--config``, else ``$LABKIT_CONFIG``, else the
   shipped lab) is loaded as ``labkit design --config`` loads it (:meth:`labkit.lab.Lab.load`), its
   design is computed and every file it names is read (:func:`labkit.lab.lab_files`). A run that is
   not recorded yet is allowed: the book is written for it.
2. **One lab, one book.** Each chapter listed in the book's ``_toc.yml`` is read as text (its code
   cells parsed, never run) for a ``Lab.load(...)`` that changes the lab: a keyword
   (``Lab.load(tau=0.03)``) or another lab file (``Lab.load("x.toml")``). The built book shows the lab
   file's lab; a change belongs in the lab file, and a what-if in a chapter is written as one
   (``lab.with_values(...)``, and the text says so).

A mistake prints one line on stderr (the lab file and the key or file and what was expected, or the
chapter, the value and where such a change belongs) and exits with status 2. Warnings about the lab
(:class:`labkit.errors.LabkitWarning`, and any other warning raised while it is checked) are printed
one line each on stderr and are not fatal. Nothing is printed when all is well (exit status 0).

``--make`` prints the mistake's line on stdout instead, and without a final full stop, for the
Makefile, which shows it with ``$(error ...)`` so that it is the last line of ``make``'s output.
"""

from __future__ import annotations

import argparse
import ast
import json
import re
import sys
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from labkit.errors import LabkitError, LabkitWarning
from labkit.keys import SECTIONS, key_text

EXIT_MISTAKE = 2

#: A page of ``_toc.yml`` (``root: book/00_intro``, ``- file: book/01_curve_fit``).
_TOC_ENTRY = re.compile(r"^\s*(?:-\s*)?(?:root|file):\s*(\S+)\s*$", re.M)
#: IPython's line magics and shell escapes, which are not Python (``%matplotlib inline``, ``!ls``).
_MAGIC = re.compile(r"^(\s*)[%!].*$", re.M)


@dataclass(frozen=True)
class ChapterChange:
    """A ``Lab.load(...)`` in a chapter's code that changes the lab the book shows.

    Attributes
    ----------
    chapter : Path
        The chapter's file, as ``_toc.yml`` names it (relative to the book's folder).
    cell : int
        The code cell's number, from 1, among all the chapter's cells.
    call : str
        The call as written (``Lab.load(tau=0.03)``).
    values : tuple of str
        What it changes: the keywords' names (``tau``; ``**name`` for keywords passed as a
        mapping), or ``("path",)`` for another lab file.
    """

    chapter: Path
    cell: int
    call: str
    values: tuple[str, ...]
    keywords: str = ""

    def message(self, lab_file: Path | str) -> str:
        """One line: the chapter, the value, and where such a change belongs."""
        where = f"{self.chapter}: cell {self.cell}: {self.call}"
        if self.values == ("path",):
            return (f"{where} loads another lab file, but the book shows one lab, the one it is built from"
                    f" ({lab_file}): write Lab.load() and point LABKIT_CONFIG at that lab file instead")
        return (f"{where} changes {', '.join(self.values)}, but the book shows one lab, its lab file's:"
                f" change the value in the lab file ({lab_file}), or write a what-if in the chapter as"
                f" lab.with_values({self.keywords}) and say in its text that it is one")


def _is_lab_load(func: ast.expr) -> bool:
    """True for ``Lab.load`` (also ``labkit.Lab.load``, ``labkit.lab.Lab.load``)."""
    if not (isinstance(func, ast.Attribute) and func.attr == "load"):
        return False
    owner = func.value
    return (isinstance(owner, ast.Name) and owner.id == "Lab") or (
        isinstance(owner, ast.Attribute) and owner.attr == "Lab")


def _code_cells(path: Path) -> Iterator[tuple[int, str]]:
    """(cell number from 1, source) of each code cell of a notebook."""
    nb = json.loads(path.read_text(encoding="utf-8"))
    for number, cell in enumerate(nb.get("cells", []), start=1):
        if cell.get("cell_type") == "code":
            source = cell.get("source", "")
            yield number, "".join(source) if isinstance(source, list) else source


def _parse(source: str) -> ast.Module | None:
    """The cell's syntax tree (magics blanked out); None when it is not Python (the build says so)."""
    try:
        return ast.parse(_MAGIC.sub(r"\1pass", source))
    except SyntaxError:
        return None


def chapter_changes(chapter: Path, name: Path | None = None) -> list[ChapterChange]:
    """The ``Lab.load(...)`` calls of a notebook's code cells that change the lab.

    Parameters
    ----------
    chapter : Path
        The notebook.
    name : Path, optional
        How to name it in messages (default ``chapter``).

    Returns
    -------
    list of ChapterChange
        In the order of the cells; ``Lab.load()`` with no argument is not a change.
    """
    found = []
    for number, source in _code_cells(chapter):
        tree = _parse(source)
        calls = [] if tree is None else [node for node in ast.walk(tree) if isinstance(node, ast.Call)
                                         and _is_lab_load(node.func) and _changes_the_lab(node)]
        for node in sorted(calls, key=lambda n: (n.lineno, n.col_offset)):  # ast.walk is breadth-first
            values = tuple(k.arg or f"**{ast.unparse(k.value)}" for k in node.keywords) or ("path",)
            found.append(ChapterChange(name or chapter, number, ast.unparse(node), values,
                                       ", ".join(ast.unparse(k) for k in node.keywords)))
    return found


def _changes_the_lab(call: ast.Call) -> bool:
    """A keyword, or a lab file: ``Lab.load()`` and ``Lab.load(None)`` are the book's own lab."""
    args = [a for a in call.args if not (isinstance(a, ast.Constant) and a.value is None)]
    return bool(args or call.keywords)


def toc_pages(book: Path) -> list[str]:
    """The pages ``_toc.yml`` lists, in reading order, as it names them (read as text: no YAML needed).

    Parameters
    ----------
    book : Path
        The folder of ``_toc.yml``.

    Returns
    -------
    list of str
        Each ``root:`` and ``file:`` entry (``book/03_ragazzini``), whether or not its file exists.
    """
    return _TOC_ENTRY.findall((Path(book) / "_toc.yml").read_text(encoding="utf-8"))


def toc_chapters(book: Path) -> list[Path]:
    """The notebooks ``_toc.yml`` lists, in reading order (relative to the book's folder).

    Parameters
    ----------
    book : Path
        The book's folder, as for :func:`toc_pages`.

    Returns
    -------
    list of Path
        Each page's notebook (``book/03_ragazzini.ipynb``); pages that are not notebooks
        (Markdown pages), or whose file is not there, are left out.
    """
    out = []
    for entry in toc_pages(book):
        path = Path(entry)
        path = path if path.suffix else path.with_suffix(".ipynb")
        if path.suffix == ".ipynb" and (book / path).is_file():
            out.append(path)
    return out


def check_lab(path: str | Path | None = None):
    """Load a lab as the book does, compute its design and read every file it names.

    Parameters
    ----------
    path : path-like, optional
        The lab file (default ``$LABKIT_CONFIG``, else the shipped lab).

    Returns
    -------
    labkit.lab.Lab

    Raises
    ------
    LabkitError
        The lab file or a file it names is wrong (the message names which, and the key).
    """
    from labkit.config import load_lab

    load_lab(path)  # the lab file's own mistakes (they name it and their key), before the design chain is imported
    from labkit.lab import Lab, lab_files

    lab = Lab.load(path)
    try:
        lab.design  # noqa: B018 - computed (the design's step test read and fitted) for its checks
        lab_files(lab)
        lab.warn()  # the lab's inputs checked against each other: a LabkitWarning each (main prints them)
    except LabkitError as exc:  # a named file that is not what its key says names only itself
        raise LabkitError(_in_lab_file(lab, str(exc))) from None
    return lab


def _in_lab_file(lab, message: str) -> str:
    """``message``, led by the lab file and the key of the file it names, when it does not name them."""
    lab_file = lab.config.path
    if str(lab_file) in message:
        return message
    for section in ("design", "part_a", "part_b"):
        config = getattr(lab.config, section, None)
        if config is None:
            continue
        for k in SECTIONS[section]:
            value = getattr(config, k.field)
            if k.kind == "file" and isinstance(value, Path) and str(value) in message:
                return f"{lab_file}: {key_text(section, k.key)}: {message}"
    return f"{lab_file}: {message}"


def check_chapters(book: Path) -> list[ChapterChange]:
    """Every ``Lab.load(...)`` that changes the lab, in the chapters of ``book/_toc.yml``.

    Parameters
    ----------
    book : Path
        The book's folder (where ``_toc.yml`` is).

    Returns
    -------
    list of ChapterChange
        In reading order; empty when the chapters show the lab file's lab.
    """
    return [change for chapter in toc_chapters(book) for change in chapter_changes(book / chapter, chapter)]


def _warning_line(w: warnings.WarningMessage) -> str:
    text = " ".join(str(w.message).split())
    kind = "" if issubclass(w.category, LabkitWarning) else f"{w.category.__name__}: "
    return f"labkit: warning: {kind}{text}"


def main(argv: list[str] | None = None) -> int:
    """Run the checks; return the exit status (0, or 2 for a mistake)."""
    ap = argparse.ArgumentParser(prog="python -m labkit.tools.preflight", description=__doc__.splitlines()[0])
    ap.add_argument("--config", metavar="FILE", help="the lab file (default: $LABKIT_CONFIG, else the shipped lab)")
    ap.add_argument("--book", metavar="DIR", default=".",
                    help="the book's folder, with _toc.yml (default: the current folder; no _toc.yml there:"
                         " the chapters are not checked)")
    ap.add_argument("--make", action="store_true",
                    help="print the mistake on stdout, without its final full stop (for make's $(error))")
    args = ap.parse_args(argv)
    from labkit.config import config_path

    lab_file = config_path(args.config).resolve()
    book = Path(args.book)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("default")  # each warning once; but not the libraries' notices to programmers:
            for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning, ResourceWarning):
                warnings.simplefilter("ignore", category)
            try:
                check_lab(lab_file)
            finally:
                for w in caught:
                    print(_warning_line(w), file=sys.stderr)
        if args.book != "." or (book / "_toc.yml").is_file():
            if not (book / "_toc.yml").is_file():
                raise LabkitError(f"--book {book}: no _toc.yml there")
            changes = check_chapters(book)
            if changes:
                n, where = len(changes) - 1, ", ".join(dict.fromkeys(str(c.chapter) for c in changes[1:]))
                more = f" ({n} more such call{'s' if n > 1 else ''}: {where})" if n else ""
                raise LabkitError(changes[0].message(lab_file) + more)
    except (LabkitError, OSError) as exc:
        message = " ".join(str(exc).split())
        if args.make:
            print(message.rstrip("."))
        else:
            print(f"labkit: error: {message}", file=sys.stderr)
        return EXIT_MISTAKE
    return 0


if __name__ == "__main__":
    sys.exit(main())
