"""A lab's inputs checked against each other, and each Part's run file against its Part, with their messages.

:func:`lab_checks` gives :attr:`labkit.lab.Lab.checks`: the given A and B against the step tests
the lab names, each step test's name against its section's arm, the design's arm against Part A's,
and each recorded run against its Part (:func:`run_check`, :attr:`labkit.lab.Part.run_check`).
A failed :class:`Check` is a warning (:meth:`labkit.lab.Lab.warn`), one line naming the files,
keys and arms.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from labkit.course import MATCH_TOLERANCE_A, MATCH_TOLERANCE_B, step_test_arm_mm
from labkit.keys import key_text
from labkit.rig import shipped_file, shipped_run_arm_mm

if TYPE_CHECKING:  # the facade and the Part import this module: their classes are named here for annotations only
    from labkit.lab.core import Lab
    from labkit.lab.part import Part

__all__ = ["Check", "RunCheck", "lab_checks", "run_check"]


@dataclass(frozen=True)
class RunCheck:
    """A Part's run file set against its Part.

    What can be checked: that the named file is there (else a file of a close name in its
    folder is looked for), its sample time against the design's, and its set points against
    the lab's profile (both are in the file). Its arm only for the files the book knows, which
    are known to have been made on a given arm: the virtual rig's shipped runs
    (:func:`labkit.rig.shipped_run_arm_mm`) and the course's measured runs, told by their
    content (:meth:`labkit.rig.Fidelity.find`). A run file records no arm, and its response
    cannot name one either, since it depends as much on the controller that made it as on the arm.

    Attributes
    ----------
    recorded : bool
        False: the run does not exist yet, and nothing else is known (the rest None, but
        ``named``, ``file_missing`` and ``close_name``).
    named : bool
        The lab file names a run file.
    file_missing : bool
        It names one that is not there.
    close_name : str or None
        For a missing file, the name of a file in the same folder whose name is close
        (:func:`difflib.get_close_matches`), else None.
    sample_time_s : float or None
        The run's sample time, s.
    sample_time_ok : bool or None
        It is the design's.
    setpoints_ok : bool or None
        The run's set points are the lab's profile (:attr:`labkit.lab.Lab.setpoints`), sample for sample.
    setpoint_difference_s : float or None
        Time of the first sample where they differ, s (None where they agree, or differ in length).
    n_samples, n_profile : int or None
        The run's samples and the profile's.
    made_on_arm_mm : float or None
        The arm a known file was made on, mm (None for any other file).
    known_as : str or None
        The known file's name: ``"A_VIRTUAL.M"`` (the virtual rig's) or ``"A_MORRIS.M"``
        (the course's measured run), wherever it lies and whatever it is called; None for
        any other file.
    known_kind : str or None
        ``"virtual"`` or ``"measured"`` (None for any other file).
    arm_ok : bool or None
        ``made_on_arm_mm`` is the Part's arm (None: the file cannot tell).
    """

    recorded: bool
    named: bool = False
    file_missing: bool = False
    close_name: str | None = None
    sample_time_s: float | None = None
    sample_time_ok: bool | None = None
    setpoints_ok: bool | None = None
    setpoint_difference_s: float | None = None
    n_samples: int | None = None
    n_profile: int | None = None
    made_on_arm_mm: float | None = None
    known_as: str | None = None
    known_kind: str | None = None
    arm_ok: bool | None = None

    @property
    def ok(self) -> bool:
        """No check failed (an unrecorded run, or one whose arm cannot be told, is not a failure; a missing file is)."""
        return not self.file_missing and False not in (self.sample_time_ok, self.setpoints_ok, self.arm_ok)


@dataclass(frozen=True)
class Check:
    """One check of a lab's inputs against each other.

    Attributes
    ----------
    name : str
        What is checked: ``"design arm"``, ``"plant match"``, ``"design step test"``,
        ``"part_a step test"``, ``"part_b run"`` ...
    ok : bool
        False: the inputs disagree (:meth:`labkit.lab.Lab.warn` issues ``message`` as a LabkitWarning).
    message : str
        One line saying what disagrees, naming the files, keys and arms (mm).
    """

    name: str
    ok: bool
    message: str


def _close_name(path: Path) -> str | None:
    """The name of a file beside ``path`` whose name is close to its own (difflib), None when there is none."""
    folder = path.parent
    if not folder.is_dir():
        return None
    import difflib  # here: only a missing file asks for a close name

    names = sorted(p.name for p in folder.iterdir() if p.is_file())
    close = difflib.get_close_matches(path.name, names, n=1, cutoff=0.75)
    if not close:  # the same name in another case (a_morris.m)
        close = [n for n in names if n.lower() == path.name.lower()][:1]
    return close[0] if close else None


def _known_run(path: Path) -> tuple[str | None, str | None, float | None]:
    """(name, "virtual" or "measured", arm mm) of a run file the book knows by its content, else Nones."""
    arm = shipped_run_arm_mm(path)
    if arm is not None:
        return shipped_file(path), "virtual", arm
    from labkit.rig import fidelity  # here: it reads and hashes the parameter file; a recorded run of another rig only

    fid = fidelity()
    found = fid.find(path)
    if found is not None and found.file in fid.runs:
        return found.file, "measured", float(found.arm_mm)
    return None, None, None


def run_check(part: Part) -> RunCheck:
    """A Part's run file set against its Part (:attr:`labkit.lab.Part.run_check`).

    Parameters
    ----------
    part : Part

    Returns
    -------
    RunCheck
    """
    cfg = part.config
    if not part.recorded:
        missing = cfg.run_named
        return RunCheck(recorded=False, named=missing, file_missing=missing,
                        close_name=_close_name(cfg.run_file) if missing else None)
    run, lab = part.run, part.lab
    T = float(run.sample_time_s)
    sp, profile = run.column("setpoint_counts"), lab.setpoints.counts
    same_length = sp.size == profile.size
    differ = np.flatnonzero(sp != profile) if same_length else np.array([], dtype=int)
    first = float(run.column("time_s")[differ[0]]) if differ.size else None
    known, kind, arm = _known_run(cfg.run_file)
    return RunCheck(recorded=True, named=True, sample_time_s=T, sample_time_ok=math.isclose(T, lab.T_s, rel_tol=1e-6),
                    setpoints_ok=same_length and not differ.size, setpoint_difference_s=first,
                    n_samples=int(sp.size), n_profile=int(profile.size), made_on_arm_mm=arm, known_as=known,
                    known_kind=kind, arm_ok=None if arm is None else math.isclose(arm, part.arm_mm, rel_tol=1e-9))


def _mm(arm: float | None) -> str:
    return "an arm the lab does not give" if arm is None else f"the {arm:g} mm arm"


def _pct(x: float) -> str:
    return f"{100 * x:+.1f} %"


def lab_checks(lab: Lab) -> Iterator[Check]:
    """The checks of :attr:`labkit.lab.Lab.checks`, in order (a generator).

    Parameters
    ----------
    lab : Lab

    Yields
    ------
    Check
    """
    where = f"{lab.config.path}: " if lab.config.path is not None else ""
    arm = lab.design_arm
    if lab.plant_given:
        yield from _plant_checks(lab, where)
    yield from _step_name_checks(lab, where)
    if lab.config.part_a is not None and arm.arm_mm is not None:
        yield _design_arm_check(lab, where)
    for part in (lab.config.part_a, lab.config.part_b):
        if part is not None:
            yield from _run_checks(lab, getattr(lab, part.section), where)


def _plant_checks(lab: Lab, where: str) -> Iterator[Check]:
    """The given A and B against the step tests the lab names, and against the design's step test."""
    match = lab.plant_match
    if match.matched is not None:
        m = match.matched
        yield Check(name="plant match", ok=True,
                    message=f"{where}[design] A and B match {m.path.name} ({_mm(m.arm_mm)}: A "
                            f"{_pct(m.A_rel_diff)}, B {_pct(m.B_rel_diff)} from its {m.method} fit)")
    elif match.step_tests:
        far = "; ".join(f"{m.path.name} ({_mm(m.arm_mm)}): A {_pct(m.A_rel_diff)}, B {_pct(m.B_rel_diff)}"
                        for m in match.step_tests)
        a_arm = lab.config.part_a.arm_mm if lab.config.part_a is not None else None
        own = [m for m in match.step_tests if a_arm is not None and m.arm_mm == a_arm]
        yield Check(name="plant match", ok=not own,
                    message=f"{where}[design] A and B match none of the lab's step tests, within"
                            f" {MATCH_TOLERANCE_A:.0%} in A and {MATCH_TOLERANCE_B:.0%} in B ({far})")
    d_step = lab.config.design.step_file
    if d_step is not None and match.matched is not None and match.matched.path != d_step:
        named = step_test_arm_mm(d_step.name)
        yield Check(name="design step test", ok=False,
                    message=f"{where}{key_text('design', 'step_file')} {d_step.name} is not the step test that A and B match"
                            f" ({match.matched.path.name}, {_mm(match.matched.arm_mm)})"
                            + (f"; its name says the {named:g} mm arm" if named is not None else ""))


def _step_name_checks(lab: Lab, where: str) -> Iterator[Check]:
    """Each step test's name (``ROT445.M``) against the arm its section gives."""
    d = lab.config.design
    if d.arm_mm is not None and d.step_file is not None:
        named = step_test_arm_mm(d.step_file.name)
        if named is not None and not math.isclose(named, d.arm_mm):
            yield Check(name="design step test", ok=False,
                        message=f"{where}{key_text('design', 'arm_mm')} = {d.arm_mm:g}, but its step_file {d.step_file.name}"
                                f" is named for the {named:g} mm arm")
    for part in (lab.config.part_a, lab.config.part_b):
        if part is None or part.step_file is None:
            continue
        named = step_test_arm_mm(part.step_file.name)
        if named is not None and not math.isclose(named, part.arm_mm):
            yield Check(name=f"{part.section} step test", ok=False,
                        message=f"{where}{key_text(part.section, 'step_file')} {part.step_file.name} is named for the"
                                f" {named:g} mm arm, but {key_text(part.section, 'arm_mm')} = {part.arm_mm:g}")


def _design_arm_check(lab: Lab, where: str) -> Check:
    """The design's arm against Part A's."""
    arm, a = lab.design_arm, lab.part_a
    told_by = arm.step_file.name if arm.step_file else ""
    how = {"arm_mm": key_text("design", "arm_mm"), "step_file": f"its step test {told_by}", "match": f"A and B match {told_by}",
           "part_a": "Part A's arm", "none": ""}[arm.source]
    if a.on_design_arm:
        return Check(name="design arm", ok=True,
                     message=f"{where}the design is made for Part A's arm, {arm.arm_mm:g} mm ({how})")
    message = (f"{where}the design is made for the {arm.arm_mm:g} mm arm ({how}), but Part A's run is on the"
               f" {a.arm_mm:g} mm arm ({key_text('part_a', 'arm_mm')})")
    message += (f"; Part A is simulated on its own arm's plant, from {a.config.step_file.name}" if a.own_step
                else f"; the lab names no step test of Part A's arm ({key_text('part_a', 'step_file')}), so Part A is"
                     " simulated on the design plant, of the other arm")
    return Check(name="design arm", ok=False, message=message)


def _run_checks(lab: Lab, part: Part, where: str) -> Iterator[Check]:
    """A Part's run file against its Part (:attr:`labkit.lab.Part.run_check`), a Check for each thing that disagrees."""
    cfg, rc = part.config, part.run_check
    name = f"{cfg.section} run"
    if rc.file_missing:
        hint = f"; did you mean {rc.close_name}?" if rc.close_name else ""
        yield Check(name=name, ok=False, message=f"{where}{key_text(cfg.section, 'run_file')} {cfg.run_file.name}: no such"
                                                 f" file in {cfg.run_file.parent}{hint}")
    if not rc.recorded:
        return
    run = f"{where}{key_text(cfg.section, 'run_file')} {cfg.run_file.name}"
    if not rc.sample_time_ok:
        yield Check(name=name, ok=False, message=f"{run} was logged at a sample time of {1000 * rc.sample_time_s:g}"
                                                 f" ms, the design's is {1000 * lab.T_s:g} ms")
    if not rc.setpoints_ok:
        how = (f"from {rc.setpoint_difference_s:g} s on" if rc.setpoint_difference_s is not None
               else f"{rc.n_samples} samples against {rc.n_profile}")
        yield Check(name=name, ok=False, message=f"{run} does not follow the lab's set-point profile"
                                                 f" {lab.setpoints.path.name} ({how}; {key_text('design', 'setpoint_file')})")
    if rc.arm_ok is False:
        whose = "the virtual rig's" if rc.known_kind == "virtual" else "the course's measured"
        yield Check(name=name, ok=False, message=f"{run} is {whose} run {rc.known_as} on the {rc.made_on_arm_mm:g}"
                                                 f" mm arm, but {key_text(cfg.section, 'arm_mm')} = {part.arm_mm:g}")
