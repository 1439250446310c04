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
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from labkit.units import PWM_LIMIT, TYPED_GAIN_DECIMALS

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
    # chapters 4-5
    "LocusEquations",
    "LocusValues",
    "complex_text",
    "demand_table",
    "locus_equations",
    "locus_values",
    "rig_error",
    "rig_inputs_table",
    "saturation_text",
    "setpoint_source",
    "twice",
    # chapters 0-2
    "Scales",
    "data_origin",
    "files_table",
    "fit_table",
    "misfit",
    "path",
    "plant_choice_summary",
    "plant_choice_table",
    "plant_comparison",
    "plant_source",
    "scales",
    "step_test",
    "zoh_agreement",
    "zoh_terms",
    # chapter 7
    "arm_plant",
    "arm_plant_text",
    "arm_table",
    "arm_text",
    "clip_table",
    "controller_equation",
    "controller_used",
    "overshoot",
    "pole_table",
    "replay_gap",
    "run_source",
    "sweep_text",
    "verdict",
    "Note",
    "report_plant_note",
    "rise_against_linear",
    "arm_range",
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
    elif mag == 0.0:  # an exact zero has no significant figures to keep
        return "", "0", None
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
    "B_stderr": Format(sig=2, unit="ms", scale=1e3),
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
    "k": Format(sig=4, unit="s", small=1e-2),
    # K as the rig takes it (typed with TYPED_GAIN_DECIMALS decimals); tiny gains, which cannot be
    # typed that way (the design warns), in powers of ten
    "K": Format(sig=None, decimals=TYPED_GAIN_DECIMALS, unit="1/s", small=10.0**-TYPED_GAIN_DECIMALS),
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
    # chapters 4-5
    "z": _POLE,  # a point of the z-plane (the locus's re-entry point, a closed-loop pole)
    "duration": Format(sig=3, unit="s", trim=True),
    "pwm_per_count": Format(sig=3, unit="PWM units per count"),
    "time_beyond": Format(sig=3, unit="ms", scale=1e3, trim=True),  # whole samples beyond a limit
    # chapters 0-2: the rig's scales, the fit's differences, the ZOH's terms
    "counts_per_rev": Format(sig=None, decimals=0, unit="counts/rev"),
    "drive_volts": Format(sig=4, unit="V", trim=True),
    "A_change": Format(sig=2, unit="counts/s/V"),
    "B_change": Format(sig=2, unit="ms", scale=1e3),
    "rel_change": Format(sig=2, unit="%", sign=True, small=1e-2, small_sig=2),
    "x": Format(sig=4),
    "pq": Format(sig=4, small=1e-2),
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
        The position gain typed into the rig (1/s), and what the rig multiplies the error
        by: exactly twice K as written (:func:`twice`), since the rig doubles what is typed.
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
    shown = {name: number(x, name) for name, x in raw.items() if name != "two_K"}
    return Values(two_K=twice(shown["K"]), **shown)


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


#: An overshoot smaller than this, output counts, is none: the encoder cannot show it (a linear
#: model's rounding, 10⁻¹¹ %, would otherwise be printed).
OVERSHOOT_NOISE_COUNTS = 0.5


def step_overshoot(m: Any) -> Number:
    """A step's overshoot in %, as the book shows it: 0 when it is below :data:`OVERSHOOT_NOISE_COUNTS`.

    Parameters
    ----------
    m : labkit.metrics.StepMetrics

    Returns
    -------
    Number
    """
    from labkit.metrics import overshoot_counts

    return number(0.0 if overshoot_counts(m) < OVERSHOOT_NOISE_COUNTS else m.overshoot_pct, "percent")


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


# --- chapters 4-5: the root locus, what is typed into the rig, the linear drive against the limit


def twice(x: Number) -> Number:
    """Exactly twice a number as it is written, digit for digit (``2 × 95.877`` is ``191.754``).

    The rig doubles the K that is typed, so the book's 2K is twice the K it shows, not
    2K rounded on its own (which could end in another digit).

    Parameters
    ----------
    x : Number

    Returns
    -------
    Number
        Its value is twice the written one; it is written with as many decimals (or, in
        the powers-of-ten form, as many significant figures as the doubled mantissa has).
    """
    from decimal import Decimal

    text = x.bare.translate(str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789"))
    if "×" in text:
        mantissa, power = text.split(" × 10")
        doubled = 2 * Decimal(mantissa)
        # in the powers-of-ten form again, even if doubling carried it above the format's threshold
        fmt = replace(x.format, small_sig=len(doubled.as_tuple().digits), small=math.inf)
        return Number(float(doubled.scaleb(int(power))), fmt)
    doubled = 2 * Decimal(text)
    decimals = max(-doubled.as_tuple().exponent, 0)
    return Number(float(doubled), replace(x.format, sig=None, decimals=decimals, trim=False))


def complex_text(z: complex, kind: str = "z") -> Text:
    """A point of the z-plane as text: ``0.90720 ± 0.08891j`` for a conjugate pair, ``-2.87305`` when real.

    Parameters
    ----------
    z : complex
        One of the pair (the sign of its imaginary part is not shown).
    kind : str
        The format of both parts (a key of :data:`FORMATS`).

    Returns
    -------
    Text
    """
    z = complex(z)
    fixed = replace(FORMATS[kind], small=0.0)  # both parts to the same decimals
    re_part, im_part = Number(z.real, fixed), Number(abs(z.imag), fixed)
    if float(im_part.bare) == 0.0:
        return Text(re_part.bare)
    return Text(f"{re_part.bare} ± {im_part.bare}j")


@dataclass(frozen=True)
class LocusValues:
    """The root locus's numbers in the book's formats (see :class:`labkit.locus.RootLocus`).

    Attributes
    ----------
    r : Number
        Radius of the circle about the zero.
    zr : Number
        The re-entry point −z1 − r.
    K_reentry : Number
        The gain at the re-entry point, 1/s.
    K_limit : Number
        The largest stable K, 1/s.
    margin : Number
        K_limit over the design's K: by how much K could grow before the loop is unstable.
    z_limit : Text
        Where the locus leaves the unit circle.
    doubled : Text
        The closed-loop poles if 2K were typed in place of K, said in words.
    slower : Number
        The closed position loop's time constant over the speed loop's τ.
    """

    r: Number
    zr: Number
    K_reentry: Number
    K_limit: Number
    margin: Number
    z_limit: Text
    doubled: Text
    slower: Number


def locus_values(lab: Any) -> LocusValues:
    """The numbers of a lab's root locus, as the book writes them.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    LocusValues
    """
    loc = lab.locus
    p1, p2 = loc.closed_loop_poles(2.0 * loc.K_break)
    if "±" in complex_text(p1):
        doubled = f"a complex pair, {complex_text(p1)}, whose response oscillates"
    else:
        doubled = f"two real poles, {number(p1.real, 'z').bare} and {number(p2.real, 'z').bare}"
    return LocusValues(r=number(loc.radius, "z"), zr=number(loc.z_reentry, "z"), K_reentry=number(loc.K_reentry, "K"),
                       K_limit=number(loc.K_limit, "K"), margin=number(loc.K_limit / loc.K_break, "ratio"),
                       z_limit=complex_text(loc.z_limit), doubled=Text(doubled),
                       slower=number(lab.outer.closed_loop_tau_s / lab.tau_s, "ratio"))


@dataclass(frozen=True)
class LocusEquations:
    """The root locus's equations with a lab's numbers.

    Attributes
    ----------
    r : Equation
        The circle's radius.
    zr : Equation
        The re-entry point.
    K_limit : Equation
        The stability limit, the smaller of the two bounds on K.
    """

    r: Equation
    zr: Equation
    K_limit: Equation


def locus_equations(lab: Any) -> LocusEquations:
    """A lab's root-locus equations (radius, re-entry point, stability limit) with its numbers.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    LocusEquations
    """
    loc, v, lv = lab.locus, values(lab), locus_values(lab)
    zp, z1, k = v.zp.latex, v.z1.latex, v.k.latex
    pair = number(-math.expm1(-lab.T_s / lab.tau_s) / (loc.k * -loc.zero), "K")
    minus_one = number(2.0 * (1.0 + loc.poles[1]) / (loc.k * (1.0 + loc.zero)), "K")
    return LocusEquations(
        r=Equation(f"r = \\sqrt{{(1 + z_1)(z_p + z_1)}} = \\sqrt{{(1 + {z1})({zp} + {z1})}} = {lv.r.latex}"),
        zr=Equation(f"z_r = -z_1 - r = -{z1} - {lv.r.latex} = {lv.zr.latex}"),
        K_limit=Equation(
            "K_{\\max} = \\min\\left(\\frac{1 - z_p}{k\\,z_1},\\; \\frac{2\\,(1 + z_p)}{k\\,(1 - z_1)}\\right)"
            f" = \\min\\left({pair.latex},\\; {minus_one.latex}\\right) = {lv.K_limit.latex}"),
    )


def rig_error(lab: Any) -> Equation:
    """The rig's speed error e(k) with the lab's 2K: what the program computes from its two counts.

    Parameters
    ----------
    lab : labkit.lab.Lab or labkit.design.Design

    Returns
    -------
    Equation
    """
    from labkit.units import COUNTS_PER_REV

    v = values(lab)
    return Equation(f"e(k) = \\frac{{2\\pi}}{{{COUNTS_PER_REV}}}\\,\\big({v.two_K.latex}\\cdot\\text{{position error}}(k)"
                    " - \\text{motor speed}(k)\\big)")


def rig_inputs_table(lab: Any) -> Table:
    """What is typed into the rig (``lab.rig_inputs``): each number, what it multiplies, its unit.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Table
    """
    typed = lab.rig_inputs
    rows = [("a1", "m(k−1)", "", number(typed.a1, "a1")), ("a2", "m(k−2)", "", number(typed.a2, "a2")),
            ("c0", "e(k)", "V per rad/s", number(typed.c0, "c0")), ("c1", "e(k−1)", "V per rad/s", number(typed.c1, "c1")),
            ("K", "the position error; the rig doubles it: 2K", "1/s", number(typed.K, "K"))]
    return table(("typed into the rig", "multiplies", "unit", "value"), rows)


def setpoint_source(lab: Any) -> Text:
    """Where the set points of the design's linear simulation come from, in words.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Text
        The Part A run's name, or the shipped profile's and why.
    """
    sp = lab.setpoints
    if sp.from_run:
        return Text(f"the set points of the Part A run {sp.path.name}")
    part = lab.config.part_a
    why = ("this lab names no Part A run" if part is None
           else f"the Part A run {part.run_file.name} has not been recorded yet")
    return Text(f"the set-point profile {sp.path.name} that comes with the workbook ({why})")


def _step_words(step: Any) -> str:
    return f"{step.setpoint_from_counts:.0f} to {step.setpoint_to_counts:.0f} counts"


def demand_table(demand: Any) -> Table:
    """Per set-point step: its size, the largest drive the linear model asks for, and the time beyond the limit.

    Parameters
    ----------
    demand : labkit.saturation.Demand

    Returns
    -------
    Table
    """
    rows = [(f"{s.setpoint_from_counts:.0f} → {s.setpoint_to_counts:.0f}", number(s.peak_pwm, "pwm"),
             number(s.peak_pwm / demand.limit_pwm, "ratio"), number(s.beyond_s, "time_beyond"))
            for s in demand.steps]
    return table(("step (counts)", "largest demand (PWM units)", "times the limit",
                  f"beyond ±{demand.limit_pwm} (ms)"), rows)


def saturation_text(demand: Any) -> Text:
    """What the linear drive does against the rig's limit, in one or two sentences chosen by the data.

    Parameters
    ----------
    demand : labkit.saturation.Demand

    Returns
    -------
    Text
    """
    big = demand.largest
    peak = number(big.peak_pwm, "pwm")
    over = demand.steps_beyond
    if not over:
        return Text(f"Its largest demand, {peak}, comes at the step from {_step_words(big)} and stays within the "
                    f"±{demand.limit_pwm} the rig can give: for these set points the rig never has to clip the drive.")
    ratio = number(big.peak_pwm / demand.limit_pwm, "ratio")
    n = len(demand.steps)
    which = ("every one of the" if len(over) == n else f"{len(over)} of the") + f" {n} set-point steps"
    return Text(f"At the step from {_step_words(big)} it asks for {peak}, {ratio} times the {demand.limit_pwm} the "
                f"rig can give, and {number(big.beyond_s, 'time_beyond')} of that move are beyond the limit. "
                f"The demand goes beyond the limit in {which}.")


# --- chapters 0-2: the lab's files, the rig's scales, the step fit and the discretisation


def _and(items: Sequence[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _project_folder() -> Path | None:
    """The book's project folder: the nearest folder at or above the working one that holds _toc.yml."""
    here = Path.cwd().resolve()
    return next((f for f in (here, *here.parents) if (f / "_toc.yml").is_file()), None)


def path(p: Any) -> Text:
    """A file as the book names it: relative to the project folder when it is inside it, else absolute.

    The project folder is the nearest folder at or above the working folder that holds
    ``_toc.yml`` (a chapter runs in ``book/``, so that is the book's own folder).

    Parameters
    ----------
    p : path-like

    Returns
    -------
    Text
        ``data/lab.toml``, or ``/tmp/lab.toml`` for a file elsewhere.
    """
    full = Path(p).expanduser().resolve()
    root = _project_folder()
    if root is not None and full.is_relative_to(root):
        return Text(full.relative_to(root).as_posix())
    return Text(str(full))


@dataclass(frozen=True)
class Scales:
    """The rig's fixed scales (:mod:`labkit.units`), each a :class:`Number`.

    Attributes
    ----------
    counts_per_rev : Number
        Encoder counts per revolution, on the motor shaft and on the output shaft alike.
    pwm_full, volts_full : Number
        Full scale of the amplifier: this many PWM units are this many volts.
    pwm_limit : Number
        Where the rig software clips its output, PWM units.
    step_pwm, step_volts : Number
        The step tests' drive in PWM units, and in volts at the amplifier's scale.
    report_volts : Number
        The volts the report takes that drive to be (full scale).
    drive_gap : Number
        How much larger A is when divided by ``step_volts`` instead of ``report_volts``, %.
    rig_factor : Number
        The rig software multiplies the position error by this times K.
    """

    counts_per_rev: Number
    pwm_full: Number
    volts_full: Number
    pwm_limit: Number
    step_pwm: Number
    step_volts: Number
    report_volts: Number
    drive_gap: Number
    rig_factor: Number


def scales() -> Scales:
    """The rig's fixed scales, written as the book writes them.

    Returns
    -------
    Scales
    """
    from labkit import units

    full_pwm = units.PWM_PER_VOLT * units.REPORT_DRIVE_VOLTS
    return Scales(
        counts_per_rev=number(units.COUNTS_PER_REV, "counts_per_rev"),
        pwm_full=number(full_pwm, "pwm"),
        volts_full=number(full_pwm * units.VOLTS_PER_PWM, "drive_volts"),
        pwm_limit=number(units.PWM_LIMIT, "pwm"),
        step_pwm=number(units.STEP_DRIVE_PWM, "pwm"),
        step_volts=number(units.STEP_DRIVE_VOLTS, "drive_volts"),
        report_volts=number(units.REPORT_DRIVE_VOLTS, "drive_volts"),
        drive_gap=number(100.0 * (units.REPORT_DRIVE_VOLTS / units.STEP_DRIVE_VOLTS - 1.0), "percent"),
        rig_factor=number(units.RIG_GAIN_FACTOR, sig=None, decimals=0),
    )


_KIND_NAMES = {"step": "step test", "run": "closed-loop run"}


def files_table(lab: Any) -> Table:
    """The data files a lab names: role, file, kind, rows, sample time, and whether it is a shipped virtual-rig file.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Table
        A run not recorded yet shows as such, with dashes.
    """
    from labkit.lab import lab_files

    rows = []
    for f in lab_files(lab):
        if not f.exists:
            rows.append((f.role, path(f.path), "not recorded yet", None, None, None))
            continue
        rows.append((f.role, path(f.path), _KIND_NAMES[f.kind], f.rows, number(f.sample_time_s, "T"),
                     "yes" if f.virtual else "no"))
    return table(("role", "file", "kind", "rows", "sample time (ms)", "shipped virtual-rig file"), rows)


def data_origin(lab: Any) -> Text:
    """Which of a lab's files are the virtual rig's shipped files (the model's output), in one or two sentences.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Text
    """
    from labkit.lab import lab_files

    files = lab_files(lab)
    if not files:
        return Text("This lab names no data files.")
    virtual = [f.role for f in files if f.exists and f.virtual]
    other = [f.role for f in files if f.exists and not f.virtual]
    missing = [f.role for f in files if not f.exists]

    def be(items: list[str]) -> str:
        return "is" if len(items) == 1 else "are"

    virtual, other, missing = ([f"the {r}" for r in roles] for roles in (virtual, other, missing))
    if virtual and not other:
        what = "Every file this lab names" + (" that exists" if missing else "")
        out = (f"{what} is one of the virtual rig's shipped files: its step tests and runs are the model's "
               "output, not measurements.")
    elif other and not virtual:
        out = "None of the files this lab names is one of the virtual rig's shipped files."
    elif virtual:
        out = (f"Of the files this lab names, {_and(virtual)} {be(virtual)} the virtual rig's shipped files "
               f"(the model's output, not measurements); {_and(other)} {be(other)} not.")
    else:
        out = ""
    if missing:
        late = f"{_and(missing)} {be(missing)} not recorded yet."
        out += " " + late[0].upper() + late[1:]
    return Text(out.strip())


_PLANT_NAMES = {"graphical": "graphical reading", "lsq": "least squares", "given": "A and B given"}
#: The same, as the object of "designing with ...".
_PLANT_OBJECTS = {"graphical": "the graphical reading", "lsq": "the least-squares fit",
                  "given": "the given A and B"}


def plant_source(lab: Any) -> Text:
    """Where a lab's A and B come from, as a phrase (``fitted to ROT445.M by the graphical reading``).

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Text
    """
    if lab.plant_given:
        return Text("given directly, not fitted")
    how = {"graphical": "the graphical reading", "lsq": "least squares"}[lab.fit.method]
    return Text(f"fitted to the step test {lab.config.design.step_file.name} by {how}")


def _given_curve(lab: Any) -> Any:
    from labkit.fit import model_curve

    return model_curve(lab.step, lab.A, lab.B, logged=True) if lab.plant_given and lab.step is not None else None


def fit_table(lab: Any) -> Table:
    """A and B of each plant the lab has (both fits of its step test, and A and B when given directly).

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Table
        One row per plant, the design's marked "(used)": A and its standard error
        (counts/s/V), B (s) and its standard error (ms), and the RMS of logged minus
        model speed (counts/s) where there is a step test to compare with.
    """
    used = "given" if lab.plant_given else lab.config.design.fit
    rows = []

    def name(key: str) -> str:
        return _PLANT_NAMES[key] + (" (used)" if key == used else "")

    for method, f in lab.fits.items():
        se = ((number(f.A_stderr, "A_stderr"), number(f.B_stderr, "B_stderr")) if f.A_stderr is not None
              else (None, None))
        rows.append((name(method), number(f.A_counts_per_s_per_V, "A"), se[0], number(f.B_s, "B"), se[1],
                     number(f.residual_rms_counts_per_s, "speed")))
    if lab.plant_given:
        curve = _given_curve(lab)
        rms = number(curve.rms_counts_per_s, "speed") if curve is not None else None
        rows.insert(0, (name("given"), number(lab.A, "A"), None, number(lab.B, "B"), None, rms))
    header = ("plant", "A (counts/s/V)", "± A (counts/s/V)", "B (s)", "± B (ms)", "residual RMS (counts/s)")
    return table(header, rows)


def _pct(new: float, old: float, kind: str = "change") -> Number:
    return number(100.0 * (new / old - 1.0), kind)


def _standard_errors(ratio: Mapping[str, float]) -> str:
    """One sentence: in which of A and B the readings agree within one, two or more standard errors."""
    groups: dict[str, list[str]] = {}
    for name, r in ratio.items():
        band = ("agree within one standard error" if r < 1.0 else
                "differ by one to two standard errors" if r < 2.0 else "differ by more than two standard errors")
        groups.setdefault(band, []).append(name)
    parts = [f"{band} in {'both A and B' if len(names) == 2 else names[0]}" for band, names in groups.items()]
    return "The readings " + " and ".join(parts) + "."


def plant_comparison(lab: Any) -> Text:
    """The lab's plants compared, in a few sentences: the two fits against the least-squares errors, and given values.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Text
        Worded for what the lab has: both fits of a step test; A and B given and a
        step test to compare them with; or A and B given and no step test.
    """
    if not lab.fits:
        return Text("This lab gives A and B directly and names no step test: there is nothing to fit, "
                    "and the design uses the given values as they are.")
    g, q = lab.fits["graphical"], lab.fits["lsq"]
    out = []
    if lab.plant_given:
        out.append(
            f"This lab gives A = {number(lab.A, 'A')} and B = {number(lab.B, 'B')} directly. Against the step test's "
            f"graphical reading that is {_pct(lab.A, g.A_counts_per_s_per_V)} in A and {_pct(lab.B, g.B_s)} in B; "
            f"against its least-squares fit {_pct(lab.A, q.A_counts_per_s_per_V)} and {_pct(lab.B, q.B_s)}, or "
            f"{number(abs(lab.A - q.A_counts_per_s_per_V) / q.A_stderr, 'ratio')} and "
            f"{number(abs(lab.B - q.B_s) / q.B_stderr, 'ratio')} of that fit's standard errors.")
    dA, dB = q.A_counts_per_s_per_V - g.A_counts_per_s_per_V, q.B_s - g.B_s
    out.append(
        f"The least-squares fit puts A {number(abs(dA), 'A_change')} {'above' if dA >= 0 else 'below'} the "
        f"graphical reading ({_pct(q.A_counts_per_s_per_V, g.A_counts_per_s_per_V)}) and B "
        f"{number(abs(dB), 'B_change')} {'longer' if dB >= 0 else 'shorter'} ({_pct(q.B_s, g.B_s)}). Its standard "
        f"errors are {number(q.A_stderr, 'A_stderr')} and {number(q.B_stderr, 'B_stderr')}: the differences are "
        f"{number(abs(dA) / q.A_stderr, 'ratio')} and {number(abs(dB) / q.B_stderr, 'ratio')} standard errors.")
    out.append(_standard_errors({"A": abs(dA) / q.A_stderr, "B": abs(dB) / q.B_stderr}))
    return Text(" ".join(out))


def misfit(lab: Any, early_s: float) -> Text:
    """Where the design's model misses the step test: the share of the squared residual early in the drive.

    Parameters
    ----------
    lab : labkit.lab.Lab
    early_s : float
        Length of the early window after the drive starts, s.

    Returns
    -------
    Text
    """
    from labkit.fit import fit_curve

    if lab.step is None:
        return Text("Without a step test the model cannot be set against a logged curve here; chapters 6 and 7 "
                    "set the whole design against the logged runs.")
    curve = _given_curve(lab) if lab.plant_given else fit_curve(lab.step, lab.fit)
    share, early = number(100.0 * curve.share_before(early_s), "percent"), number(early_s, "T")
    if curve.share_before(early_s) > 0.5:
        return Text(f"Most of the misfit of the design's model lies in the first {early} of the drive: {share} of "
                    "its sum of squared residuals. There the motor runs through the gearbox's play and then takes "
                    "up the arm, a motion that no first-order model can follow.")
    return Text(f"The misfit of the design's model is spread over the drive: the first {early} hold {share} of "
                "its sum of squared residuals.")


_CHOICE_ROWS = (("A (counts/s/V)", "A"), ("B (s)", "B"), ("plant pole a", "a"), ("z1 (zero at −z1)", "z1"),
                ("c0 (V per rad/s)", "c0"), ("c1 (V per rad/s)", "c1"), ("a2", "a2"), ("K (1/s)", "K"))


def plant_choice_table(lab: Any) -> Table:
    """The design made with each plant the lab has, side by side, with the changes from the one it uses.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Table
        One column per plant (the design's first), then one column of relative changes per other plant.
    """
    from labkit.lab import plant_choices

    designs = plant_choices(lab)
    names = list(designs)
    vals = {k: values(d) for k, d in designs.items()}
    header = ["quantity", f"{_PLANT_NAMES[names[0]]} (used)", *(_PLANT_NAMES[k] for k in names[1:])]
    header += [f"change, {_PLANT_NAMES[k]} (%)" for k in names[1:]]
    rows = []
    for label, key in _CHOICE_ROWS:
        cells = [getattr(vals[k], key) for k in names]
        ref = cells[0].value
        rows.append([label, *cells, *(_pct(c.value, ref, "rel_change") for c in cells[1:])])
    return table(header, rows)


def plant_choice_summary(lab: Any) -> Text:
    """How far the choice of plant carries into the design, against the tolerance of the run test (chapter 6).

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Text
    """
    from labkit.lab import plant_choices
    from labkit.verdict import TOLERANCE

    designs = plant_choices(lab)
    names = list(designs)
    if len(names) == 1:
        return Text("With one plant only there is no other design to compare.")
    used = designs[names[0]]
    changes, within, beyond = [], [], []
    for other in names[1:]:
        d = designs[other]
        c0 = d.inner.c0 / used.inner.c0 - 1.0
        ba = (d.plant.B_s / d.plant.A_counts_per_s_per_V) / (used.plant.B_s / used.plant.A_counts_per_s_per_V) - 1.0
        follows = abs(c0 - ba) <= 0.1 * abs(ba)
        changes.append(
            f"{'Designing' if not changes else 'designing'} with {_PLANT_OBJECTS[other]} instead changes c0 by "
            f"{number(100.0 * c0, 'rel_change')} "
            + (f"(nearly as much as B/A, {number(100.0 * ba, 'rel_change')})" if follows
               else f"(B/A by {number(100.0 * ba, 'rel_change')})")
            + f" and K by {_pct(d.outer.K_break, used.outer.K_break, 'rel_change')}")
        (within if abs(c0) <= TOLERANCE else beyond).append(other)
    tol = number(100.0 * TOLERANCE, "percent")
    test = f"the {tol} by which the run test of chapter 6 lets a run's law differ in gain from a design"
    one = len(names) == 2
    that, be, it = ("That change", "is", "it") if one else ("Both changes", "are", "either")
    if not beyond:
        verdict = (f"{that} of c0 {be} within {test}: by its gain, a run made with {it} could hardly be told "
                   "from one made with the design.")
    elif not within:
        verdict = f"{that} of c0 {be} more than {test}: a run made with {it} would not pass as made with the design."
    else:
        verdict = (f"The change with {_PLANT_OBJECTS[within[0]]} is within {test}, the change with "
                   f"{_PLANT_OBJECTS[beyond[0]]} more than that: a run could tell the second from the design, "
                   "hardly the first.")
    return Text("; ".join(changes) + ". " + verdict)


def zoh_terms(lab: Any) -> Equation:
    """The terms of the closed-form ZOH plant with the lab's numbers: x = T/B, p, q, z1 = q/p and g.

    Parameters
    ----------
    lab : labkit.lab.Lab or labkit.design.Design

    Returns
    -------
    Equation
    """
    p = _design(lab).plant
    v = values(lab)
    x = p.T_s / p.B_s
    pp = p.gv / p.Kv_rad_per_s_per_V * x  # g = Kv·p/x, kept to full precision by labkit.plant
    qq = p.z1 * pp
    T, B = (number(y, sig=4, trim=True).latex for y in (p.T_s, p.B_s))
    lines = [
        f"x = T/B = {T}/{B} = {number(x, 'x').latex}, \\qquad a = e^{{-x}} = {v.a.latex}",
        (f"p = x - 1 + e^{{-x}} = {number(pp, 'pq').latex}, \\qquad "
         f"q = 1 - e^{{-x}} - x\\,e^{{-x}} = {number(qq, 'pq').latex}"),
        f"z_1 = q/p = {v.z1.latex}, \\qquad g = K_v\\,p/x = {v.g.latex}",
    ]
    return together(*(Equation(line) for line in lines))


def step_test(lab: Any) -> Text:
    """What the lab's design step test is, in a sentence or two (its file, its sampling, whether it is virtual).

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Text
    """
    if lab.step is None:
        return Text("This lab gives A and B directly and names no step test, so there is no logged curve "
                    "to read them from.")
    out = (f"This lab's step test is {lab.config.design.step_file.name}, {len(lab.step.data)} rows sampled every "
           f"{number(lab.step.sample_time_s, 'T')}.")
    if lab.virtual_step:
        out += " It is one of the virtual rig's shipped files: the model's output, not a measurement."
    if lab.plant_given:
        out += (" This lab gives A and B directly, so the step test is read here only to compare them with "
                "what it shows.")
    return Text(out)


def zoh_agreement(check: Any) -> Text:
    """How closely python-control's c2d agrees with the closed-form ZOH plant, in words.

    Parameters
    ----------
    check : labkit.plant.ZohCheck

    Returns
    -------
    Text
    """
    gap = check.largest_gap
    said = ("Its zero and poles differ from the closed form's, and its gain relatively, by at most "
            f"{number(gap, 'tiny')}")
    if gap < 1e-9:
        return Text(said + ": rounding error in the last digits of the arithmetic.")
    shown = 0.5 * 10.0 ** -_POLE.decimals
    where = "less than the last digit shown" if gap < shown else "enough to change the digits shown"
    return Text(said + f", {where}. The sample is so short beside B that c2d's numerical route loses digits; "
                "the closed form does not.")


# --- chapter 7: Part B, the same controller on another arm


def verdict(v: Any) -> Text:
    """The verdict on a run (:class:`labkit.verdict.Verdict`) as the book says it: the answer, then its reasons.

    Parameters
    ----------
    v : labkit.verdict.Verdict

    Returns
    -------
    Text
        "The run was made with this design." or "The run was not made with this design.",
        followed by the verdict's reasons.
    """
    head = "The run was made with this design." if v.made_with_design else "The run was not made with this design."
    return Text(" ".join((head, *v.reasons)))


def controller_used(part: Any) -> Text:
    """Which controller a Part's simulations run: the design's, or the one estimated from the run.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Text
    """
    if part.made_with_design:
        return Text("The simulations of this chapter therefore run this design's controller.")
    return Text("The simulations of this chapter therefore run the controller estimated from the run itself "
                "(what the rig ran), not this design's.")


def run_source(part: Any) -> Text:
    """Where a Part's run comes from: one of the workbook's virtual-rig files, or a measurement.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Text
    """
    from labkit.rig import shipped_run_arm_mm

    name = part.config.run_file.name
    made_on = shipped_run_arm_mm(part.config.existing_run_file())
    if made_on is not None:
        text = (f"{name} is one of the files shipped with the workbook: the virtual rig made it, with the "
                f"report's controller on the {number(made_on, 'arm')} arm, so the \u201cexperiment\u201d of this "
                "chapter is the model's output, not a measurement.")
        if made_on != part.arm_mm:
            text += (f" This lab says the run was made on the {number(part.arm_mm, 'arm')} arm: the simulations "
                     "below run on that arm, not on the one that made the file.")
        return Text(text)
    return Text(f"{name} is not one of the workbook's virtual-rig files: it is taken to be a measurement on the rig.")


def replay_gap(part: Any) -> Text:
    """How far the virtual rig and the linear model are from a Part's run, worded for a virtual or a real run.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Text
    """
    from labkit.rig import shipped_run_arm_mm

    gs = part.gap_shares
    full, lin = number(gs.full_rms_counts, "counts"), number(gs.linear_rms_counts, "counts")
    made_on = shipped_run_arm_mm(part.config.existing_run_file())
    if made_on is not None and made_on != part.arm_mm:
        return Text(f"The virtual rig on the {number(part.arm_mm, 'arm')} arm is {full} RMS away from the run, "
                    f"which the same model made on the {number(made_on, 'arm')} arm: that gap is what the arm "
                    f"length alone changes in the model. The linear model is {lin} RMS away.")
    if made_on is not None:
        differ = "other encoder phases, the slip phase estimated from the file" + (
            "" if part.made_with_design else ", the controller estimated from it")
        return Text(f"The virtual rig follows the run to {full} RMS, but the run is the virtual rig's own output, "
                    f"so this compares the model with itself ({differ}): it says nothing about a real rig. The "
                    f"linear model is {lin} RMS away.")
    return Text(f"The virtual rig follows the run to {full} RMS; the linear model is {lin} RMS away.")


def arm_plant(part: Any, design: bool = False) -> Equation:
    """A Part's velocity plant at the run's sample time: its arm's (``G_{v,B}``) or the design's (``G_v``).

    Parameters
    ----------
    part : labkit.lab.Part
    design : bool
        The design plant instead of the arm's own.

    Returns
    -------
    Equation
    """
    plant = part.design_plant if design else part.plant
    lhs = "G_v(z)" if design else f"G_{{v,{part.name}}}(z)"
    return Equation(tf_latex(plant.Gv_z, lhs=lhs, form="zpk", gain=FORMATS["g"]))


#: The step fits' methods in words.
_FIT_NAMES = MappingProxyType({"graphical": "graphical", "lsq": "least-squares"})


def arm_plant_text(part: Any) -> Text:
    """Where a Part's plant comes from: its own step test, the design's, or none.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Text
    """
    arm = number(part.arm_mm, "arm")
    if not part.own_step:
        return Text(f"This lab names no step test for Part {part.name}'s arm ({arm}), so that arm has no plant of its "
                    "own here: the linear simulations below use the design plant for it, and only the run and the "
                    "virtual rig see the other arm.")
    lab = part.lab
    method = _FIT_NAMES["graphical" if lab.plant_given else lab.config.design.fit]  # as labkit.lab.Part.fit fits
    f = part.fit
    same = (f.A_counts_per_s_per_V, f.B_s) == (lab.A, lab.B)
    text = (f"The step test {part.config.step_file.name} of the {arm} arm, fitted by the {method} method, "
            f"gives A = {number(f.A_counts_per_s_per_V, 'A')} and B = {number(f.B_s, 'B')}.")
    if same:
        text += " That is the design's own fit, so this arm's plant is the design plant."
    return Text(text)


def controller_equation(controller: Any, T_s: float) -> Equation:
    """The controller a Part's simulations run, factored: ``G_c(z) = c0 z (z − zc)/((z − 1)(z + a2))``.

    Parameters
    ----------
    controller : labkit.law.RigController
    T_s : float
        Its sample time, s.

    Returns
    -------
    Equation
    """
    import control

    c = controller
    tf = control.tf([c.c0, c.c1, 0.0], [1.0, -c.a1, -c.a2], T_s)
    return Equation(tf_latex(tf, lhs="G_c(z)", form="zpk", gain=FORMATS["c0"]))


def _roots_text(roots: Sequence[complex], f: Format = _POLE) -> str:
    """``0.95116 ± 0.01792j, 0.76503, 0`` (a pair once, a repeated real root with "(twice)")."""
    out: list[str] = []
    last: complex | None = None
    for r in roots:
        if r.imag < 0:
            continue
        if r.imag > 0:
            out.append(f"{format_text(r.real, f)} ± {format_text(r.imag, f)}j")
        elif last is not None and last.imag == 0 and abs(last - r) <= 1e-6:
            out[-1] = out[-1].removesuffix(" (twice)") + " (twice)"
        else:
            out.append("0" if abs(r) <= 1e-9 else format_text(r.real, f))
        last = r
    return ", ".join(out) if out else "none"


def pole_table(part: Any) -> Table:
    """The linear position loop's poles and zeros, with the Part's controller, on the design plant and on the arm's.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Table
        Also the time constant of the envelope and the damping ratio of the slowest complex
        pair (– when all poles are real).
    """
    rows = []
    for name, lp in (("design plant", part.design_plant_poles), (f"Part {part.name}'s arm", part.poles)):
        pair = next((p for p in lp.poles if p.imag > 0), None)
        tau = None if pair is None else number(lp.time_constant_s(pair), "cl_tau")
        zeta = None if pair is None else number(lp.damping_ratio(pair), "ratio")
        rows.append((name, _roots_text(lp.poles), _roots_text(lp.zeros), tau, zeta))
    return table(("plant", "closed-loop poles", "closed-loop zeros", "complex pair: time constant (ms)",
                  "complex pair: damping ratio"), rows)


def overshoot(measures: Sequence[Any]) -> Text:
    """The largest overshoot of a signal's steps, as a phrase: ``overshoots by up to 0.22 % (6.8 counts)``.

    Parameters
    ----------
    measures : sequence of labkit.metrics.StepMetrics

    Returns
    -------
    Text
        "does not overshoot by as much as half a count" when no step overshoots by that much.
    """
    from labkit.metrics import overshoot_counts

    counts = [overshoot_counts(m) for m in measures]
    i = int(np.argmax(counts))
    if counts[i] < OVERSHOOT_NOISE_COUNTS:
        return Text("does not overshoot by as much as half a count")
    return Text(f"overshoots by up to {number(measures[i].overshoot_pct, 'percent')} "
                f"({number(counts[i], 'counts')}, step {_step_name(measures[i])})")


def _step_name(m: Any) -> str:
    return f"{m.setpoint_from_counts:.0f} → {m.setpoint_to_counts:.0f}"


def _paired(a: Sequence[Any], b: Sequence[Any]) -> list[tuple[Any, Any, int, int]]:
    """Steps of two runs that are the same step (same time and set points), with their indices."""
    key = {(round(m.t_step_s, 9), m.setpoint_from_counts, m.setpoint_to_counts): i for i, m in enumerate(a)}
    out = []
    for j, m in enumerate(b):
        i = key.get((round(m.t_step_s, 9), m.setpoint_from_counts, m.setpoint_to_counts))
        if i is not None:
            out.append((a[i], m, i, j))
    return out


def _ms(x: float | None) -> Number | None:
    return None if x is None else number(x, "time_ms")


def arm_table(part: Any) -> Table:
    """Step by step, the other Part's run against this one: time at the drive limit and rise time.

    Parameters
    ----------
    part : labkit.lab.Part
        Part B (compared with Part A), or the reverse.

    Returns
    -------
    Table
        One row per step the two runs share (same time and set points).
    """
    o = part.other
    names = (o.name, part.name)
    header = ("step (counts)", *(f"at the limit, Part {n} (ms)" for n in names),
              *(f"rise time, Part {n} (ms)" for n in names))
    rows = [(_step_name(ma), _ms(o.limit_s[i]), _ms(part.limit_s[j]), _ms(ma.rise_time_s), _ms(mb.rise_time_s))
            for ma, mb, i, j in _paired(o.steps.experiment, part.steps.experiment)]
    return table(header, rows)


def _faster(a: Any, b: Any) -> bool | None:
    """Whether b rises faster than a, at the digits the book shows (None: a tie, or a rise time missing)."""
    if a.rise_time_s is None or b.rise_time_s is None:
        return None
    ta, tb = (float(number(m.rise_time_s, "time_ms").bare) for m in (a, b))
    return None if ta == tb else tb < ta


def _how_many(k: int, n: int) -> str:
    return "every step" if k == n else ("no step" if k == 0 else f"{k} of the {n} steps")


def _ties(pairs: Sequence[Any]) -> str:
    """`` (and as fast, to the digits shown, on 1)`` for the steps whose rise times show the same, else ``""``."""
    n = sum(1 for a, b, *_ in pairs if a.rise_time_s is not None and b.rise_time_s is not None and _faster(a, b) is None)
    return f" (and as fast, to the digits shown, on {n})" if n else ""


def arm_text(part: Any) -> Text:
    """What the two runs and the models say about which arm is faster, step by step, and why.

    Parameters
    ----------
    part : labkit.lab.Part
        Part B (compared with Part A), or the reverse.

    Returns
    -------
    Text
    """
    o, n = part.other, part.name
    lin, lin_d = part.steps.linear[0].rise_time_s, part.steps.linear_design_plant[0].rise_time_s
    out = []
    same = (part.plant.a, part.plant.gv) == (part.design_plant.a, part.design_plant.gv)
    if same and lin is not None:
        out.append(f"In the linear model Part {n}'s plant is the design plant, so the model cannot tell the arms "
                   f"apart: its loop rises in {number(lin, 'time_ms')} on every step.")
    elif lin is not None and lin_d is not None:
        ahead = _faster(part.steps.linear_design_plant[0], part.steps.linear[0])
        word = {True: "faster", False: "slower", None: "as fast, to the digits shown"}[ahead]
        out.append(f"In the linear model, with the controller of this chapter, the loop rises in "
                   f"{number(lin, 'time_ms')} on Part {n}'s plant and in {number(lin_d, 'time_ms')} on the design "
                   f"plant, on every step (a linear loop's rise time does not depend on the step's size): there "
                   f"Part {n}'s arm is {word}.")
    pairs = [p for p in _paired(o.steps.experiment, part.steps.experiment)
             if p[0].rise_time_s is not None and p[1].rise_time_s is not None]
    if not pairs:
        out.append(f"The runs of Part {o.name} and Part {n} share no step that both complete, so they cannot be "
                   "compared step by step.")
        return Text(" ".join(out))
    fast = [p for p in pairs if _faster(p[0], p[1]) is True]
    slow = [p for p in pairs if _faster(p[0], p[1]) is False]
    arms = f"the {number(part.arm_mm, 'arm')} arm against the {number(o.arm_mm, 'arm')} one"
    out.append(f"On the rig, Part {n}'s run ({arms}) rises faster than Part {o.name}'s on "
               f"{_how_many(len(fast), len(pairs))}{_ties(pairs)}.")
    if fast and slow:
        at_fast = [part.limit_s[j] for *_, j in fast]
        at_slow = [part.limit_s[j] for *_, j in slow]
        if min(at_fast) > max(at_slow):
            out.append(f"Those are the steps on which its drive sits longest at the ±{PWM_LIMIT} limit: at least "
                       f"{number(min(at_fast), 'time_ms')}, against at most {number(max(at_slow), 'time_ms')} on the "
                       "others.")
        elif max(at_fast) < min(at_slow):
            out.append(f"Those are the steps on which its drive sits least at the ±{PWM_LIMIT} limit: at most "
                       f"{number(max(at_fast), 'time_ms')}, against at least {number(min(at_slow), 'time_ms')} on the "
                       "others.")
        else:
            out.append(f"Those are not simply the steps on which its drive sits longest, or least, at the "
                       f"±{PWM_LIMIT} limit.")
    out.append(_clip_text(part))
    return Text(" ".join(out))


def _clip_text(part: Any) -> str:
    """What the virtual rig shows on both arms with and without the clip (:attr:`labkit.lab.Part.clip_check`)."""
    from labkit.rig import FULL

    c = part.clip_check
    if part.arm_mm == part.other.arm_mm:
        return "The two Parts' arms have the same length, so the virtual rig cannot tell them apart."
    counts = []
    for sw in c.switches:
        pairs = [p for p in _paired(c.measures(part.other.arm_mm, switches=sw), c.measures(part.arm_mm, switches=sw))
                 if p[0].rise_time_s is not None and p[1].rise_time_s is not None]
        counts.append((sum(1 for p in pairs if _faster(p[0], p[1]) is True), len(pairs), _ties(pairs)))
    (k_on, n_on, t_on), (k_off, n_off, t_off) = counts if c.switches[0] == FULL else counts[::-1]
    text = (f"The virtual rig with the same controller and set points puts Part {part.name}'s arm ahead on "
            f"{_how_many(k_on, n_on)}{t_on} with the ±{PWM_LIMIT} clip, and on {_how_many(k_off, n_off)}{t_off} "
            "without it.")
    if k_off == 0 < k_on:
        text += f" So in the model it is the clip that puts Part {part.name}'s arm ahead on those steps."
    elif k_on < k_off == n_off:
        text += f" So in the model it is the clip that puts Part {part.name}'s arm behind on the other steps."
    return text


def clip_table(part: Any) -> Table:
    """Rise times of the virtual rig on both Parts' arms, with and without the ±126 clip, step by step.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Table
    """
    from labkit.rig import FULL

    c = part.clip_check
    arms = (part.other.arm_mm, part.arm_mm)
    cols = [(sw, a) for sw in sorted(c.switches, key=lambda s: s != FULL) for a in arms]
    header = ("step (counts)", *(f"{number(a, 'arm')}, {'with' if sw == FULL else 'without'} clip (ms)"
                                 for sw, a in cols))
    measures = [c.measures(a, switches=sw) for sw, a in cols]
    return table(header, [(_step_name(ms[0]), *(_ms(m.rise_time_s) for m in ms)) for ms in zip(*measures)])


def sweep_text(sweep: Any) -> Text:
    """What the robustness sweep shows (:class:`labkit.rig.Sweep`), every claim computed from it.

    Parameters
    ----------
    sweep : labkit.rig.Sweep

    Returns
    -------
    Text
    """
    from labkit.metrics import overshoot_counts
    from labkit.rig import FULL

    s = sweep
    i = s.switches.index(FULL)
    os_, st, err = s.overshoot_counts[i], s.settling_s[i], s.final_error_counts[i]
    n = os_.size

    def where(j: int, k: int) -> str:
        play = s.play_factors[j]
        return f"{number(s.arms_mm[k], 'arm')} arm, " + (
            "no gear play" if play == 0 else f"{number(play, 'gear')} × the calibrated play")

    unsettled = int(np.count_nonzero(np.isnan(st)))
    if unsettled:
        j, k = (int(x) for x in np.argwhere(np.isnan(st))[0])
        text = (f"{unsettled} of the {n} runs do not settle within the ±2 % band by the end of some step "
                f"(the first: {where(j, k)}).")
    else:
        j, k = np.unravel_index(int(np.nanargmax(st)), st.shape)
        text = (f"Every one of the {n} runs settles within the ±2 % band at every step, the slowest in "
                f"{number(st[j, k], 'time_ms')} ({where(j, k)}), and ends every step within "
                f"{number(np.max(err), 'counts')} of its set point.")
    j, k = np.unravel_index(int(np.argmax(os_)), os_.shape)
    worst = number(os_[j, k], "counts")
    overshoots = bool(os_[j, k] >= OVERSHOOT_NOISE_COUNTS)
    if not overshoots:
        text += " No run overshoots by as much as half a count."
    else:
        m = max(s.steps[i][j][k], key=overshoot_counts)
        text += (f" The largest overshoot is {worst}, {number(m.overshoot_pct, 'percent')} "
                 f"of the step {_step_name(m)} ({where(j, k)}).")
    if s.play_factors.count(1.0):
        j = s.play_factors.index(1.0)
        lo, hi = st[j, 0], st[j, -1]
        if not (np.isnan(lo) or np.isnan(hi)):
            text += (f" With the calibrated play, the longest settling time goes from {number(lo, 'time_ms')} on the "
                     f"{number(s.arms_mm[0], 'arm')} arm to {number(hi, 'time_ms')} on the "
                     f"{number(s.arms_mm[-1], 'arm')} arm.")
    span = f"the {number(s.arms_mm[0], 'arm').bare}–{number(s.arms_mm[-1], 'arm')} arms"
    if unsettled:
        text += (f" So in the model the controller does not bring every one of {span} to rest within the band "
                 "with every amount of play.")
    else:
        text += (f" So in the model the controller brings every one of {span} to rest within the band, with "
                 "any of these amounts of play, " + (f"overshooting by {worst} at most." if overshoots else
                                                     "without overshooting by as much as half a count."))
    return Text(text)


@dataclass(frozen=True)
class Note:
    """A titled admonition, shown as MyST Markdown in both renderers (the output of a code cell).

    Attributes
    ----------
    title : str
    body : str
        MyST Markdown; math between ``$`` signs.
    """

    title: str
    body: str

    def _repr_markdown_(self) -> str:
        return f"```{{admonition}} {self.title}\n{self.body}\n```"

    def __repr__(self) -> str:
        return self._repr_markdown_()


def report_plant_note(part: Any) -> Note | None:
    """The note on the report's printed Part B plant, when the Part is on the report's Part B arm (else None).

    The report prints g(z + z1)/(z(z − a)) for the 335 mm arm at T = 8 ms; a zero-order
    hold ties the zero to the pole (:func:`labkit.plant.zoh_consistency`), and the printed
    zero is not the one its pole implies.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Note or None
    """
    from labkit.plant import REPORT_PART_B_PLANT as R, zoh_consistency

    if part.arm_mm != R["arm_mm"]:
        return None
    c = zoh_consistency(R["g"], R["z1"], R["a"], R["T_s"])
    printed = f"G_{{v,B}}(z) = \\dfrac{{{R['g']}\\,(z + {R['z1']:.4f})}}{{z\\,(z - {R['a']})}}"
    # inline math: display math in a cell's output would be numbered in JupyterLab but not in the book
    body = (f"For the {number(R['arm_mm'], 'arm')} arm at $T$ = {number(R['T_s'], 'T')} the report prints "
            f"${printed}$. "
            "A zero-order hold does not give this pair. Its pole and its zero both follow from $T/B$: a pole at "
            f"{R['a']} means $B$ = {number(c.B_s, 'B')}, and a ZOH plant with that $B$ has its zero at "
            f"$-{number(c.z1_zoh, 'z1').latex}$, not at $-{R['z1']:.4f}$.")
    if part.own_step:
        body += (f" The fit of this lab's step test of the arm gives $B$ = {number(part.fit.B_s, 'B')}; the plant "
                 "above is computed from it, so its zero and its pole belong together.")
    return Note("The report's Part B plant", body)


def rise_against_linear(part: Any) -> Text:
    """How the run's rise times compare with the linear model's on the Part's arm, over every step both complete.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Text
    """
    pairs = [(e, m) for e, m, *_ in _paired(part.steps.experiment, part.steps.linear)
             if e.rise_time_s is not None and m.rise_time_s is not None]
    if not pairs:
        return Text("The run and the linear model share no step that both complete.")
    slower = sum(1 for e, m in pairs if _faster(e, m) is True)  # the linear model ahead: the run slower
    faster = sum(1 for e, m in pairs if _faster(e, m) is False)

    def span(times: list[float]) -> str:
        lo, hi = number(min(times), "time_ms"), number(max(times), "time_ms")
        return str(lo) if lo.bare == hi.bare else f"{lo.bare}–{hi}"

    how = ("faster than" if faster == len(pairs) else "more slowly than")
    where = "on every step" if len(pairs) in (slower, faster) else f"on {_how_many(slower, len(pairs))}"
    return Text(f"The run rises {how} the linear model on Part {part.name}'s plant {where}: in "
                f"{span([e.rise_time_s for e, _ in pairs])}, against {span([m.rise_time_s for _, m in pairs])}.")


def arm_range(part: Any) -> Text:
    """Whether a Part's arm is within the lengths the virtual rig was calibrated on.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Text
    """
    from labkit.rig import ARM_RANGE_MM

    lo, hi = (number(a, "arm") for a in ARM_RANGE_MM)
    arm = number(part.arm_mm, "arm")
    if ARM_RANGE_MM[0] <= part.arm_mm <= ARM_RANGE_MM[1]:
        return Text(f"Part {part.name}'s arm, {arm}, is within the {lo.bare}–{hi} the virtual rig was calibrated on.")
    return Text(f"Part {part.name}'s arm, {arm}, is outside the {lo.bare}–{hi} the virtual rig was calibrated on: "
                "there the model extrapolates, and its results are less certain.")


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
