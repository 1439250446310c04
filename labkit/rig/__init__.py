"""The virtual rig: a calibrated nonlinear model of the position-control rig.

The model makes the files in ``data/`` (the course's own measured files may not be
shipped) and measures, switch by switch, how much each non-ideality adds to the gap
between the report's linear simulation and the experiment. Its parts:

* :mod:`labkit.rig.params` — :class:`RigParams`, their TOML file, the shipped default, :class:`Switches`;
* :mod:`labkit.rig.kernel` — the numba-compiled physics, encoders and law;
* :mod:`labkit.rig.simulate` — step tests and closed-loop runs, one or a batch;
* :mod:`labkit.rig.replay` — a logged run on the model: slip phase, :func:`replay`,
  :func:`gap_shares`, step-test fidelity;
* :mod:`labkit.rig.sweep` — a run's controller over other arms, gear play or switches (:func:`sweep`);
* :mod:`labkit.rig.data` — the shipped data (:func:`make_data`), the course's profile,
  the report's controller;
* :mod:`labkit.rig.calibrate` — the fit of the parameters to the course's files;
* :mod:`labkit.rig.fidelity` — what the parameters reach on those files, written into the
  parameter file by the calibration and read back by :func:`fidelity`.

``python -m labkit.rig ...`` is the command line's ``labkit rig ...``.
"""

from labkit.rig.data import (
    REPORT_DESIGN,
    SHIPPED_FILES,
    SHIPPED_RUN_ARMS_MM,
    course_profile,
    is_virtual,
    make_data,
    report_controller,
    shipped_controller,
    shipped_design,
    shipped_file,
    shipped_run_arm_mm,
)
from labkit.rig.fidelity import Fidelity, RunFigures, StepTestFigures, fidelity
from labkit.rig.params import (
    ARM_RANGE_MM,
    DEFAULT_PARAMS_PATH,
    FULL,
    IDEAL,
    RigParams,
    RigWarning,
    Switches,
    arm_inertia_kg_m2,
    load_params,
    params_text,
    save_params,
)
from labkit.rig.replay import (
    GapShares,
    Replay,
    StepFidelity,
    estimate_slip_phase,
    gap_shares,
    replay,
    step_fidelity,
)
from labkit.rig.simulate import (
    BatchRuns,
    RunSim,
    StepSim,
    round_controller,
    simulate_run,
    simulate_runs_batch,
    simulate_step_test,
    simulate_step_tests_batch,
)
from labkit.rig.sweep import ROBUSTNESS_ARMS_MM, ROBUSTNESS_PLAY, Sweep, robustness_arms, sweep

__all__ = [
    "ARM_RANGE_MM",
    "DEFAULT_PARAMS_PATH",
    "FULL",
    "IDEAL",
    "REPORT_DESIGN",
    "BatchRuns",
    "Fidelity",
    "GapShares",
    "Replay",
    "RunFigures",
    "RigParams",
    "RigWarning",
    "RunSim",
    "StepFidelity",
    "StepSim",
    "StepTestFigures",
    "Switches",
    "arm_inertia_kg_m2",
    "course_profile",
    "estimate_slip_phase",
    "fidelity",
    "gap_shares",
    "load_params",
    "is_virtual",
    "make_data",
    "params_text",
    "replay",
    "report_controller",
    "shipped_controller",
    "shipped_design",
    "round_controller",
    "save_params",
    "simulate_run",
    "simulate_runs_batch",
    "simulate_step_test",
    "simulate_step_tests_batch",
    "step_fidelity",
    "SHIPPED_RUN_ARMS_MM",
    "shipped_file",
    "shipped_run_arm_mm",
    "ROBUSTNESS_ARMS_MM",
    "ROBUSTNESS_PLAY",
    "Sweep",
    "robustness_arms",
    "sweep",
]
