"""Long lines of code wrap, on screen and on paper, instead of running off the page.

A lab file's listing holds the student's own paths, which can be of any length, and a command
line carries them: no fixed width holds every lab. ``_static/wrap_code.css`` makes every code
block wrap its long lines (a wrapped line still reads as one, and copying it gives it whole).
"""

from __future__ import annotations

from pathlib import Path

_STATIC = Path(__file__).resolve().with_name("_static")


def _add_static(app) -> None:
    if str(_STATIC) not in app.config.html_static_path:
        app.config.html_static_path.append(str(_STATIC))


def setup(app):
    app.connect("builder-inited", _add_static)
    app.add_css_file("wrap_code.css")
    return {"parallel_read_safe": True, "parallel_write_safe": True}
