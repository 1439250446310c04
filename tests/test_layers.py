"""The package's layers, read from its imports: each module imports only the layers below it.

Every module of labkit is parsed with ``ast`` (not imported), and every import in it counts:
at module level, inside functions, and under ``TYPE_CHECKING``. ``from labkit import units``
is an import of ``labkit.units``; ``from labkit import Lab`` one of the package ``labkit``.
The package ``__init__`` that Python runs on the way to a submodule is not counted as an
import of the importer: ``labkit``'s own imports ``labkit.lab`` only when ``labkit.Lab`` is
first asked for, and ``labkit.display`` and ``labkit.rig`` are lazy (:mod:`labkit._lazy`).
"""

from __future__ import annotations

import ast
import graphlib
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "labkit"


@dataclass(frozen=True)
class Layer:
    """A layer: its modules (names under ``labkit.``; ``x.*`` is every module below ``x``) and the layers it uses."""

    name: str
    modules: str
    uses: str


#: The layers, bottom first. A module imports modules of its own layer and of the layers it uses, nothing else.
LAYERS = (
    # the rules every layer shares: units, the one error class, lazy packages, the lab file's keys
    Layer("bottom", "units errors _lazy keys course", uses=""),
    # the design chain and the virtual rig: numbers in, numbers and dataclasses out
    Layer("domain", "io fit plant design locus law sim metrics identify verdict ran_design config saturation compare "
                    "printed numba_cache rig rig.*", uses="bottom"),
    # the Lab facade: one pipeline from a lab file through the chain
    Layer("lab", "lab lab.*", uses="bottom domain"),
    # what is computed from a Lab: the audit of the published report, the explorer, the checklist, the what-ifs
    Layer("on the lab", "labkit published explore checklist rival run_slips alone", uses="bottom domain lab"),
    # formatting: takes numbers and dataclasses, imports nothing that computes them
    Layer("display", "display display.*", uses="bottom"),
    # figures: drawn from the chain's results, their numbers written as the display writes them
    Layer("plots", "plots plots.*", uses="bottom domain display"),
    # the tools around the book: the command line, the hand-in, the build's checks, chapter 10's explorer page
    # (tools.explorer), the class check
    Layer("tooling", "cli tools tools.* classcheck rig.__main__",
          uses="bottom domain lab on-the-lab display plots"),
)
BY_NAME = {layer.name.replace(" ", "-"): layer for layer in LAYERS}


def module_files() -> dict[str, Path]:
    """Every module of labkit (``labkit.display.numbers``; a package by its own name) and its file."""
    out = {}
    for f in sorted(PACKAGE.rglob("*.py")):
        parts = f.relative_to(ROOT).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return out


MODULES = module_files()


def layer_of(module: str) -> Layer | None:
    """The layer a module belongs to: a module named in a layer, else the nearest ``x.*`` above it."""
    name = module.removeprefix("labkit").removeprefix(".") or "labkit"
    for layer in LAYERS:
        if name in layer.modules.split():
            return layer
    below = [(len(p), layer) for layer in LAYERS for p in layer.modules.split()
             if p.endswith(".*") and name.startswith(p[:-1])]
    return max(below, key=lambda x: x[0])[1] if below else None


@cache
def imports(module: str) -> frozenset[str]:
    """The labkit modules ``module`` imports, anywhere in its file."""
    f = MODULES[module]
    package = module if f.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"), filename=str(f))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "labkit"}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the importer's package
                up = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join([*up, *([node.module] if node.module else [])])
            if base.split(".")[0] != "labkit":
                continue
            found |= {f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names}
    return frozenset(found - {module})


def test_every_module_is_in_one_layer():
    unplaced = [m for m in MODULES if layer_of(m) is None]
    assert not unplaced, f"modules in no layer (add them to LAYERS in {Path(__file__).name}): {unplaced}"
    named = [p for layer in LAYERS for p in layer.modules.split()]
    assert len(named) == len(set(named)), "a module named in two layers"
    gone = [p for p in named if not p.endswith(".*") and ("labkit." + p if p != "labkit" else p) not in MODULES]
    assert not gone, f"LAYERS names modules that are not there: {gone}"
    for layer in LAYERS:
        assert set(layer.uses.split()) <= set(BY_NAME), layer.name


@pytest.mark.parametrize("module", sorted(MODULES))
def test_a_module_imports_only_its_layer_and_the_layers_it_uses(module):
    layer = layer_of(module)
    allowed = {layer.name, *(BY_NAME[u].name for u in layer.uses.split())}
    wrong = {m: layer_of(m).name for m in imports(module) if m in MODULES and layer_of(m).name not in allowed}
    assert not wrong, f"{module} ({layer.name}) imports {wrong}; it may use {sorted(allowed)}"


def test_every_import_names_a_module_of_labkit():
    """An import the table cannot place (a module moved or removed, a typo) fails here, not silently."""
    unknown = {m: sorted(i for i in imports(m) if i not in MODULES) for m in MODULES}
    assert not {m: i for m, i in unknown.items() if i}


def test_the_domain_is_a_chain_without_cycles():
    domain = {m for m in MODULES if layer_of(m).name == "domain"}
    graph = {m: imports(m) & domain for m in domain}
    graphlib.TopologicalSorter(graph).prepare()  # raises CycleError naming the cycle


def test_no_module_of_labkit_imports_the_books_tooling():
    """book/_ext is the build's: the installed package runs without it."""
    tooling = {f.stem for f in (ROOT / "book" / "_ext").glob("*.py")}
    for module, f in MODULES.items():
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else [])
            assert not {n.split(".")[0] for n in names} & tooling, module
            assert "_ext" not in " ".join(names), module



def test_only_the_books_tooling_imports_the_widgets_and_the_browser():
    """The live explorer (ipywidgets) and the hand-in's printing (playwright) are the tooling's (labkit.tools)."""
    for module, f in MODULES.items():
        found = set()
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                found.add(node.module.split(".")[0])
        if found & {"ipywidgets", "playwright"}:
            assert layer_of(module).name == "tooling" and module.startswith("labkit.tools."), module


# ---------------------------------------------------------------- labkit.display's exports
def _display_names_used(source: str) -> set[str]:
    """The names of labkit.display a source uses: ``display.X`` (after ``from labkit import display [as d]`` or
    ``import labkit.display as d``), ``labkit.display.X``, and ``from labkit.display import X``."""
    tree = ast.parse(source)
    aliases, names = set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            aliases |= {a.asname for a in node.names if a.name == "labkit.display" and a.asname}
        elif isinstance(node, ast.ImportFrom) and not node.level:
            if node.module == "labkit":
                aliases |= {a.asname or a.name for a in node.names if a.name == "display"}
            elif node.module == "labkit.display":
                names |= {a.name for a in node.names}
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            v = node.value
            if isinstance(v, ast.Name) and v.id in aliases:
                names.add(node.attr)
            elif isinstance(v, ast.Attribute) and v.attr == "display" and isinstance(v.value, ast.Name) \
                    and v.value.id == "labkit":
                names.add(node.attr)
    return names


def _chapter_code(path: Path) -> str:
    import json

    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    return "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")


def test_display_exports_what_the_chapters_use():
    """Every name of labkit.display is used by a chapter; the rest of labkit imports what else it needs from
    display's modules; and every name used as a labkit.display name is exported."""
    import labkit.display as display

    assert set(display._LAZY_NAMES) == set(display.__all__), "the lazy map and __all__ list other names"
    chapters = {p.name: _chapter_code(p) for p in sorted((ROOT / "book").glob("*.ipynb"))}
    package = {m: f.read_text(encoding="utf-8") for m, f in MODULES.items() if layer_of(m).name != "display"}
    users: dict[str, list[str]] = {}
    for where, source in (chapters | package).items():
        for name in _display_names_used(source):
            users.setdefault(name, []).append(where)
    unused = sorted(n for n in display.__all__ if not set(users.get(n, ())) & set(chapters))
    assert not unused, f"exported by labkit.display but used by no chapter: { {n: users.get(n, []) for n in unused} }"
    missing = sorted(set(users) - set(display.__all__))
    assert not missing, f"used as labkit.display names but not exported: { {n: users[n] for n in missing} }"
    for name in display.__all__:
        assert getattr(display, name) is not None, name
