"""Figures of the published report's design: its root locus at its K, the controller's cancellations (chapters 8-9)."""

from __future__ import annotations

import numpy as np

from labkit.plots.style import COLORS, figure

__all__ = [
    "audit_locus",
    "cancellations",
]


def audit_locus(outer, K_printed: float):
    """Chapter 8: the position loop's root locus near its breakaway point, with three gains marked.

    The closed-loop poles at the report's K (from its mouse click), at the closed-form
    breakaway gain and at twice that gain (2K typed where K was meant). The right panel
    magnifies the breakaway point, where the first two lie a hair apart.

    Parameters
    ----------
    outer : labkit.design.OuterLoop
    K_printed : float
        The report's K, 1/s.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from labkit.design import closed_loop_poles

    zp, zb, Kb = outer.inner.zp, outer.z_break, outer.K_break
    gains = np.concatenate([np.linspace(0.0, Kb, 400), np.linspace(Kb, 4.0 * Kb, 400)[1:]])
    branches = np.array([closed_loop_poles(outer, K) for K in gains])
    marks = [(closed_loop_poles(outer, K_printed), "linear", "o", "poles at the report's K"),
             ((complex(zb), complex(zb)), "design", "D", "breakaway point"),
             (closed_loop_poles(outer, 2.0 * Kb), "other", "s", "poles at twice the breakaway gain")]
    fig, (ax, zoom) = figure(1, 2)
    for axes in (ax, zoom):
        for b in range(branches.shape[1]):
            axes.plot(branches[:, b].real, branches[:, b].imag, color=COLORS["setpoint"], linewidth=1.2,
                      label="root locus" if (axes is ax and b == 0) else None)
        axes.plot([zp, 1.0], [0.0, 0.0], "x", color="black", ms=9, mew=1.5,
                  label="open-loop poles" if axes is ax else None)
        for poles, kind, marker, label in marks:
            p = np.asarray(poles)
            axes.plot(p.real, p.imag, marker, color=COLORS[kind], mfc="none", ms=8, mew=1.5, linestyle="none",
                      label=label if axes is ax else None)
        axes.set_aspect("equal", adjustable="box")
    width = 1.0 - zp
    ax.set_xlim(zp - 0.1 * width, 1.0 + 0.1 * width)
    ax.set_ylim(-0.6 * width, 0.6 * width)
    half = 4.0 * abs(closed_loop_poles(outer, K_printed)[0] - zb) + 1e-4
    zoom.set_xlim(zb - half, zb + half)
    zoom.set_ylim(-half, half)
    zoom.ticklabel_format(useOffset=False)
    zoom.locator_params(nbins=3)
    ax.set_xlabel("real part")
    ax.set_ylabel("imaginary part")
    zoom.set_xlabel("real part, near the breakaway")
    fig.legend(loc="outside upper center", ncol=2)
    return fig



def cancellations(plant, inner):
    """Chapter 9: the poles and zeros of the velocity plant Gv(z) and of its controller Gc(z).

    Gc's zeros sit on Gv's poles at z = 0 and z = a (drawn as rings round the crosses);
    Gv's zero at −z1 is left alone; Gc's poles are the integrator at 1 and −a2. The right
    panel magnifies the neighbourhood of z = 1, where a and the integrator lie close.

    Parameters
    ----------
    plant : labkit.plant.VelocityPlant
    inner : labkit.design.InnerDesign

    Returns
    -------
    matplotlib.figure.Figure
    """
    import control

    fig, (ax, zoom) = figure(1, 2)
    gv, gc = COLORS["linear"], COLORS["other"]
    pz = [(control.zeros(plant.Gv_z), "o", gv, 8, "zero of $G_v(z)$"),
          (control.poles(plant.Gv_z), "x", gv, 9, "poles of $G_v(z)$"),
          (control.zeros(inner.Gc), "o", gc, 15, "zeros of $G_c(z)$"),
          (control.poles(inner.Gc), "+", gc, 12, "poles of $G_c(z)$")]
    names = [(-plant.z1, "$-z_1$", 14), (-inner.a2, "$-a_2$", 14), (0.0, "$0$", -24), (plant.a, "$a$", 14),
             (1.0, "$1$", 14)]
    span = 1.0 - plant.a
    window = (plant.a - 0.6 * span, 1.0 + 0.6 * span)
    for axes in (ax, zoom):
        theta = np.linspace(0.0, 2.0 * np.pi, 2001)
        axes.plot(np.cos(theta), np.sin(theta), color=COLORS["setpoint"], linewidth=0.8, linestyle=":")
        axes.axhline(0.0, color="black", linewidth=0.5)
        for points, marker, color, size, label in pz:
            p = np.asarray(points, dtype=complex)
            axes.plot(p.real, p.imag, marker, color=color, mfc="none", ms=size, mew=1.6, linestyle="none",
                      label=label if axes is ax else None)
        for x, text, above in names:
            if axes is ax and x > plant.a - 0.1:
                continue  # a and 1 are named in the magnified panel
            if axes is zoom and not window[0] <= x <= window[1]:
                continue
            axes.annotate(text, (x, 0.0), xytext=(0, above), textcoords="offset points", ha="center")
        axes.set_aspect("equal", adjustable="box")
    ax.axvline(0.0, color="black", linewidth=0.5)
    ax.set_xlim(-1.2, 1.2)
    ax.set_ylim(-1.2, 1.2)
    zoom.set_xlim(*window)
    half = (window[1] - window[0]) / 2.0
    zoom.set_ylim(-half, half)
    ax.indicate_inset((window[0], -half, window[1] - window[0], 2.0 * half), zoom, edgecolor="black")
    ax.set_xlabel("real part")
    ax.set_ylabel("imaginary part")
    zoom.set_xlabel("real part, near z = 1")
    fig.legend(loc="outside upper center", ncol=2)
    return fig

