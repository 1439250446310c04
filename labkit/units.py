"""The rig's fixed scales: encoder counts, PWM units and volts, and how numbers are typed into it (one place for each).

Typing into the rig
    The student types a1, a2, c0, c1 and K into the rig software with a fixed number of
    decimals (:data:`TYPED_DECIMALS`), rounding as a person does: the number as it is
    written (its shortest decimal form, ``repr``), halves away from zero (0.123455 is typed
    0.12346, −0.123455 is typed −0.12346). :func:`typed` is that rule, written once: the
    checklist, the design's warnings, the display, the command line and the virtual rig call it.
    It lives here, at the bottom of the package (this module imports nothing of labkit),
    beside the decimals it rounds to, because it is a fact of the rig's input as the
    scales above are of its signals: every layer above may use it, none has to be imported
    for it.

Relative differences
    :func:`relative_difference` is the one formula by which a number is set against a reference
    across the package, (value − reference)/|reference|: a run's identified law against the
    design, the design a run ran against the lab's, the printed report against the chain, a lab's
    A and B against a fit. It is here for the same reason: every layer uses it, the display too.
"""

import math
from decimal import ROUND_HALF_UP, Context, Decimal
from types import MappingProxyType

#: Encoder counts per revolution (motor and output shaft).
COUNTS_PER_REV = 8192
#: Radians per encoder count.
RAD_PER_COUNT = 2.0 * math.pi / COUNTS_PER_REV
#: PWM units per volt at the amplifier (±128 units = ±24 V).
PWM_PER_VOLT = 128.0 / 24.0
#: Volts per PWM unit (24/128, exact in floating point).
VOLTS_PER_PWM = 24.0 / 128.0
#: The rig software clips its output at ±126 PWM units.
PWM_LIMIT = 126
#: The clip level in volts (126·24/128 = 23.625 V).
VOLT_LIMIT = PWM_LIMIT * VOLTS_PER_PWM
#: The rig software multiplies the position error (output counts) by 2K: the 2 is fixed.
RIG_GAIN_FACTOR = 2.0
#: PWM units of the step tests' positive drive segment.
STEP_DRIVE_PWM = 127
#: Volts the report assigns to the +127 drive: it divides the final speed by 24 V (full scale).
REPORT_DRIVE_VOLTS = 24.0
#: Volts the +127 drive really is at the amplifier: 127·24/128 = 23.8125 V (0.79 % below 24 V).
STEP_DRIVE_VOLTS = STEP_DRIVE_PWM * VOLTS_PER_PWM
#: Decimals the difference-equation coefficients a1, a2, c0, c1 are typed into the rig with.
TYPED_COEFFICIENT_DECIMALS = 5
#: Decimals the position gain K is typed into the rig with.
TYPED_GAIN_DECIMALS = 2
#: Enough digits for any finite float with its decimals (quantize refuses results longer than the precision).
_TYPING = Context(prec=400, rounding=ROUND_HALF_UP)
#: Decimals each of the five numbers typed into the rig has (the rig forms 2K from the K typed).
TYPED_DECIMALS = MappingProxyType({"a1": TYPED_COEFFICIENT_DECIMALS, "a2": TYPED_COEFFICIENT_DECIMALS,
                                   "c0": TYPED_COEFFICIENT_DECIMALS, "c1": TYPED_COEFFICIENT_DECIMALS,
                                   "K": TYPED_GAIN_DECIMALS})


def typed_with(x: float, decimals: int) -> float:
    """``x`` as a person types it with ``decimals`` decimals: its written form rounded, halves away from zero.

    Parameters
    ----------
    x : float
        The number (its shortest decimal form, ``repr``, is what is rounded: 0.123455 is a
        half, although its binary value lies just below it).
    decimals : int
        Decimals typed, at least 0.

    Returns
    -------
    float
        The typed number (never a negative zero); ``x`` itself when it is not finite.
    """
    x = float(x)
    if not math.isfinite(x):
        return x
    return float(Decimal(repr(x)).quantize(Decimal(1).scaleb(-decimals), context=_TYPING)) + 0.0


def typed(x: float, kind: str) -> float:
    """``x`` as it is typed into the rig: :func:`typed_with` the decimals of its kind (:data:`TYPED_DECIMALS`).

    Parameters
    ----------
    x : float
    kind : str
        ``"a1"``, ``"a2"``, ``"c0"``, ``"c1"`` or ``"K"`` (K, not 2K: the rig forms 2K itself).

    Returns
    -------
    float
    """
    return typed_with(x, TYPED_DECIMALS[kind])


def relative_difference(value: float, reference: float) -> float:
    """How much ``value`` differs from ``reference``, as a fraction of the reference's size.

    Parameters
    ----------
    value : float
        The number set against the reference (identified, ran, printed, given).
    reference : float
        What it is measured against (the design's, the lab's, the chain's, a fit's); not zero.

    Returns
    -------
    float
        (value − reference)/|reference|: 0.01 is 1 % larger, also for a negative reference
        (−0.99 against −1 is +0.01).
    """
    return (value - reference) / abs(reference)
