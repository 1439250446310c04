"""How the workbook shows its values: numbers, equations, tables and figures.

Every chapter is read in two places, the built book (myst-nb) and JupyterLab (with
jupyterlab-myst), and both must show the same thing. The objects made here show themselves
the same way in both:

- a :class:`Number` is plain text (``{eval}`v.K``` in a sentence gives ``111.40``), with one
  format per kind of quantity across the book (:data:`FORMATS`): significant figures or the
  decimals a student types into the rig, powers of ten for small magnitudes, never a
  negative zero;
- an :class:`Equation` is LaTeX (the output of a code cell, or ``{eval}`` inline);
- a :class:`Table` is a Markdown table;
- a :class:`Figure` is a PNG, rendered once;
- a :class:`Text` is a sentence, shown without quotes.

Nothing else in labkit knows how a value is shown in a notebook: the rest of the package
returns plain numbers, dataclasses and python-control transfer functions, and the chapters
pass them through here. The LaTeX of the design's equations is written here too
(:func:`equations`), so that no notebook builds LaTeX from strings.
"""

from __future__ import annotations

import io
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import Any

import numpy as np

__all__ = [
    "FORMATS",
    "Equation",
    "Figure",
    "Format",
    "Number",
    "Table",
    "Text",
    "Values",
    "equations",
    "figure",
    "law_table",
    "number",
    "poly_latex",
    "factors_latex",
    "step_table",
    "table",
    "tf_latex",
    "together",
    "transfer_function",
    "values",
]

_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


# ----------------------------------------------------------------------------- numbers


@dataclass(frozen=True)
class Format:
    """How one kind of quantity is written.

    Attributes
    ----------
    sig : int or None
        Significant figures (trailing zeros kept: ``0.36410``). Digits left of the decimal
        point are never rounded away (``277``, not ``280``, with ``sig=2``).
    decimals : int or None
        Fixed decimals instead (``sig`` None): what a student types into the rig.
    unit : str
        Unit written after the number in text (``"ms"``), empty for none.
    scale : float
        The value shown is ``value * scale`` (1000 shows seconds as ms).
    small : float
        Magnitudes below this (and not zero) are written as ``a × 10ⁿ`` with ``small_sig``
        significant figures.
    small_sig : int
        Significant figures of the powers-of-ten form.
    trim : bool
        Drop trailing zeros after the decimal point (``8 ms``, ``38.4``), for the lab's inputs.
    sign : bool
        Write ``+`` before positive numbers (for changes).
    """

    sig: int | None = 5
    decimals: int | None = None
    unit: str = ""
    scale: float = 1.0
    small: float = 1e-3
    small_sig: int = 4
    trim: bool = False
    sign: bool = False

    def __post_init__(self) -> None:
        if (self.sig is None) == (self.decimals is None):
            raise ValueError("a Format has either sig or decimals")
        if (self.sig is not None and self.sig < 1) or (self.decimals is not None and self.decimals < 0):
            raise ValueError("sig must be at least 1 and decimals at least 0")


def _as_float(x: Any) -> float:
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


def _parts(x: float, f: Format) -> tuple[str, str, int | None]:
    """(sign, mantissa digits, power of ten or None) of ``x`` written in format ``f``."""
    value = x * f.scale
    if not math.isfinite(value):
        return ("-" if value < 0 else ""), ("∞" if math.isinf(value) else "nan"), None
    mag = abs(value)
    if mag != 0.0 and mag < f.small:
        rounded = float(f"{mag:.{f.small_sig - 1}e}")
        exponent = math.floor(math.log10(rounded))
        mantissa = f"{rounded / 10.0**exponent:.{f.small_sig - 1}f}"
        if mantissa.startswith("10"):  # 9.9996 rounds to 10.000
            exponent += 1
            mantissa = f"{rounded / 10.0**exponent:.{f.small_sig - 1}f}"
        sign = "-" if value < 0 else ("+" if f.sign else "")
        return sign, mantissa, exponent
    if f.decimals is not None:
        decimals = f.decimals
    else:
        exponent = math.floor(math.log10(mag)) if mag > 0 else 0
        decimals = max(f.sig - 1 - exponent, 0)
        # rounding may carry into the next decade (9.99996 -> 10.000): one decimal fewer
        if mag > 0 and decimals > 0 and float(f"{mag:.{decimals}f}") >= 10.0 ** (exponent + 1):
            decimals -= 1
    digits = f"{mag:.{decimals}f}"
    if f.trim and "." in digits:
        digits = digits.rstrip("0").rstrip(".")
    zero = float(digits) == 0.0
    sign = "" if zero else ("-" if value < 0 else ("+" if f.sign else ""))
    return sign, digits, None


def format_text(x: Any, f: Format = Format(), unit: bool = True) -> str:
    """``x`` written in format ``f`` as plain text (``3.727 × 10⁻⁵``, ``41 ms``).

    Parameters
    ----------
    x : number
    f : Format
    unit : bool
        Append the format's unit.

    Returns
    -------
    str
    """
    sign, digits, exponent = _parts(_as_float(x), f)
    body = digits if exponent is None else f"{digits} × 10{str(exponent).translate(_SUPERSCRIPT)}"
    text = sign + body
    return f"{text} {f.unit}" if unit and f.unit else text


def format_latex(x: Any, f: Format = Format()) -> str:
    """``x`` written in format ``f`` as LaTeX, without unit (``3.727 \\times 10^{-5}``).

    Parameters
    ----------
    x : number
    f : Format

    Returns
    -------
    str
    """
    sign, digits, exponent = _parts(_as_float(x), f)
    body = digits if exponent is None else f"{digits} \\times 10^{{{exponent}}}"
    return sign + body


@dataclass(frozen=True)
class Number:
    """A number that knows how it is written.

    ``str(n)`` and the notebook's plain-text output (what ``{eval}`` shows) are the text
    with the unit; :attr:`bare` is the text without it (a table cell); :attr:`latex` is
    the LaTeX for an equation.

    Attributes
    ----------
    value : float
        The value, in SI units (seconds, not ms: the format scales it).
    format : Format
        How it is written.
    """

    value: float
    format: Format = Format()

    def __post_init__(self) -> None:
        object.__setattr__(self, "value", _as_float(self.value))

    def __str__(self) -> str:
        return format_text(self.value, self.format)

    def __repr__(self) -> str:  # the text/plain that {eval} and a cell's output show
        return str(self)

    def __float__(self) -> float:
        return self.value

    @property
    def bare(self) -> str:
        """The text without the unit."""
        return format_text(self.value, self.format, unit=False)

    @property
    def latex(self) -> str:
        """The LaTeX of the number (without unit)."""
        return format_latex(self.value, self.format)

    @property
    def magnitude(self) -> Number:
        """The same number without its sign (``|x|``, for "at most" and "within")."""
        return Number(abs(self.value), replace(self.format, sign=False))


def number(x: Any, kind: str | None = None, **fmt: Any) -> Number:
    """A :class:`Number` in the book's format for ``kind`` (a key of :data:`FORMATS`), or ``fmt``.

    Parameters
    ----------
    x : number
    kind : str, optional
        The kind of quantity (``"zp"``, ``"K"``, ``"percent"``, ...); its format is used,
        updated with ``fmt``.
    **fmt
        Fields of :class:`Format` (``sig=3, unit="ms", scale=1e3``).

    Returns
    -------
    Number
    """
    base = FORMATS[kind] if kind is not None else Format()
    return Number(x, replace(base, **fmt) if fmt else base)


_POLE = Format(sig=None, decimals=5)  # poles, zeros and the coefficients typed into the rig
_MS = Format(sig=4, unit="ms", scale=1e3, trim=True)

#: One format per kind of quantity, used across the whole book.
FORMATS: Mapping[str, Format] = MappingProxyType({
    # the step fit and the plant
    "A": Format(sig=5, unit="counts/s/V"),
    "A_stderr": Format(sig=2, unit="counts/s/V"),
    "B": Format(sig=4, unit="s"),
    "B_stderr": Format(sig=2, unit="s"),
    "speed": Format(sig=4, unit="counts/s"),
    "Kv": Format(sig=5, unit="rad/s/V"),
    "g": Format(sig=5),
    "gpz": Format(sig=5),
    "a": _POLE,
    "z1": _POLE,
    # the lab's inputs
    "T": _MS,
    "tau": _MS,
    "time_ms": Format(sig=3, unit="ms", scale=1e3),
    "gear": Format(sig=4, trim=True),
    "arm": Format(sig=3, unit="mm", trim=True),
    # the speed loop
    "zp": _POLE,
    "b0": _POLE,
    "a1": _POLE,
    "a2": _POLE,
    "c0": _POLE,
    "c1": _POLE,
    # the position loop
    "k": Format(sig=4, small=1e-2),
    "K": Format(sig=5),
    "zb": _POLE,
    "cl_tau": Format(sig=3, unit="ms", scale=1e3),
    # everything else
    "percent": Format(sig=2, unit="%", small=1e-9),
    "change": Format(sig=2, unit="%", sign=True, small=1e-9),
    "counts": Format(sig=2, unit="counts"),
    "pwm": Format(sig=None, decimals=0, unit="PWM units"),
    "volts": Format(sig=3, unit="V"),
    "ratio": Format(sig=2),
    "tiny": Format(sig=1, small=1e-2, small_sig=1),
})


@dataclass(frozen=True)
class Values:
    """The design's numbers, each as a :class:`Number` in its book format (``v.K``, ``v.zp``).

    Attributes
    ----------
    A, B : Number
        The plant's speed gain (counts/s/V) and time constant (s).
    Kv : Number
        A·2π/8192, rad/s/V.
    T, tau : Number
        Sample time and the speed loop's time constant (shown in ms).
    gear : Number
        Gear ratio.
    a, z1, g, gpz : Number
        Plant pole e^(−T/B), the hold's zero at −z1, the gain of Gv(z) and of Gp(z).
    zp, b0 : Number
        Desired pole and gain of F(z).
    a1, a2, c0, c1 : Number
        The difference equation's coefficients (c0, c1 in V per rad/s).
    k : Number
        Forward-path gain per unit K of the position loop.
    K, two_K : Number
        The position gain typed into the rig, and what the rig multiplies the error by.
    zb : Number
        The breakaway point.
    cl_tau : Number
        The dominant closed-loop pole read as a time constant (shown in ms).
    """

    A: Number
    B: Number
    Kv: Number
    T: Number
    tau: Number
    gear: Number
    a: Number
    z1: Number
    g: Number
    gpz: Number
    zp: Number
    b0: Number
    a1: Number
    a2: Number
    c0: Number
    c1: Number
    k: Number
    K: Number
    two_K: Number
    zb: Number
    cl_tau: Number


def _design(lab_or_design: Any) -> Any:
    return getattr(lab_or_design, "design", lab_or_design)


def values(lab: Any) -> Values:
    """Every number of a lab's design, in the book's format.

    Parameters
    ----------
    lab : labkit.lab.Lab or labkit.design.Design

    Returns
    -------
    Values
    """
    design = _design(lab)
    p, i, o = design.plant, design.inner, design.outer
    raw = {
        "A": p.A_counts_per_s_per_V, "B": p.B_s, "Kv": p.Kv_rad_per_s_per_V, "T": p.T_s, "tau": i.tau_s,
        "gear": o.gear_ratio, "a": p.a, "z1": p.z1, "g": p.gv, "gpz": p.gv * p.T_s, "zp": i.zp, "b0": i.b0,
        "a1": i.a1, "a2": i.a2, "c0": i.c0, "c1": i.c1, "k": o.k_outer, "K": o.K_break, "two_K": 2.0 * o.K_break,
        "zb": o.z_break, "cl_tau": o.closed_loop_tau_s,
    }
    kinds = {"two_K": "K"}
    return Values(**{name: number(x, kinds.get(name, name)) for name, x in raw.items()})


# ----------------------------------------------------------------------------- equations


@dataclass(frozen=True)
class Equation:
    """An equation, shown as typeset math in both renderers.

    Attributes
    ----------
    latex : str
        The LaTeX, without delimiters.
    """

    latex: str

    def _repr_latex_(self) -> str:
        return f"$\\displaystyle {self.latex}$"

    def __repr__(self) -> str:
        return self.latex


def _coeffs(tf: Any) -> tuple[np.ndarray, np.ndarray, float | None]:
    """Numerator, denominator (highest power first, leading zeros dropped) and dt of a SISO tf."""
    if getattr(tf, "ninputs", 1) != 1 or getattr(tf, "noutputs", 1) != 1:
        raise ValueError("a SISO transfer function is needed")
    num = np.atleast_1d(np.asarray(tf.num_array[0, 0], dtype=float))
    den = np.atleast_1d(np.asarray(tf.den_array[0, 0], dtype=float))

    def trim(c: np.ndarray) -> np.ndarray:
        nz = np.flatnonzero(c != 0.0)
        return c[nz[0]:] if nz.size else np.zeros(1)

    dt = tf.dt
    return trim(num), trim(den), (None if (dt is None or dt is True or dt == 0) else float(dt))


def poly_latex(coeffs: Sequence[float], var: str = "z", f: Format = _POLE) -> str:
    """LaTeX of a polynomial, highest power first: ``0.36410 z^{2} - 0.34429 z``.

    Zero terms are left out and a coefficient that is written as 1 is not written.

    Parameters
    ----------
    coeffs : sequence of float
        Highest power first.
    var : str
        The variable.
    f : Format
        How the coefficients are written.

    Returns
    -------
    str
    """
    c = np.atleast_1d(np.asarray(coeffs, dtype=float))
    n = len(c) - 1
    terms: list[str] = []
    for i, a in enumerate(c):
        power = n - i
        if a == 0.0:
            continue
        mag = format_latex(abs(a), replace(f, sign=False))
        unit = float(mag) == 1.0 if "times" not in mag else False
        pw = "" if power == 0 else (var if power == 1 else f"{var}^{{{power}}}")
        body = mag if power == 0 else (pw if unit else f"{mag}\\,{pw}")
        sign = "-" if a < 0 else "+"
        terms.append((("-" if a < 0 else "") + body) if not terms else f"{sign} {body}")
    return " ".join(terms) if terms else "0"


def factors_latex(roots: Iterable[complex], var: str = "z", f: Format = _POLE, tol: float = 1e-9) -> str:
    """LaTeX of the product of ``(var - r)``: ``z\\,(z - 0.94559)``; a root at 0 gives a bare ``z``.

    Parameters
    ----------
    roots : iterable of complex
    var : str
    f : Format
        How the roots are written.
    tol : float
        Imaginary parts (and roots) smaller than this are zero.

    Returns
    -------
    str
        Empty for no roots.
    """
    rs = [complex(r) for r in roots]
    reals = sorted((r.real for r in rs if abs(r.imag) <= tol), key=lambda r: (abs(r) > tol, -r))
    pieces: list[str] = []
    zeros = sum(1 for r in reals if abs(r) <= tol)
    if zeros:
        pieces.append(var if zeros == 1 else f"{var}^{{{zeros}}}")
    for r in (r for r in reals if abs(r) > tol):
        sign = "+" if r < 0 else "-"
        whole = abs(r - round(r)) <= tol  # the integrator: (z - 1), not (z - 1.00000)
        pieces.append(f"({var} {sign} {abs(round(r)) if whole else format_latex(abs(r), f)})")
    for r in sorted((r for r in rs if r.imag > tol), key=lambda c: (-c.real, c.imag)):
        pieces.append(f"({poly_latex([1.0, -2.0 * r.real, abs(r) ** 2], var, f)})")
    out: list[str] = []
    for piece in pieces:  # repeated factors as powers
        if out and out[-1][0] == piece:
            out[-1] = (piece, out[-1][1] + 1)
        else:
            out.append((piece, 1))
    return "\\,".join(p if n == 1 else f"{p}^{{{n}}}" for p, n in out)


def tf_latex(tf: Any, lhs: str | None = None, form: str = "poly", f: Format = _POLE, gain: Format | None = None) -> str:
    """LaTeX of a python-control transfer function.

    Parameters
    ----------
    tf : control.TransferFunction
        SISO, continuous (variable s) or discrete (z).
    lhs : str, optional
        Left-hand side: the result is then ``lhs = ...``.
    form : {"poly", "zpk"}
        Polynomials over a monic denominator, or gain times factored zeros over factored poles.
    f : Format
        How coefficients, zeros and poles are written.
    gain : Format, optional
        How the gain of the ``"zpk"`` form is written (default 5 significant figures).

    Returns
    -------
    str
    """
    num, den, dt = _coeffs(tf)
    var = "s" if dt is None else "z"
    if form == "poly":
        top = poly_latex(num / den[0], var, f)
        bottom = poly_latex(den / den[0], var, f)
        body = top if bottom == "1" else f"\\frac{{{top}}}{{{bottom}}}"
    elif form == "zpk":
        k = format_latex(num[0] / den[0], gain or Format(sig=5))
        top = factors_latex(np.roots(num) if len(num) > 1 else [], var, f)
        bottom = factors_latex(np.roots(den) if len(den) > 1 else [], var, f)
        top = f"{k}\\,{top}" if top else k
        body = f"\\frac{{{top}}}{{{bottom}}}" if bottom else top
    else:
        raise ValueError(f"form must be 'poly' or 'zpk', got {form!r}")
    return f"{lhs} = {body}" if lhs else body


#: Left-hand sides a chapter can name for :func:`transfer_function` (so it writes no LaTeX).
LEFT_SIDES: Mapping[str, str] = MappingProxyType({
    "Gp(s)": "G_p(s)", "Gp(z)": "G_p(z)", "Gv(z)": "G_v(z)", "F(z)": "F(z)", "Gc(z)": "G_c(z)", "G(z)": "G(z)",
    "closed speed loop": "\\frac{G_c(z)\\,G_v(z)}{1 + G_c(z)\\,G_v(z)}",
})


def transfer_function(tf: Any, lhs: str | None = None, form: str = "poly", gain: str | None = None) -> Equation:
    """A python-control transfer function as an :class:`Equation` (see :func:`tf_latex`).

    Parameters
    ----------
    tf : control.TransferFunction
    lhs : str, optional
        Left-hand side: a key of :data:`LEFT_SIDES` (``"Gc(z)"``, ``"closed speed loop"``).
    form : {"poly", "zpk"}
    gain : str, optional
        The kind of quantity the ``"zpk"`` gain is (a key of :data:`FORMATS`, e.g. ``"b0"``),
        so that it is written as that quantity is everywhere else.

    Returns
    -------
    Equation
    """
    if lhs is not None and lhs not in LEFT_SIDES:
        raise ValueError(f"lhs={lhs!r}: expected one of {', '.join(LEFT_SIDES)}")
    side = LEFT_SIDES[lhs] if lhs is not None else None
    return Equation(tf_latex(tf, lhs=side, form=form, gain=FORMATS[gain] if gain else None))


def together(*equations: Equation) -> Equation:
    """Several equations shown as one, one line each, centred.

    Parameters
    ----------
    *equations : Equation

    Returns
    -------
    Equation
    """
    return Equation("\\begin{gathered} " + " \\\\[1ex] ".join(e.latex for e in equations) + " \\end{gathered}")


def _plus(x: Number) -> str:
    """``+ 0.98153`` or ``- 0.98153``: a number as the second term of a sum."""
    return f"- {x.magnitude.latex}" if x.value < 0 else f"+ {x.latex}"


@dataclass(frozen=True)
class Equations:
    """The design's equations with the lab's numbers (``eq.Gc``), each an :class:`Equation`.

    Attributes
    ----------
    Gp_s, Gp_z, Gv_z : Equation
        The continuous plant, its ZOH equivalent and the velocity plant.
    a : Equation
        The plant pole e^(−T/B).
    zp, b0, F : Equation
        The desired pole, the gain of F(z) and F(z).
    Gc, Gc_factored : Equation
        The controller, as polynomials and factored.
    law : Equation
        The difference equation the rig runs.
    G : Equation
        The position loop's forward path per unit K.
    zb, K : Equation
        The breakaway point and the gain there.
    """

    Gp_s: Equation
    Gp_z: Equation
    Gv_z: Equation
    a: Equation
    zp: Equation
    b0: Equation
    F: Equation
    Gc: Equation
    Gc_factored: Equation
    law: Equation
    G: Equation
    zb: Equation
    K: Equation


def equations(lab: Any) -> Equations:
    """A lab's design equations, written with its numbers in the book's formats.

    Parameters
    ----------
    lab : labkit.lab.Lab or labkit.design.Design

    Returns
    -------
    Equations
    """
    design = _design(lab)
    v = values(design)
    T, tau, B = (number(x, sig=4, trim=True).latex for x in (v.T.value, v.tau.value, v.B.value))
    z1 = _plus(v.z1)
    gv = f"{v.g.latex}\\,(z {z1})"
    eqs = {
        "Gp_s": f"G_p(s) = \\frac{{{v.Kv.latex}}}{{s\\,(1 + {B}\\,s)}}",
        "Gp_z": f"G_p(z) = \\frac{{{v.gpz.latex}\\,(z {z1})}}{{(z - 1)\\,(z {_plus(number(-v.a.value, 'a'))})}}",
        "Gv_z": f"G_v(z) = \\frac{{{gv}}}{{z\\,(z {_plus(number(-v.a.value, 'a'))})}}",
        "a": f"a = e^{{-T/B}} = e^{{-{T}/{B}}} = {v.a.latex}",
        "zp": f"z_p = e^{{-T/\\tau}} = e^{{-{T}/{tau}}} = {v.zp.latex}",
        "b0": f"b_0 = \\frac{{1 - z_p}}{{1 + z_1}} = \\frac{{1 - {v.zp.latex}}}{{1 {z1}}} = {v.b0.latex}",
        "F": f"F(z) = \\frac{{{v.b0.latex}\\,(z {z1})}}{{z\\,(z {_plus(number(-v.zp.value, 'zp'))})}}",
        "Gc": tf_latex(design.inner.Gc, lhs="G_c(z)"),
        "Gc_factored": (f"G_c(z) = \\frac{{{v.c0.latex}\\,z\\,(z {_plus(number(-v.a.value, 'a'))})}}"
                        f"{{(z - 1)\\,(z {_plus(v.a2)})}}"),
        "law": (f"\\begin{{aligned}} m(k) &= {v.a1.latex}\\,m(k-1) {_plus(v.a2)}\\,m(k-2) \\\\ "
                f"&\\quad {_plus(v.c0)}\\,e(k) {_plus(v.c1)}\\,e(k-1) \\end{{aligned}}"),
        "G": (f"G(z) = \\frac{{{v.k.latex}\\,(z {z1})}}{{(z - 1)\\,(z {_plus(number(-v.zp.value, 'zp'))})}}"),
        "zb": f"z_b = -z_1 + \\sqrt{{(1 + z_1)(z_p + z_1)}} = {v.zb.latex}",
        "K": (f"K = \\frac{{(1 - z_b)(z_b - z_p)}}{{k\\,(z_b + z_1)}} = {v.K.latex}"),
    }
    return Equations(**{name: Equation(tex) for name, tex in eqs.items()})


# ----------------------------------------------------------------------------- text, tables, figures


class Text(str):
    """A sentence, shown as it is (no quotes) by ``{eval}`` and as a cell's output."""

    __slots__ = ()

    def __repr__(self) -> str:
        return str(self)


def law_table(lab: Any) -> Table:
    """The difference equation's four coefficients, what each multiplies, and its value.

    Parameters
    ----------
    lab : labkit.lab.Lab or labkit.design.Design

    Returns
    -------
    Table
    """
    v = values(lab)
    rows = [("a1", "m(k−1)", "", v.a1), ("a2", "m(k−2)", "", v.a2),
            ("c0", "e(k)", "V per rad/s", v.c0), ("c1", "e(k−1)", "V per rad/s", v.c1)]
    return table(("coefficient", "multiplies", "unit", "value"), rows)


def _cell(x: Any) -> str:
    if x is None:
        return "–"
    if isinstance(x, Number):
        return x.bare
    if isinstance(x, str):
        return x.replace("|", "\\|")
    if isinstance(x, (int, np.integer)) and not isinstance(x, bool):
        return str(int(x))
    return format_text(x)


@dataclass(frozen=True)
class Table:
    """A table, shown as Markdown (a GitHub-style table) in both renderers.

    Attributes
    ----------
    header : tuple of str
        Column titles (with units: ``"rise time (ms)"``).
    rows : tuple of tuple of str
        The cells, already written (see :func:`table`).
    """

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]

    def _repr_markdown_(self) -> str:
        lines = ["| " + " | ".join(self.header) + " |", "|" + "|".join(["---"] * len(self.header)) + "|"]
        lines += ["| " + " | ".join(r) + " |" for r in self.rows]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return self._repr_markdown_()


def table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> Table:
    """A :class:`Table`; cells are strings, :class:`Number` (written without unit), numbers or None (–).

    Parameters
    ----------
    header : sequence of str
    rows : iterable of sequences
        One sequence per row, as long as the header.

    Returns
    -------
    Table
    """
    head = tuple(str(h) for h in header)
    body = []
    for row in rows:
        cells = tuple(_cell(x) for x in row)
        if len(cells) != len(head):
            raise ValueError(f"a row has {len(cells)} cells, the header {len(head)}")
        body.append(cells)
    return Table(head, tuple(body))


#: Columns of :func:`step_table`.
STEP_TABLE_HEADER = ("step (counts)", "signal", "rise time (ms)", "settling time (ms)", "overshoot (%)",
                     "final error (counts)")


def step_table(signals: Mapping[str, Sequence[Any]], steps: int | None = None) -> Table:
    """The step-measures table: for each set-point step, one row per signal.

    The same step of different signals is found by its time, not by its place in the list,
    so a signal that misses a step (a window too short to measure) leaves a row of dashes
    rather than shifting the others.

    Parameters
    ----------
    signals : mapping of str to sequences of labkit.metrics.StepMetrics
        Signal name → its step measures (:func:`labkit.metrics.segment_metrics`), in the
        order the rows should take.
    steps : int, optional
        Only the first ``steps`` set-point steps.

    Returns
    -------
    Table
        Times in ms to 3 significant figures (– where the window does not reach the
        measure), overshoot in % to 2 significant figures, final error in whole counts.
    """
    by_time: dict[float, dict[str, Any]] = {}
    for name, measures in signals.items():
        for m in measures:
            by_time.setdefault(round(m.t_step_s, 9), {})[name] = m
    times = sorted(by_time)[:steps] if steps is not None else sorted(by_time)
    ms = number(0.0, "time_ms")

    def t(x: float | None) -> str:
        return "–" if x is None else replace(ms, value=x).bare

    rows = []
    for when in times:
        found = by_time[when]
        first = next(iter(found.values()))
        step = f"{first.setpoint_from_counts:.0f} → {first.setpoint_to_counts:.0f}"
        for name in signals:
            m = found.get(name)
            if m is None:
                rows.append((step, name, "–", "–", "–", "–"))
                continue
            rows.append((step, name, t(m.rise_time_s), t(m.settling_time_s),
                         number(m.overshoot_pct / 100.0, "percent", scale=100.0).bare,
                         f"{int(round(m.steady_state_error_counts)) + 0:d}"))
    return table(STEP_TABLE_HEADER, rows)


@dataclass(frozen=True, eq=False)
class Figure:
    """A matplotlib figure rendered once to PNG (the figure itself is closed).

    A chapter's figure cell ends with ``display.figure(fig)``; the cell's metadata
    (``mystnb: figure: {caption, name}``) gives it its number and caption in the book.

    Attributes
    ----------
    png : bytes
        The image.
    """

    png: bytes

    def _repr_png_(self) -> bytes:
        return self.png

    def __repr__(self) -> str:
        return f"<Figure: {len(self.png)} bytes of PNG>"


def figure(fig: Any, dpi: float | None = None) -> Figure:
    """Render a matplotlib figure to PNG at its own size and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    dpi : float, optional
        Resolution; default the figure's.

    Returns
    -------
    Figure
        Shown as the image (once: the closed figure is not shown again by the inline backend).
    """
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi or fig.dpi, metadata={"Software": None})
    plt.close(fig)
    return Figure(buf.getvalue())


# --- chapters 8-9: the reproduction audit, and your own lab


def printed_format(printed: Any, unit: str = "") -> Format:
    """The format that writes a number with the digits the report printed it with.

    The audit compares digit by digit, so its numbers are written to the printed digits:
    the same decimals, or, for magnitudes below 10⁻³, the same significant figures as a
    power of ten (the report's 0.00003728 is written 3.728 × 10⁻⁵).

    Parameters
    ----------
    printed : labkit.report.Printed
    unit : str
        Unit written after the number in text.

    Returns
    -------
    Format
    """
    if 0.0 < abs(printed.value) < 1e-3:
        return Format(sig=printed.significant, small=1e-3, small_sig=printed.significant, unit=unit)
    return Format(sig=None, decimals=printed.decimals, unit=unit)


#: How the audit names each number in its tables (Markdown, with math), and its unit.
AUDIT_LABELS: Mapping[str, tuple[str, str]] = MappingProxyType({
    "A": ("$A$", "counts/s/V"), "B": ("$B$", "s"), "Kv": ("$K_v$", "rad/s/V"), "gpz": ("$g\\,T$", "rad/V"),
    "z1": ("$z_1$", ""), "a": ("$a$", ""), "g": ("$g$", "rad/s/V"), "s": ("$-1/\\tau$", "1/s"), "zp": ("$z_p$", ""),
    "b0": ("$b_0$", ""), "c0": ("$c_0$", "V per rad/s"), "c1": ("$c_1$", "V per rad/s"), "a1": ("$a_1$", ""),
    "a2": ("$a_2$", ""), "zp_eq18": ("$z_p$", ""), "k": ("$k$", "s"), "z1_eq19": ("$z_1$", ""), "K": ("$K$", "1/s"),
    "kK": ("$k\\,K$", ""),
})

#: The book's format kind of each audited number (for a lab's own values).
_AUDIT_KINDS = MappingProxyType({
    "A": "A", "B": "B", "Kv": "Kv", "gpz": "gpz", "z1": "z1", "a": "a", "g": "g", "zp": "zp", "b0": "b0",
    "c0": "c0", "c1": "c1", "a1": "a1", "a2": "a2", "zp_eq18": "zp", "k": "k", "z1_eq19": "z1", "K": "K",
})

#: The audit table's word for each cause of a difference (labkit.report.CAUSES says it in full).
_CAUSE_WORDS = MappingProxyType({"slip": "no: slip", "kv": "no: $K_v$", "rounding": "no: rounding",
                                 "click": "no: click", "typing": "no: typing"})

#: How the report got each differing number from its own printed numbers (the audit's routes).
_ROUTE_WORDS = MappingProxyType({
    "gpz": "the zero-order hold with eq. 4's $K_v$",
    "c0": "the chain with eq. 4's $K_v$",
    "c1": "the chain with eq. 4's $K_v$",
    "k": "$2\\,b_0\\,T/N$ with the printed $b_0$, the half rounded up",
    "kK": "the printed $k$ times the printed $K$",
})


def _label(key: str) -> str:
    name, unit = AUDIT_LABELS[key]
    return f"{name} ({unit})" if unit else name


def _lab_cell(key: str, x: float, printed: Any) -> Number:
    kind = _AUDIT_KINDS.get(key)
    return number(x, kind) if kind else Number(x, printed_format(printed))


def audit_table(audit: Any) -> Table:
    """The report's printed numbers beside the chain run on the report's inputs.

    Both are written to the printed digits, so that "agrees" can be read off digit by digit.

    Parameters
    ----------
    audit : labkit.report.Audit

    Returns
    -------
    Table
        Columns: quantity (with unit), where the report prints it, printed, chain, agrees?
        (yes, input, or "no:" and the cause).
    """
    from labkit.report import PRINTED

    rows = []
    inputs = [(PRINTED[k], PRINTED[k].value, "input") for k in ("A", "B")]
    found = [(f.printed, f.chain, "yes" if f.agrees else _CAUSE_WORDS[f.cause]) for f in audit.findings]
    for p, chain, word in inputs + found:
        fmt = printed_format(p)
        rows.append([_label(p.key), p.where.replace("section ", "§ "), Number(p.value, fmt), Number(chain, fmt), word])
    return table(["quantity", "where", "printed", "chain", "agrees?"], rows)


def lab_audit_table(audit: Any, comparison: Any) -> Table | None:
    """A lab's own numbers beside the printed ones, when the lab is the report's design.

    Parameters
    ----------
    audit : labkit.report.Audit
    comparison : labkit.report.LabComparison

    Returns
    -------
    Table or None
        Columns: quantity, printed, this lab (in the book's formats), this lab vs printed (%),
        for the inputs A and B and each printed design number (once: not the repeats of eqs. 18
        and 19); None (nothing to show) when the lab is not the report's design.
    """
    if not comparison.same:
        return None
    from labkit.report import PRINTED

    rows = []
    repeats = ("zp_eq18", "z1_eq19")  # the same numbers printed again: nothing more to compare
    for p in [PRINTED["A"], PRINTED["B"]] + [f.printed for f in audit.findings if f.key not in repeats]:
        ours = comparison.numbers[p.key]
        # below 10⁻³ % a change is written as a power of ten, like any small magnitude
        change = number((ours - p.value) / abs(p.value), "change", scale=100.0, small=1e-3, small_sig=2)
        rows.append([_label(p.key), Number(p.value, printed_format(p)), _lab_cell(p.key, ours, p), change])
    return table(["quantity", "printed", "this lab", "this lab vs printed (%)"], rows)


def routes_table(audit: Any) -> Table:
    """The differing numbers worked out from the report's own printed numbers, as it must have.

    Parameters
    ----------
    audit : labkit.report.Audit

    Returns
    -------
    Table
        One row per finding with a route; the route's value is written to the printed digits
        and to two more, so that its rounding can be seen.
    """
    rows = []
    for f in audit.differing:
        if f.route is None:
            continue
        fmt = printed_format(f.printed)
        more = replace(fmt, small_sig=fmt.small_sig + 2, sig=fmt.sig + 2) if fmt.sig else replace(
            fmt, decimals=fmt.decimals + 2)
        rows.append([_label(f.key), Number(f.printed.value, fmt), Number(f.route, more), Number(f.route, fmt),
                     _ROUTE_WORDS[f.key]])
    return table(["quantity", "printed", "worked out", "to the printed digits", "how"], rows)


@dataclass(frozen=True)
class AuditValues:
    """The audit's numbers for the prose of chapter 8, each a :class:`Number`.

    Attributes
    ----------
    A, A_plot, B, T, tau, gear, arm, arm_b : Number
        The report's inputs as printed (A of eq. 3 and of eq. 2), T and τ in ms.
    n_design, n_agree, n_differ : Number
        Printed design numbers, and how many the chain reproduces to every digit or not.
    largest_difference : Number
        The largest relative difference of a differing number, %.
    coefficient_change : Number
        The largest relative difference of a1, a2, c0, c1 from the chain, %.
    tolerance : Number
        How far a run's controller may be from a design's and still count as made with it
        (:data:`labkit.verdict.TOLERANCE`), %.
    Kv, Kv_chain, Kv_change : Number
        Eq. 4's Kv, A·2π/8192 with eq. 3's A, and how far apart (%, a magnitude).
    A_low, A_high : Number
        The range of A that gives the printed Kv.
    zp, zp_eq18, b0 : Number
        As printed.
    k, k_chain, k_route, k_without_2 : Number
        The printed k, the chain's, 2·b0·T/gear with the printed b0 (unrounded), and b0·T/gear.
    K, K_break, K_change, z_break : Number
        The printed K, the closed-form breakaway gain, how far apart (%), the breakaway point.
    pole_high, pole_low, pole_gap : Number
        The closed-loop poles at the printed K, and their distance.
    two_K, double_re, double_im, overshoot : Number
        2K, the closed-loop poles re ± j·im when 2K is typed as K, and the overshoot then (%).
    B_low, B_high, c0_low, c0_high, c0_spread, K_spread : Number
        The B range the printed B stands for, c0 at its ends, and the half-spreads of c0 and K (%).
    drive_volts, A_volts, A_volts_change, c0_volts_change : Number
        The +127 drive in volts, the A it gives, and the changes of A and c0 (%).
    b_a, b_z1, b_B_pole, b_z1_pole, b_pole_zero, b_B_zero : Number
        The Part B pole and zero as printed, the B the pole means and the zero that goes
        with it, the pole that goes with the printed zero and its B.
    """

    A: Number
    A_plot: Number
    B: Number
    T: Number
    tau: Number
    gear: Number
    arm: Number
    arm_b: Number
    n_design: Number
    n_agree: Number
    n_differ: Number
    largest_difference: Number
    coefficient_change: Number
    tolerance: Number
    Kv: Number
    Kv_chain: Number
    Kv_change: Number
    A_low: Number
    A_high: Number
    zp: Number
    zp_eq18: Number
    b0: Number
    k: Number
    k_chain: Number
    k_route: Number
    k_without_2: Number
    K: Number
    K_break: Number
    K_change: Number
    z_break: Number
    pole_high: Number
    pole_low: Number
    pole_gap: Number
    two_K: Number
    double_re: Number
    double_im: Number
    overshoot: Number
    B_low: Number
    B_high: Number
    c0_low: Number
    c0_high: Number
    c0_spread: Number
    K_spread: Number
    drive_volts: Number
    A_volts: Number
    A_volts_change: Number
    c0_volts_change: Number
    b_a: Number
    b_z1: Number
    b_B_pole: Number
    b_z1_pole: Number
    b_pole_zero: Number
    b_B_zero: Number


def audit_values(audit: Any, slips: Any) -> AuditValues:
    """The numbers chapter 8's prose quotes, in the book's formats (printed ones to their digits).

    Parameters
    ----------
    audit : labkit.report.Audit
    slips : labkit.report.Slips

    Returns
    -------
    AuditValues
    """
    from labkit.report import PRINTED
    from labkit.verdict import TOLERANCE

    def printed(key: str, unit: str = "") -> Number:
        return Number(PRINTED[key].value, printed_format(PRINTED[key], unit))

    def pct(x: float) -> Number:
        return number(x, "percent", scale=100.0)

    def change(x: float) -> Number:
        return number(x, "change", scale=100.0)

    count = Format(sig=None, decimals=0)
    s = slips
    kv, k = audit["Kv"], audit["k"]
    high, low = sorted((p.real for p in s.printed_K_poles), reverse=True)
    c0 = audit.design.inner.c0
    return AuditValues(
        A=printed("A", "counts/s/V"), A_plot=printed("A_plot", "counts/s/V"), B=printed("B", "s"),
        T=number(PRINTED["T"].value, "T"), tau=number(PRINTED["tau"].value, "tau"),
        gear=number(PRINTED["gear"].value, "gear"), arm=number(PRINTED["arm"].value, "arm"),
        arm_b=number(PRINTED["arm_b"].value, "arm"),
        n_design=Number(len(audit.findings), count), n_agree=Number(len(audit.agreeing), count),
        n_differ=Number(len(audit.differing), count),
        largest_difference=pct(max(abs(f.relative_difference) for f in audit.differing)),
        coefficient_change=pct(s.largest_coefficient_change), tolerance=pct(TOLERANCE),
        Kv=printed("Kv", "rad/s/V"), Kv_chain=Number(kv.chain, printed_format(kv.printed, "rad/s/V")),
        Kv_change=pct(abs(kv.relative_difference)),
        A_low=number(s.A_for_printed_Kv[0], "A", sig=7), A_high=number(s.A_for_printed_Kv[1], "A", sig=7),
        zp=printed("zp"), zp_eq18=printed("zp_eq18"), b0=printed("b0"),
        k=printed("k", "s"), k_chain=Number(k.chain, printed_format(k.printed, "s")),
        k_route=number(k.route, "k", small_sig=5, unit="s"), k_without_2=number(s.k_without_2, "k", unit="s"),
        K=printed("K", "1/s"), K_break=number(s.K_break, "K", unit="1/s"), K_change=pct(abs(s.K_change)),
        z_break=number(s.z_break, "zb"),
        pole_high=number(high, "zb"), pole_low=number(low, "zb"), pole_gap=number(high - low, sig=2),
        two_K=number(2.0 * s.K_break, "K"), double_re=number(s.double_K_poles[0].real, "zb"),
        double_im=number(abs(s.double_K_poles[0].imag), "zb"), overshoot=pct(s.double_K_overshoot),
        B_low=number(s.B_range_s[0], "B"), B_high=number(s.B_range_s[1], "B"),
        c0_low=number(s.c0_for_B_range[0], "c0"), c0_high=number(s.c0_for_B_range[1], "c0"),
        c0_spread=pct(abs(s.c0_for_B_range[1] - s.c0_for_B_range[0]) / 2.0 / c0),
        K_spread=pct(abs(s.K_for_B_range[1] - s.K_for_B_range[0]) / 2.0 / s.K_break),
        drive_volts=number(s.drive_volts, "volts", sig=4), A_volts=number(s.A_at_drive_volts, "A"),
        A_volts_change=change(s.A_at_drive_volts / PRINTED["A"].value - 1.0),
        c0_volts_change=change(s.c0_at_drive_volts / c0 - 1.0),
        b_a=printed("b_a"), b_z1=printed("b_z1"), b_B_pole=number(s.b_B_from_pole_s, "time_ms"),
        b_z1_pole=number(s.b_z1_for_pole, "z1"), b_pole_zero=number(s.b_pole_for_z1, "a"),
        b_B_zero=number(s.b_B_from_zero_s, "time_ms"),
    )


_DIFFERENCE_KINDS = MappingProxyType({"arm": "arm", "T": "T", "tau": "tau", "gear": "gear"})


def _difference_words(d: Any) -> tuple[str, str]:
    """(this lab's, the report's) value of one differing input, as words."""
    kind = _DIFFERENCE_KINDS[d.key]
    theirs = str(number(d.report, kind))
    if d.key == "arm":
        return ("an arm its lab file does not tell" if d.lab is None else f"the {number(d.lab, kind)} arm"), theirs
    name = {"T": "T = ", "tau": "τ = ", "gear": "gear ratio "}[d.key]
    return f"{name}{number(d.lab, kind)}", theirs


def _and(words: Sequence[str]) -> str:
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]


def comparison_text(comparison: Any, lab: Any) -> Text:
    """Whether a lab is the report's design and, if so, what its numbers beside the printed ones show.

    Parameters
    ----------
    comparison : labkit.report.LabComparison
    lab : labkit.lab.Lab
        The lab compared (for its plant: A and B given, or the fit of which step test).

    Returns
    -------
    Text
    """
    from labkit.report import INPUTS, PRINTED

    if not comparison.same:
        ours, theirs = zip(*(_difference_words(d) for d in comparison.differences))
        return Text(f"This lab is not the report's design: it designs for {_and(ours)}, where the report has "
                    f"{_and(theirs)}. Its numbers answer other inputs, so they are not compared with the printed "
                    "ones.")
    first = (f"This lab is the report's design (the {number(PRINTED['arm'].value, 'arm')} arm, "
             f"T = {number(INPUTS['T'], 'T')}, τ = {number(INPUTS['tau'], 'tau')}, gear ratio "
             f"{number(INPUTS['gear_ratio'], 'gear')}), so the table below puts its numbers beside the printed ones.")
    if comparison.plant == "given" and comparison.plant_is_reports:
        rest = ("It gives the report's own A and B, so its numbers repeat the chain on the report's inputs, "
                "written in the book's formats.")
    elif comparison.plant == "given":
        rest = (f"It gives its plant as A = {number(lab.A, 'A')} and B = {number(lab.B, 'B')}: its numbers differ "
                "from the printed ones through those two values alone.")
    elif comparison.plant == "virtual":
        rest = (f"Its plant is {plant_name(lab)}, a file of the virtual rig shipped with the book, not a "
                "measurement: the differences show how the virtual rig, as calibrated, differs from the report's "
                "reading of its own rig, and say nothing about the report's arithmetic.")
    else:
        rest = (f"Its plant is {plant_name(lab)}, which is not one of the virtual rig's files, while the report "
                "read its A and B off a plot of its step test: the differences are those between the two readings "
                "(and between the two recordings, if the files differ).")
    return Text(f"{first} {rest}")


@dataclass(frozen=True)
class Block:
    """A block of Markdown (a code listing, a short list), shown as Markdown in both renderers.

    Attributes
    ----------
    markdown : str
    """

    markdown: str

    def _repr_markdown_(self) -> str:
        return self.markdown

    def __repr__(self) -> str:
        return self.markdown


def listing(text: str, language: str = "") -> Block:
    """A file's text or commands as a fenced code block.

    Parameters
    ----------
    text : str
    language : str
        The fence's language (``"toml"``, ``"console"``), for highlighting.

    Returns
    -------
    Block
    """
    import re

    body = text.rstrip("\n")
    fence = "`" * max(3, 1 + max((len(run) for run in re.findall(r"`+", body)), default=0))
    return Block(f"{fence}{language}\n{body}\n{fence}")


#: How each design value changed in code is written (its lab.toml key → format kind).
_KEY_KINDS = MappingProxyType({"sample_time": "T", "tau": "tau", "gear_ratio": "gear", "A": "A", "B": "B"})


def _changed_words(key: str, value: Any) -> str:
    if key in _KEY_KINDS:
        return f"{key} = {number(value, _KEY_KINDS[key])}"
    return f"{key} = {getattr(value, 'name', value)}"


def lab_file(lab: Any) -> Block:
    """The lab file a lab was loaded from, as it reads, and the values changed in code.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Block
        A TOML listing, followed by a line naming what ``Lab.load(...)`` or
        ``with_values(...)`` changed (nothing when the file is used as it is).
    """
    from labkit.lab import changed_in_code

    if lab.config.path is None:
        return Block("This lab was given by its values alone (`Lab.from_values`): it has no lab file.")
    block = listing(lab.config.path.read_text(encoding="utf-8"), "toml").markdown
    changes = changed_in_code(lab)
    if changes:
        words = "; ".join(_changed_words(k, v) for k, v in changes.items())
        block += f"\n\nChanged in code, not in the file: {words}."
    return Block(block)


#: Command lines longer than this are continued on the next line (with a backslash).
_LINE = 78

#: The command-line option of each design value changed in code.
_OPTIONS = MappingProxyType({"sample_time": "--sample-time", "tau": "--tau", "gear_ratio": "--gear-ratio",
                             "fit": "--fit", "A": "--A", "B": "--B"})


def commands(lab: Any) -> Block:
    """The command lines that give this lab's design and check its runs, with its own paths.

    Values changed in code become options, which override the lab file's.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Block
        ``labkit design --config ...`` and ``labkit verify-run RUN --config ...`` for each
        Part, as a listing.
    """
    import shlex

    from labkit.lab import changed_in_code

    if lab.config.path is None:
        from labkit.errors import LabkitError

        raise LabkitError("a lab given by its values alone (Lab.from_values) has no lab file for --config")
    changes = changed_in_code(lab)
    options = [("--config", str(lab.config.path))]
    for key, value in changes.items():
        if key in _OPTIONS:
            options.append((_OPTIONS[key], format(value, ".10g") if isinstance(value, float) else str(value)))
    step = changes.get("step_file") if not lab.plant_given else None
    lines = [(["labkit", "design", *([str(step)] if step else [])], options)]
    for part in (lab.config.part_a, lab.config.part_b):
        lines.append((["labkit", "verify-run", str(part.run_file)],
                      ([("--step-file", str(step))] if step else []) + options))

    def command(words: list[str], pairs: list[tuple[str, str]]) -> str:
        pieces = [shlex.join(words)] + [shlex.join(pair) for pair in pairs]
        one = " ".join(pieces)
        return one if len(one) <= _LINE else " \\\n    ".join(pieces)

    return listing("\n".join(command(words, pairs) for words, pairs in lines), "console")


def plant_name(lab_or_part: Any) -> Text:
    """Where a design's plant (or a Part's arm's) comes from, in words: "the graphical fit of ROT445.M".

    Parameters
    ----------
    lab_or_part : labkit.lab.Lab or labkit.lab.Part

    Returns
    -------
    Text
    """
    fit, step = lab_or_part.fit, lab_or_part.step
    if fit is None:
        return Text("A and B as given")
    return Text(f"the {fit.method} fit of {step.path.name}")


__all__ += ["AUDIT_LABELS", "AuditValues", "Block", "audit_table", "audit_values", "commands", "comparison_text",
            "lab_audit_table", "lab_file", "listing", "plant_name", "printed_format", "routes_table"]
