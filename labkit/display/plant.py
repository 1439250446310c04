"""The plant's tables and equations: the step fits, the design with each plant, the zero-order hold (chapters 1-2).

Formatting only: the chapters word what the tables show, from the facts of
:mod:`labkit.fit`, :mod:`labkit.plant` and :mod:`labkit.lab`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from labkit.display.equations import Equation, together, values
from labkit.display.numbers import Format, Number, Text, change, number
from labkit.display.tables import Table, table

__all__ = [
    "PLANT_NAMES",
    "plant_name",
    "fit_table",
    "plant_choice_table",
    "plant_match_table",
    "zoh_terms",
]


#: Each plant a lab can have, as a table names it: the two readings of a step test, and A and B given.
PLANT_NAMES = {"graphical": "graphical reading", "lsq": "least squares", "given": "A and B given"}

#: The same, as the object of a phrase ("the design made with ...").
_PLANT_OBJECTS = {"graphical": "graphical reading", "lsq": "least-squares fit"}

#: A relative difference, in % with one decimal and its sign.
_REL = Format(sig=None, decimals=1, unit="%", scale=100.0, small=0.0, sign=True)


def plant_name(lab_or_part: Any) -> Text:
    """Where a design's plant (or a Part's arm's) comes from: "the graphical reading of ROT445.M", "A and B as given".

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
    return Text(f"the {_PLANT_OBJECTS[fit.method]} of {step.path.name}")


def fit_table(fits: Mapping[str, Any], used: str, given: tuple[float, float] | None = None,
              curves: Mapping[str, Any] | None = None, differences: Mapping[str, Any] | None = None,
              early_s: float = 0.050,
              header: Sequence[str] = ("plant", "A (counts/s/V)", "± A (counts/s/V)", "B (s)", "± B (ms)",
                                       "RMS (counts/s)", "A off (σ)", "B off (σ)", "early share (%)")) -> Table:
    """Each plant's A and B, their standard errors, its misfit, and how far it lies from the least-squares fit.

    Parameters
    ----------
    fits : mapping of str to labkit.fit.StepFit
        The readings of the step test by method (may be empty).
    used : str
        The plant the design uses: a method, or ``"given"``; its row is marked "(used)".
    given : (float, float), optional
        A (counts/s/V) and B (s) of a plant the lab gives; its row comes first.
    curves : mapping of str to labkit.fit.ModelCurve, optional
        Each plant's model beside the logged speed (by the keys of ``fits`` and ``"given"``).
    differences : mapping of str to labkit.fit.FitDifference, optional
        Each plant's distance from the least-squares fit, by the same keys
        (:func:`labkit.fit.lsq_differences`).
    early_s : float
        The start of the drive whose share of the squared residuals is shown, s.
    header : sequence of str
        The nine column titles: plant, A, its standard error, B, its standard error, the RMS of
        the logged minus the model speed, |A − A_lsq| and |B − B_lsq| in the least-squares
        standard errors (``differences``), and the share of the sum of
        squared residuals in the first ``early_s`` of the drive.

    Returns
    -------
    Table
        A dash where there is nothing to show (no step test, or no least-squares fit).
    """
    curves, differences = curves or {}, differences or {}
    plants = ({"given": (given[0], given[1], None, None)} if given is not None else {})
    plants.update({m: (f.A_counts_per_s_per_V, f.B_s, f.A_stderr, f.B_stderr) for m, f in fits.items()})
    rows = []
    for key, (A, B, A_se, B_se) in plants.items():
        c = curves.get(key)
        d = differences.get(key)
        rows.append((PLANT_NAMES[key] + (" (used)" if key == used else ""), number(A, "A"),
                     None if A_se is None else number(A_se, "A_stderr"), number(B, "B"),
                     None if B_se is None else number(B_se, "B_stderr"),
                     None if c is None else number(c.rms_counts_per_s, "speed"),
                     None if d is None else number(d.A_in_stderr, "ratio"),
                     None if d is None else number(d.B_in_stderr, "ratio"),
                     None if c is None else number(100.0 * c.share_before(early_s), "percent")))
    return table(header, rows)


#: The rows of :func:`plant_choice_table`: the label and the key of :func:`labkit.display.values`.
_CHOICE_ROWS = (("$A$ (counts/s/V)", "A"), ("$B$ (s)", "B"), ("$a$", "a"), ("$z_1$", "z1"),
                ("$c_0$ (V per rad/s)", "c0"), ("$c_1$ (V per rad/s)", "c1"), ("$a_2$", "a2"), ("$K$ (1/s)", "K"))


def plant_choice_table(designs: Mapping[str, Any], first: str = "quantity", change_word: str = "change") -> Table:
    """The design made with each plant, side by side, with the change from the first (the one used).

    Parameters
    ----------
    designs : mapping of str to labkit.design.Design
        By plant (``"graphical"``, ``"lsq"``, ``"given"``), the used one first.
    first : str
        The title of the first column.
    change_word : str
        The word before each column of changes ("change, least squares (%)").

    Returns
    -------
    Table
        One column per plant, then one column of relative changes per other plant; a change
        is 0 where the two values are written alike (:func:`labkit.display.change`).
    """
    names = list(designs)
    vals = {k: values(d) for k, d in designs.items()}
    header = [first, f"{PLANT_NAMES[names[0]]} (used)", *(PLANT_NAMES[k] for k in names[1:])]
    header += [f"{change_word}, {PLANT_NAMES[k]} (%)" for k in names[1:]]
    rows = []
    for label, key in _CHOICE_ROWS:
        cells = [getattr(vals[k], key) for k in names]
        rows.append([label, *cells, *(change(c.value, cells[0].value, "rel_change", of=key) for c in cells[1:])])
    return table(header, rows)


def plant_match_table(lab: Any, header: Sequence[str] = ("step test", "named by", "arm (mm)", "reading",
                                                          "A (counts/s/V)", "B (s)", "A against it (%)",
                                                          "B against it (%)", "match")) -> Table:
    """The design's A and B against the fit of each step test the lab names (:attr:`labkit.lab.Lab.plant_match`).

    Parameters
    ----------
    lab : labkit.lab.Lab
    header : sequence of str
        The nine column titles.

    Returns
    -------
    Table
        Per step test: the lab file's keys that name it, its arm, the reading compared (the
        one whose B is nearer the design's), its A and B, the design's A and B against them
        (signed, %), and whether they match (yes or no).
    """
    rows = [(m.path.name, ", ".join(f"`{k}`" for k in m.keys), None if m.arm_mm is None else number(m.arm_mm, "arm"),
             PLANT_NAMES.get(m.method, m.method), number(m.A_counts_per_s_per_V, "A"), number(m.B_s, "B"),
             Number(m.A_rel_diff, _REL), Number(m.B_rel_diff, _REL), "yes" if m.matches else "no")
            for m in lab.plant_match.step_tests]
    return table(header, rows)


def zoh_terms(plant: Any) -> Equation:
    """The terms of the closed-form ZOH plant with its numbers: x = T/B, a, n1, n0, z1 = n0/n1 and g.

    Parameters
    ----------
    plant : labkit.plant.VelocityPlant, or anything :func:`labkit.display.values` takes

    Returns
    -------
    Equation
    """
    v = values(plant)
    p = getattr(getattr(plant, "design", plant), "plant", plant)
    p = getattr(getattr(p, "inner", p), "plant", p)
    x = p.T_s / p.B_s
    n1 = p.gv / p.Kv_rad_per_s_per_V * x  # g = Kv·n1/x, kept to full precision by labkit.plant
    n0 = p.z1 * n1
    T, B = (number(y, sig=4, trim=True).latex for y in (p.T_s, p.B_s))
    lines = [
        f"x = T/B = {T}/{B} = {number(x, 'x').latex}, \\qquad a = e^{{-x}} = {v.a.latex}",
        (f"n_1 = x - 1 + e^{{-x}} = {number(n1, 'pq').latex}, \\qquad "
         f"n_0 = 1 - e^{{-x}} - x\\,e^{{-x}} = {number(n0, 'pq').latex}"),
        f"z_1 = n_0/n_1 = {v.z1.latex}, \\qquad g = K_v\\,n_1/x = {v.g.latex}",
    ]
    return together(*(Equation(line) for line in lines))
