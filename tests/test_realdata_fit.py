"""The step fit on the course's measured step tests (skipped when the files are absent)."""

from __future__ import annotations

import pytest

from labkit.design import design_chain
from labkit.fit import fit_step
from labkit.io import read_step_test

pytestmark = pytest.mark.realdata

# Least-squares fits of the notes (../shared/notes/rig-facts.md).
LSQ = {"ROT445": (11643.0, 0.1452), "ROT335": (11686.0, 0.1039), "ROT225": (11713.0, 0.0818)}


def test_graphical_on_rot445_matches_the_report(real_data_dir, report):
    fit = fit_step(read_step_test(real_data_dir / "ROT445.M"))
    assert fit.method == "graphical"
    assert fit.A_counts_per_s_per_V == pytest.approx(report["A_plot"], rel=0.005)
    assert fit.B_s == pytest.approx(report["B"], rel=0.02)
    # the notes' interpolated crossing is about 0.142 s
    assert fit.B_s == pytest.approx(0.142, abs=0.0015)
    assert fit.t0_s == 0.0 and fit.t_end_s == pytest.approx(0.998)


@pytest.mark.parametrize("name", sorted(LSQ))
def test_lsq_matches_the_notes(real_data_dir, name):
    A, B = LSQ[name]
    fit = fit_step(read_step_test(real_data_dir / f"{name}.M"), method="lsq")
    assert fit.A_counts_per_s_per_V == pytest.approx(A, abs=1.0)
    assert fit.B_s == pytest.approx(B, abs=0.0001)
    # standard errors are small but not zero; the rms is dominated by the backlash dip
    assert 0 < fit.A_stderr < 0.005 * A
    assert 0 < fit.B_stderr < 0.02 * B
    assert 1000 < fit.residual_rms_counts_per_s < 20000


def test_lsq_fits_better_than_graphical(real_data_dir):
    f = read_step_test(real_data_dir / "ROT445.M")
    assert fit_step(f, "lsq").residual_rms_counts_per_s < fit_step(f).residual_rms_counts_per_s


@pytest.mark.parametrize("name", ["A_MORRIS.M", "INPUT.TXT"])
def test_files_without_a_step_are_refused(real_data_dir, name):
    from labkit.errors import LabkitError
    from labkit.io import read_lab_file

    lab = read_lab_file(real_data_dir / name)
    with pytest.raises(LabkitError, match=name.replace(".", r"\.")):
        fit_step(lab)


def test_fit_to_design_on_rot445(real_data_dir):
    fit = fit_step(read_step_test(real_data_dir / "ROT445.M"))
    d = design_chain(fit.A_counts_per_s_per_V, fit.B_s, 0.008, 0.041, 38.4, fit=fit)
    assert d.fit is fit
    # the design moves little from the report's K = 111.40 when the fit's own B is used
    assert d.outer.K_break == pytest.approx(111.40, rel=0.03)
