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

from labkit.units import PWM_LIMIT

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


#: Overshoots smaller than this, output counts, are a simulation's rounding noise and are shown as 0
#: (the encoders resolve one count).
OVERSHOOT_NOISE_COUNTS = 1e-3


def step_overshoot(m: Any) -> Number:
    """A step's overshoot in %, as the book shows it: 0 when it is below :data:`OVERSHOOT_NOISE_COUNTS`.

    Parameters
    ----------
    m : labkit.metrics.StepMetrics

    Returns
    -------
    Number
    """
    step = abs(m.setpoint_to_counts - m.setpoint_from_counts)
    noise = m.overshoot_pct / 100.0 * step < OVERSHOOT_NOISE_COUNTS
    return number(0.0 if noise else m.overshoot_pct, "percent")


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
        measure), overshoot in % to 2 significant figures (:func:`step_overshoot`), final error in
        whole counts.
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
                         step_overshoot(m).bare,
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


# ----------------------------------------------------------------------------- chapter 6: Part A


class Markdown(str):
    """A few sentences or a list in MyST Markdown, shown rendered (a cell's output) in both renderers."""

    __slots__ = ()

    def _repr_markdown_(self) -> str:
        return str(self)

    def __repr__(self) -> str:
        return str(self)


#: What each switch of the virtual rig (:meth:`labkit.rig.Switches.names`) is called on the pages.
SWITCH_LABELS: Mapping[str, str] = MappingProxyType({
    "saturation": f"saturation at ±{PWM_LIMIT} PWM", "backlash": "gear backlash", "compliance": "shaft compliance",
    "friction": "friction", "quantisation": "whole counts and PWM", "delay": "computation delay",
    "coefficient_rounding": "coefficient rounding", "encoder_slip": "encoder count loss",
})

#: A share of the gap, in % with one decimal and its sign (the shares can be negative).
SHARE = Format(sig=None, decimals=1, unit="%", scale=100.0, small=0.0, sign=True)


def verdict_note(part: Any) -> Markdown:
    """Whether a Part's run was made with the design, the verdict's reasons, and which controller follows.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Markdown
        "The run was made with this design." or "The run was not made with this design.",
        the reasons as a list, and a sentence naming the controller the comparisons use
        (:attr:`labkit.lab.Part.controller`) with its c0 and 2K.
    """
    v = part.verdict
    head = "The run was made with this design." if v.made_with_design else "The run was not made with this design."
    c = part.controller
    c0, two_K = number(c.c0, "c0"), number(c.two_K, "K")
    if v.made_with_design:
        then = (f"The comparisons below therefore run the design's own controller ($c_0$ = {c0} V per rad/s, "
                f"$2K$ = {two_K} 1/s).")
    else:
        then = ("The comparisons below therefore run the controller identified from the run itself "
                f"($c_0$ = {c0} V per rad/s, $2K$ = {two_K} 1/s), so that the simulations run the law "
                "that made the run, not the design's.")
    reasons = "\n".join(f"- {r}" for r in v.reasons)
    return Markdown(f"**{head}**\n\n{reasons}\n\n{then}")


def run_origin(part: Any, fid: Any) -> Text:
    """Whether a Part's run is a measurement or one of the virtual rig's shipped files, and where it comes from.

    Parameters
    ----------
    part : labkit.lab.Part
    fid : labkit.rig.Fidelity
        The calibration's figures (:func:`labkit.rig.fidelity`): a run the calibration
        measured is named as such.

    Returns
    -------
    Text
    """
    if not part.virtual_run:
        known = fid.find(part.config.run_file)
        if known is None:
            return Text("It is not one of the virtual rig's shipped files, so the chapter treats it as a measurement.")
        role = "one the virtual rig was calibrated on" if getattr(known, "fitted", True) else \
            "one the calibration of the virtual rig held out to check it"
        return Text(f"It is the course's measured {known.file}, {role}.")
    from labkit.rig import REPORT_DESIGN, shipped_run_arm_mm

    d = REPORT_DESIGN
    made_on = shipped_run_arm_mm(part.config.run_file)
    text = ("It is one of the files the virtual rig wrote for this book: the model's output, not a measurement. "
            f"The virtual rig made it on the {number(made_on, 'arm')} arm with the controller of the report's design "
            f"(A = {number(d['A'], 'A')}, B = {number(d['B'], 'B')}, T = {number(d['T'], 'T')}, "
            f"τ = {number(d['tau'], 'tau')}).")
    if made_on != part.arm_mm:
        text += (f" This lab says the run was made on the {number(part.arm_mm, 'arm')} arm: the virtual rig below runs "
                 "on that arm, not on the one that made the file.")
    return Text(text)


def arm_note(part: Any) -> Text:
    """A sentence for an arm outside the lengths the virtual rig was calibrated on (empty inside them).

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Text
    """
    from labkit.rig import ARM_RANGE_MM

    lo, hi = ARM_RANGE_MM
    if lo <= part.arm_mm <= hi:
        return Text("")
    return Text(f"The arm of this run, {number(part.arm_mm, 'arm')}, lies outside the {number(lo, 'arm').bare}–"
                f"{number(hi, 'arm')} the virtual rig was calibrated on: what the virtual rig says about this run is "
                "an extrapolation.")


def _ratio_range(ratios: Sequence[float]) -> str:
    lo, hi = number(min(ratios), "ratio"), number(max(ratios), "ratio")
    return f"{lo} times" if lo.bare == hi.bare else f"{lo} to {hi} times"


def compare_steps(run: Sequence[Any], linear: Sequence[Any], model: Sequence[Any]) -> Text:
    """What the step-measures table shows, in sentences that hold for every step of it.

    Parameters
    ----------
    run, linear, model : sequences of labkit.metrics.StepMetrics
        The step measures of the run, the linear simulation and the virtual rig
        (:func:`labkit.metrics.segment_metrics` of the same set points).

    Returns
    -------
    Text
        The run's largest final error and overshoot, how its rise times compare with the
        linear simulation's on each step, and how far the virtual rig's are from the run's.
    """
    if not run:
        return Text("The run's set point never changes, so there is no step to measure.")
    worst = max(abs(round(m.steady_state_error_counts)) for m in run)
    out = ["The run ends every level exactly on its set point." if worst == 0 else
           f"The run ends every level within {worst} count{'' if worst == 1 else 's'} of its set point."]
    peak = max((step_overshoot(m) for m in run), key=lambda n: n.value)
    out.append("It never overshoots." if peak.value == 0.0 else f"It overshoots by at most {peak} of a step.")
    lin = {round(m.t_step_s, 9): m for m in linear}
    pairs = [(m.rise_time_s, lin[k].rise_time_s) for m in run
             if (k := round(m.t_step_s, 9)) in lin and m.rise_time_s is not None and lin[k].rise_time_s is not None]
    ratios = [a / b for a, b in pairs if b > 0]
    missing = len(run) - len(ratios)
    if ratios:
        n = len(ratios)
        kinds = [(sum(r > 1.005 for r in ratios), "more slowly"), (sum(r < 0.995 for r in ratios), "faster"),
                 (sum(0.995 <= r <= 1.005 for r in ratios), "as fast")]
        uniform = next((words for count, words in kinds if count == n), None)
        if uniform is not None:
            every = "every step" if missing == 0 else f"every step where both have a rise time ({n} of {len(run)})"
            than = "than" if uniform != "as fast" else "as"
            s = f"On {every} the run rises {uniform} {than} the linear simulation"
        else:
            where = "" if missing == 0 else " where both have a rise time"
            said = [f"{words} on {count}" for count, words in kinds if count]
            first = said[0].replace(" on ", " than the linear simulation on ", 1)
            middle = "".join(f", {x}" for x in said[1:-1])
            s = f"Of the {n} steps{where}, the run rises {first}{middle} and {said[-1]}"
        out.append(f"{s}: its rise time is {_ratio_range(ratios)} the simulation's.")
    else:
        out.append("On no step do both the run and the linear simulation reach 90 % of the step, so their rise "
                   "times cannot be compared.")
    rig = {round(m.t_step_s, 9): m for m in model}
    gaps = [abs(rig[k].rise_time_s / m.rise_time_s - 1.0) for m in run
            if (k := round(m.t_step_s, 9)) in rig and m.rise_time_s and rig[k].rise_time_s is not None]
    if gaps:
        where = "every step" if len(gaps) == len(run) else f"the {len(gaps)} steps where both have a rise time"
        if max(gaps) == 0.0:
            out.append(f"The virtual rig's rise times equal the run's on {where}.")
        else:
            out.append(f"The virtual rig's rise times are within {number(max(gaps), 'percent', scale=100.0)} of the "
                       f"run's on {where}.")
    return Text(" ".join(out))


def gap_usable(gs: Any) -> bool:
    """True when the full model is closer to the run than the linear one, so that the shares mean something.

    Parameters
    ----------
    gs : labkit.rig.GapShares

    Returns
    -------
    bool
    """
    values = [gs.linear_rms_counts, gs.full_rms_counts, *gs.share.values()]
    return gs.linear_rms_counts > gs.full_rms_counts and all(math.isfinite(x) for x in values)


def gap_order(gs: Any) -> list[str]:
    """The switches of a :class:`labkit.rig.GapShares`, largest share first.

    When the shares mean nothing (the full model no closer to the run than the linear
    one), the switch closest to the run alone comes first.

    Parameters
    ----------
    gs : labkit.rig.GapShares

    Returns
    -------
    list of str
    """
    if gap_usable(gs):
        return sorted(gs.names, key=lambda n: -gs.share[n])
    return sorted(gs.names, key=lambda n: gs.alone_rms_counts[n])


def gap_table(gs: Any) -> Table:
    """Each non-ideality of the virtual rig switched on alone: its distance to the run and its share of the gap.

    Parameters
    ----------
    gs : labkit.rig.GapShares

    Returns
    -------
    Table
        One row for the linear model (all off), one per non-ideality (largest share first)
        and one for the full model (all on): output RMS to the run, share of the gap in %
        (signed; "–" for every row when the full model is no closer than the linear one),
        and the full model's RMS with only that one off.
    """
    usable = gap_usable(gs)

    def share(x: float) -> Number | None:
        return Number(x, SHARE) if usable else None

    rows = [("none: the linear model", number(gs.linear_rms_counts, "counts"), share(0.0), None)]
    rows += [(SWITCH_LABELS.get(n, n), number(gs.alone_rms_counts[n], "counts"), share(gs.share[n]),
              number(gs.without_rms_counts[n], "counts")) for n in gap_order(gs)]
    rows.append(("all: the full model", number(gs.full_rms_counts, "counts"), share(1.0), None))
    return table(("switched on", "RMS to the run (counts)", "share of the gap (%)", "all on but this one (counts)"),
                 rows)


def _capital(text: str) -> str:
    return text[:1].upper() + text[1:]


def gap_summary(gs: Any) -> Text:
    """What the gap-share table says, in sentences computed from it (they hold for any run).

    Parameters
    ----------
    gs : labkit.rig.GapShares

    Returns
    -------
    Text
        The largest share, the largest of the others, and the non-idealities the full
        model needs most (its RMS with each left out).
    """
    lin, full = number(gs.linear_rms_counts, "counts"), number(gs.full_rms_counts, "counts")
    if not gap_usable(gs):
        return Text(f"On this run the full model is no closer to the run than the linear model ({full} against "
                    f"{lin} RMS), so the shares of the table say nothing about it.")
    order = gap_order(gs)
    top, others = order[0], order[1:]
    label = SWITCH_LABELS.get(top, top)
    if gs.share[top] <= 0.0:
        out = ["No non-ideality closes any of the gap on its own: each alone moves the model further from the run."]
    else:
        more = ", more than all of them together" if gs.share[top] > 1.0 else ""
        out = [f"{_capital(label)} alone closes {Number(gs.share[top], SHARE).magnitude} of the gap{more}."]
        if others:
            big = max(others, key=lambda n: abs(gs.share[n]))
            out.append(f"No other non-ideality alone moves the model by more than "
                       f"{Number(gs.share[big], SHARE).magnitude} of the gap (the largest of them: "
                       f"{SWITCH_LABELS.get(big, big)}).")
    shown = {n: number(gs.without_rms_counts[n], "counts") for n in gs.names}
    worse = sorted((n for n in gs.names if float(shown[n].bare) > float(full.bare)),
                   key=lambda n: -gs.without_rms_counts[n])[:3]
    if worse:
        listed = [f"{SWITCH_LABELS.get(n, n)} ({shown[n]}" + (" without it)" if i == 0 else ")")
                  for i, n in enumerate(worse)]
        names = listed[0] if len(listed) == 1 else f"{', '.join(listed[:-1])} and {listed[-1]}"
        out.append(f"Switched off one at a time in the full model, those whose absence costs most are {names}, "
                   f"against {full} with everything on.")
    better = [n for n in gs.names if float(shown[n].bare) < float(full.bare)]
    if better:
        listed = [f"{SWITCH_LABELS.get(n, n)} ({shown[n]})" for n in better]
        names = listed[0] if len(listed) == 1 else f"{', '.join(listed[:-1])} or {listed[-1]}"
        out.append(f"Without {names}, though, the full model would come closer to this run than it does.")
    return Text(" ".join(out))


def _real_run_words(real: Any) -> str:
    return f"the course's measured run {real.file} ({number(real.arm_mm, 'arm')} arm)"


def replay_note(part: Any, fid: Any, reference: str) -> Text:
    """How to read the virtual rig's distance to a Part's run: a measurement, or the model against itself.

    Parameters
    ----------
    part : labkit.lab.Part
    fid : labkit.rig.Fidelity
        The calibration's figures (:func:`labkit.rig.fidelity`).
    reference : str
        The measured run whose figures are quoted when the Part's run is the virtual
        rig's own output (``"A_MORRIS.M"`` for Part A).

    Returns
    -------
    Text
    """
    if not part.virtual_run:
        out = "Both distances are to a measured run: the virtual rig's says how well the model follows the real rig."
        known = fid.find(part.config.run_file)
        if getattr(known, "fitted", None) is True:
            out += (" The calibration fitted the virtual rig to this very run, so that figure is a fit, not a "
                    "prediction.")
        elif getattr(known, "fitted", None) is False:
            out += " The calibration held this run out, so that figure is a prediction."
        return Text(out)
    from labkit.rig import shipped_run_arm_mm

    real = fid.runs[reference]
    made_on = shipped_run_arm_mm(part.config.run_file)
    if made_on != part.arm_mm:
        out = (f"The run is the virtual rig's own output on the {number(made_on, 'arm')} arm, and the virtual rig here "
               f"runs on the {number(part.arm_mm, 'arm')} arm: its distance to the run is what the arm length alone "
               "changes in the model, not a check of the model.")
    else:
        out = ("Since the run is itself the virtual rig's output, the virtual rig's distance to it compares the model "
               "with itself: it only shows how much the details of a replay (the encoders' sub-count phases, where "
               "the lost encoder counts fall, the controller) move the model.")
    return Text(f"{out} How close the model comes to the real rig was measured by its calibration: it replays "
                f"{_real_run_words(real)} to {number(real.replay_rms_counts, 'counts')} RMS.")


def gap_note(part: Any, fid: Any, reference: str) -> Text:
    """For a Part whose run is the virtual rig's output: the same gap shares on a measured run (else empty).

    Parameters
    ----------
    part : labkit.lab.Part
    fid : labkit.rig.Fidelity
        The calibration's figures (:func:`labkit.rig.fidelity`).
    reference : str
        The measured run whose figures are quoted (``"A_MORRIS.M"`` for Part A).

    Returns
    -------
    Text
    """
    if not part.virtual_run:
        return Text("")
    real = fid.runs[reference]
    top = max(real.share, key=real.share.get)
    return Text(f"Here too the run is the model's own output. On {_real_run_words(real)}, with the report's "
                f"design, the calibration found the linear model {number(real.linear_rms_counts, 'counts')} RMS "
                f"away and the full model {number(real.full_rms_counts, 'counts')}; there "
                f"{SWITCH_LABELS.get(top, top)} alone closes {Number(real.share[top], SHARE).magnitude} of the "
                "gap.")


def drive_limit_note(part: Any) -> Text:
    """The drive the linear simulation asks for against the rig's clip, and what that means for the run.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Text
        The linear controller's largest drive, the clip, the share of the run's samples at
        the clip, and, when saturation has the largest share of the gap, why.
    """
    from labkit.units import VOLT_LIMIT

    peak, limit = number(part.linear_peak_volts, "volts"), number(VOLT_LIMIT, "volts")
    at_clip = number(100.0 * part.saturated_fraction, "percent")
    if part.linear_peak_volts <= VOLT_LIMIT:
        return Text(f"On this run the linear controller never asks for more than the rig can give: at most {peak}, "
                    f"against the {limit} of the ±{PWM_LIMIT} PWM clip.")
    out = (f"After a set-point step the linear controller asks for up to {peak}, where the rig clips its drive at "
           f"±{PWM_LIMIT} PWM units, {limit}; {at_clip} of the run's samples sit at the clip.")
    gs = part.gap_shares
    if gap_usable(gs) and gap_order(gs)[0] == "saturation":
        out += (" While the drive is clipped the motor can only accelerate as fast as the limit allows, and the run "
                "falls behind a linear model that gets every volt it asks for: that is the saturation share.")
    else:
        out += " On this run, though, the clip is not what separates the model from the run most."
    return Text(out)


__all__ += [
    "OVERSHOOT_NOISE_COUNTS",
    "step_overshoot",
    "SHARE",
    "SWITCH_LABELS",
    "Markdown",
    "arm_note",
    "compare_steps",
    "gap_note",
    "gap_order",
    "gap_summary",
    "gap_table",
    "gap_usable",
    "drive_limit_note",
    "replay_note",
    "run_origin",
    "verdict_note",
]
