"""A student's lab, computed once: from lab.toml to the numbers for the rig, and each Part's runs.

The book's chapters, the command line and the tests all ask this one object::

    lab = Lab.load()                          # data/lab.toml, $LABKIT_CONFIG, or the shipped lab
    lab = Lab.load("my/lab.toml", tau=0.030)  # the same lab with a value changed in code
    lab = Lab.from_values(A=11667, B=0.143, sample_time=0.008, tau=0.041, gear_ratio=38.4)

    lab.fit, lab.plant, lab.inner, lab.outer  # the design chain
    lab.rig_inputs                            # what the student types into the rig
    lab.design_arm, lab.plant_match           # which arm the design plant belongs to, and which step test it matches
    lab.checks                                # the lab's inputs checked against each other
    lab.part_a.recorded, lab.part_a.state     # has the Part A run been recorded? made / not made / not recorded / file missing
    lab.part_a.measured_on                    # "run" or "prediction": what its measures are measured on
    lab.part_a.steps, lab.part_a.gap_shares   # its measures: the run's once recorded, the prediction's before
    lab.part_a.prediction                     # what the design predicts for it (before and after the session)
    lab.part_a.verdict                        # was the Part A run made with this design? (None before the run)
    lab.part_a.ran_design                     # the design the rig ran, read back from the run (None before it)
    lab.same_controller                       # did Parts A and B run the same controller?
    lab.part_a.linear, lab.part_a.virtual     # the linear simulation and the virtual rig beside the run
    lab.part_a.replay_kind                    # that replay: the rig's own output, a fit, or a prediction

Values changed in code take the lab file's own names (:data:`labkit.config.DESIGN_KEYS`):
``sample_time`` (or ``T``), ``tau``, ``gear_ratio``, ``fit``, ``A``, ``B``, ``step_file``,
``arm_mm`` and ``setpoint_file``.

Each result is computed the first time it is asked for and kept, so a chapter that shows
the design and another that uses it run the chain once each, the same way, and the command
line gives the same answers as the book.

The package, one job a module (the facade imports the others; none of them imports it):

- :mod:`labkit.lab.core`: :class:`Lab` and :class:`RigInputs`, the facade;
- :mod:`labkit.lab.part`: :class:`Part` (a Part's run, its verdict, the simulations beside it);
- :mod:`labkit.lab.prediction`: :class:`Prediction`, what the design predicts for a Part's run;
- :mod:`labkit.lab.arms`: which arm the design plant belongs to (:class:`PlantMatch`, :class:`DesignArm`);
- :mod:`labkit.lab.checks`: the lab's inputs checked against each other (:class:`Check`, :class:`RunCheck`);
- :mod:`labkit.lab.files`: the set points and the data files a lab names (:func:`lab_files`);
- :mod:`labkit.lab.whatifs`: other designs of a lab (:func:`plant_choices`, :func:`rival_designs`, :func:`design_on`).
"""


from labkit.course import MATCH_TOLERANCE_A, MATCH_TOLERANCE_B
from labkit.lab.arms import DesignArm, PlantMatch, StepTestMatch
from labkit.lab.checks import Check, RunCheck
from labkit.lab.core import Lab, RigInputs
from labkit.lab.files import (DIGEST_PREFIX, FileOrigins, NamedFile, ReportFile, Setpoints, changed_in_code,
                              file_origins, file_sha256, input_files, lab_files, project_folder, report_files)
from labkit.lab.part import MEASURED_ON, PART_STATES, REPLAY_KINDS, Part, StepSignals
from labkit.lab.prediction import PredictedSteps, Prediction
from labkit.lab.whatifs import design_on, plant_choices, rival_designs

__all__ = ["DIGEST_PREFIX", "MATCH_TOLERANCE_A", "MATCH_TOLERANCE_B", "MEASURED_ON", "PART_STATES", "Check", "DesignArm",
           "FileOrigins", "Lab", "NamedFile", "Part", "PlantMatch", "PredictedSteps", "Prediction", "REPLAY_KINDS",
           "ReportFile", "RigInputs", "RunCheck", "Setpoints", "StepSignals", "StepTestMatch", "changed_in_code", "design_on",
           "file_origins", "file_sha256", "input_files", "lab_files", "plant_choices", "project_folder", "report_files",
           "rival_designs"]
