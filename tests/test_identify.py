"""Identification of the law from a run alone (labkit.identify) on virtual and synthetic runs."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from labkit import rig
from labkit.errors import LabkitError
from labkit.identify import Identification, identify_run
from labkit.law import RigController

#: The controller the virtual run is made with: the report's design, not rounded.
MADE_WITH = RigController(0.912193529, 0.087806471, 0.364093610, -0.344284017, 222.80135)


@pytest.fixture(scope="module")
def virtual_run() -> pd.DataFrame:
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
    assert ident.controller() == RigController(ident.a1, ident.a2, ident.c0, ident.c1, ident.two_K)


def test_identify_is_deterministic(virtual_run):
    assert identify_run(virtual_run) == identify_run(virtual_run.copy())


def test_identify_refuses_a_run_at_rest():
    n = 200
    df = pd.DataFrame({"time_s": np.arange(n) * 0.008, "error_counts": np.zeros(n),
                       "motor_speed_counts_per_s": np.zeros(n), "pwm": np.zeros(n)})
    with pytest.raises(LabkitError, match="excite"):
        identify_run(df)


def _two_error_spikes(seed: int) -> pd.DataFrame:
    """68 samples of noise PWM and speed; the position error is zero except at two samples."""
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
