"""labkit.plots: the chapters' figures draw what they say."""

from __future__ import annotations

import numpy as np
import pytest

from labkit import Lab, published


# --- chapters 8-9: the report's root locus at its K, and the cancellations of Ragazzini's controller
def _lines(fig, label):
    return [line for ax in fig.axes for line in ax.get_lines() if line.get_label() == label]


def test_audit_locus_marks_the_three_gains_where_the_poles_are():
    import matplotlib.pyplot as plt
    from labkit import plots

    from labkit.design import closed_loop_poles

    outer = published.audit().design.outer
    K = published.PRINTED["K"].value
    fig = plots.audit_locus(outer, K)
    try:
        assert len(fig.axes) == 2
        (brk,) = _lines(fig, "breakaway point")
        assert brk.get_xdata()[0] == outer.z_break and brk.get_ydata()[0] == 0.0
        (at_K,) = _lines(fig, "poles at the report's K")
        assert sorted(at_K.get_xdata()) == pytest.approx(sorted(p.real for p in closed_loop_poles(outer, K)))
        (double,) = _lines(fig, "poles at twice the breakaway gain")
        assert sorted(np.abs(double.get_ydata())) == pytest.approx([0.0886] * 2, abs=1e-4)
        zoom = fig.axes[1]
        lo, hi = zoom.get_xlim()
        assert lo < min(at_K.get_xdata()) and max(at_K.get_xdata()) < hi and hi - lo < 0.01
    finally:
        plt.close(fig)


def test_cancellations_put_the_controllers_zeros_on_the_plants_poles():
    import matplotlib.pyplot as plt
    from labkit import plots

    lab = Lab.load()
    fig = plots.cancellations(lab.plant, lab.inner)
    try:
        (gc_zeros,) = _lines(fig, "zeros of $G_c(z)$")
        (gv_poles,) = _lines(fig, "poles of $G_v(z)$")
        (gv_zero,) = _lines(fig, "zero of $G_v(z)$")
        (gc_poles,) = _lines(fig, "poles of $G_c(z)$")
        assert sorted(gc_zeros.get_xdata()) == pytest.approx(sorted(gv_poles.get_xdata()), abs=1e-12)
        assert sorted(gv_poles.get_xdata()) == pytest.approx([0.0, lab.plant.a], abs=1e-12)
        assert gv_zero.get_xdata() == pytest.approx([-lab.plant.z1])
        assert sorted(gc_poles.get_xdata()) == pytest.approx([-lab.inner.a2, 1.0])
        lo, hi = fig.axes[1].get_xlim()
        assert lo < lab.plant.a < 1.0 < hi
    finally:
        plt.close(fig)
