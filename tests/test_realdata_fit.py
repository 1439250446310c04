"""The step fit on the course's measured step tests (skipped when the files are absent)."""

from __future__ import annotations

import numpy as np
import pytest

from labkit.design import design_chain
from labkit.errors import LabkitError
from labkit.fit import first_order_logged_speed, fit_step
from labkit.io import read_lab_file, read_step_test

pytestmark = pytest.mark.realdata

# Least-squares fits of the notes (../shared/notes/rig-facts.md). They take the logged speed
# for the speed at the end of its sample, which puts the curve about half a sample late.
NOTES_LSQ = {"ROT445": (11643.0, 0.1452), "ROT335": (11686.0, 0.1039), "ROT225": (11713.0, 0.0818)}


def test_graphical_on_rot445_matches_the_report(real_data_dir, report):
    fit = fit_step(read_step_test(real_data_dir / "ROT445.M"))
    assert fit.method == "graphical"
    assert fit.A_counts_per_s_per_V == pytest.approx(report["A_plot"], rel=0.005)
    assert fit.B_s == pytest.approx(report["B"], rel=0.02)
    # the notes' interpolated crossing is about 0.142 s
    assert fit.B_s == pytest.approx(0.142, abs=0.0015)
    assert fit.t0_s == 0.0 and fit.t_end_s == pytest.approx(0.998)


@pytest.mark.parametrize("name", sorted(NOTES_LSQ))
def test_lsq_against_the_notes(real_data_dir, name):
    """A as in the notes (the plateau does not care when a sample is logged); B shorter by about
    half a 2 ms sample, the lag the notes' fit put into the curve."""
    A, B = NOTES_LSQ[name]
    fit = fit_step(read_step_test(real_data_dir / f"{name}.M"), method="lsq")
    assert fit.A_counts_per_s_per_V == pytest.approx(A, rel=1e-3)
    assert 0.0009 < B - fit.B_s < 0.0013
    assert fit.t_end_s == pytest.approx(1.000) and fit.hac_lag_samples == 5
    assert 1000 < fit.residual_rms_counts_per_s < 20000


@pytest.mark.parametrize("name", sorted(NOTES_LSQ))
def test_lsq_errors_allow_for_the_correlated_residuals(real_data_dir, name):
    """The residuals are positively correlated over the first samples (the gearbox transient), so the
    Newey–West error of B is larger than the one that takes them as independent (lag 0)."""
    step = read_step_test(real_data_dir / f"{name}.M")
    hac = fit_step(step, method="lsq")
    white = fit_step(step, method="lsq", hac_lag_s=0.0)
    assert hac.B_s == white.B_s and hac.A_counts_per_s_per_V == white.A_counts_per_s_per_V
    assert hac.B_stderr > 1.5 * white.B_stderr
    assert hac.A_stderr > 1.5 * white.A_stderr
    # and still well below the spread of the report's own readings of B (0.142-0.146 s)
    assert hac.B_stderr < 0.003 and hac.A_stderr < 0.005 * hac.A_counts_per_s_per_V


def test_lsq_is_the_least_squares_optimum(real_data_dir):
    """No nearby (A, B), the graphical reading among them, fits the logged speed better."""
    step = read_step_test(real_data_dir / "ROT445.M")
    fit = fit_step(step, "lsq")
    d = step.data
    rows = (d["time_s"] > 0) & (d["time_s"] <= fit.t_end_s + 1e-9)
    t, v = d["time_s"][rows].to_numpy(), d["motor_speed_counts_per_s"][rows].to_numpy()

    def rms(A, B):
        return float(np.sqrt(np.mean((v - first_order_logged_speed(t, A, B, 0.002)) ** 2)))

    best = rms(fit.A_counts_per_s_per_V, fit.B_s)
    assert best == pytest.approx(fit.residual_rms_counts_per_s, rel=1e-12)
    g = fit_step(step)
    assert rms(g.A_counts_per_s_per_V, g.B_s) > best
    for dA, dB in ((1.001, 1.0), (0.999, 1.0), (1.0, 1.001), (1.0, 0.999)):
        assert rms(fit.A_counts_per_s_per_V * dA, fit.B_s * dB) > best


@pytest.mark.parametrize("name", ["A_MORRIS.M", "INPUT.TXT"])
def test_files_without_a_step_are_refused(real_data_dir, name):
    lab = read_lab_file(real_data_dir / name)
    with pytest.raises(LabkitError, match=name.replace(".", r"\.")):
        fit_step(lab)


def test_fit_to_design_on_rot445(real_data_dir):
    fit = fit_step(read_step_test(real_data_dir / "ROT445.M"))
    d = design_chain(A=fit.A_counts_per_s_per_V, B=fit.B_s, T=0.008, tau=0.041, gear_ratio=38.4, fit=fit)
    assert d.fit is fit
    # the design moves little from the report's K = 111.40 when the fit's own B is used
    assert d.outer.K_break == pytest.approx(111.40, rel=0.03)
