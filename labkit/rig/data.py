"""The virtual rig's shipped data: the course's set-point profile, the report's controller, make_data.

:func:`make_data` writes the stand-ins for the course's files that the workbook ships
in ``data/`` (the course's own measured files may not be redistributed).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from labkit.config import SHIPPED_LAB_TOML
from labkit.course import step_test_name
from labkit.errors import LabkitError
from labkit.io import atomic_write, write_profile, write_run, write_step_test
from labkit.law import RigController
from labkit.printed import INPUTS
from labkit.rig.params import RigParams, load_params
from labkit.rig.shipped import (  # noqa: F401 - which file is shipped, where it was defined before
    SHIPPED_FILES,
    SHIPPED_RUN_ARMS_MM,
    is_virtual,
    shipped_file,
    shipped_run_arm_mm,
)

#: The course's set-point profile: these levels, output counts, each held this many samples.
PROFILE_LEVELS = (3072, 1024, 2048, 2560, 0)
PROFILE_HOLD = 400
#: The report's design (A = 11667, B = 0.143, T = 8 ms, tau = 41 ms, gear 38.4): the report's
#: inputs as printed, :data:`labkit.printed.INPUTS`.
REPORT_DESIGN = INPUTS
#: Seed of the encoders' sub-count phases in the shipped files.
DATA_SEED = 20240607


def course_profile() -> np.ndarray:
    """The course's set-point profile: 3072, 1024, 2048, 2560, 0 counts, 400 samples each.

    Returns
    -------
    ndarray
        2000 set points, output counts.
    """
    return np.repeat(np.array(PROFILE_LEVELS, dtype=float), PROFILE_HOLD)


def report_controller() -> RigController:
    """The report's design as a RigController, unrounded.

    Computed by :func:`labkit.design.design_chain` from A = 11667, B = 0.143, T = 8 ms,
    τ = 41 ms and gear 38.4 (:data:`REPORT_DESIGN`); :func:`round_controller` gives
    the coefficients as typed into the rig.

    Returns
    -------
    RigController
    """
    from labkit.design import design_chain  # here, not at the top: the rig needs python-control only for this

    return design_chain(**REPORT_DESIGN).controller()


def shipped_design(folder: str | Path | None = None):
    """The shipped lab's design (:data:`labkit.config.SHIPPED_LAB_TOML`) on the step test in ``folder``.

    The shipped lab fits its ``[design] step_file`` (ROT445.M) by its ``fit`` and designs for
    its sample time, τ and gear ratio: the design the shipped runs are made with
    (:func:`shipped_controller`), so that the shipped book finds them made with its own design.

    Parameters
    ----------
    folder : str or Path, optional
        Where the step test is (the folder :func:`make_data` writes); default the shipped
        files (``labkit.shipped``).

    Returns
    -------
    labkit.design.Design
    """
    import tomllib

    from labkit.config import DEFAULT_LAB
    from labkit.design import design_chain
    from labkit.fit import fit_step
    from labkit.io import read_step_test

    d = tomllib.loads(SHIPPED_LAB_TOML)["design"]
    where = DEFAULT_LAB.parent if folder is None else Path(folder)
    f = fit_step(read_step_test(where / d["step_file"]), method=d.get("fit", "graphical"))
    return design_chain(A=f.A_counts_per_s_per_V, B=f.B_s, T=d["sample_time"], tau=d["tau"],
                        gear_ratio=d["gear_ratio"], fit=f)


def shipped_controller(folder: str | Path | None = None) -> RigController:
    """The controller of :func:`shipped_design`, unrounded: the one the shipped runs are made with.

    The rig rounds the coefficients as they are typed (:data:`labkit.rig.FULL`'s
    ``coefficient_rounding``).

    Parameters
    ----------
    folder : str or Path, optional
        As for :func:`shipped_design`.

    Returns
    -------
    RigController
    """
    return shipped_design(folder).controller()


# ----------------------------------------------------------------------------- shipped data


def make_data(out_dir: str | Path, params: RigParams | str | Path | None = None,
              controller: RigController | None = None) -> list[Path]:
    """Write the workbook's data files, made by the virtual rig.

    ROT225.M, ROT335.M, ROT445.M (step tests), A_VIRTUAL.M (the shipped lab's design,
    :func:`shipped_controller`, on the 445 mm arm), B_VIRTUAL.M (the same controller on the
    335 mm arm), INPUT.TXT (the set-point profile), rig_params.toml (the parameters they
    were made with, which ``labkit rig calibrate --params`` reads) and, only if the folder
    has none yet, lab.toml (a student's edited lab.toml is kept). Seeded encoder phases: the
    same parameters give byte-identical files. Every file is written atomically.

    Parameters
    ----------
    out_dir : str or Path
        Folder to write into (created if missing).
    params : RigParams, or a parameter file, optional
        Default: the shipped parameters (:data:`labkit.rig.DEFAULT_PARAMS_PATH`). A file is
        copied into the folder as it is (with its comments and calibration figures); given
        as RigParams, the parameters are written out (:func:`labkit.rig.params_text`).
        rig_params.toml is not rewritten when it is the very file given.
    controller : RigController, optional
        The controller the two runs are made with (a rival design, to make runs that were
        not made with the lab's); default the shipped lab's design on the step test just
        written (:func:`shipped_controller`). The rig rounds it as typed.

    Returns
    -------
    list of Path
        The files written (lab.toml only when it was absent and so written).
    """
    from labkit.rig.params import DEFAULT_PARAMS_PATH, params_text
    from labkit.rig.simulate import simulate_run, simulate_step_test  # here: which file is shipped needs no numba

    if params is None or not isinstance(params, RigParams):
        source = Path(params) if params is not None else DEFAULT_PARAMS_PATH
        p = load_params(source)
        params_bytes = source.read_bytes()
    else:
        p, source = params, None
        params_bytes = params_text(p, "Parameters of the virtual rig (labkit.rig) these files were made with.").encode()
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise LabkitError(f"{out}: cannot create the output folder: {exc}") from None
    rng = np.random.default_rng(DATA_SEED)
    written: list[Path] = []
    for arm in (225, 335, 445):
        sim = simulate_step_test(p, arm, seed=int(rng.integers(0, 2**31 - 1)))
        path = out / step_test_name(arm)
        write_step_test(path, sim.frame())
        written.append(path)
    sp = course_profile()
    ctl = shipped_controller(out) if controller is None else controller
    for name, arm in SHIPPED_RUN_ARMS_MM.items():
        sim = simulate_run(p, arm, sp, ctl, seed=int(rng.integers(0, 2**31 - 1)))
        path = out / name
        write_run(path, sim.frame())
        written.append(path)
    path = out / "INPUT.TXT"
    # LF endings, where the course's profile file has CRLF: the profile is defined by its five
    # levels, so in the course's own line endings this file would be the course's file byte for
    # byte, and the repository holds no copies of the course's files. The reader takes both.
    write_profile(path, sp, newline="\n")
    written.append(path)
    path = out / "rig_params.toml"
    if source is None or not path.exists() or not path.samefile(source):
        atomic_write(path, params_bytes)
        written.append(path)
    path = out / "lab.toml"
    if not path.exists():  # never overwrite a student's edited lab description
        atomic_write(path, SHIPPED_LAB_TOML.encode("ascii"))
        written.append(path)
    return written
