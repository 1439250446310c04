"""The error class for users' mistakes (bad files, impossible parameters), its checks, and the
warning class for results that are computed but implausible."""

import math


class LabkitError(Exception):
    """A user's mistake: a malformed file, a missing option, an impossible parameter.

    The message names the file or option and says what was expected. The command
    line prints it as one line on stderr and exits with status 2. In IPython (a
    notebook in JupyterLab, nbmake, the book's execution) it shows as that one line
    too, ``LabkitError: message``, instead of a traceback through labkit's code; the
    cell still fails (its reply is an error), so a build or a test run stops there.

    How: IPython asks an exception for ``_render_traceback_()`` before formatting a
    traceback, and shows the lines it returns in place of one (``showtraceback``). That
    needs nothing registered and changes nothing else in the kernel. IPython's other
    hook, ``set_custom_exc``, holds one handler per shell (registering it would replace
    another package's), and the shell discards what that handler returns, so it would
    have to publish the error output itself through a private method.
    """

    def _render_traceback_(self) -> list[str]:
        """The error as IPython shows it: one line, ``LabkitError: message``."""
        return [f"{type(self).__name__}: {self}"]


class LabkitWarning(UserWarning):
    """A result that is computed but implausible, most likely from a unit slip.

    For example a sample time in ms typed as s (8 instead of 0.008), or a gain so
    small that the rig would be given 0.00. The command line prints it as one
    line on stderr and carries on.
    """


def finite(name: str, value: object) -> float:
    """``value`` as a float, or a LabkitError naming ``name`` if it is not a finite number.

    Parameters
    ----------
    name : str
        What the value is (an option, a parameter), for the message.
    value : object
        The value to check: a number, or anything :class:`float` accepts (a string of digits).

    Returns
    -------
    float
        ``value`` converted, neither infinite nor NaN.

    Raises
    ------
    LabkitError
        ``name={value!r}: expected a number`` if ``float`` refuses it, ``... expected a finite
        number`` if it is infinite or NaN.
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise LabkitError(f"{name}={value!r}: expected a number") from None
    if not math.isfinite(x):
        raise LabkitError(f"{name}={value!r}: expected a finite number")
    return x


def positive(name: str, value: object) -> float:
    """``value`` as a float, or a LabkitError naming ``name`` if it is not a positive finite number.

    Parameters
    ----------
    name, value
        As for :func:`finite`.

    Returns
    -------
    float
        ``value`` converted, greater than zero.

    Raises
    ------
    LabkitError
        ``name={value!r}: expected a positive number`` for every value that is not one: not a
        number, infinite, NaN, zero or negative.
    """
    try:
        x = finite(name, value)
    except LabkitError:
        x = math.nan
    if not x > 0.0:
        raise LabkitError(f"{name}={value!r}: expected a positive number")
    return x
