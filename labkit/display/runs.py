"""A Part's run: its origin, the verdict, its plant and controller, its steps (chapters 6-7)."""

from __future__ import annotations

from collections.abc import Sequence
from types import MappingProxyType
from typing import Any

from labkit.display.equations import Equation, tf_latex
from labkit.display.numbers import FORMATS, Format, Markdown, POLE, Text, format_text, number
from labkit.display.plant import plant_name
from labkit.display.steps import how_many, paired_steps, rises_faster, step_label, step_overshoot, ties, time_cell
from labkit.display.tables import Table, table
from labkit.display.virtual import gap_order, gap_usable
from labkit.units import PWM_LIMIT

__all__ = [
    "verdict_note",
    "run_check_table",
    "run_origin",
    "arm_range",
    "arm_plant",
    "arm_plant_text",
    "controller_equation",
    "pole_table",
    "compare_steps",
    "rise_against_linear",
    "arm_table",
    "arm_text",
    "clip_table",
    "drive_limit_note",
]


def verdict_note(part: Any) -> Markdown:
    """Whether a Part's run was made with the design, the verdict's reasons, and which controller follows.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Markdown
        "The run was made with this design." or "The run was not made with this design.",
        the reasons as a list, and a sentence naming the controller the comparisons use
        (:attr:`labkit.lab.Part.controller`) with its c0 and 2K.
    """
    v = part.verdict
    head = "The run was made with this design." if v.made_with_design else "The run was not made with this design."
    c = part.controller
    c0, two_K = number(c.c0, "c0"), number(c.two_K, "K")
    if v.made_with_design:
        then = (f"The comparisons below therefore run the design's own controller ($c_0$ = {c0} V per rad/s, "
                f"$2K$ = {two_K}).")
    else:
        then = ("The comparisons below therefore run the controller identified from the run itself "
                f"($c_0$ = {c0} V per rad/s, $2K$ = {two_K}), so that the simulations run the law "
                "that made the run, not the design's.")
    reasons = "\n".join(f"- {r}" for r in v.reasons)
    return Markdown(f"**{head}**\n\n{reasons}\n\n{then}")


def run_check_table(part: Any) -> Table:
    """A Part's run file set against what the lab says of it (:attr:`labkit.lab.Part.run_check`).

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Table
        Rows: sample time, set points, arm; columns: the lab's, the run file's, whether they agree.
    """
    c, lab = part.run_check, part.lab
    profile = lab.setpoints.path.name
    want = (str(number(lab.T_s, "T")), profile, str(number(part.arm_mm, "arm")))
    if not c.recorded:
        got, agree = ("not recorded yet",) * 3, (None,) * 3
    else:
        sp = ("the profile's" if c.setpoints_ok else f"differ from {number(c.setpoint_difference_s, 'duration')} on"
              if c.setpoint_difference_s is not None else f"{c.n_samples} samples, the profile {c.n_profile}")
        arm = ("not in the file" if c.made_on_arm_mm is None
               else f"{number(c.made_on_arm_mm, 'arm')} (the virtual rig made it)")
        got = (str(number(c.sample_time_s, "T")), sp, arm)
        agree = tuple({True: "yes", False: "no", None: "cannot be told"}[ok]
                      for ok in (c.sample_time_ok, c.setpoints_ok, c.arm_ok))
    rows = [(what, w, g, a) for what, w, g, a in zip(("sample time", "set points", "arm"), want, got, agree)]
    return table(("", "the lab", f"the run file {part.config.run_file.name}", "agree"), rows)


def run_origin(part: Any, fid: Any) -> Text:
    """Whether a Part's run is a measurement or one of the virtual rig's shipped files, and where it comes from.

    Parameters
    ----------
    part : labkit.lab.Part
    fid : labkit.rig.Fidelity
        The calibration's figures (:func:`labkit.rig.fidelity`): a run the calibration
        measured is named as such.

    Returns
    -------
    Text
    """
    if not part.virtual_run:
        known = fid.find(part.config.run_file)
        if known is None:
            return Text("It is not one of the virtual rig's shipped files, so the chapter treats it as a measurement.")
        role = "one the virtual rig was calibrated on" if getattr(known, "fitted", True) else \
            "one the calibration of the virtual rig held out to check it"
        return Text(f"It is the course's measured {known.file}, {role}.")
    from labkit.rig import REPORT_DESIGN, shipped_run_arm_mm

    d = REPORT_DESIGN
    made_on = shipped_run_arm_mm(part.config.run_file)
    text = ("It is one of the files the virtual rig wrote for this book: the model's output, not a measurement. "
            f"The virtual rig made it on the {number(made_on, 'arm')} arm with the controller of the report's design "
            f"(A = {number(d['A'], 'A')}, B = {number(d['B'], 'B')}, T = {number(d['T'], 'T')}, "
            f"τ = {number(d['tau'], 'tau')}).")
    if made_on != part.arm_mm:
        text += (f" This lab says the run was made on the {number(part.arm_mm, 'arm')} arm: the virtual rig below runs "
                 "on that arm, not on the one that made the file.")
    return Text(text)


def arm_range(part: Any) -> Text:
    """Whether a Part's arm is within the lengths the virtual rig was calibrated on.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Text
    """
    from labkit.rig import ARM_RANGE_MM

    lo, hi = (number(a, "arm") for a in ARM_RANGE_MM)
    arm = number(part.arm_mm, "arm")
    if ARM_RANGE_MM[0] <= part.arm_mm <= ARM_RANGE_MM[1]:
        return Text(f"Part {part.name}'s arm, {arm}, is within the {lo.bare}–{hi} the virtual rig was calibrated on.")
    return Text(f"Part {part.name}'s arm, {arm}, is outside the {lo.bare}–{hi} the virtual rig was calibrated on: "
                "there the model extrapolates, and its results are less certain.")


def arm_plant(part: Any, design: bool = False) -> Equation:
    """A Part's velocity plant at the run's sample time: its arm's (``G_{v,B}``) or the design's (``G_v``).

    Parameters
    ----------
    part : labkit.lab.Part
    design : bool
        The design plant instead of the arm's own.

    Returns
    -------
    Equation
    """
    plant = part.design_plant if design else part.plant
    lhs = "G_v(z)" if design else f"G_{{v,{part.name}}}(z)"
    return Equation(tf_latex(plant.Gv_z, lhs=lhs, form="zpk", gain=FORMATS["g"]))


#: The step fits' methods in words.
_FIT_NAMES = MappingProxyType({"graphical": "graphical", "lsq": "least-squares"})


def arm_plant_text(part: Any) -> Text:
    """Where a Part's plant comes from: its own step test, the design's, or none.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Text
    """
    arm = number(part.arm_mm, "arm")
    if not part.own_step:
        return Text(f"This lab names no step test for Part {part.name}'s arm ({arm}), so that arm has no plant of its "
                    "own here: the linear simulations below use the design plant for it, and only the run and the "
                    "virtual rig see the other arm.")
    lab = part.lab
    method = _FIT_NAMES["graphical" if lab.plant_given else lab.config.design.fit]  # as labkit.lab.Part.fit fits
    f = part.fit
    same = (f.A_counts_per_s_per_V, f.B_s) == (lab.A, lab.B)
    text = (f"The step test {part.config.step_file.name} of the {arm} arm, fitted by the {method} method, "
            f"gives A = {number(f.A_counts_per_s_per_V, 'A')} and B = {number(f.B_s, 'B')}.")
    if same:
        text += " That is the design's own fit, so this arm's plant is the design plant."
    return Text(text)


def controller_equation(controller: Any, T_s: float) -> Equation:
    """The controller a Part's simulations run, factored: ``G_c(z) = c0 z (z − zc)/((z − 1)(z + a2))``.

    Parameters
    ----------
    controller : labkit.law.RigController
    T_s : float
        Its sample time, s.

    Returns
    -------
    Equation
    """
    import control

    c = controller
    tf = control.tf([c.c0, c.c1, 0.0], [1.0, -c.a1, -c.a2], T_s)
    return Equation(tf_latex(tf, lhs="G_c(z)", form="zpk", gain=FORMATS["c0"]))


def _roots_text(roots: Sequence[complex], f: Format = POLE) -> str:
    """``0.95116 ± 0.01792j, 0.76503, 0`` (a pair once, a repeated real root with "(twice)")."""
    out: list[str] = []
    last: complex | None = None
    for r in roots:
        if r.imag < 0:
            continue
        if r.imag > 0:
            out.append(f"{format_text(r.real, f)} ± {format_text(r.imag, f)}j")
        elif last is not None and last.imag == 0 and abs(last - r) <= 1e-6:
            out[-1] = out[-1].removesuffix(" (twice)") + " (twice)"
        else:
            out.append("0" if abs(r) <= 1e-9 else format_text(r.real, f))
        last = r
    return ", ".join(out) if out else "none"


def pole_table(part: Any) -> Table:
    """The linear position loop's poles and zeros, with the Part's controller, on the design plant and on the arm's.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Table
        Also the time constant of the envelope and the damping ratio of the slowest complex
        pair (– when all poles are real).
    """
    rows = []
    for name, lp in (("design plant", part.design_plant_poles), (f"Part {part.name}'s arm", part.poles)):
        pair = next((p for p in lp.poles if p.imag > 0), None)
        tau = None if pair is None else number(lp.time_constant_s(pair), "cl_tau")
        zeta = None if pair is None else number(lp.damping_ratio(pair), "ratio")
        rows.append((name, _roots_text(lp.poles), _roots_text(lp.zeros), tau, zeta))
    return table(("plant", "closed-loop poles", "closed-loop zeros", "complex pair: time constant (ms)",
                  "complex pair: damping ratio"), rows)


def _ratio_range(ratios: Sequence[float]) -> str:
    lo, hi = number(min(ratios), "ratio"), number(max(ratios), "ratio")
    return f"{lo} times" if lo.bare == hi.bare else f"{lo} to {hi} times"


def compare_steps(run: Sequence[Any], linear: Sequence[Any], model: Sequence[Any] | None = None,
                  name: str = "run") -> Text:
    """What the step-measures table shows, in sentences that hold for every step of it.

    Parameters
    ----------
    run, linear, model : sequences of labkit.metrics.StepMetrics
        The step measures of the run, the linear simulation and the virtual rig
        (:func:`labkit.metrics.segment_metrics` of the same set points); ``model`` None
        when the virtual rig is itself ``run`` (a prediction).
    name : str
        What ``run`` is called (``"run"``, ``"predicted run"``).

    Returns
    -------
    Text
        The run's largest final error and overshoot, how its rise times compare with the
        linear simulation's on each step, and how far the virtual rig's are from the run's.
    """
    if not run:
        return Text(f"The {name}'s set point never changes, so there is no step to measure.")
    worst = max(abs(round(m.steady_state_error_counts)) for m in run)
    out = [f"The {name} ends every level exactly on its set point." if worst == 0 else
           f"The {name} ends every level within {worst} count{'' if worst == 1 else 's'} of its set point."]
    peak = max((step_overshoot(m) for m in run), key=lambda n: n.value)
    out.append("It never overshoots." if peak.value == 0.0 else f"It overshoots by at most {peak} of a step.")
    lin = {round(m.t_step_s, 9): m for m in linear}
    pairs = [(m.rise_time_s, lin[k].rise_time_s) for m in run
             if (k := round(m.t_step_s, 9)) in lin and m.rise_time_s is not None and lin[k].rise_time_s is not None]
    ratios = [a / b for a, b in pairs if b > 0]
    missing = len(run) - len(ratios)
    if ratios:
        n = len(ratios)
        kinds = [(sum(r > 1.005 for r in ratios), "more slowly"), (sum(r < 0.995 for r in ratios), "faster"),
                 (sum(0.995 <= r <= 1.005 for r in ratios), "as fast")]
        uniform = next((words for count, words in kinds if count == n), None)
        if uniform is not None:
            every = "every step" if missing == 0 else f"every step where both have a rise time ({n} of {len(run)})"
            than = "than" if uniform != "as fast" else "as"
            s = f"On {every} the {name} rises {uniform} {than} the linear simulation"
        else:
            where = "" if missing == 0 else " where both have a rise time"
            said = [f"{words} on {count}" for count, words in kinds if count]
            first = said[0].replace(" on ", " than the linear simulation on ", 1)
            middle = "".join(f", {x}" for x in said[1:-1])
            s = f"Of the {n} steps{where}, the {name} rises {first}{middle} and {said[-1]}"
        out.append(f"{s}: its rise time is {_ratio_range(ratios)} the simulation's.")
    else:
        out.append(f"On no step do both the {name} and the linear simulation reach 90 % of the step, so their rise "
                   "times cannot be compared.")
    if model is None:
        return Text(" ".join(out))
    rig = {round(m.t_step_s, 9): m for m in model}
    gaps = [abs(rig[k].rise_time_s / m.rise_time_s - 1.0) for m in run
            if (k := round(m.t_step_s, 9)) in rig and m.rise_time_s and rig[k].rise_time_s is not None]
    if gaps:
        where = "every step" if len(gaps) == len(run) else f"the {len(gaps)} steps where both have a rise time"
        if max(gaps) == 0.0:
            out.append(f"The virtual rig's rise times equal the run's on {where}.")
        else:
            out.append(f"The virtual rig's rise times are within {number(max(gaps), 'percent', scale=100.0)} of the "
                       f"run's on {where}.")
    return Text(" ".join(out))


def rise_against_linear(part: Any) -> Text:
    """How the run's rise times compare with the linear model's on the Part's arm, over every step both complete.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Text
    """
    pairs = [(e, m) for e, m, *_ in paired_steps(part.steps.experiment, part.steps.linear)
             if e.rise_time_s is not None and m.rise_time_s is not None]
    if not pairs:
        return Text("The run and the linear model share no step that both complete.")
    slower = sum(1 for e, m in pairs if rises_faster(e, m) is True)  # the linear model ahead: the run slower
    faster = sum(1 for e, m in pairs if rises_faster(e, m) is False)

    def span(times: list[float]) -> str:
        lo, hi = number(min(times), "time_ms"), number(max(times), "time_ms")
        return str(lo) if lo.bare == hi.bare else f"{lo.bare}–{hi}"

    how = ("faster than" if faster == len(pairs) else "more slowly than")
    where = "on every step" if len(pairs) in (slower, faster) else f"on {how_many(slower, len(pairs))}"
    return Text(f"The run rises {how} the linear model on Part {part.name}'s plant {where}: in "
                f"{span([e.rise_time_s for e, _ in pairs])}, against {span([m.rise_time_s for _, m in pairs])}.")


def _run_measures(part: Any, predicted: bool) -> tuple[tuple, tuple]:
    """(step measures, time at the limit per step) of a Part's run, or of its prediction's virtual rig."""
    if predicted:
        return part.prediction.steps.virtual, part.prediction.limit_s
    return part.steps.experiment, part.limit_s


def arm_table(part: Any, predicted: bool = False) -> Table:
    """Step by step, the other Part's run against this one: time at the drive limit and rise time.

    Parameters
    ----------
    part : labkit.lab.Part
        Part B (compared with Part A), or the reverse.
    predicted : bool
        The two Parts' predictions (:attr:`labkit.lab.Part.prediction`, the virtual rig) instead of their runs.

    Returns
    -------
    Table
        One row per step the two share (same time and set points).
    """
    o = part.other
    names = (o.name, part.name)
    (steps_o, limit_o), (steps_p, limit_p) = _run_measures(o, predicted), _run_measures(part, predicted)
    header = ("step (counts)", *(f"at the limit, Part {n} (ms)" for n in names),
              *(f"rise time, Part {n} (ms)" for n in names))
    rows = [(step_label(ma), time_cell(limit_o[i]), time_cell(limit_p[j]), time_cell(ma.rise_time_s),
             time_cell(mb.rise_time_s))
            for ma, mb, i, j in paired_steps(steps_o, steps_p)]
    return table(header, rows)


def _first_linear_step(sim: Any, setpoints: Any) -> Any:
    """The step measures of a linear simulation's first set-point step (None if it has none)."""
    from labkit.metrics import segment_metrics

    steps = segment_metrics(sim.time_s, setpoints, sim.output_counts)
    return steps[0] if steps else None


def arm_text(part: Any, predicted: bool = False) -> Text:
    """What the two runs and the models say about which arm is faster, step by step, and why.

    Parameters
    ----------
    part : labkit.lab.Part
        Part B (compared with Part A), or the reverse.
    predicted : bool
        Compare the two Parts' predictions (the virtual rig) instead of their runs.

    Returns
    -------
    Text
    """
    o, n = part.other, part.name
    first, first_d = (_first_linear_step(sim, part.setpoints) for sim in (part.linear, part.linear_design_plant))
    lin, lin_d = (None if m is None else m.rise_time_s for m in (first, first_d))
    out = []
    same = (part.plant.a, part.plant.gv) == (part.design_plant.a, part.design_plant.gv)
    if same and lin is not None:
        out.append(f"In the linear model Part {n}'s plant is the design plant, so the model cannot tell the arms "
                   f"apart: its loop rises in {number(lin, 'time_ms')} on every step.")
    elif lin is not None and lin_d is not None:
        ahead = rises_faster(first_d, first)
        text = (f"In the linear model, with the controller of this chapter, the loop rises in "
                f"{number(lin, 'time_ms')} on Part {n}'s plant and in {number(lin_d, 'time_ms')} on the design "
                f"plant, on every step (a linear loop's rise time does not depend on the step's size): ")
        if o.own_step or not o.on_design_arm:  # the design plant does not stand for the other Part's arm
            loop = {True: "the faster loop", False: "the slower loop",
                    None: "a loop as fast as the design plant's, to the digits shown"}[ahead]
            text += (f"there Part {n}'s plant gives {loop}. The design plant is {plant_name(part.lab)}, not a model "
                     f"of Part {o.name}'s arm, so this compares Part {n}'s arm with the design's, not with "
                     f"Part {o.name}'s.")
        else:
            than = {True: "faster than", False: "slower than", None: "as fast, to the digits shown, as"}[ahead]
            text += f"there Part {n}'s arm is {than} Part {o.name}'s, whose plant is the design plant."
        out.append(text)
    (steps_o, _), (steps_p, limit_p) = _run_measures(o, predicted), _run_measures(part, predicted)
    runs = "predicted runs" if predicted else "runs"
    pairs = [p for p in paired_steps(steps_o, steps_p) if p[0].rise_time_s is not None and p[1].rise_time_s is not None]
    if not pairs:
        out.append(f"The {runs} of Part {o.name} and Part {n} share no step that both complete, so they cannot be "
                   "compared step by step.")
        return Text(" ".join(out))
    fast = [p for p in pairs if rises_faster(p[0], p[1]) is True]
    slow = [p for p in pairs if rises_faster(p[0], p[1]) is False]
    arms = f"the {number(part.arm_mm, 'arm')} arm against the {number(o.arm_mm, 'arm')} one"
    where = "In the virtual rig's predictions" if predicted else "On the rig"
    out.append(f"{where}, Part {n}'s {runs[:-1]} ({arms}) rises faster than Part {o.name}'s on "
               f"{how_many(len(fast), len(pairs))}{ties(pairs)}.")
    if fast and slow:
        at_fast = [limit_p[j] for *_, j in fast]
        at_slow = [limit_p[j] for *_, j in slow]
        if min(at_fast) > max(at_slow):
            out.append(f"Those are the steps on which its drive sits longest at the ±{PWM_LIMIT} limit: at least "
                       f"{number(min(at_fast), 'time_ms')}, against at most {number(max(at_slow), 'time_ms')} on the "
                       "others.")
        elif max(at_fast) < min(at_slow):
            out.append(f"Those are the steps on which its drive sits least at the ±{PWM_LIMIT} limit: at most "
                       f"{number(max(at_fast), 'time_ms')}, against at least {number(min(at_slow), 'time_ms')} on the "
                       "others.")
        else:
            out.append(f"Those are not simply the steps on which its drive sits longest, or least, at the "
                       f"±{PWM_LIMIT} limit.")
    out.append(_clip_text(part))
    return Text(" ".join(out))


def _clip_text(part: Any) -> str:
    """What the virtual rig shows on both arms with and without the clip (:attr:`labkit.lab.Part.clip_check`)."""
    from labkit.rig import FULL

    c = part.clip_check
    if part.arm_mm == part.other.arm_mm:
        return "The two Parts' arms have the same length, so the virtual rig cannot tell them apart."
    counts = []
    for sw in c.switches:
        pairs = [p for p in paired_steps(c.measures(part.other.arm_mm, switches=sw),
                                         c.measures(part.arm_mm, switches=sw))
                 if p[0].rise_time_s is not None and p[1].rise_time_s is not None]
        counts.append((sum(1 for p in pairs if rises_faster(p[0], p[1]) is True), len(pairs), ties(pairs)))
    (k_on, n_on, t_on), (k_off, n_off, t_off) = counts if c.switches[0] == FULL else counts[::-1]
    text = (f"The virtual rig with the same controller and set points puts Part {part.name}'s arm ahead on "
            f"{how_many(k_on, n_on)}{t_on} with the ±{PWM_LIMIT} clip, and on {how_many(k_off, n_off)}{t_off} "
            "without it.")
    if k_off == 0 < k_on:
        text += f" So in the model it is the clip that puts Part {part.name}'s arm ahead on those steps."
    elif k_on < k_off == n_off:
        text += f" So in the model it is the clip that puts Part {part.name}'s arm behind on the other steps."
    return text


def clip_table(part: Any) -> Table:
    """Rise times of the virtual rig on both Parts' arms, with and without the ±126 clip, step by step.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    Table
    """
    from labkit.rig import FULL

    c = part.clip_check
    arms = (part.other.arm_mm, part.arm_mm)
    cols = [(sw, a) for sw in sorted(c.switches, key=lambda s: s != FULL) for a in arms]
    header = ("step (counts)", *(f"{number(a, 'arm')}, {'with' if sw == FULL else 'without'} clip (ms)"
                                 for sw, a in cols))
    measures = [c.measures(a, switches=sw) for sw, a in cols]
    return table(header, [(step_label(ms[0]), *(time_cell(m.rise_time_s) for m in ms)) for ms in zip(*measures)])


def drive_limit_note(part: Any, name: str = "run") -> Text:
    """The drive the linear simulation asks for against the rig's clip, and what that means for the run.

    Parameters
    ----------
    part : labkit.lab.Part or labkit.lab.Prediction
        Its ``linear_peak_volts``, ``saturated_fraction`` and ``gap_shares``.
    name : str
        What the run is called (``"run"``, ``"predicted run"``).

    Returns
    -------
    Text
        The linear controller's largest drive, the clip, the share of the run's samples at
        the clip, and, when saturation has the largest share of the gap, why.
    """
    from labkit.units import VOLT_LIMIT

    peak, limit = number(part.linear_peak_volts, "volts"), number(VOLT_LIMIT, "volts")
    at_clip = number(100.0 * part.saturated_fraction, "percent")
    if part.linear_peak_volts <= VOLT_LIMIT:
        return Text(f"On this {name} the linear controller never asks for more than the rig can give: at most {peak}, "
                    f"against the {limit} of the ±{PWM_LIMIT} PWM clip.")
    out = (f"After a set-point step the linear controller asks for up to {peak}, where the rig clips its drive at "
           f"±{PWM_LIMIT} PWM units, {limit}; {at_clip} of the {name}'s samples sit at the clip.")
    gs = part.gap_shares
    if gap_usable(gs) and gap_order(gs)[0] == "saturation":
        out += (f" While the drive is clipped the motor can only accelerate as fast as the limit allows, and the {name} "
                "falls behind a linear model that gets every volt it asks for: that is the saturation share.")
    else:
        out += f" On this {name}, though, the clip is not what separates the model from the {name} most."
    return Text(out)

