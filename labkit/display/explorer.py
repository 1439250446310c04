"""Chapter 10: the explorer's numbers and texts, each in its book format (:data:`labkit.display.FORMATS`).

What each slider shows for each of its values (:func:`slider_labels`), a frame's numbers
(:func:`explorer_values`, for ``{eval}`` in the chapter's sentences) and its readouts
(:func:`explorer_readouts`). The explorer's page and its live view, which show these, are the book's
tooling (:mod:`labkit.tools.explorer`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from labkit.display.numbers import Number, Text, number
from labkit.display.plant import PLANT_NAMES

__all__ = ["ExplorerValues", "explorer_readouts", "explorer_values", "slider_labels"]


def slider_labels(grid: Any) -> dict[str, tuple[Text, ...]]:
    """What each slider shows for each of its values: ``τ = 41 ms``, ``T = 8 ms``, ``fit: least squares``.

    Parameters
    ----------
    grid : labkit.explore.Grid

    Returns
    -------
    dict
        ``"tau"``, ``"T"`` and (when the lab fits a step test) ``"fit"`` → one text per value,
        in the grid's order.
    """
    labels = {"tau": tuple(Text(f"τ = {number(v, 'tau')}") for v in grid.tau_s),
              "T": tuple(Text(f"T = {number(v, 'T')}") for v in grid.T_s)}
    if grid.fits != (None,):
        labels["fit"] = tuple(Text(f"fit: {PLANT_NAMES[m]}") for m in grid.fits)
    return labels


@dataclass(frozen=True)
class ExplorerValues:
    """A frame's numbers in the book's formats (``{eval}`fast.K``` in a sentence).

    Attributes
    ----------
    tau, T : Number
        The choice's τ and T (ms).
    zp, c0, zb, K : Number
        The desired pole, the controller's gain (V per rad/s), the breakaway point, the gain K (1/s).
    cl_tau : Number
        The closed position loop's time constant (ms).
    slower : Number
        That time constant over τ.
    step : Number
        The set-point step the position loop is shown for (counts).
    peak : Number
        The largest drive that step asks for (PWM units, neither rounded nor clipped).
    beyond : Number
        How long that drive is beyond the rig's limit (ms).
    within : Number
        The largest step whose drive stays within the limit (counts).
    """

    tau: Number
    T: Number
    zp: Number
    c0: Number
    zb: Number
    K: Number
    cl_tau: Number
    slower: Number
    step: Number
    peak: Number
    beyond: Number
    within: Number


def explorer_values(frame: Any) -> ExplorerValues:
    """A frame's numbers, each in the book's format for its kind.

    Parameters
    ----------
    frame : labkit.explore.Frame

    Returns
    -------
    ExplorerValues
    """
    d, demand, c = frame.design, frame.demand, frame.choice
    step = demand.steps[0]
    return ExplorerValues(
        tau=number(c.tau_s, "tau"), T=number(c.T_s, "T"), zp=number(d.inner.zp, "zp"), c0=number(d.inner.c0, "c0"),
        zb=number(d.outer.z_break, "zb"), K=number(d.outer.K_break, "K"),
        cl_tau=number(d.outer.closed_loop_tau_s, "cl_tau"), slower=number(d.outer.closed_loop_tau_s / c.tau_s, "ratio"),
        step=number(step.setpoint_to_counts - step.setpoint_from_counts, "counts"), peak=number(step.peak_pwm, "pwm"),
        beyond=number(step.beyond_s, "time_beyond"), within=number(demand.largest_step_within_counts, "counts"))


def explorer_readouts(frame: Any) -> dict[str, Text]:
    """A frame's readouts as the explorer shows them (:func:`explorer_values` with their names).

    Parameters
    ----------
    frame : labkit.explore.Frame

    Returns
    -------
    dict
        ``zp``, ``c0``, ``zb``, ``K``, ``cl_tau`` (the closed position loop's time constant),
        ``peak`` (the step's largest drive), ``beyond`` (how long it is beyond the limit),
        ``within`` (the largest step whose drive stays within it) and ``warning`` (what the
        design's checks said, or empty) → text.
    """
    v = explorer_values(frame)
    limit = frame.demand.limit_pwm
    return {
        "zp": Text(f"desired pole zp = {v.zp}"),
        "c0": Text(f"c0 = {v.c0} V per rad/s"),
        "zb": Text(f"breakaway point zb = {v.zb}"),
        "K": Text(f"K = {v.K}"),
        "cl_tau": Text(f"closed-loop time constant = {v.cl_tau}"),
        "peak": Text(f"peak drive = {v.peak}"),
        "beyond": Text(f"beyond ±{limit} for {v.beyond}"),
        "within": Text(f"steps up to {v.within} stay within ±{limit}"),
        "warning": Text("; ".join(frame.warnings)),
    }
