"""Identification of the law from a run alone (labkit.identify) on virtual and synthetic runs."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from labkit import rig
from labkit.errors import LabkitError
from labkit.identify import Identification, identify_run
from labkit.law import RigController

#: The controller the virtual run is made with: the report's design, not rounded.
MADE_WITH = RigController(a1=0.912193529, a2=0.087806471, c0=0.364093610, c1=-0.344284017, two_K=222.80135)


@pytest.fixture(scope="module")
def virtual_run() -> pd.DataFrame:
    import pandas as pd

    sim = rig.simulate_run(rig.load_params(), 445, rig.course_profile(), MADE_WITH,
                           switches=replace(rig.FULL, coefficient_rounding=False), seed=7)
    return sim.frame()


def test_identify_recovers_the_controller_of_a_virtual_run(virtual_run):
    ident = identify_run(virtual_run)
    assert ident.a1 + ident.a2 == pytest.approx(1.0, abs=1e-12)
    assert ident.K == pytest.approx(ident.two_K / 2)
    assert ident.stderr["K"] == pytest.approx(ident.stderr["two_K"] / 2)
    assert ident.two_K == pytest.approx(MADE_WITH.two_K, rel=0.02)
    for name in ("a2", "c0", "c1", "two_K"):
        assert abs(getattr(ident, name) - getattr(MADE_WITH, name)) < 4 * ident.stderr[name] + 1e-3, name
    assert ident.match_within_1_pwm > 0.98
    assert 0 < ident.n_used <= len(virtual_run) - 4
    assert ident.controller() == RigController(a1=ident.a1, a2=ident.a2, c0=ident.c0, c1=ident.c1, two_K=ident.two_K)


def test_identify_is_deterministic(virtual_run):
    assert identify_run(virtual_run) == identify_run(virtual_run.copy())


def test_identify_refuses_a_run_at_rest():
    import pandas as pd

    n = 200
    df = pd.DataFrame({"time_s": np.arange(n) * 0.008, "error_counts": np.zeros(n),
                       "motor_speed_counts_per_s": np.zeros(n), "pwm": np.zeros(n)})
    with pytest.raises(LabkitError, match="excite"):
        identify_run(df)


def _two_error_spikes(seed: int) -> pd.DataFrame:
    """68 samples of noise PWM and speed; the position error is zero except at two samples."""
    import pandas as pd

    rng = np.random.default_rng(seed)
    n = 68
    err = np.zeros(n)
    err[30], err[55] = 3.0, -3.0
    return pd.DataFrame({"time_s": np.arange(n) * 0.008, "error_counts": err,
                         "motor_speed_counts_per_s": rng.integers(-3, 4, n) * 125.0,
                         "pwm": rng.integers(-2, 3, n).astype(float)})


def test_a_singular_identification_is_one_labkit_error():
    # Seed 3: the two samples with an error are the ones dropped as outliers, so the kept
    # samples leave 2K without data and the least-squares covariance is singular.
    # (It was a numpy.linalg.LinAlgError traceback.)
    with pytest.raises(LabkitError, match=r"run DataFrame: .*do not determine it"):
        identify_run(_two_error_spikes(3))


@pytest.mark.parametrize("seed", range(12))
def test_identification_of_noise_fails_only_with_labkit_error(seed):
    try:
        ident = identify_run(_two_error_spikes(seed))
    except LabkitError as exc:
        assert str(exc).startswith("run DataFrame: ") and "\n" not in str(exc)
    else:
        assert isinstance(ident, Identification) and ident.two_K > 0


# ----------------------------------------------------------------------------- which number of a law is off


def _ident(**values) -> Identification:
    base = dict(T_s=0.008, a1=0.912, a2=0.088, c0=0.364, c1=-0.344, two_K=222.8, K=111.4,
                stderr={"a1": 0.002, "a2": 0.002, "c0": 0.0007, "c1": 0.0007, "two_K": 3.0, "K": 1.5},
                match_within_1_pwm=0.99, n_used=1900, n_rejected=0, residual_rms_pwm=0.4)
    return Identification(**{**base, **values})


def test_a_number_is_off_when_it_is_beyond_three_standard_errors_and_the_tolerance():
    from labkit.identify import law_difference

    design = RigController(a1=0.912, a2=0.088, c0=0.364, c1=-0.344, two_K=222.8)
    # c0 1 % off at 5 standard errors (A_MORRIS.M's case): more than noise, less than the tolerance: not off
    # c1 2 % off at 10 standard errors: off; 2K 2 % off but within 3 standard errors: not off
    found = {d.name: d for d in law_difference(_ident(c0=0.364 * 0.99, c1=-0.344 * 1.02, two_K=222.8 * 1.02), design)}
    assert list(found) == ["a2", "c0", "c1", "two_K"]
    assert [found[n].off for n in found] == [False, False, True, False]
    assert found["c0"].rel_diff == pytest.approx(-0.01) and found["c0"].stderrs == pytest.approx(-0.00364 / 0.0007)
    assert found["c1"].rel_diff == pytest.approx(-0.02)  # c1 is negative: larger in magnitude is a negative change
    assert found["two_K"].rel_stderr == pytest.approx(3.0 / 222.8)


def test_the_books_design_has_its_c0_and_c1_off_and_its_2K_right(virtual_run):
    """The graphical fit of the virtual ROT445.M changes c0 and c1 by 2.3 % and K hardly: the law names them, not 2K."""
    from pathlib import Path

    from labkit.design import design_chain
    from labkit.fit import fit_step
    from labkit.identify import law_difference
    from labkit.io import read_step_test

    fit = fit_step(read_step_test(Path(__file__).resolve().parents[1] / "data" / "ROT445.M"), method="graphical")
    book = design_chain(A=fit.A_counts_per_s_per_V, B=fit.B_s, T=0.008, tau=0.041, gear_ratio=38.4).controller()
    ident = identify_run(virtual_run)
    off = {d.name: d.off for d in law_difference(ident, book)}
    assert off == {"a2": False, "c0": True, "c1": True, "two_K": False}
    assert not any(d.off for d in law_difference(ident, rig.report_controller()))
