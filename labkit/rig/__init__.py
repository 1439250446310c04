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
* :mod:`labkit.rig.shipped` — which shipped file a file is (:func:`is_virtual`), and the arm of a shipped run;
* :mod:`labkit.rig.calibrate` — the fit of the parameters to the course's files;
* :mod:`labkit.rig.fidelity` — what the parameters reach on those files, written into the
  parameter file by the calibration and read back by :func:`fidelity`.

``python -m labkit.rig ...`` is the command line's ``labkit rig ...``.
"""

from labkit._lazy import lazy_package

# Each name is imported from its submodule on first use (labkit._lazy), so that the design's
# checks, which ask labkit.rig.is_virtual, do not import the numba-compiled simulation.
lazy_package(__name__, {
    **dict.fromkeys(("REPORT_DESIGN", "course_profile", "make_data", "report_controller", "shipped_controller",
                     "shipped_design"), "data"),
    **dict.fromkeys(("SHIPPED_FILES", "SHIPPED_RUN_ARMS_MM", "is_virtual", "shipped_file", "shipped_run_arm_mm"),
                    "shipped"),
    **dict.fromkeys(("Fidelity", "RunFigures", "StepTestFigures", "fidelity"), "fidelity"),
    **dict.fromkeys(("ARM_RANGE_MM", "DEFAULT_PARAMS_PATH", "FULL", "IDEAL", "RigParams", "RigWarning", "Switches",
                     "arm_inertia_kg_m2", "load_params", "params_text", "save_params"), "params"),
    **dict.fromkeys(("GapShares", "Replay", "StepFidelity", "estimate_slip_phase", "gap_shares", "replay",
                     "step_fidelity"), "replay"),
    **dict.fromkeys(("BatchRuns", "RunSim", "StepSim", "round_controller", "simulate_run", "simulate_runs_batch",
                     "simulate_step_test", "simulate_step_tests_batch"), "simulate"),
    **dict.fromkeys(("ROBUSTNESS_ARMS_MM", "ROBUSTNESS_PLAY", "Sweep", "robustness_arms", "sweep"), "sweep"),
})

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
