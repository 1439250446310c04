"""Figures of a Part's run: the verdict's evidence, the run beside the models, the gap shares, the sweep.

Chapters 6 and 7.
"""

from __future__ import annotations

import re

import numpy as np
from matplotlib import transforms

from labkit.plots.style import COLORS, family_styles, figure, finish, plot_signal, style_of

__all__ = [
    "OVERLAY_SIZE",
    "verdict_evidence",
    "run_overlay",
    "gap_share_bars",
    "robustness_sweep",
]


#: The overlay's size, inches: the page's width, and room for three panels.
OVERLAY_SIZE = (6.7, 7.4)


def _run_signals(part):
    d = part.run.data
    return (d["time_s"].to_numpy(dtype=float), d["setpoint_counts"].to_numpy(dtype=float),
            d["output_counts"].to_numpy(dtype=float))



def _minus(text: str) -> str:
    """A legend's text with the minus sign of the equations ("−", not "-") before a digit."""
    return re.sub(r"-(?=\d)", "\u2212", text)


def verdict_evidence(part):
    """Chapters 6 and 7: what the design's law leaves on a Part's run (its prediction's, until it is recorded).

    On each unsaturated sample, the residual d(k) (logged PWM minus what the design's law
    gives from the log's own past outputs) against the design's increment u(k) (top) and
    against its position-error part w(k) (bottom), each with the other fitted correction
    taken out. A law stronger or weaker by a fraction δc leaves d = δc·u: the fitted line,
    and the band of slopes within the tolerance (:data:`labkit.verdict.TOLERANCE`). The line
    assumes the design's zero and a2, so it is drawn only when the law identified from the
    run has them within its errors (:attr:`labkit.verdict.Verdict.shape_matches`): else the
    samples alone.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    matplotlib.figure.Figure
    """
    from labkit import display
    from labkit.verdict import TOLERANCE, evidence

    ev = evidence(part.run, part.lab.controller) if part.recorded else part.prediction.evidence
    u, w, d, kept = ev.increment_pwm, ev.position_pwm, ev.residual_pwm, ev.kept
    x, y = ev.gain_error, ev.two_K_error
    shape = (part.verdict if part.recorded else part.prediction.verdict).shape_matches
    fitted = bool(np.isfinite(x) and np.isfinite(y) and shape)
    fig, axes = figure(2, 1, tall=True)
    panels = ((u, d - y * w if fitted else d, x, "δc", "increment u(k) (PWM units)"),
              (w, d - x * u if fitted else d, y, "δK", "its position part w(k) (PWM units)"))
    tol = display.number(100.0 * TOLERANCE, "percent")
    for ax, (z, rest, slope, what, xlabel) in zip(axes, panels):
        ax.plot(z[kept], rest[kept], ".", ms=3, color=COLORS["linear"], label="samples")
        if np.any(~kept):
            ax.plot(z[~kept], rest[~kept], "x", ms=4, color=COLORS["setpoint"], label="left out")
        if fitted:
            line = np.array([z.min(), z.max()])
            ax.fill_between(line, -TOLERANCE * line, TOLERANCE * line, color=COLORS["setpoint"], alpha=0.25,
                            linewidth=0, label=f"slopes the test accepts (±{tol})")
            change = display.number(100.0 * slope, "change")
            ax.plot(line, slope * line, **style_of("design"), label=_minus(f"fitted: {what} = {change}"))
        finish(ax, xlabel=xlabel, ylabel="residual d(k) (PWM units)", ncol=2)
    return fig


def run_overlay(part, design_plant: bool = False):
    """Chapters 6 and 7: a Part's run beside the linear simulation and the virtual rig, and how far each is from it.

    Top: the whole run. Middle: its first set-point step, up to one and a half times the
    run's settling time there (or up to the next step if it never settles), where the rise
    of each signal can be told apart. Bottom: each simulation minus the run, over the whole
    run, on a scale linear within ±10 counts and logarithmic beyond, so that the virtual
    rig's few counts and the linear simulation's hundreds both show. Until the run is
    recorded, the simulations alone: the design's prediction (:attr:`labkit.lab.Part.prediction`),
    timed by the virtual rig's steps, and the bottom panel sets the linear simulation
    against the virtual rig, which stands for the run.

    Parameters
    ----------
    part : labkit.lab.Part
    design_plant : bool
        Also the linear simulation on the design plant (:attr:`labkit.lab.Part.linear_design_plant`),
        beside the one on the Part's arm's plant.

    Returns
    -------
    matplotlib.figure.Figure
    """
    linear = f"linear, Part {part.name}'s plant" if design_plant else "linear simulation"
    if part.recorded:
        t, sp, y = _run_signals(part)
        curves = [(sp, "setpoint", "set point", {}), (y, "experiment", f"run ({part.config.run_file.name})", {})]
        steps, reference, against = part.steps.experiment, y, "run"
    else:
        t, sp = part.linear.time_s, part.setpoints
        curves = [(sp, "setpoint", "set point", {})]
        steps, reference, against = part.prediction.steps.virtual, part.virtual, "virtual rig"
    linears = [(part.linear.output_counts, "linear", linear, {})]
    if design_plant:
        linears.append((part.linear_design_plant.output_counts, "other", "linear, design plant", {"linewidth": 1.0}))
    rig = (part.virtual, "rig", "virtual rig", {})
    curves += [*linears, rig]
    models = [*linears, rig] if part.recorded else linears  # what the bottom panel sets against the reference
    start = steps[0].t_step_s if steps else t[0]
    end = steps[1].t_step_s if len(steps) > 1 else t[-1]
    if steps and steps[0].settling_time_s is not None:
        end = min(end, start + 1.5 * steps[0].settling_time_s)
    zoom = (t >= start) & (t <= end)
    fig, (ax, az, ad) = figure(3, 1, figsize=OVERLAY_SIZE, height_ratios=(1.2, 1.0, 1.0))
    for signal, kind, label, extra in curves:
        plot_signal(ax, t, signal, kind, label, **extra)
        plot_signal(az, t[zoom], np.asarray(signal)[zoom], kind, label, **extra)
    for signal, kind, label, extra in models:
        plot_signal(ad, t, np.asarray(signal) - np.asarray(reference), kind, label, **extra)
    ad.set_yscale("symlog", linthresh=10.0)
    ad.axhline(0.0, color="black", linewidth=0.6)
    finish(ax, xlabel="time (s)", ylabel="output (counts)", ncol=2)
    finish(az, xlabel="time (s)", ylabel="output (counts)", legend=False)
    finish(ad, xlabel="time (s)", ylabel=f"{'simulation' if part.recorded else 'linear'} minus {against} (counts)",
           legend=False)
    return fig


def gap_share_bars(gs, labels):
    """Chapter 6: the share of the linear model's gap that each non-ideality closes alone.

    Bars in the order of :attr:`labkit.rig.GapShares.order`, each labelled with its share;
    bars that move the model further from the run (negative shares) are grey. A dotted
    line marks the whole gap (100 %). When the full model is no closer to the run than the
    linear one, the shares mean nothing and the axes say so instead of drawing them.

    Parameters
    ----------
    gs : labkit.rig.GapShares
    labels : mapping of str to str
        What each switch is called (the chapter's words).

    Returns
    -------
    matplotlib.figure.Figure
    """
    from labkit import display

    order = gs.order
    fig, ax = figure()
    y = np.arange(len(order))
    ax.set_yticks(y, [labels.get(n, n) for n in order])
    ax.invert_yaxis()
    ax.grid(axis="y", visible=False)
    if not gs.usable:
        ax.text(0.5, 0.5, "no gap to share: the full model is\nno closer to the run than the linear one",
                transform=ax.transAxes, ha="center", va="center")
        finish(ax, xlabel="share of the gap closed alone (%)", legend=False)
        return fig
    shares = np.array([100.0 * gs.share[n] for n in order])
    ax.barh(y, shares, color=[COLORS["rig"] if s > 0 else COLORS["setpoint"] for s in shares])
    ax.axvline(0.0, color="black", linewidth=0.6)
    ax.axvline(100.0, **style_of("setpoint"), linewidth=1.0)
    lo, hi = min(0.0, shares.min()), max(100.0, shares.max())
    pad = 0.18 * (hi - lo)
    ax.set_xlim(lo - (pad if lo < 0 else 0.0), hi + pad)
    for yi, n, s in zip(y, order, shares):
        text = _minus(display.Number(gs.share[n], display.SHARE).bare)
        ax.text(s + (0.01 if s >= 0 else -0.01) * (hi - lo), yi, text, va="center", ha="left" if s >= 0 else "right")
    finish(ax, xlabel="share of the gap closed alone (%)", legend=False)
    return fig


def robustness_sweep(sweep, arm_mm: float):
    """Chapter 7: the robustness sweep's largest overshoot and longest settling time against arm length.

    One curve per amount of gear play (:func:`family_styles`); a vertical line marks the
    run's own arm. A run that does not settle at some step has no settling time: it is
    marked by a cross in its curve's colour along the top of the lower panel.

    Parameters
    ----------
    sweep : labkit.rig.Sweep
    arm_mm : float
        The run's arm, mm.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from labkit.rig import FULL

    i = sweep.switches.index(FULL)
    fig, (ax, az) = figure(2, 1, tall=True, sharex=True)
    arms = np.asarray(sweep.arms_mm)
    n = len(sweep.play_factors)
    # overshoots are whole counts, often equal: spread the markers sideways so that each stays visible
    spread = 0.012 * (arms[-1] - arms[0] if arms.size > 1 else 100.0) * (np.arange(n) - (n - 1) / 2.0)
    top = transforms.blended_transform_factory(az.transData, az.transAxes)
    for j, (k, style) in enumerate(zip(sweep.play_factors, family_styles(n))):
        label = f"{k:g} × calibrated play"
        ax.plot(arms + spread[j], sweep.overshoot_counts[i, j], label=label, **style)
        settle = 1e3 * sweep.settling_s[i, j]
        az.plot(arms, settle, **style)
        never = np.isnan(settle)
        if never.any():
            az.plot(arms[never] + spread[j], np.full(never.sum(), 0.96), transform=top, marker="x", ms=9, mew=2,
                    linestyle="none", color=style["color"])
    if np.isnan(sweep.settling_s[i]).any():
        az.plot([], [], marker="x", ms=9, mew=2, linestyle="none", color="black", label="does not settle")
        lo, hi = az.get_ylim()
        az.set_ylim(lo, hi + 0.15 * (hi - lo))  # a strip above the data for the crosses
    for a in (ax, az):
        a.axvline(arm_mm, **style_of("setpoint"), label="the run's arm" if a is ax else None)
    ax.set_ylim(bottom=-0.1)
    finish(ax, ylabel="largest overshoot (counts)", ncol=3)
    finish(az, xlabel="arm length (mm)", ylabel="longest settling (ms)")
    return fig

