"""The plant: the step test's fits and the zero-order hold, worded from the numbers (chapters 1-2)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from labkit.display.equations import Equation, design_of, together, values
from labkit.display.numbers import Format, Number, POLE, Text, number
from labkit.display.tables import Table, table

__all__ = [
    "plant_match_table",
    "plant_source",
    "plant_name",
    "fit_table",
    "plant_comparison",
    "misfit",
    "plant_choice_table",
    "plant_choice_summary",
    "zoh_terms",
    "step_test",
    "zoh_agreement",
]


_PLANT_NAMES = {"graphical": "graphical reading", "lsq": "least squares", "given": "A and B given"}


#: The same, as the object of "designing with ...".
_PLANT_OBJECTS = {"graphical": "the graphical reading", "lsq": "the least-squares fit",
                  "given": "the given A and B"}
#: A relative difference, in % with one decimal and its sign.
_REL = Format(sig=None, decimals=1, unit="%", scale=100.0, small=0.0, sign=True)
#: A step test's two readings, as a table names them.
_FIT_WORDS = {"graphical": "graphical", "lsq": "least squares"}


def plant_source(lab: Any) -> Text:
    """Where a lab's A and B come from, as a phrase (``fitted to ROT445.M by the graphical reading``).

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Text
    """
    if lab.plant_given:
        return Text("given directly, not fitted")
    how = {"graphical": "the graphical reading", "lsq": "least squares"}[lab.fit.method]
    return Text(f"fitted to the step test {lab.config.design.step_file.name} by {how}")


def plant_name(lab_or_part: Any) -> Text:
    """Where a design's plant (or a Part's arm's) comes from, in words: "the graphical reading of ROT445.M".

    Parameters
    ----------
    lab_or_part : labkit.lab.Lab or labkit.lab.Part

    Returns
    -------
    Text
    """
    fit, step = lab_or_part.fit, lab_or_part.step
    if fit is None:
        return Text("A and B as given")
    return Text(f"{_PLANT_OBJECTS[fit.method]} of {step.path.name}")


def _given_curve(lab: Any) -> Any:
    from labkit.fit import model_curve

    return model_curve(lab.step, lab.A, lab.B, logged=True) if lab.plant_given and lab.step is not None else None


def fit_table(lab: Any) -> Table:
    """A and B of each plant the lab has (both fits of its step test, and A and B when given directly).

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Table
        One row per plant, the design's marked "(used)": A and its standard error
        (counts/s/V), B (s) and its standard error (ms), and the RMS of logged minus
        model speed (counts/s) where there is a step test to compare with.
    """
    used = "given" if lab.plant_given else lab.config.design.fit
    rows = []

    def name(key: str) -> str:
        return _PLANT_NAMES[key] + (" (used)" if key == used else "")

    for method, f in lab.fits.items():
        se = ((number(f.A_stderr, "A_stderr"), number(f.B_stderr, "B_stderr")) if f.A_stderr is not None
              else (None, None))
        rows.append((name(method), number(f.A_counts_per_s_per_V, "A"), se[0], number(f.B_s, "B"), se[1],
                     number(f.residual_rms_counts_per_s, "speed")))
    if lab.plant_given:
        curve = _given_curve(lab)
        rms = number(curve.rms_counts_per_s, "speed") if curve is not None else None
        rows.insert(0, (name("given"), number(lab.A, "A"), None, number(lab.B, "B"), None, rms))
    header = ("plant", "A (counts/s/V)", "± A (counts/s/V)", "B (s)", "± B (ms)", "residual RMS (counts/s)")
    return table(header, rows)


def _pct(new: float, old: float, kind: str = "change") -> Number:
    return number(100.0 * (new / old - 1.0), kind)


def _standard_errors(ratio: Mapping[str, float]) -> str:
    """One sentence: in which of A and B the readings agree within one, two or more standard errors."""
    groups: dict[str, list[str]] = {}
    for name, r in ratio.items():
        band = ("agree within one standard error" if r < 1.0 else
                "differ by one to two standard errors" if r < 2.0 else "differ by more than two standard errors")
        groups.setdefault(band, []).append(name)
    parts = [f"{band} in {'both A and B' if len(names) == 2 else names[0]}" for band, names in groups.items()]
    return "The readings " + " and ".join(parts) + "."


def plant_comparison(lab: Any) -> Text:
    """The lab's plants compared, in a few sentences: the two fits against the least-squares errors, and given values.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Text
        Worded for what the lab has: both fits of a step test; A and B given and a
        step test to compare them with; or A and B given and no step test.
    """
    if not lab.fits:
        return Text("This lab gives A and B directly and names no step test: there is nothing to fit, "
                    "and the design uses the given values as they are.")
    g, q = lab.fits["graphical"], lab.fits["lsq"]
    out = []
    if lab.plant_given:
        out.append(
            f"This lab gives A = {number(lab.A, 'A')} and B = {number(lab.B, 'B')} directly. Against the step test's "
            f"graphical reading that is {_pct(lab.A, g.A_counts_per_s_per_V)} in A and {_pct(lab.B, g.B_s)} in B; "
            f"against its least-squares fit {_pct(lab.A, q.A_counts_per_s_per_V)} and {_pct(lab.B, q.B_s)}, or "
            f"{number(abs(lab.A - q.A_counts_per_s_per_V) / q.A_stderr, 'ratio')} and "
            f"{number(abs(lab.B - q.B_s) / q.B_stderr, 'ratio')} of that fit's standard errors.")
    dA, dB = q.A_counts_per_s_per_V - g.A_counts_per_s_per_V, q.B_s - g.B_s
    out.append(
        f"The least-squares fit puts A {number(abs(dA), 'A_change')} {'above' if dA >= 0 else 'below'} the "
        f"graphical reading ({_pct(q.A_counts_per_s_per_V, g.A_counts_per_s_per_V)}) and B "
        f"{number(abs(dB), 'B_change')} {'longer' if dB >= 0 else 'shorter'} ({_pct(q.B_s, g.B_s)}). Its standard "
        f"errors are {number(q.A_stderr, 'A_stderr')} and {number(q.B_stderr, 'B_stderr')}: the differences are "
        f"{number(abs(dA) / q.A_stderr, 'ratio')} and {number(abs(dB) / q.B_stderr, 'ratio')} standard errors.")
    out.append(_standard_errors({"A": abs(dA) / q.A_stderr, "B": abs(dB) / q.B_stderr}))
    return Text(" ".join(out))


def misfit(lab: Any, early_s: float) -> Text:
    """Where the design's model misses the step test: the share of the squared residual early in the drive.

    Parameters
    ----------
    lab : labkit.lab.Lab
    early_s : float
        Length of the early window after the drive starts, s.

    Returns
    -------
    Text
    """
    from labkit.fit import fit_curve

    if lab.step is None:
        return Text("Without a step test the model cannot be set against a logged curve here; chapters 6 and 7 "
                    "set the whole design against the logged runs.")
    curve = _given_curve(lab) if lab.plant_given else fit_curve(lab.step, lab.fit)
    share, early = number(100.0 * curve.share_before(early_s), "percent"), number(early_s, "T")
    if curve.share_before(early_s) > 0.5:
        return Text(f"Most of the misfit of the design's model lies in the first {early} of the drive: {share} of "
                    "its sum of squared residuals. There the motor runs through the gearbox's play and then takes "
                    "up the arm, a motion that no first-order model can follow.")
    return Text(f"The misfit of the design's model is spread over the drive: the first {early} hold {share} of "
                "its sum of squared residuals.")


_CHOICE_ROWS = (("A (counts/s/V)", "A"), ("B (s)", "B"), ("plant pole a", "a"), ("z1 (zero at −z1)", "z1"),
                ("c0 (V per rad/s)", "c0"), ("c1 (V per rad/s)", "c1"), ("a2", "a2"), ("K (1/s)", "K"))


def plant_choice_table(lab: Any) -> Table:
    """The design made with each plant the lab has, side by side, with the changes from the one it uses.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Table
        One column per plant (the design's first), then one column of relative changes per other plant.
    """
    from labkit.lab import plant_choices

    designs = plant_choices(lab)
    names = list(designs)
    vals = {k: values(d) for k, d in designs.items()}
    header = ["quantity", f"{_PLANT_NAMES[names[0]]} (used)", *(_PLANT_NAMES[k] for k in names[1:])]
    header += [f"change, {_PLANT_NAMES[k]} (%)" for k in names[1:]]
    rows = []
    for label, key in _CHOICE_ROWS:
        cells = [getattr(vals[k], key) for k in names]
        ref = cells[0].value
        rows.append([label, *cells, *(_pct(c.value, ref, "rel_change") for c in cells[1:])])
    return table(header, rows)


def plant_choice_summary(lab: Any) -> Text:
    """How far the choice of plant carries into the design, against the tolerance of the run test (chapter 6).

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Text
    """
    from labkit.lab import plant_choices
    from labkit.verdict import TOLERANCE

    designs = plant_choices(lab)
    names = list(designs)
    if len(names) == 1:
        return Text("With one plant only there is no other design to compare.")
    used = designs[names[0]]
    changes, within, beyond = [], [], []
    for other in names[1:]:
        d = designs[other]
        c0 = d.inner.c0 / used.inner.c0 - 1.0
        ba = (d.plant.B_s / d.plant.A_counts_per_s_per_V) / (used.plant.B_s / used.plant.A_counts_per_s_per_V) - 1.0
        follows = abs(c0 - ba) <= 0.1 * abs(ba)
        changes.append(
            f"{'Designing' if not changes else 'designing'} with {_PLANT_OBJECTS[other]} instead changes c0 by "
            f"{number(100.0 * c0, 'rel_change')} "
            + (f"(nearly as much as B/A, {number(100.0 * ba, 'rel_change')})" if follows
               else f"(B/A by {number(100.0 * ba, 'rel_change')})")
            + f" and K by {_pct(d.outer.K_break, used.outer.K_break, 'rel_change')}")
        (within if abs(c0) <= TOLERANCE else beyond).append(other)
    tol = number(100.0 * TOLERANCE, "percent")
    test = f"the {tol} by which the run test of chapter 6 lets a run's law differ in gain from a design"
    one = len(names) == 2
    that, be, it = ("That change", "is", "it") if one else ("Both changes", "are", "either")
    if not beyond:
        verdict = (f"{that} of c0 {be} within {test}: by its gain, a run made with {it} could hardly be told "
                   "from one made with the design.")
    elif not within:
        verdict = f"{that} of c0 {be} more than {test}: a run made with {it} would not pass as made with the design."
    else:
        verdict = (f"The change with {_PLANT_OBJECTS[within[0]]} is within {test}, the change with "
                   f"{_PLANT_OBJECTS[beyond[0]]} more than that: a run could tell the second from the design, "
                   "hardly the first.")
    return Text("; ".join(changes) + ". " + verdict)


def zoh_terms(lab: Any) -> Equation:
    """The terms of the closed-form ZOH plant with the lab's numbers: x = T/B, p, q, z1 = q/p and g.

    Parameters
    ----------
    lab : labkit.lab.Lab or labkit.design.Design

    Returns
    -------
    Equation
    """
    p = design_of(lab).plant
    v = values(lab)
    x = p.T_s / p.B_s
    pp = p.gv / p.Kv_rad_per_s_per_V * x  # g = Kv·p/x, kept to full precision by labkit.plant
    qq = p.z1 * pp
    T, B = (number(y, sig=4, trim=True).latex for y in (p.T_s, p.B_s))
    lines = [
        f"x = T/B = {T}/{B} = {number(x, 'x').latex}, \\qquad a = e^{{-x}} = {v.a.latex}",
        (f"p = x - 1 + e^{{-x}} = {number(pp, 'pq').latex}, \\qquad "
         f"q = 1 - e^{{-x}} - x\\,e^{{-x}} = {number(qq, 'pq').latex}"),
        f"z_1 = q/p = {v.z1.latex}, \\qquad g = K_v\\,p/x = {v.g.latex}",
    ]
    return together(*(Equation(line) for line in lines))


def step_test(lab: Any) -> Text:
    """What the lab's design step test is, in a sentence or two (its file, its sampling, whether it is virtual).

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Text
    """
    if lab.step is None:
        return Text("This lab gives A and B directly and names no step test, so there is no logged curve "
                    "to read them from.")
    out = (f"This lab's step test is {lab.config.design.step_file.name}, {len(lab.step.data)} rows sampled every "
           f"{number(lab.step.sample_time_s, 'T')}.")
    if lab.virtual_step:
        out += " It is one of the virtual rig's shipped files: the model's output, not a measurement."
    if lab.plant_given:
        out += (" This lab gives A and B directly, so the step test is read here only to compare them with "
                "what it shows.")
    return Text(out)


def zoh_agreement(check: Any) -> Text:
    """How closely python-control's c2d agrees with the closed-form ZOH plant, in words.

    Parameters
    ----------
    check : labkit.plant.ZohCheck

    Returns
    -------
    Text
    """
    gap = check.largest_gap
    said = ("Its zero and poles differ from the closed form's, and its gain relatively, by at most "
            f"{number(gap, 'tiny')}")
    if gap < 1e-9:
        return Text(said + ": rounding error in the last digits of the arithmetic.")
    shown = 0.5 * 10.0 ** -POLE.decimals
    where = "less than the last digit shown" if gap < shown else "enough to change the digits shown"
    return Text(said + f", {where}. The sample is so short beside B that c2d's numerical route loses digits; "
                "the closed form does not.")


def plant_match_table(lab: Any) -> Table:
    """The design's A and B against the fit of each step test the lab names (:attr:`labkit.lab.Lab.plant_match`).

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Table
        Per step test: the lab file's keys that name it, its arm, the reading compared (the
        one whose B is nearer the design's), its A and B, the design's A and B against them
        (signed, %), and whether they match.
    """
    rows = [(m.path.name, ", ".join(f"`{k}`" for k in m.keys), None if m.arm_mm is None else number(m.arm_mm, "arm"),
             _FIT_WORDS.get(m.method, m.method), number(m.A_counts_per_s_per_V, "A"), number(m.B_s, "B"),
             Number(m.A_rel_diff, _REL), Number(m.B_rel_diff, _REL), "yes" if m.matches else "no")
            for m in lab.plant_match.step_tests]
    return table(("step test", "named by", "arm (mm)", "reading", "A (counts/s/V)", "B (s)", "design's A against it (%)",
                  "design's B against it (%)", "match"), rows)
