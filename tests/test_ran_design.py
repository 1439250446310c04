"""The design the rig ran (labkit.ran_design): the design chain inverted, from a law back to A, B, τ, T and K.

References: the report's design (A = 11667, B = 0.143, T = 8 ms, τ = 41 ms, gear 38.4: rig-facts), and
a real lab's case (issue 21: the lab file says A = 11686, B = 0.1039, T = 8 ms, τ = 48 ms; the rig ran
the design for B = 0.110 s), remade here on the virtual rig.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit import rig
from labkit.design import design_chain
from labkit.errors import LabkitError, LabkitWarning
from labkit.identify import identify_run
from labkit.law import verify_run
from labkit.ran_design import (DESIGN_NUMBERS, NOT_A_DESIGN, NotADesign, RanDesign, design_differences, invert,
                               ran_design)

REPORT = {"A": 11667.0, "B": 0.143, "T": 0.008, "tau": 0.041, "gear_ratio": 38.4}


def chain(**values):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabkitWarning)  # an implausible lab still has an exact inverse
        return design_chain(**values)


# 100 examples (Hypothesis's default; 200 before): each checks the inverse to 1e-9, which a wrong formula misses
# over most of the box; the report's design and the refusals are tested on their own below.
@settings(max_examples=100, deadline=None)
@given(A=st.floats(2000.0, 40000.0), B=st.floats(0.02, 1.0), T=st.floats(0.001, 0.02),
       tau_over_T=st.floats(1.5, 40.0), gear=st.floats(5.0, 100.0))
def test_design_law_inverse_gives_the_design_back(A, B, T, tau_over_T, gear) -> None:
    d = chain(A=A, B=B, T=T, tau=tau_over_T * T, gear_ratio=gear)
    ran = invert(d.controller(), T)
    assert isinstance(ran, RanDesign)
    for got, want in ((ran.A_counts_per_s_per_V, A), (ran.B_s, B), (ran.tau_s, tau_over_T * T),
                      (ran.K_per_s, d.outer.K_break)):
        assert got == pytest.approx(want, rel=1e-9)
    assert ran.sample_time_s == T and set(ran.stderr) == set(DESIGN_NUMBERS) and not any(ran.stderr.values())
    again = ran.controller()  # and forward once more: the same law
    for name in ("a1", "a2", "c0", "c1", "two_K"):
        assert getattr(again, name) == pytest.approx(getattr(d.controller(), name), rel=1e-9, abs=1e-15)


def test_the_reports_law_is_the_reports_design() -> None:
    ran = invert(chain(**REPORT).controller(), 0.008)
    assert ran.values() == pytest.approx({"A": 11667.0, "B": 0.143, "tau": 0.041, "sample_time": 0.008, "K": 111.40},
                                         rel=1e-4)


@pytest.mark.parametrize(("change", "cause", "value"), [
    ({"a1": 0.95}, "not_integrating", 0.95 + 0.08780647),
    ({"c1": -0.37}, "zero_outside", 0.37 / 0.36409361),
    ({"c1": 0.1}, "zero_outside", -0.1 / 0.36409361),
    ({"a2": -0.01, "a1": 1.01}, "a2_not_positive", -0.01),
    ({"a2": 0.9, "a1": 0.1}, "pole_outside", 1 - 0.9 * (1 + 0.98153) / 0.98153),
    ({"c0": -0.36, "c1": 0.34}, "c0_not_positive", -0.36),
])
def test_a_law_that_is_no_design_says_why(change, cause, value) -> None:
    law = dataclasses.replace(chain(**REPORT).controller(), **change)
    found = invert(law, 0.008)
    assert isinstance(found, NotADesign) and found.cause == cause and cause in NOT_A_DESIGN
    assert found.value == pytest.approx(value, rel=1e-3)


def test_no_law_is_no_design_and_a_controller_needs_its_sample_time() -> None:
    assert ran_design(None) == NotADesign(cause="not_identified", value=None)
    with pytest.raises(LabkitError, match="sample_time_s"):
        invert(chain(**REPORT).controller())
    with pytest.raises(LabkitError, match="sample_time_s=0"):
        invert(chain(**REPORT).controller(), 0.0)


# ----------------------------------------------------------------------------- from a run


LAB = {"A": 11686.0, "B": 0.1039, "T": 0.008, "tau": 0.048, "gear_ratio": 38.4}


@pytest.fixture(scope="module")
def run_for_another_B() -> pd.DataFrame:
    made_with = rig.round_controller(chain(**{**LAB, "B": 0.110}).controller())
    return rig.simulate_run(rig.load_params(), 335, rig.course_profile(), made_with, seed=21, warn=False).frame()


def test_the_design_a_run_was_made_with_is_read_back_from_it(run_for_another_B) -> None:
    """The lab file says B = 0.1039 s; the rig ran the design for 0.110 s: ran_design finds 0.110, and only B differs."""
    ident = identify_run(run_for_another_B)
    ran = ran_design(ident)
    assert abs(ran.B_s - 0.110) < 3 * ran.stderr["B"] and ran.stderr["B"] < 0.002
    lab = chain(**LAB)
    lab_values = {"A": LAB["A"], "B": LAB["B"], "tau": LAB["tau"], "sample_time": LAB["T"], "K": lab.outer.K_break}
    differs = {d.key: d.differs for d in design_differences(ran, lab_values)}
    assert differs == {"A": False, "B": True, "tau": False, "sample_time": False, "K": False}
    # that design replays the logged PWM within ±1 unit on (nearly) every sample; the lab file's does not
    assert verify_run(run_for_another_B, ran.controller()).match_within_1_pwm >= 0.995
    assert verify_run(run_for_another_B, lab.controller()).match_within_1_pwm < 0.995


def test_the_delta_method_errors_are_the_spread_over_runs_that_differ_only_in_their_encoders() -> None:
    n = 32
    off = np.random.default_rng(5).uniform(0.0, 1.0, (2, n))
    c = rig.round_controller(chain(**REPORT).controller())
    b = rig.simulate_runs_batch([rig.load_params()] * n, 445.0, rig.course_profile(), c, encoder_offsets=off,
                                warn=False)
    found = []
    for j in range(n):
        frame = pd.DataFrame({"time_s": 0.008 * np.arange(b.pwm.shape[0]),
                              "error_counts": b.setpoint_counts - b.output_counts[:, j],
                              "motor_speed_counts_per_s": b.motor_speed_counts_per_s[:, j], "pwm": b.pwm[:, j]})
        found.append(ran_design(identify_run(frame)))
    for key in ("A", "B", "tau", "K"):
        spread = np.std([r.value(key) for r in found], ddof=1)
        se = np.mean([r.stderr[key] for r in found])
        assert 0.6 < spread / se < 1.6, key
        mean = np.mean([r.value(key) for r in found])  # and around the design that made them
        assert abs(mean - invert(c, 0.008).value(key)) < 4 * se / math.sqrt(n) + 0.01 * se, key


def test_a_ran_design_is_frozen() -> None:
    ran = invert(chain(**REPORT).controller(), 0.008)
    with pytest.raises(dataclasses.FrozenInstanceError):
        ran.B_s = 0.1  # type: ignore[misc]
    with pytest.raises(TypeError):
        ran.stderr["B"] = 1.0  # type: ignore[index]
