"""The virtual rig beside a run: its distance, the gap shares, the robustness sweep (chapters 6-7)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

from labkit.display.numbers import Format, Number, Text, number
from labkit.display.steps import OVERSHOOT_NOISE_COUNTS, step_label
from labkit.display.tables import Table, table
from labkit.units import PWM_LIMIT

__all__ = [
    "SWITCH_LABELS",
    "SHARE",
    "replay_note",
    "gap_usable",
    "gap_order",
    "gap_table",
    "gap_summary",
    "gap_note",
    "sweep_text",
]


#: What each switch of the virtual rig (:meth:`labkit.rig.Switches.names`) is called on the pages.
SWITCH_LABELS: Mapping[str, str] = MappingProxyType({
    "saturation": f"saturation at ±{PWM_LIMIT} PWM", "backlash": "gear backlash", "compliance": "shaft compliance",
    "friction": "friction", "quantisation": "whole counts and PWM", "delay": "computation delay",
    "coefficient_rounding": "coefficient rounding", "encoder_slip": "encoder count loss",
})


#: A share of the gap, in % with one decimal and its sign (the shares can be negative).
SHARE = Format(sig=None, decimals=1, unit="%", scale=100.0, small=0.0, sign=True)


def _real_run_words(real: Any) -> str:
    return f"the course's measured run {real.file} ({number(real.arm_mm, 'arm')} arm)"


def replay_note(part: Any, fid: Any, reference: str) -> Text:
    """How to read the virtual rig's distance to a Part's run: a measurement, or the model against itself.

    Parameters
    ----------
    part : labkit.lab.Part
    fid : labkit.rig.Fidelity
        The calibration's figures (:func:`labkit.rig.fidelity`).
    reference : str
        The measured run whose figures are quoted when the Part's run is the virtual
        rig's own output (``"A_MORRIS.M"`` for Part A).

    Returns
    -------
    Text
    """
    if not part.virtual_run:
        out = "Both distances are to a measured run: the virtual rig's says how well the model follows the real rig."
        known = fid.find(part.config.run_file)
        if getattr(known, "fitted", None) is True:
            out += (" The calibration fitted the virtual rig to this very run, so that figure is a fit, not a "
                    "prediction.")
        elif getattr(known, "fitted", None) is False:
            out += " The calibration held this run out, so that figure is a prediction."
        return Text(out)
    from labkit.rig import shipped_run_arm_mm

    real = fid.runs[reference]
    made_on = shipped_run_arm_mm(part.config.run_file)
    if made_on != part.arm_mm:
        out = (f"The run is the virtual rig's own output on the {number(made_on, 'arm')} arm, and the virtual rig here "
               f"runs on the {number(part.arm_mm, 'arm')} arm: its distance to the run is what the arm length alone "
               "changes in the model, not a check of the model.")
    else:
        out = ("Since the run is itself the virtual rig's output, the virtual rig's distance to it compares the model "
               "with itself: it only shows how much the details of a replay (the encoders' sub-count phases, where "
               "the lost encoder counts fall, the controller) move the model.")
    return Text(f"{out} How close the model comes to the real rig was measured by its calibration: it replays "
                f"{_real_run_words(real)} to {number(real.replay_rms_counts, 'counts')} RMS.")


def gap_usable(gs: Any) -> bool:
    """True when the full model is closer to the run than the linear one, so that the shares mean something.

    Parameters
    ----------
    gs : labkit.rig.GapShares

    Returns
    -------
    bool
    """
    values = [gs.linear_rms_counts, gs.full_rms_counts, *gs.share.values()]
    return gs.linear_rms_counts > gs.full_rms_counts and all(math.isfinite(x) for x in values)


def gap_order(gs: Any) -> list[str]:
    """The switches of a :class:`labkit.rig.GapShares`, largest share first.

    When the shares mean nothing (the full model no closer to the run than the linear
    one), the switch closest to the run alone comes first.

    Parameters
    ----------
    gs : labkit.rig.GapShares

    Returns
    -------
    list of str
    """
    if gap_usable(gs):
        return sorted(gs.names, key=lambda n: -gs.share[n])
    return sorted(gs.names, key=lambda n: gs.alone_rms_counts[n])


def gap_table(gs: Any, name: str = "run") -> Table:
    """Each non-ideality of the virtual rig switched on alone: its distance to the run and its share of the gap.

    Parameters
    ----------
    gs : labkit.rig.GapShares
    name : str
        What the run is called (``"run"``, ``"predicted run"``).

    Returns
    -------
    Table
        One row for the linear model (all off), one per non-ideality (largest share first)
        and one for the full model (all on): output RMS to the run, share of the gap in %
        (signed; "–" for every row when the full model is no closer than the linear one),
        and the full model's RMS with only that one off.
    """
    usable = gap_usable(gs)

    def share(x: float) -> Number | None:
        return Number(x, SHARE) if usable else None

    rows = [("none: the linear model", number(gs.linear_rms_counts, "counts"), share(0.0), None)]
    rows += [(SWITCH_LABELS.get(n, n), number(gs.alone_rms_counts[n], "counts"), share(gs.share[n]),
              number(gs.without_rms_counts[n], "counts")) for n in gap_order(gs)]
    rows.append(("all: the full model", number(gs.full_rms_counts, "counts"), share(1.0), None))
    return table(("switched on", f"RMS to the {name} (counts)", "share of the gap (%)", "all on but this one (counts)"),
                 rows)


def _capital(text: str) -> str:
    return text[:1].upper() + text[1:]


def gap_summary(gs: Any, name: str = "run") -> Text:
    """What the gap-share table says, in sentences computed from it (they hold for any run).

    Parameters
    ----------
    gs : labkit.rig.GapShares
    name : str
        What the run is called (``"run"``, ``"predicted run"``).

    Returns
    -------
    Text
        The largest share, the largest of the others, and the non-idealities the full
        model needs most (its RMS with each left out).
    """
    lin, full = number(gs.linear_rms_counts, "counts"), number(gs.full_rms_counts, "counts")
    if not gap_usable(gs):
        return Text(f"On this {name} the full model is no closer to the {name} than the linear model ({full} against "
                    f"{lin} RMS), so the shares of the table say nothing about it.")
    order = gap_order(gs)
    top, others = order[0], order[1:]
    label = SWITCH_LABELS.get(top, top)
    if gs.share[top] <= 0.0:
        out = [f"No non-ideality closes any of the gap on its own: each alone moves the model further from the {name}."]
    else:
        more = ", more than all of them together" if gs.share[top] > 1.0 else ""
        out = [f"{_capital(label)} alone closes {Number(gs.share[top], SHARE).magnitude} of the gap{more}."]
        if others:
            big = max(others, key=lambda n: abs(gs.share[n]))
            out.append(f"No other non-ideality alone moves the model by more than "
                       f"{Number(gs.share[big], SHARE).magnitude} of the gap (the largest of them: "
                       f"{SWITCH_LABELS.get(big, big)}).")
    shown = {n: number(gs.without_rms_counts[n], "counts") for n in gs.names}
    worse = sorted((n for n in gs.names if float(shown[n].bare) > float(full.bare)),
                   key=lambda n: -gs.without_rms_counts[n])[:3]
    if worse:
        listed = [f"{SWITCH_LABELS.get(n, n)} ({shown[n]}" + (" without it)" if i == 0 else ")")
                  for i, n in enumerate(worse)]
        names = listed[0] if len(listed) == 1 else f"{', '.join(listed[:-1])} and {listed[-1]}"
        out.append(f"Switched off one at a time in the full model, those whose absence costs most are {names}, "
                   f"against {full} with everything on.")
    better = [n for n in gs.names if float(shown[n].bare) < float(full.bare)]
    if better:
        listed = [f"{SWITCH_LABELS.get(n, n)} ({shown[n]})" for n in better]
        names = listed[0] if len(listed) == 1 else f"{', '.join(listed[:-1])} or {listed[-1]}"
        out.append(f"Without {names}, though, the full model would come closer to this {name} than it does.")
    return Text(" ".join(out))


def gap_note(part: Any, fid: Any, reference: str, name: str = "run", predicted: bool = False) -> Text:
    """For a Part whose run is the virtual rig's output: the same gap shares on a measured run (else empty).

    Parameters
    ----------
    part : labkit.lab.Part
    fid : labkit.rig.Fidelity
        The calibration's figures (:func:`labkit.rig.fidelity`).
    reference : str
        The measured run whose figures are quoted (``"A_MORRIS.M"`` for Part A).
    name : str
        What the run is called (``"run"``, ``"predicted run"``).
    predicted : bool
        The gap shares are those of the Part's prediction (:attr:`labkit.lab.Part.prediction`),
        which is the model's output whatever the run.

    Returns
    -------
    Text
    """
    if not predicted and not part.virtual_run:
        return Text("")
    real = fid.runs[reference]
    top = max(real.share, key=real.share.get)
    return Text(f"Here too the {name} is the model's own output. On {_real_run_words(real)}, with the report's "
                f"design, the calibration found the linear model {number(real.linear_rms_counts, 'counts')} RMS "
                f"away and the full model {number(real.full_rms_counts, 'counts')}; there "
                f"{SWITCH_LABELS.get(top, top)} alone closes {Number(real.share[top], SHARE).magnitude} of the "
                "gap.")


def sweep_text(sweep: Any) -> Text:
    """What the robustness sweep shows (:class:`labkit.rig.Sweep`), every claim computed from it.

    Parameters
    ----------
    sweep : labkit.rig.Sweep

    Returns
    -------
    Text
    """
    from labkit.metrics import overshoot_counts
    from labkit.rig import FULL

    s = sweep
    i = s.switches.index(FULL)
    os_, st, err = s.overshoot_counts[i], s.settling_s[i], s.final_error_counts[i]
    n = os_.size

    def where(j: int, k: int) -> str:
        play = s.play_factors[j]
        return f"{number(s.arms_mm[k], 'arm')} arm, " + (
            "no gear play" if play == 0 else f"{number(play, 'gear')} × the calibrated play")

    unsettled = int(np.count_nonzero(np.isnan(st)))
    if unsettled:
        j, k = (int(x) for x in np.argwhere(np.isnan(st))[0])
        text = (f"{unsettled} of the {n} runs do not settle within the ±2 % band by the end of some step "
                f"(the first: {where(j, k)}).")
    else:
        j, k = np.unravel_index(int(np.nanargmax(st)), st.shape)
        text = (f"Every one of the {n} runs settles within the ±2 % band at every step, the slowest in "
                f"{number(st[j, k], 'time_ms')} ({where(j, k)}), and ends every step within "
                f"{number(np.max(err), 'counts')} of its set point.")
    j, k = np.unravel_index(int(np.argmax(os_)), os_.shape)
    worst = number(os_[j, k], "counts")
    overshoots = bool(os_[j, k] >= OVERSHOOT_NOISE_COUNTS)
    if not overshoots:
        text += " No run overshoots by as much as half a count."
    else:
        m = max(s.steps[i][j][k], key=overshoot_counts)
        text += (f" The largest overshoot is {worst}, {number(m.overshoot_pct, 'percent')} "
                 f"of the step {step_label(m)} ({where(j, k)}).")
    if s.play_factors.count(1.0):
        j = s.play_factors.index(1.0)
        lo, hi = st[j, 0], st[j, -1]
        if not (np.isnan(lo) or np.isnan(hi)):
            text += (f" With the calibrated play, the longest settling time goes from {number(lo, 'time_ms')} on the "
                     f"{number(s.arms_mm[0], 'arm')} arm to {number(hi, 'time_ms')} on the "
                     f"{number(s.arms_mm[-1], 'arm')} arm.")
    span = f"the {number(s.arms_mm[0], 'arm').bare}–{number(s.arms_mm[-1], 'arm')} arms"
    if unsettled:
        text += (f" So in the model the controller does not bring every one of {span} to rest within the band "
                 "with every amount of play.")
    else:
        text += (f" So in the model the controller brings every one of {span} to rest within the band, with "
                 "any of these amounts of play, " + (f"overshooting by {worst} at most." if overshoots else
                                                     "without overshooting by as much as half a count."))
    return Text(text)

