"""Figures of the rig, the step test and its fits, and the discrete plant (chapters 0-2)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from labkit.plots.style import COLORS, FIGSIZE, FONT_PT, figure, finish, plot_signal, use_style

__all__ = [
    "step_test_fits",
    "rig_schematic",
    "pole_zero_maps",
    "velocity_plant_step",
]


#: How each plant of chapter 1 is drawn: (legend name, kind of signal, line style).
_PLANT_STYLES = {
    "graphical": ("graphical reading", "fit", "--"),
    "lsq": ("least squares, as logged", "other", "-."),
    "given": ("given A and B, as logged", "design", ":"),
}



def step_test_fits(step, fits, given=None):
    """Chapter 1: a step test's logged speed with each first-order model, and a residual panel per model.

    Each model is drawn as its reading compares it with the log: the graphical reading's
    speed at the row times, the least-squares fit's and the given plant's mean speed over
    each sample (:func:`labkit.fit.model_curve`).

    Parameters
    ----------
    step : labkit.io.LabFile or None
        The step test (None: only the given plant's step response is drawn).
    fits : mapping of str to labkit.fit.StepFit
        The fits of ``step`` by method (may be empty).
    given : (float, float), optional
        A (counts/s/V) and B (s) when the lab gives them directly.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from labkit.fit import first_order_speed, fit_curve, model_curve

    if step is None:
        A, B = given
        fig, ax = figure()
        t = np.linspace(0.0, 5.0 * B, 400)
        kind = _PLANT_STYLES["given"][1]
        plot_signal(ax, t, first_order_speed(t, A, B), kind, "given A and B, the step tests' drive", linewidth=2.0)
        finish(ax, xlabel="time since the step (s)", ylabel="motor speed (counts/s)")
        return fig
    curves = {m: fit_curve(step, f) for m, f in fits.items()}
    if given is not None:
        curves = {"given": model_curve(step, *given, logged=True), **curves}
    n = len(curves)
    fig, axes = figure(1 + n, 1, sharex=True, figsize=(FIGSIZE[0], 4.2 + 1.5 * n),
                       gridspec_kw={"height_ratios": [3.0] + [1.2] * n})
    ax = axes[0]
    data = step.data
    plot_signal(ax, data["time_s"], data["motor_speed_counts_per_s"], "experiment", "logged speed", linewidth=1.0)
    widths = [3.0, 2.2, 1.5][3 - n:]  # the first model broadest, so that the later ones do not hide it
    for key, c in curves.items():
        name, kind, ls = _PLANT_STYLES[key]
        plot_signal(ax, c.t_s, c.model_counts_per_s, kind, name, linestyle=ls, linewidth=widths.pop(0))
    finish(ax, ylabel="speed (counts/s)", ncol=2)
    # the residual axes show the settled part; the start-up transient (in the top panel) runs off them
    spread = max(float(np.percentile(np.abs(c.residual_counts_per_s), 80)) for c in curves.values())
    whole = max(float(np.max(np.abs(c.residual_counts_per_s))) for c in curves.values())
    limit = min(4.0 * spread, 1.05 * whole) if spread > 0.0 else 1.0
    for axr, (key, c) in zip(axes[1:], curves.items()):
        name, kind, ls = _PLANT_STYLES[key]
        plot_signal(axr, c.t_s, c.residual_counts_per_s, kind, name, linestyle="-", linewidth=1.0)
        axr.axhline(0.0, color="black", linewidth=0.5)
        axr.set_ylim(-limit, limit)
        axr.set_title(f"logged − {name.split(',')[0]}", loc="left", fontsize=FONT_PT)
        axr.set_ylabel("counts/s")
    axes[-1].set_xlabel("time (s)")
    return fig



#: The rig schematic's size, inches: the page width.
_RIG_SIZE = (FIGSIZE[0], 5.6)



def rig_schematic(gear, sample_time, counts_per_rev, pwm_full, volts_full):
    """Chapter 0: the rig's parts and the signals between them.

    The numbers come in already written (:func:`labkit.display.values` and
    :func:`labkit.display.scales`), so the figure shows them as the text does. Drawn with
    schemdraw in inches on one axes; each part's box and its label share a gid
    (``"box-pc"``, ``"box-amp"``, ``"box-motor"``, ``"box-menc"``, ``"box-gear"``, ``"box-oenc"``).

    Parameters
    ----------
    gear : str or labkit.display.Number
        Gear ratio.
    sample_time : str or labkit.display.Number
        The lab's sample time T.
    counts_per_rev : str or labkit.display.Number
        Encoder resolution (both shafts).
    pwm_full, volts_full : str or labkit.display.Number
        Full scale of the amplifier in PWM units and in volts.

    Returns
    -------
    matplotlib.figure.Figure
        Lettering at the book's 12 pt; every label inside its box or clear of the others.
    """
    from schemdraw import dsp, flow

    from labkit.plots._schematic import canvas, draw

    fig, ax = canvas(_RIG_SIZE)
    head = {"arrowwidth": 0.1, "arrowlength": 0.11}  # arrowheads, inches

    def part(x0, x1, y0, y1, lines, color):  # a box from (x0, y0) to (x1, y1), inches
        return (flow.RoundBox(w=x1 - x0, h=y1 - y0, cornerradius=0.04).anchor("SW").at((x0, y0)).fill(color)
                .linewidth(1.0).label("\n".join(lines)))

    # the mechanical column, bottom to top: motor encoder, motor, gearbox, output encoder
    parts = {
        "box-menc": part(4.2, 5.98, 0.32, 1.06, ["motor encoder", f"{counts_per_rev}"], "#f4e3b2"),
        "box-motor": part(4.2, 5.98, 1.2, 2.12, ["DC motor"], "#c9d9ee"),
        "box-gear": part(4.2, 5.98, 2.26, 3.0, ["gearbox", f"{gear} : 1"], "#d9d9d9"),
        "box-oenc": part(4.2, 5.98, 3.3, 4.04, ["output encoder", f"{counts_per_rev}"], "#f4e3b2"),
        # the electrical side: the computer and the amplifier
        "box-pc": part(0.31, 2.5, 3.48, 4.86, ["control computer", "runs the law", f"every T = {sample_time}"],
                       "#e2efd9"),
        "box-amp": part(0.31, 2.5, 1.06, 1.96, ["PWM amplifier", f"±{pwm_full}", f"= ±{volts_full}"], "#f8d7d7"),
    }
    for gid, box in parts.items():
        draw(ax, [box], gid=gid, linespacing=1.3)
    pc, amp, motor = parts["box-pc"], parts["box-amp"], parts["box-motor"]
    menc, oenc = parts["box-menc"], parts["box-oenc"]
    # the output shaft runs behind the output encoder up to the arm, on its pivot; the bench below
    shaft, arm_y, pivot = motor.N[0], 4.94, 6.5
    shaft_pt, arm_pt = 5.0, 7.0  # their widths, points: they meet in a square corner
    draw(ax, [
        dsp.Line(capstyle="butt").at(parts["box-gear"].N).to((shaft, arm_y + arm_pt / 144.0)).color("#666666")
        .linewidth(shaft_pt).zorder(0),
        dsp.Line(capstyle="butt").at((shaft - shaft_pt / 144.0, arm_y)).to((pivot, arm_y)).color("#888888")
        .linewidth(arm_pt).label("arm", ofst=0.2, color="black"),
        dsp.Circle(radius=0.11).anchor("center").at((pivot, arm_y)).fill("#555555").linewidth(1.0),
        flow.Box(w=2.14, h=0.13).anchor("W").at((4.02, 0.17)).fill("#555555").linewidth(1.0)
        .label("bench", loc="left", ofst=0.1),
    ])
    # the signals
    blue, red = COLORS["linear"], COLORS["experiment"]
    left, up = 0.134, 4.165  # the motor counts' way round to the computer
    draw(ax, [
        # schemdraw keeps a "top" label on top; on this arrow, pointing down, "bottom" is its right
        dsp.Arrow(**head).at((1.41, pc.S[1])).to((1.41, amp.N[1]))
        .label("drive command\n(PWM units)", loc="bottom", ofst=0.13),
        dsp.Arrow(**head).at(amp.E).to((motor.W[0], amp.E[1])).label("motor voltage", ofst=0.05),
        dsp.Line().at(menc.W).to((left, menc.W[1])).color(blue)
        .label("motor counts: speed", loc="bottom", ofst=0.1, color=blue),
        dsp.Line().at((left, menc.W[1])).to((left, up)).color(blue),
        dsp.Arrow(**head).at((left, up)).to((pc.W[0], up)).color(blue),
        dsp.Arrow(**head).at(oenc.W).to((pc.E[0], oenc.W[1])).color(red)
        .label("output counts:\nposition", ofst=0.05, color=red),
    ], linespacing=1.3)
    return fig



def _pz_markers(ax, zeros, poles, kind, label, big):
    """Zeros (circles) and poles (crosses) of one transfer function; ``big`` ones surround the small ones."""
    color = COLORS[kind]
    z, p = np.asarray(zeros, dtype=complex), np.asarray(poles, dtype=complex)
    size = 15 if big else 8
    ax.plot(z.real, z.imag, "o", mfc="none", mec=color, ms=size, mew=1.6, linestyle="none", label=f"{label} zero")
    ax.plot(p.real, p.imag, "x" if big else "+", color=color, ms=size, mew=1.8 if big else 2.2, linestyle="none",
            label=f"{label} poles")



def pole_zero_maps(plant):
    """Chapter 2: poles and zeros of Gp(z) and Gv(z), the whole unit circle and zooms near z = 1 and z = −1.

    Gp(z)'s markers are drawn large and Gv(z)'s small, so that where the two share a pole
    or a zero both stay visible; the zooms separate the poles at 1 and a and show the
    hold's zero beside the unit circle.

    Parameters
    ----------
    plant : labkit.plant.VelocityPlant

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.ticker import MaxNLocator

    gp = ([-plant.z1], [1.0, plant.a])
    gv = ([-plant.z1], [0.0, plant.a])
    fig = plt.figure(figsize=(FIGSIZE[0], 5.0), layout="constrained")
    use_style()
    grid = fig.add_gridspec(2, 2, width_ratios=[1.7, 1.0])
    main = fig.add_subplot(grid[:, 0])
    w1 = max(0.7 * (1.0 - plant.a), 0.02)
    c1 = 0.5 * (1.0 + plant.a)
    w2 = max(1.6 * (1.0 - plant.z1), 0.01)
    c2 = -0.5 * (1.0 + plant.z1)
    zooms = [(fig.add_subplot(grid[0, 1]), c1, w1, "near z = 1"),
             (fig.add_subplot(grid[1, 1]), c2, w2, "near z = −1")]
    for ax in [main] + [z[0] for z in zooms]:
        theta = np.linspace(0.0, 2.0 * np.pi, 4001)
        ax.plot(np.cos(theta), np.sin(theta), color=COLORS["setpoint"], lw=1.0, ls=":", label="unit circle"
                if ax is main else None)
        ax.axhline(0.0, color="black", lw=0.5)
        ax.axvline(0.0, color="black", lw=0.5)
        _pz_markers(ax, *gp, "other", "Gp(z)", big=True)
        _pz_markers(ax, *gv, "linear", "Gv(z)", big=False)
        ax.set_aspect("equal", adjustable="box")
    main.set_xlim(-1.25, 1.25)
    main.set_ylim(-1.25, 1.25)
    main.set_xlabel("real part")
    main.set_ylabel("imaginary part")
    for ax, c, w, title in zooms:
        ax.set_xlim(c - w, c + w)
        ax.set_ylim(-w, w)
        ax.set_title(title, fontsize=FONT_PT)
        ax.set_xlabel("real part")
        ax.xaxis.set_major_locator(MaxNLocator(2))
        ax.yaxis.set_major_locator(MaxNLocator(3))
    zooms[1][0].set_xticks([-1.0])  # its ticks would run into each other: the unit circle's −1 says where it is
    shown = dict(zip(*reversed(main.get_legend_handles_labels())))
    order = ["Gp(z) poles", "Gv(z) poles", "Gp(z) zero", "Gv(z) zero", "unit circle"]  # a row per function
    fig.legend([shown[k] for k in order], order, loc="outside upper center", ncol=3)
    fig.get_layout_engine().set(hspace=0.06)
    return fig



def velocity_plant_step(step, first: int = 8):
    """Chapter 2: Gv(z)'s response to a held 1 V step at the samples, over the continuous model's speed.

    Left, the whole response; right, the first samples, with the continuous model's mean
    speed over each sample (what the rig's count difference measures) on which Gv(z)'s
    samples lie.

    Parameters
    ----------
    step : labkit.plant.VelocityStep
    first : int
        Samples shown in the right panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax, axz) = figure(1, 2, figsize=(FIGSIZE[0], 4.4), gridspec_kw={"width_ratios": [1.4, 1.0]})
    n = min(first, step.t_s.size - 1)
    near = step.t_fine_s <= step.t_s[n] * 1.0001
    for a, fine, k in ((ax, slice(None), slice(None)), (axz, near, slice(0, n + 1))):
        plot_signal(a, step.t_fine_s[fine], step.continuous_rad_per_s[fine], "fit", "continuous model, speed at t")
        if a is axz:
            a.plot(step.t_s[k], step.mean_rad_per_s[k], "s", ms=10, mfc="none", mec=COLORS["other"], mew=1.4,
                   linestyle="none", label="its mean over the sample ending at t")
        a.plot(step.t_s[k], step.gv_rad_per_s[k], "o", ms=4, color=COLORS["linear"], linestyle="none",
               label="Gv(z) at the samples")
    ax.set_ylabel("motor speed (rad/s per V)")
    ax.set_xlabel("time (s)")
    axz.set_xlabel("time (s), first samples")
    handles = dict(zip(*reversed(axz.get_legend_handles_labels())))
    fig.legend(list(handles.values()), list(handles), loc="outside upper center", ncol=2)
    return fig

