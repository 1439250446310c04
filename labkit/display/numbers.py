"""How the book writes a number, and a sentence.

One :class:`Format` per kind of quantity (:data:`FORMATS`): significant figures or the
decimals a student types into the rig, powers of ten for small and for very large
magnitudes, never a negative zero, and one minus sign: text writes "−" (U+2212, :data:`MINUS`),
as the equations typeset it, LaTeX writes "-". A :class:`Number` is a value with its format;
:func:`change` is a relative change that is 0 when the two values are written alike;
:func:`same` is the one line a chapter shows to say that its own step gives what the lab
computed. :class:`Text` and :class:`Markdown` are shown as they are, in the book and in
JupyterLab alike.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import Any

import numpy as np

from labkit.units import TYPED_DECIMALS, typed_with

__all__ = [
    "MINUS",
    "Format",
    "format_text",
    "format_latex",
    "Number",
    "number",
    "POLE",
    "FORMATS",
    "twice",
    "change",
    "same",
    "Text",
    "with_error",
    "Markdown",
    "and_list",
]


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
#: Superscripts and the minus sign back to plain digits (to read a written number back).
_PLAIN = str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹\u2212", "-0123456789-")

#: The minus sign of the book's text, tables, legends and axis labels (U+2212), as the equations typeset it.
MINUS = "\u2212"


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
    large : float
        Magnitudes at or above this are written that way too (no line of thirty digits for an
        absurd input).
    small_sig : int
        Significant figures of the powers-of-ten form.
    trim : bool
        Drop trailing zeros after the decimal point (``8 ms``, ``38.4``), for the lab's inputs.
    sign : bool
        Write ``+`` before positive numbers (for changes).
    as_typed : bool
        Round to ``decimals`` as the number is typed into the rig (:func:`labkit.units.typed_with`:
        the written number, halves away from zero), not the binary value to the nearest: the
        five numbers typed show the digits typed (0.123455 is written 0.12346).
    """

    sig: int | None = 5
    decimals: int | None = None
    unit: str = ""
    scale: float = 1.0
    small: float = 1e-3
    large: float = 1e7
    small_sig: int = 4
    trim: bool = False
    sign: bool = False
    as_typed: bool = False

    def __post_init__(self) -> None:
        if (self.sig is None) == (self.decimals is None):
            raise ValueError("a Format has either sig or decimals")
        if self.as_typed and self.decimals is None:
            raise ValueError("a Format as typed has decimals")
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
    if mag != 0.0 and (mag < f.small or mag >= f.large):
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
    digits = f"{typed_with(mag, decimals) if f.as_typed else mag:.{decimals}f}"
    if float(digits) >= f.large:  # rounded up to the threshold (9999999.9): the powers-of-ten form
        return _parts(math.copysign(float(digits), value) / f.scale, f)
    if f.trim and "." in digits:
        digits = digits.rstrip("0").rstrip(".")
    zero = float(digits) == 0.0
    sign = "" if zero else ("-" if value < 0 else ("+" if f.sign else ""))
    return sign, digits, None


def format_text(x: Any, f: Format = Format(), unit: bool = True) -> str:
    """``x`` written in format ``f`` as plain text (``3.727 × 10⁻⁵``, ``41 ms``, ``−0.34429``).

    A negative number starts with the minus sign :data:`MINUS`, not a hyphen.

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
    text = sign.replace("-", MINUS) + body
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
    def bare(self) -> Text:
        """The text without the unit (a :class:`Text`: ``{eval}`v.K.bare``` shows it without quotes)."""
        return Text(format_text(self.value, self.format, unit=False))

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


#: Poles and zeros: five decimals.
POLE = Format(sig=None, decimals=5)
#: The coefficients a1, a2, c0, c1 as they are typed into the rig (:data:`labkit.units.TYPED_DECIMALS`).
_TYPED = {n: Format(sig=None, decimals=TYPED_DECIMALS[n], as_typed=True) for n in ("a1", "a2", "c0", "c1")}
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
    "a": POLE,
    "z1": POLE,
    # the lab's inputs
    "T": _MS,
    "tau": _MS,
    "time_ms": Format(sig=3, unit="ms", scale=1e3, trim=True),
    "gear": Format(sig=4, trim=True),
    "arm": Format(sig=3, unit="mm", trim=True),
    # the speed loop
    "zp": POLE,
    "b0": POLE,
    **_TYPED,
    # the position loop
    "k": Format(sig=4, unit="s", small=1e-2),
    # K as the rig takes it (as typed, with TYPED_DECIMALS["K"] decimals); tiny gains, which cannot be
    # typed that way (the design warns), in powers of ten
    "K": Format(sig=None, decimals=TYPED_DECIMALS["K"], unit="1/s", small=10.0 ** -TYPED_DECIMALS["K"], as_typed=True),
    # a gain that is not typed (where the locus re-enters the axis, the stability limit)
    "gain": Format(sig=5, unit="1/s", large=1e5),  # 2.0158 × 10⁵, not 201580: no more digits than it has figures
    "zb": POLE,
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
    "z": POLE,  # a point of the z-plane (the locus's re-entry point, a closed-loop pole)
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

    text = x.bare.translate(_PLAIN)
    if "×" in text:
        mantissa, power = text.split(" × 10")
        doubled = 2 * Decimal(mantissa)
        # in the powers-of-ten form again, even if doubling carried it above the format's threshold
        fmt = replace(x.format, small_sig=len(doubled.as_tuple().digits), small=math.inf)
        return Number(float(doubled.scaleb(int(power))), fmt)
    doubled = 2 * Decimal(text)
    decimals = max(-doubled.as_tuple().exponent, 0)
    return Number(float(doubled), replace(x.format, sig=None, decimals=decimals, trim=False))


class Text(str):
    """A word or a line, shown as it is (no quotes) by ``{eval}`` and as a cell's output.

    ``float()`` of a Text that holds a written number (``−0.34429``, ``3.727 × 10⁻⁵``) reads it back.
    """

    __slots__ = ()

    def __repr__(self) -> str:
        return str(self)

    def __float__(self) -> float:
        return float(str(self).translate(_PLAIN).replace(" × 10", "e").split(" ")[0])


def change(new: Any, old: Any, kind: str = "change", of: str | Format | None = None) -> Number:
    """The relative change from ``old`` to ``new``, in % (a :class:`Number` of format ``kind``).

    Parameters
    ----------
    new, old : number
        The two values (``old`` not zero).
    kind : str
        The format of the change (a key of :data:`FORMATS`: ``"change"``, ``"rel_change"``).
    of : str or Format, optional
        The format the two values are written in (a key of :data:`FORMATS`). When both are
        written alike in it, the change is exactly 0: a difference under the resolution the
        book shows them with is no difference (two identical inputs give 0, not
        ``−1.6 × 10⁻⁵ %``).

    Returns
    -------
    Number
    """
    new, old = _as_float(new), _as_float(old)
    if of is not None:
        f = FORMATS[of] if isinstance(of, str) else of
        if format_text(new, f) == format_text(old, f):
            return number(0.0, kind)
    return number(100.0 * (new / old - 1.0), kind)


def same(name: str, mine: Any, theirs: Any, where: str, kind: str | None = None, rel: float = 1e-9) -> Text:
    """One line saying whether a chapter's own step gives the value the lab computed.

    ``same("c0", inner.c0, lab.inner.c0, "lab.inner.c0", "c0")`` is ``c0 = 0.37251 = lab.inner.c0``
    when the two agree (to ``rel``, relative), and ``c0 = 0.36960 ≠ lab.inner.c0 = 0.37251``
    when a student has changed the step.

    Parameters
    ----------
    name : str
        The quantity's name as the chapter writes it.
    mine, theirs : number (real or complex)
        The chapter's value and the lab's.
    where : str
        How the lab's value is reached (``"lab.inner.c0"``).
    kind : str, optional
        The format of both (a key of :data:`FORMATS`).
    rel : float
        Relative tolerance of "the same" (floating-point rounding).

    Returns
    -------
    Text
    """
    a, b = complex(mine), complex(theirs)
    f = FORMATS[kind] if kind is not None else Format()

    def written(z: complex) -> str:
        if z.imag == 0.0:
            return format_text(z.real, f)
        sign = "+" if z.imag > 0 else MINUS
        return f"{format_text(z.real, f, unit=False)} {sign} {format_text(abs(z.imag), f, unit=False)}j"

    if abs(a - b) <= rel * max(abs(a), abs(b)):
        return Text(f"{name} = {written(a)} = {where}")
    return Text(f"{name} = {written(a)} ≠ {where} = {written(b)}")


class Markdown(str):
    """A few sentences or a list in MyST Markdown, shown rendered (a cell's output) in both renderers."""

    __slots__ = ()

    def _repr_markdown_(self) -> str:
        return str(self)

    def __repr__(self) -> str:
        return str(self)


def and_list(items: Sequence[str]) -> str:
    """Words joined as a sentence lists them: ``a``, ``a and b``, ``a, b and c``.

    Parameters
    ----------
    items : sequence of str
        At least one.

    Returns
    -------
    str
    """
    items = list(items)
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def with_error(x: float, stderr: float, kind: str, error: bool = True, unit: bool = True) -> Text:
    """A value known to a standard error, written to the decimal of the error's first figure: ``0.1097 ± 0.0004 s``.

    Parameters
    ----------
    x, stderr : float
        In the unit the format ``kind`` scales from (s for ``"tau"``, written in ms).
    kind : str
        The quantity's format (:data:`labkit.display.FORMATS`), for its unit and scale; an exact
        value (a zero or non-finite error) is written in it as it is.
    error : bool
        Write the ``± error`` (False: the value alone, to the same decimal).
    unit : bool
        Write the format's unit after it.

    Returns
    -------
    Text
    """
    f = FORMATS[kind]
    se = abs(stderr) * f.scale
    if not (se > 0.0 and math.isfinite(se)):
        n = number(x, kind)
        return Text(str(n) if unit else n.bare)
    place = -math.floor(math.log10(float(f"{se:.0e}")))   # the decimal of the error's first figure
    plain = Format(sig=None, decimals=max(0, place), small=0.0, large=math.inf)

    def written(v: float) -> str:                        # rounded to that decimal (tens, hundreds too)
        return format_text(round(v * f.scale, place), plain, unit=False)

    text = written(x) + (f" ± {written(abs(stderr))}" if error else "")
    return Text(f"{text} {f.unit}" if unit and f.unit else text)
