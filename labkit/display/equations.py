"""Equations with a lab's numbers, written as LaTeX (the only place that writes LaTeX).

Transfer functions (:func:`transfer_function`, :func:`tf_latex`), the design's numbers in
their formats (:func:`values`) and its equations (:func:`equations`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import Any

import numpy as np

from labkit.display.numbers import FORMATS, Format, Number, POLE, Text, format_latex, number, twice

__all__ = [
    "Equation",
    "tf_latex",
    "transfer_function",
    "together",
    "Values",
    "design_parts",
    "values",
    "Equations",
    "equations",
    "NumberedEquation",
    "Numbered",
    "numbered",
]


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


def _poly_latex(coeffs: Sequence[float], var: str = "z", f: Format = POLE) -> str:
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


def _factors_latex(roots: Iterable[complex], var: str = "z", f: Format = POLE, tol: float = 1e-9) -> str:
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
    # a double real root comes out of np.roots split by rounding into a pair about 1e-8 apart: real
    rs = [complex(r.real, 0.0) if abs(r.imag) <= max(tol, 1e-7 * abs(r)) else complex(r) for r in map(complex, roots)]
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
        pieces.append(f"({_poly_latex([1.0, -2.0 * r.real, abs(r) ** 2], var, f)})")
    out: list[str] = []
    for piece in pieces:  # repeated factors as powers
        if out and out[-1][0] == piece:
            out[-1] = (piece, out[-1][1] + 1)
        else:
            out.append((piece, 1))
    return "\\,".join(p if n == 1 else f"{p}^{{{n}}}" for p, n in out)


def tf_latex(tf: Any, lhs: str | None = None, form: str = "poly", f: Format = POLE, gain: Format | None = None) -> str:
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
        top = _poly_latex(num / den[0], var, f)
        bottom = _poly_latex(den / den[0], var, f)
        body = top if bottom == "1" else f"\\frac{{{top}}}{{{bottom}}}"
    elif form == "zpk":
        k = format_latex(num[0] / den[0], gain or Format(sig=5))
        top = _factors_latex(np.roots(num) if len(num) > 1 else [], var, f)
        bottom = _factors_latex(np.roots(den) if len(den) > 1 else [], var, f)
        top = f"{k}\\,{top}" if top else k
        body = f"\\frac{{{top}}}{{{bottom}}}" if bottom else top
    else:
        raise ValueError(f"form must be 'poly' or 'zpk', got {form!r}")
    return f"{lhs} = {body}" if lhs else body


#: Left-hand sides a chapter can name for :func:`transfer_function` (so it writes no LaTeX).
_LEFT_SIDES: Mapping[str, str] = MappingProxyType({
    "Gp(s)": "G_p(s)", "Gp(z)": "G_p(z)", "Gv(z)": "G_v(z)", "Gv,B(z)": "G_{v,B}(z)", "F(z)": "F(z)", "Gc(z)": "G_c(z)", "G(z)": "G(z)",
    "closed speed loop": "\\frac{G_c(z)\\,G_v(z)}{1 + G_c(z)\\,G_v(z)}",
    # the speed loop's drive per speed request, and its speed per volt of disturbance at the plant's input
    "M/Ωref": "\\frac{M(z)}{\\Omega_{\\mathrm{ref}}(z)} = \\frac{G_c(z)}{1 + G_c(z)\\,G_v(z)}",
    "Ω/D": "\\frac{\\Omega(z)}{D(z)} = \\frac{G_v(z)}{1 + G_c(z)\\,G_v(z)}",
    # the closed position loop
    "Y/R": "\\frac{Y(z)}{R(z)} = \\frac{K\\,G(z)}{1 + K\\,G(z)}",
})


def transfer_function(tf: Any, lhs: str | None = None, form: str = "poly", gain: str | None = None) -> Equation:
    """A python-control transfer function as an :class:`Equation` (see :func:`tf_latex`).

    Parameters
    ----------
    tf : control.TransferFunction
    lhs : str, optional
        Left-hand side: a key of :data:`_LEFT_SIDES` (``"Gc(z)"``, ``"closed speed loop"``).
    form : {"poly", "zpk"}
    gain : str, optional
        The kind of quantity the ``"zpk"`` gain is (a key of :data:`FORMATS`, e.g. ``"b0"``),
        so that it is written as that quantity is everywhere else.

    Returns
    -------
    Equation
    """
    if lhs is not None and lhs not in _LEFT_SIDES:
        raise ValueError(f"lhs={lhs!r}: expected one of {', '.join(_LEFT_SIDES)}")
    side = _LEFT_SIDES[lhs] if lhs is not None else None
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
class Values:
    """The design's numbers, each as a :class:`Number` in its book format (``v.K``, ``v.zp``).

    Made from a whole design, or from one step of it (:func:`values`): the numbers of the
    steps not given are None.

    Attributes
    ----------
    A, B : Number
        The plant's speed gain (counts/s/V) and time constant (s).
    Kv : Number
        A·2π/8192, rad/s/V.
    T, tau : Number
        Sample time and the speed loop's time constant (shown in ms).
    gear : Number
        Gear ratio N.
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
    a: Number
    z1: Number
    g: Number
    gpz: Number
    tau: Number | None = None
    zp: Number | None = None
    b0: Number | None = None
    a1: Number | None = None
    a2: Number | None = None
    c0: Number | None = None
    c1: Number | None = None
    gear: Number | None = None
    k: Number | None = None
    K: Number | None = None
    two_K: Number | None = None
    zb: Number | None = None
    cl_tau: Number | None = None


def design_parts(x: Any) -> tuple[Any, Any, Any]:
    """(plant, speed loop, position loop) of a lab, a design or one step of it; the steps not given are None.

    Parameters
    ----------
    x : labkit.lab.Lab, labkit.design.Design, labkit.design.OuterLoop, labkit.design.InnerDesign or labkit.plant.VelocityPlant

    Returns
    -------
    tuple
        (VelocityPlant, InnerDesign or None, OuterLoop or None).
    """
    x = getattr(x, "design", x)
    if hasattr(x, "outer") and hasattr(x, "plant"):  # a Design
        return x.plant, x.inner, x.outer
    if hasattr(x, "k_outer"):  # an OuterLoop
        return x.inner.plant, x.inner, x
    if hasattr(x, "zp") and hasattr(x, "plant"):  # an InnerDesign
        return x.plant, x, None
    if hasattr(x, "gv") and hasattr(x, "z1"):  # a VelocityPlant (asked without making its transfer functions)
        return x, None, None
    raise TypeError(f"expected a lab, a design, a loop or a plant, got {type(x).__name__}")


def values(lab: Any) -> Values:
    """Every number of a lab's design (or of one step of it: a plant, a speed loop, a position loop), in the book's format.

    Parameters
    ----------
    lab : labkit.lab.Lab, labkit.design.Design, labkit.design.OuterLoop, labkit.design.InnerDesign or labkit.plant.VelocityPlant

    Returns
    -------
    Values
        The numbers of the steps the argument does not hold are None.
    """
    p, i, o = design_parts(lab)
    raw = {"A": p.A_counts_per_s_per_V, "B": p.B_s, "Kv": p.Kv_rad_per_s_per_V, "T": p.T_s, "a": p.a, "z1": p.z1,
           "g": p.gv, "gpz": p.gv * p.T_s}
    if i is not None:
        raw.update({"tau": i.tau_s, "zp": i.zp, "b0": i.b0, "a1": i.a1, "a2": i.a2, "c0": i.c0, "c1": i.c1})
    if o is not None:
        raw.update({"gear": o.gear_ratio, "k": o.k_outer, "K": o.K_break, "zb": o.z_break, "cl_tau": o.closed_loop_tau_s})
    shown = {name: number(x, name) for name, x in raw.items()}
    if o is not None:
        shown["two_K"] = twice(shown["K"])
    return Values(**shown)


@dataclass(frozen=True)
class Equations:
    """The design's equations with the lab's numbers (``eq.Gc``), each an :class:`Equation`.

    Attributes
    ----------
    Gp_s, Gp_z, Gv_z : Equation
        The continuous plant, its ZOH equivalent and the velocity plant.
    model : Equation
        The motor's speed (counts/s) after a step of V volts, from A and B: the first-order model.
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
    model: Equation | None = None
    zp: Equation | None = None
    b0: Equation | None = None
    F: Equation | None = None
    Gc: Equation | None = None
    Gc_factored: Equation | None = None
    law: Equation | None = None
    G: Equation | None = None
    zb: Equation | None = None
    K: Equation | None = None


def equations(lab: Any) -> Equations:
    """A lab's design equations (or those of one step of it), written with its numbers in the book's formats.

    Parameters
    ----------
    lab : labkit.lab.Lab, labkit.design.Design, labkit.design.OuterLoop, labkit.design.InnerDesign or labkit.plant.VelocityPlant

    Returns
    -------
    Equations
        The equations of the steps the argument does not hold are None.
    """
    p, i, o = design_parts(lab)
    v = values(lab)
    T, B = (number(x, sig=4, trim=True).latex for x in (v.T.value, v.B.value))
    z1 = _plus(v.z1)
    gv = f"{v.g.latex}\\,(z {z1})"
    a = _plus(number(-v.a.value, "a"))
    eqs = {
        "Gp_s": f"G_p(s) = \\frac{{{v.Kv.latex}}}{{s\\,(1 + {B}\\,s)}}",
        "Gp_z": f"G_p(z) = \\frac{{{v.gpz.latex}\\,(z {z1})}}{{(z - 1)\\,(z {a})}}",
        "Gv_z": f"G_v(z) = \\frac{{{gv}}}{{z\\,(z {a})}}",
        "a": f"a = e^{{-T/B}} = e^{{-{T}/{B}}} = {v.a.latex}",
        "model": f"\\omega(t) = {v.A.latex}\\,V\\,\\big(1 - e^{{-t/{B}}}\\big)",
    }
    if i is not None:
        tau = number(v.tau.value, sig=4, trim=True).latex
        zp = _plus(number(-v.zp.value, "zp"))
        eqs.update({
            "zp": f"z_p = e^{{-T/\\tau}} = e^{{-{T}/{tau}}} = {v.zp.latex}",
            "b0": f"b_0 = \\frac{{1 - z_p}}{{1 + z_1}} = \\frac{{1 - {v.zp.latex}}}{{1 {z1}}} = {v.b0.latex}",
            "F": f"F(z) = \\frac{{{v.b0.latex}\\,(z {z1})}}{{z\\,(z {zp})}}",
            "Gc": tf_latex(i.Gc, lhs="G_c(z)"),
            "Gc_factored": f"G_c(z) = \\frac{{{v.c0.latex}\\,z\\,(z {a})}}{{(z - 1)\\,(z {_plus(v.a2)})}}",
            "law": (f"\\begin{{aligned}} m(k) &= {v.a1.latex}\\,m(k-1) {_plus(v.a2)}\\,m(k-2) \\\\ "
                    f"&\\quad {_plus(v.c0)}\\,e(k) {_plus(v.c1)}\\,e(k-1) \\end{{aligned}}"),
        })
    if o is not None:
        zp = _plus(number(-v.zp.value, "zp"))
        eqs.update({
            "G": f"G(z) = \\frac{{{v.k.latex}\\,(z {z1})}}{{(z - 1)\\,(z {zp})}}",
            "zb": f"z_b = -z_1 + \\sqrt{{(1 + z_1)(z_p + z_1)}} = {v.zb.latex}",
            "K": f"K = \\frac{{(1 - z_b)(z_b - z_p)}}{{\\kappa\\,(z_b + z_1)}} = {v.K.latex}",
        })
    return Equations(**{name: Equation(tex) for name, tex in eqs.items()})


@dataclass(frozen=True)
class NumberedEquation:
    """A displayed equation with its number, ``(3)`` at its right in both renderers (``\\tag``).

    Attributes
    ----------
    equation : Equation
    number : int
    """

    equation: Equation
    number: int

    def _repr_latex_(self) -> str:
        return f"$$ {self.equation.latex} \\tag{{{self.number}}} $$"

    def __repr__(self) -> str:
        return f"{self.equation.latex} ({self.number})"

    @property
    def ref(self) -> Text:
        """The equation's number as the text refers to it: ``(3)``."""
        return Text(f"({self.number})")


@dataclass(frozen=True)
class Numbered:
    """A document's numbered equations, by name (``eqs.Gv_z``, and ``eqs.Gv_z.ref`` in a sentence).

    Attributes
    ----------
    equations : mapping of str to NumberedEquation
    """

    equations: Mapping[str, NumberedEquation]

    def __getattr__(self, name: str) -> NumberedEquation:
        found = object.__getattribute__(self, "equations")
        if name not in found:
            raise AttributeError(f"no numbered equation {name!r} (there are {', '.join(found)})")
        return found[name]


def numbered(**equations: Equation) -> Numbered:
    """Number a document's displayed equations 1, 2, ... in the order given.

    A notebook's code cells cannot number their outputs in JupyterLab, nor can its Markdown refer
    to them, so the numbers are given here, once, in the order the equations are shown, and each
    is typeset with its number (``\\tag``); the text refers to one as ``{eval}`eqs.Gv_z.ref```.

    Parameters
    ----------
    **equations : Equation
        Name → equation, in the order they are shown.

    Returns
    -------
    Numbered
    """
    return Numbered(MappingProxyType({name: NumberedEquation(eq, n) for n, (name, eq) in
                                      enumerate(equations.items(), start=1)}))
