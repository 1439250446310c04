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



def _box(ax, x, y, w, h, lines, color, gid):
    """A labelled box of the rig schematic; the label is centred and tagged with the box's gid."""
    import matplotlib.patches as mpatches

    ax.add_patch(mpatches.FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.04", fc=color, ec="black", lw=1.0,
                                         gid=gid))
    ax.text(x + w / 2, y + h / 2, "\n".join(lines), ha="center", va="center", gid=gid, linespacing=1.3)



def _wire(ax, points, color="black"):
    """A signal path through ``points`` with an arrow head at the last one."""
    xs, ys = zip(*points)
    ax.plot(xs[:-1], ys[:-1], color=color, lw=1.4, solid_capstyle="butt")
    ax.annotate("", xy=points[-1], xytext=points[-2], arrowprops={"arrowstyle": "-|>", "lw": 1.4, "color": color,
                                                                  "shrinkA": 0, "shrinkB": 0})



def rig_schematic(gear, sample_time, counts_per_rev, pwm_full, volts_full):
    """Chapter 0: the rig's parts and the signals between them.

    The numbers come in already written (:func:`labkit.display.values` and
    :func:`labkit.display.scales`), so the figure shows them as the text does.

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
    import matplotlib.patches as mpatches

    fig, ax = figure(figsize=(FIGSIZE[0], 5.6))
    ax.set_xlim(0.0, 10.0)
    ax.set_ylim(0.0, 8.0)
    ax.axis("off")
    # the mechanical column: bench, motor encoder, motor, gearbox, output shaft and its encoder, arm
    shaft = 7.6
    ax.add_patch(mpatches.Rectangle((6.0, 0.15), 3.2, 0.18, fc="#555555", ec="black"))
    ax.text(5.85, 0.24, "bench", ha="right", va="center")
    _box(ax, 6.3, 0.5, 2.6, 1.0, ["motor encoder", f"{counts_per_rev}"], "#f4e3b2", "box-menc")
    _box(ax, 6.3, 1.75, 2.6, 1.25, ["DC motor"], "#c9d9ee", "box-motor")
    _box(ax, 6.3, 3.25, 2.6, 1.0, ["gearbox", f"{gear} : 1"], "#d9d9d9", "box-gear")
    ax.plot([shaft, shaft], [4.3, 7.05], color="#666666", lw=5, solid_capstyle="butt", zorder=0)
    _box(ax, 6.3, 4.75, 2.6, 1.0, ["output encoder", f"{counts_per_rev}"], "#f4e3b2", "box-oenc")
    ax.plot([shaft, 9.7], [7.05, 7.05], color="#888888", lw=7, solid_capstyle="butt")
    ax.add_patch(mpatches.Circle((9.7, 7.05), 0.16, fc="#555555", ec="black"))
    ax.text(8.65, 7.35, "arm", ha="center", va="bottom")
    # the electrical side: the computer and the amplifier
    _box(ax, 0.5, 5.0, 3.2, 1.9, ["control computer", "runs the law", f"every T = {sample_time}"], "#e2efd9",
         "box-pc")
    _box(ax, 0.5, 1.55, 3.2, 1.2, ["PWM amplifier", f"±{pwm_full}", f"= ±{volts_full}"], "#f8d7d7", "box-amp")
    _wire(ax, [(2.1, 4.96), (2.1, 2.81)])
    ax.text(2.3, 3.9, "drive command\n(PWM units)", va="center", linespacing=1.3)
    _wire(ax, [(3.76, 2.15), (6.24, 2.15)])
    ax.text(5.0, 2.3, "motor voltage", ha="center", va="bottom")
    _wire(ax, [(6.24, 1.0), (0.2, 1.0), (0.2, 5.95), (0.44, 5.95)], COLORS["linear"])
    ax.text(3.3, 0.85, "motor counts: speed", ha="center", va="top", color=COLORS["linear"])
    _wire(ax, [(6.24, 5.25), (3.76, 5.25)], COLORS["experiment"])
    ax.text(5.0, 5.4, "output counts:\nposition", ha="center", va="bottom", color=COLORS["experiment"],
            linespacing=1.3)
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
        ax.xaxis.set_major_locator(MaxNLocator(2))
        ax.yaxis.set_major_locator(MaxNLocator(3))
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

