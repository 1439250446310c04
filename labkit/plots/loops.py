"""Figures of the loops: the speed loop's step, the root locus, the block diagram, the drive (chapters 3-5)."""

from __future__ import annotations

import numpy as np

from labkit.plots.style import COLORS, figure, finish, plot_signal, style_of, unit_circle

__all__ = [
    "speed_loop_step",
    "disturbance_step",
    "LOCUS_SIZE",
    "root_locus",
    "DIAGRAM_SIZE",
    "block_diagram",
    "linear_simulation",
    "drive_demand",
]


def speed_loop_step(inner, lag_samples: float, seconds: float | None = None):
    """Chapter 3: the designed speed loop's step response and the drive it asks for.

    Top: the samples of F(z)'s step response, the first-order response with time constant
    τ, and the same delayed by ``lag_samples`` (on which the samples lie). Bottom: the
    controller output for a unit step of speed request.

    Parameters
    ----------
    inner : labkit.design.InnerDesign
    lag_samples : float
        The lag of F(z)'s samples behind the first-order response (:func:`labkit.design.step_lag_samples`).
    seconds : float, optional
        Length shown, s (default six time constants).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import control

    T, tau = inner.plant.T_s, inner.tau_s
    n = int(round((seconds or 6.0 * tau) / T)) + 1
    t = np.arange(n) * T
    w = np.asarray(control.forced_response(inner.F, T=t, U=np.ones(n)).outputs, dtype=float).reshape(-1)
    m = np.asarray(control.forced_response(control.feedback(inner.Gc, inner.plant.Gv_z), T=t, U=np.ones(n)).outputs,
                   dtype=float).reshape(-1)
    fine = np.linspace(0.0, t[-1], 400)
    fig, (ax, axm) = figure(2, 1, tall=True, sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    plot_signal(ax, fine, -np.expm1(-fine / tau), "setpoint", "first order, τ")
    delayed = np.where(fine >= lag_samples * T, -np.expm1(-(fine - lag_samples * T) / tau), 0.0)
    plot_signal(ax, fine, delayed, "fit", "the same, delayed")
    ax.plot(t, w, "o", ms=4, color=COLORS["linear"], label="F(z), at the samples")
    finish(ax, ylabel="speed / request", ncol=3)
    axm.step(t, m, where="post", color=COLORS["other"])
    finish(axm, xlabel="time (s)", ylabel="m (V per rad/s)", legend=False)
    return fig


def disturbance_step(cancellation, seconds: float | None = None):
    """Chapter 3: the speed after a held 1 V step added to the drive at the plant's input, and its two modes.

    The speed per disturbance Gv(1 − F) keeps the cancelled pole a: its step response is
    ca·a^k + cp·zp^k (:attr:`labkit.design.Cancellation.disturbance_modes`), the second part
    gone after a few τ, the first dying away with the plant's B.

    Parameters
    ----------
    cancellation : labkit.design.Cancellation
    seconds : float, optional
        Length shown, s (default four time constants B).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import control

    H = cancellation.speed_per_disturbance
    T = float(H.dt)
    n = int(round((seconds or 4.0 * cancellation.B_s) / T)) + 1
    t = np.arange(n) * T
    k = np.arange(n)
    w = np.asarray(control.forced_response(H, T=t, U=np.ones(n)).outputs, dtype=float).reshape(-1)
    zp = float(np.exp(-T / cancellation.tau_s))
    fig, ax = figure()
    ax.axhline(0.0, color="black", linewidth=0.5)
    ax.plot(t, w, "o", ms=3, color=COLORS["linear"], label="speed, at the samples")
    if cancellation.disturbance_modes is None:  # τ = B: one double pole, no two parts to draw
        finish(ax, xlabel="time (s)", ylabel="speed (rad/s per V)", ncol=2)
        return fig
    ca, cp = cancellation.disturbance_modes
    plot_signal(ax, t[2:], ca * cancellation.pole ** k[2:], "other", r"its part $c_a\,a^k$, time constant $B$", linestyle="--")
    plot_signal(ax, t[2:], cp * zp ** k[2:], "setpoint", r"its part $c_p\,z_p^k$, time constant $\tau$", linestyle=":")
    finish(ax, xlabel="time (s)", ylabel="speed (rad/s per V)", ncol=2)
    return fig



def _direction(ax, z_from: complex, z_to: complex, color: str) -> None:
    """An arrowhead on the locus, pointing from ``z_from`` to ``z_to`` (the way K grows)."""
    ax.annotate("", xy=(z_to.real, z_to.imag), xytext=(z_from.real, z_from.imag),
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": 0, "mutation_scale": 16})



def _equal_window(ax, left: float, right: float, half_height: float) -> None:
    """Set limits that hold the window and scale both axes alike in the axes' own box (no resizing)."""
    fig = ax.get_figure()
    box = ax.get_position(original=True)
    w_in, h_in = box.width * fig.get_figwidth(), box.height * fig.get_figheight()
    scale = max((right - left) / w_in, 2.0 * half_height / h_in)  # data units per inch
    centre = (left + right) / 2.0
    ax.set_xlim(centre - scale * w_in / 2.0, centre + scale * w_in / 2.0)
    ax.set_ylim(-scale * h_in / 2.0, scale * h_in / 2.0)
    ax.set_aspect("equal", adjustable="box")



def _locus_panel(ax, locus, window: tuple[float, float, float], arrows: list[tuple[complex, complex]]) -> None:
    """One view of the root locus: the unit circle, the locus and its marked points, in the given window."""
    color = COLORS["linear"]
    unit_circle(ax)
    _equal_window(ax, *window)
    (a, b), (_, zero) = locus.real_axis
    ax.plot([a, b], [0.0, 0.0], color=color, linewidth=2.2, solid_capstyle="butt", label="root locus")
    ax.plot([ax.get_xlim()[0], zero], [0.0, 0.0], color=color, linewidth=2.2, solid_capstyle="butt")
    c = locus.circle()
    ax.plot(c.real, c.imag, color=color, linewidth=2.2)
    for z_from, z_to in arrows:
        _direction(ax, z_from, z_to, color)
    marks = COLORS["design"]
    ax.plot(list(locus.poles), [0.0, 0.0], "x", color="black", ms=9, mew=2, linestyle="none", label="open-loop poles")
    ax.plot([locus.zero], [0.0], "o", mfc="white", mec="black", ms=9, mew=2, linestyle="none", label="open-loop zero")
    ax.plot([locus.z_break], [0.0], "D", color=marks, ms=8, linestyle="none", label="breakaway point (the design)")
    ax.plot([locus.z_reentry], [0.0], "s", mfc="white", mec=marks, ms=8, mew=2, linestyle="none",
            label="re-entry point")
    zl = locus.z_limit
    ax.plot([zl.real, zl.real], [zl.imag, -zl.imag], "^", color=COLORS["experiment"], ms=8, linestyle="none",
            label="stability limit")
    ax.autoscale(False)



#: The root-locus figure's size and its margins, inches (a fixed layout, so both panels scale x and y alike).
LOCUS_SIZE = (6.7, 4.6)



_LOCUS_MARGINS = {"left": 0.8, "right": 0.3, "bottom": 0.6, "top": 1.05, "gap": 0.85}



def root_locus(locus):
    """Chapter 4: the whole root locus of the position loop (left) and its part near z = 1 (right).

    Drawn from the closed forms of :class:`labkit.locus.RootLocus`, not from a sweep over K:
    the real-axis parts [zp, 1] and (−∞, −z1], the circle about the zero through the
    breakaway and re-entry points, with arrowheads the way K grows, the unit circle, and
    the points where the locus leaves it (the stability limit). Both axes of each panel
    have the same scale, so the circles are round.

    Parameters
    ----------
    locus : labkit.locus.RootLocus

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.ticker import MaxNLocator

    (W, H), m = LOCUS_SIZE, _LOCUS_MARGINS
    fig, (ax, az) = figure(1, 2, figsize=LOCUS_SIZE, layout="none", gridspec_kw={"width_ratios": [1.35, 1.0]})
    fig.subplots_adjust(left=m["left"] / W, right=1.0 - m["right"] / W, bottom=m["bottom"] / H,
                        top=1.0 - m["top"] / H, wspace=m["gap"] / ((W - m["left"] - m["right"] - m["gap"]) / 2.0))
    r, zero, zb, zp, zr = locus.radius, locus.zero, locus.z_break, locus.poles[1], locus.z_reentry
    whole = [tuple(zero + r * np.exp(1j * np.pi * sign * np.array([0.30, 0.36]))) for sign in (1.0, -1.0)]
    whole += [(complex(zr - 0.10 * r, 0.0), complex(zr - 0.14 * r, 0.0)),
              (complex((zr + zero) / 2 - 0.02 * r, 0.0), complex((zr + zero) / 2, 0.0))]
    _locus_panel(ax, locus, (min(zr, -1.0) - 0.2 * r, 1.0 + 0.12 * r, 1.1 * r), whole)
    w = 1.0 - zp
    near = [(complex((zp + zb) / 2 - 0.04 * w, 0.0), complex((zp + zb) / 2, 0.0)),
            (complex((1.0 + zb) / 2 + 0.04 * w, 0.0), complex((1.0 + zb) / 2, 0.0))]
    for sign in (1.0, -1.0):
        theta = sign * 0.35 * w / r
        near.append((zero + r * np.exp(1j * theta), zero + r * np.exp(1j * theta * 1.15)))
    _locus_panel(az, locus, (zp - 0.3 * w, 1.0 + 0.3 * w, 0.75 * w), near)
    az.set_ylabel(None)
    for a in (ax, az):
        a.xaxis.set_major_locator(MaxNLocator(4))
        a.yaxis.set_major_locator(MaxNLocator(5))
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 1.0), ncol=2)
    return fig



#: The block diagram's size, inches: the page width, two rows.
DIAGRAM_SIZE = (6.7, 2.45)



def block_diagram():
    """Chapter 5: the position loop as the rig runs it, on two rows, lettered at the body text's size.

    Top row, left to right: the set point in counts turned into radians, the position error ε,
    the gain 2K giving the speed request, the speed error e, the controller Gc(z) and the
    rig's rounding and clipping (dashed: the linear model leaves it out). Bottom row, right to
    left: the velocity plant Gv(z), the sum of speeds times T giving the motor angle, the
    gear 1/N giving the output angle y, and y in counts. Both feedbacks are subtracted.

    Drawn with schemdraw (boxes, summing junctions, arrows and dots) in inches on one axes;
    each box's outline has the gid ``"block"`` and its label ``"block-label"``.

    Returns
    -------
    matplotlib.figure.Figure
        6.7 in wide: at the book's page width every label is 12 pt, the body text's size.
    """
    from schemdraw import dsp

    from labkit.plots._schematic import canvas, draw

    fig, ax = canvas(DIAGRAM_SIZE)
    top, bottom, h, r = 1.75, 0.55, 0.6, 0.14  # the rows' heights, the boxes' height, the summers' radius
    head = {"arrowwidth": 0.1, "arrowlength": 0.11}  # arrowheads, inches
    gap = 0.1  # from a wire up to its signal's name, inches

    def box(x, y, w, label, height=h):
        return dsp.Box(w=w, h=height).anchor("center").at((x, y)).label(label)

    def arrow(start, end, name=None):  # a name sits above the arrowhead's height (schemdraw's bbox)
        a = dsp.Arrow(**head).at(start).to(end)
        return a.label(name, ofst=gap - head["arrowwidth"]) if name else a

    def line(start, end, name):
        return dsp.Line().at(start).to(end).label(name, ofst=gap)

    def summer(x):  # the feedback enters from below and is subtracted
        return dsp.Circle(radius=r).anchor("center").at((x, top)).label("−", loc="center", ofst=(0.17, -0.25))

    # the blocks: top row left to right, bottom row right to left
    to_rad = box(1.1, top, 0.6, r"$\dfrac{2\pi}{8192}$")
    gain = box(2.85, top, 0.55, "$2K$")
    gc = box(4.75, top, 0.8, "$G_c(z)$")
    rig = box(5.95, top, 1.05, "round,\nclip ±126", height=0.72).linestyle("--")
    gv = box(5.95, bottom, 0.85, "$G_v(z)$")
    integ = box(3.25, bottom, 0.7, r"$\dfrac{Tz}{z-1}$")
    gear = box(2.35, bottom, 0.5, r"$\dfrac{1}{N}$")
    to_counts = box(1.1, bottom, 0.6, r"$\dfrac{8192}{2\pi}$")
    draw(ax, [to_rad, gain, gc, rig, gv, integ, gear, to_counts], gid="block", label_gid="block-label")
    s1, s2 = summer(1.82), summer(3.85)
    draw(ax, [s1, s2])
    y_node, w_node = (s1.S[0], bottom), (s2.S[0], bottom)  # where the feedbacks branch off
    turn = 6.6  # where the loop goes down to the bottom row
    draw(ax, [
        arrow((0.05, top), to_rad.W, "set point\n(counts)"),
        arrow(to_rad.E, s1.W, "$r$"),
        arrow(s1.E, gain.W, r"$\varepsilon$"),
        arrow(gain.E, s2.W, r"$\omega_{\mathrm{ref}}$"),
        arrow(s2.E, gc.W, "$e$"),
        arrow(gc.E, rig.W, "$m$"),
        dsp.Wire("-|").at(rig.E).to((turn, bottom)),
        arrow((turn, bottom), gv.E),
        line(gv.W, w_node, r"$\omega$"),
        dsp.Dot(radius=0.035).at(w_node),
        arrow(w_node, s2.S),
        arrow(w_node, integ.E),
        arrow(integ.W, gear.E, r"$\theta$"),
        line(gear.W, y_node, "$y$"),
        dsp.Dot(radius=0.035).at(y_node),
        arrow(y_node, s1.S),
        arrow(y_node, to_counts.E),
        arrow(to_counts.W, (0.05, bottom), "output\n(counts)"),
    ])
    return fig



def linear_simulation(sim):
    """Chapter 5: the set points and the output position of the design's linear simulation.

    Parameters
    ----------
    sim : labkit.sim.LinearSim

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure()
    ax.step(sim.time_s, sim.setpoint_counts, where="post", label="set point", **style_of("setpoint"))
    plot_signal(ax, sim.time_s, sim.output_counts, "linear", "linear simulation")
    finish(ax, xlabel="time (s)", ylabel="output position (counts)")
    return fig



def drive_demand(demand):
    """Chapter 5: the drive the linear simulation asks for against the rig's ±126 limit.

    Top: the whole run. Bottom: the set-point step with the largest demand, from its start
    until the demand has fallen to a tenth of the limit (at least 30 samples).

    Parameters
    ----------
    demand : labkit.saturation.Demand

    Returns
    -------
    matplotlib.figure.Figure
    """
    t, d, lim = demand.time_s, demand.demand_pwm, demand.limit_pwm
    T = float(t[1] - t[0])
    big = demand.largest
    i0 = int(round(big.t_step_s / T))
    later = [s.t_step_s for s in demand.steps if s.t_step_s > big.t_step_s]
    i_end = int(round(later[0] / T)) if later else t.size
    loud = np.flatnonzero(np.abs(d[i0:i_end]) > 0.1 * lim)
    n = max(30, int(1.5 * (loud[-1] + 1))) if loud.size else 30
    i1 = min(i_end, i0 + n)
    i_start = max(0, i0 - 5)
    fig, (ax, az) = figure(2, 1, tall=True)
    for a, sl in ((ax, slice(None)), (az, slice(i_start, i1))):
        a.step(t[sl], d[sl], where="post", color=COLORS["linear"], label="linear simulation: m·128/24")
        for level in (lim, -lim):
            a.axhline(level, color=COLORS["experiment"], linestyle=":", linewidth=1.4,
                      label=f"the rig's limit, ±{lim}" if level > 0 else None)
    finish(ax, xlabel="time (s)", ylabel="drive (PWM units)")
    finish(az, xlabel="time (s), the step with the largest demand", ylabel="drive (PWM units)", legend=False)
    return fig

