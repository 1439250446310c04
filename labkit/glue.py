"""Numbers, equations, tables and figures for the book (myst-nb glue).

This is the only labkit module that knows about notebooks. The rest of labkit
returns plain numbers and python-control transfer functions; the chapters pass
them through here:

- numbers are glued as Python ``float`` (a NumPy 2 scalar would print as
  ``np.float64(...)`` and break ``{glue:text}`` format specs);
- equations are glued as :class:`IPython.display.Math` (``{glue:math}`` needs
  ``text/latex``); python-control transfer functions carry no LaTeX, so
  :func:`tf_latex` writes it;
- tables are glued as Markdown (``{glue:md}`` with ``:format: gfm``);
- figures are glued and then closed, so they are not shown twice.

The formatting functions (:func:`fmt`, :func:`poly_latex`, :func:`tf_latex`, ...)
are plain Python and can be used outside a notebook.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

__all__ = [
    "as_float",
    "fmt",
    "fmt_signed",
    "poly_latex",
    "factors_latex",
    "tf_coeffs",
    "tf_latex",
    "markdown_table",
    "STEP_TABLE_HEADER",
    "step_table_rows",
    "number",
    "text",
    "math_eq",
    "tf_eq",
    "table",
    "markdown",
    "step_table",
    "figure",
]

#: Below this magnitude (and above 1e5) numbers are written as a × 10^n.
_SCI_BELOW = 1e-5
_SCI_ABOVE = 1e6


# ---------------------------------------------------------------------------
# formatting (no IPython needed)
# ---------------------------------------------------------------------------
def as_float(x) -> float:
    """A plain Python float from a NumPy scalar, 0-d array or number.

    Parameters
    ----------
    x : number, NumPy scalar or 0-d array

    Returns
    -------
    float

    Raises
    ------
    TypeError
        For arrays with more than one element, complex numbers with an imaginary part, or non-numbers.
    """
    arr = np.asarray(x)
    if arr.size != 1:
        raise TypeError(f"expected one number, got an array of shape {arr.shape}")
    value = arr.reshape(()).item()
    if isinstance(value, complex):
        if value.imag != 0.0:
            raise TypeError(f"expected a real number, got {value!r}")
        value = value.real
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"expected a number, got {x!r}")
    return float(value)


def fmt(x, digits: int = 5, latex: bool = True, trim: bool = False) -> str:
    """Write a number with ``digits`` significant figures, trailing zeros kept.

    ``fmt(0.3641, 5) == "0.36410"``, ``fmt(11666.67, 5) == "11667"``,
    ``fmt(3.728e-5, 4) == "0.00003728"``. Very small or large numbers are written
    as ``a \\times 10^{n}`` (``latex=True``) or ``a×10^n``.

    Parameters
    ----------
    x : number
    digits : int
        Significant figures (≥ 1).
    latex : bool
        Scientific notation in LaTeX (True) or plain text (False).
    trim : bool
        Drop trailing zeros after the decimal point (``1.0000`` becomes ``1``).

    Returns
    -------
    str
    """
    out = _fmt(x, digits, latex)
    if trim:
        head, sep, tail = out.partition(" ")
        if "." in head:
            head = head.rstrip("0").rstrip(".")
        out = head + sep + tail
    return out


def _fmt(x, digits: int, latex: bool) -> str:
    if digits < 1:
        raise ValueError("digits must be at least 1")
    value = as_float(x)
    if not math.isfinite(value):
        return str(value)
    if value == 0.0:
        return "0" if digits == 1 else "0." + "0" * (digits - 1)
    mag = abs(value)
    # rounding may carry into the next power of ten (9.99996 -> 10.000)
    rounded = float(f"{mag:.{digits - 1}e}")
    exponent = math.floor(math.log10(rounded))
    sign = "-" if value < 0 else ""
    if rounded < _SCI_BELOW or rounded >= _SCI_ABOVE:
        mantissa = f"{rounded / 10.0**exponent:.{digits - 1}f}"
        if latex:
            return f"{sign}{mantissa} \\times 10^{{{exponent}}}"
        return f"{sign}{mantissa}×10^{exponent}"
    decimals = max(digits - 1 - exponent, 0)
    return f"{sign}{rounded:.{decimals}f}"


def fmt_signed(x, digits: int = 5, trim: bool = True) -> str:
    """``fmt`` with an explicit sign and spaces, for terms of a sum: ``"+ 0.5"``, ``"- 0.25"``."""
    value = as_float(x)
    body = fmt(abs(value), digits, trim=trim)
    return f"- {body}" if value < 0 else f"+ {body}"


def _trim(coeffs: Sequence[float], tol: float = 0.0) -> np.ndarray:
    c = np.atleast_1d(np.asarray(coeffs, dtype=float))
    nz = np.flatnonzero(np.abs(c) > tol)
    return c[nz[0]:] if nz.size else np.zeros(1)


def poly_latex(coeffs: Sequence[float], var: str = "z", digits: int = 5) -> str:
    """LaTeX of a polynomial from its coefficients, highest power first.

    ``poly_latex([0.3641, -0.34429, 0]) == "0.3641 z^{2} - 0.34429 z"``.
    Zero terms are left out; a coefficient 1 (to ``digits`` figures) is not written;
    trailing zeros are dropped.

    Parameters
    ----------
    coeffs : sequence of float
        Highest power first (NumPy / python-control order).
    var : str
        The variable (``"z"`` or ``"s"``).
    digits : int
        Significant figures of the coefficients.

    Returns
    -------
    str
    """
    c = _trim(coeffs)
    n = len(c) - 1
    terms: list[str] = []
    for i, a in enumerate(c):
        power = n - i
        if a == 0.0:
            continue
        mag = fmt(abs(a), digits, trim=True)
        unit = mag == "1"
        if power == 0:
            body = mag
        else:
            pw = var if power == 1 else f"{var}^{{{power}}}"
            body = pw if unit else f"{mag} {pw}"
        if not terms:
            terms.append(f"-{body}" if a < 0 else body)
        else:
            terms.append(f"- {body}" if a < 0 else f"+ {body}")
    return " ".join(terms) if terms else "0"


def factors_latex(roots: Iterable[complex], var: str = "z", digits: int = 5, tol: float = 1e-9) -> str:
    """LaTeX of the product of ``(var - r)`` over the roots, e.g. ``"(z - 1)(z + 0.08781)"``.

    A root at zero gives a bare ``z``; a complex pair gives one quadratic factor.
    Repeated factors are written with a power: ``"(z - 0.5)^{2}"``.

    Parameters
    ----------
    roots : iterable of complex
    var : str
    digits : int
    tol : float
        Imaginary parts below this are taken as zero.

    Returns
    -------
    str
        Empty string for no roots.
    """
    rs = [complex(r) for r in roots]
    reals = sorted((r.real for r in rs if abs(r.imag) <= tol), reverse=True)
    cplx = [r for r in rs if r.imag > tol]
    parts: list[str] = []
    # bare z first, as in z(z - a)
    n_zero = sum(1 for r in reals if abs(r) <= tol)
    if n_zero:
        parts.append(var if n_zero == 1 else f"{var}^{{{n_zero}}}")
    pieces: list[str] = []
    for r in reals:
        if abs(r) <= tol:
            continue
        pieces.append(f"({var} {fmt_signed(-r, digits)})")
    for r in sorted(cplx, key=lambda c: (-c.real, c.imag)):
        b = -2.0 * r.real
        c = abs(r) ** 2
        quad = poly_latex([1.0, b, c], var, digits)
        pieces.append(f"({quad})")
    # collapse repeats
    i = 0
    while i < len(pieces):
        j = i
        while j + 1 < len(pieces) and pieces[j + 1] == pieces[i]:
            j += 1
        count = j - i + 1
        parts.append(pieces[i] if count == 1 else f"{pieces[i]}^{{{count}}}")
        i = j + 1
    return "".join(parts)


def tf_coeffs(tf) -> tuple[np.ndarray, np.ndarray, float | None]:
    """Numerator, denominator (highest power first) and sample time of a SISO transfer function.

    Parameters
    ----------
    tf : control.TransferFunction
        A single-input single-output transfer function.

    Returns
    -------
    num, den : ndarray
    dt : float or None
        None (or 0) for a continuous-time system.
    """
    if getattr(tf, "ninputs", 1) != 1 or getattr(tf, "noutputs", 1) != 1:
        raise ValueError("tf_coeffs needs a SISO transfer function")
    num = np.asarray(tf.num_array[0, 0], dtype=float) if hasattr(tf, "num_array") else np.asarray(tf.num[0][0], dtype=float)
    den = np.asarray(tf.den_array[0, 0], dtype=float) if hasattr(tf, "den_array") else np.asarray(tf.den[0][0], dtype=float)
    dt = tf.dt
    if dt is True:
        dt = None
    return _trim(num), _trim(den), (None if not dt else float(dt))


def tf_latex(
    tf, form: str = "poly", digits: int = 5, var: str | None = None, lhs: str | None = None, monic: bool = True
) -> str:
    """LaTeX of a python-control transfer function.

    Parameters
    ----------
    tf : control.TransferFunction
        SISO, continuous (variable ``s``) or discrete (``z``).
    form : {"poly", "zpk"}
        ``"poly"``: numerator and denominator polynomials, denominator made monic.
        ``"zpk"``: gain times factored zeros over factored poles, e.g.
        ``0.24570 (z + 0.98153) / (z (z - 0.94559))``.
    digits : int
        Significant figures.
    var : str, optional
        Variable name; default ``s`` or ``z`` from the sample time.
    lhs : str, optional
        Left-hand side, e.g. ``"G_c(z)"``: the result is then ``lhs = ...``.
    monic : bool
        ``"poly"`` form: divide through by the leading denominator coefficient.

    Returns
    -------
    str
        LaTeX without delimiters.
    """
    num, den, dt = tf_coeffs(tf)
    if var is None:
        var = "s" if dt is None else "z"
    if form == "poly":
        lead = den[0] if monic else 1.0
        top = poly_latex(num / lead, var, digits)
        bottom = poly_latex(den / lead, var, digits)
        body = top if bottom == "1" else f"\\frac{{{top}}}{{{bottom}}}"
    elif form == "zpk":
        gain = num[0] / den[0]
        zeros = np.roots(num) if len(num) > 1 else []
        poles = np.roots(den) if len(den) > 1 else []
        top = factors_latex(zeros, var, digits)
        bottom = factors_latex(poles, var, digits)
        g = fmt(gain, digits, trim=True)
        if top:
            top = top if g == "1" else f"{g}\\,{top}"
        else:
            top = g
        body = top if not bottom else f"\\frac{{{top}}}{{{bottom}}}"
    else:
        raise ValueError(f"form must be 'poly' or 'zpk', got {form!r}")
    return f"{lhs} = {body}" if lhs else body


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[object]], digits: int = 5) -> str:
    """A GitHub-style Markdown table; numbers are written with :func:`fmt`.

    Parameters
    ----------
    header : sequence of str
    rows : iterable of sequences
        Cells: str (as is), None (an en dash) or numbers.
    digits : int
        Significant figures of the numbers.

    Returns
    -------
    str
    """
    def cell(v: object) -> str:
        if v is None:
            return "–"
        if isinstance(v, str):
            return v.replace("|", "\\|")
        return fmt(v, digits, latex=False)

    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(["---"] * len(header)) + "|"]
    for row in rows:
        row = list(row)
        if len(row) != len(header):
            raise ValueError(f"row {row!r} has {len(row)} cells, the header {len(header)}")
        lines.append("| " + " | ".join(cell(v) for v in row) + " |")
    return "\n".join(lines)


#: Header of the step-measures table of :func:`step_table_rows`.
STEP_TABLE_HEADER = (
    "step (counts)", "signal", "rise time (ms)", "settling time (ms)", "overshoot (%)", "final error (counts)",
)


def step_table_rows(segments: Mapping[str, Sequence], n_steps: int | None = None) -> list[list[str]]:
    """Rows of a step-measures table: for each step, one row per signal, in the mapping's order.

    Parameters
    ----------
    segments : mapping of str to sequences of labkit.metrics.StepMetrics
        Signal name → its measures per step (:func:`labkit.metrics.segment_metrics`).
    n_steps : int, optional
        Only the first ``n_steps`` steps (default: all the signals have).

    Returns
    -------
    list of list of str
        Cells under :data:`STEP_TABLE_HEADER`: times in ms to 3 significant figures
        (an en dash where the window does not reach the measure), overshoot to 0.1 %,
        final error in whole counts.
    """
    n = min(len(ms) for ms in segments.values())
    n = n if n_steps is None else min(n, n_steps)

    def ms(x: float | None) -> str:
        return "–" if x is None else fmt(1e3 * x, 3, latex=False)

    rows = []
    for i in range(n):
        for name, measures in segments.items():
            m = measures[i]
            rows.append([
                f"{m.setpoint_from_counts:.0f} → {m.setpoint_to_counts:.0f}", name, ms(m.rise_time_s),
                ms(m.settling_time_s), f"{abs(m.overshoot_pct):.1f}",
                str(int(round(m.steady_state_error_counts))),
            ])
    return rows


# ---------------------------------------------------------------------------
# gluing (needs IPython / myst-nb; imported lazily)
# ---------------------------------------------------------------------------
#: The mime-type prefix myst-nb reads glued (not displayed) outputs under.
GLUE_PREFIX = "application/papermill.record/"


def _display(bundle: dict, metadata: dict) -> None:
    from IPython.display import display

    display(bundle, raw=True, metadata=metadata)


def _glue(name: str, value) -> None:
    """Store ``value``'s display data under ``name`` for myst-nb, without showing it.

    This is what ``myst_nb.glue(name, value, display=False)`` does, written out so
    that a chapter does not pay for importing myst-nb's notebook tooling
    (nbformat, jsonschema: about a second per kernel).
    """
    from IPython.core.formatters import format_display_data

    bundle, metadata = format_display_data(value)
    metadata = dict(metadata)
    metadata["scrapbook"] = {"name": name, "mime_prefix": GLUE_PREFIX}
    _display({GLUE_PREFIX + k: v for k, v in bundle.items()}, metadata)


def number(name: str, x) -> None:
    """Glue a number as a Python float (use ``{glue:text}`name:.4f``` in the text).

    Returns nothing, so that a cell ending in a glue call shows no output.
    """
    _glue(name, as_float(x))


def text(name: str, s: str) -> None:
    """Glue a string (shown as is by ``{glue:text}`` / ``{glue}``)."""
    _glue(name, str(s))


def math_eq(name: str, tex: str) -> None:
    """Glue an equation (LaTeX without delimiters) as :class:`IPython.display.Math` for ``{glue:math}``."""
    from IPython.display import Math

    _glue(name, Math(tex))


def tf_eq(name: str, tf, lhs: str, form: str = "poly", digits: int = 5) -> None:
    """Glue ``lhs = <transfer function>`` as an equation (see :func:`tf_latex`)."""
    math_eq(name, tf_latex(tf, form=form, digits=digits, lhs=lhs))


def table(name: str, header: Sequence[str], rows: Iterable[Sequence[object]], digits: int = 5) -> None:
    """Glue a Markdown table (:class:`IPython.display.Markdown`) for ``{glue:md}`` with ``:format: gfm``."""
    from IPython.display import Markdown

    _glue(name, Markdown(markdown_table(header, rows, digits)))


def markdown(name: str, md: str) -> None:
    """Glue Markdown text (:class:`IPython.display.Markdown`) for ``{glue:md}``, e.g. a code block."""
    from IPython.display import Markdown

    _glue(name, Markdown(md))


def step_table(name: str, segments: Mapping[str, Sequence], n_steps: int | None = None) -> None:
    """Glue the step-measures table of :func:`step_table_rows` (Markdown, for ``{glue:md}``)."""
    table(name, STEP_TABLE_HEADER, step_table_rows(segments, n_steps))


def figure(name: str, fig, dpi: float | None = None) -> None:
    """Glue a matplotlib figure as a PNG for ``{glue:figure}``, then close it.

    The PNG is rendered here once, at the figure's own size (no "tight" bounding
    box, which would lay the figure out twice), so it is also not shown a second
    time by the notebook's inline backend.

    Parameters
    ----------
    name : str
        Glue key.
    fig : matplotlib.figure.Figure
    dpi : float, optional
        Resolution; default the figure's.
    """
    import io

    import matplotlib.pyplot as plt
    from IPython.display import Image

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi or fig.dpi, metadata={"Software": None})
    plt.close(fig)
    _glue(name, Image(data=buf.getvalue(), format="png"))
