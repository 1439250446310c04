"""The ``labkit`` command line, for students who do not open notebooks.

Commands::

    labkit design [STEPFILE [--fit graphical|lsq] | --A A --B B]
                  [--sample-time T --tau TAU --gear-ratio N] [--config FILE] [--json]
    labkit verify-run RUNFILE [--step-file STEPFILE] [design options] [--json]
    labkit identify RUNFILE [--json]
    labkit --version
    labkit rig make-data --out DIR [--params FILE]
    labkit rig replay RUNFILE --arm MM [--controller a1,a2,c0,c1,2K] [--params FILE] [--json]
    labkit rig calibrate [--data DIR] [--out FILE] [--runs A|A,B] [--evolve N | --quick | --params FILE]
    labkit class-check DIR [--out DIR] [--jobs N] [--timeout S] [--only NAME]

``python -m labkit.rig ...`` is the same as ``labkit rig ...``.

The plant comes from one place: a step test to fit (STEPFILE, or ``--step-file``
for verify-run), or ``--A`` and ``--B``, or else the ``--config`` lab file (its
step test or its A and B). Options given on the command line override the lab
file's values.

``design`` and ``verify-run`` compute through :class:`labkit.lab.Lab`, as the book
does, so that a lab gives the same numbers and the same verdict in both. The text
output writes each number in the book's format for its kind
(:data:`labkit.display.FORMATS`: the rig's coefficients and K as they are typed,
:func:`labkit.units.typed`, small magnitudes as powers of ten); ``--json`` gives every
number at full precision. Shares of a run's samples are written as counts.

With ``--config``, ``design`` and ``verify-run`` also check the lab's inputs against
each other (:attr:`labkit.lab.Lab.checks`: the design's arm against Part A's, a given A
and B against the lab's step tests, each recorded run against its Part) and print each
disagreement as a one-line warning on stderr; the output and the exit status are the same.

A user's mistake (a bad file, a missing or impossible option, no command) prints
one line on stderr and exits with status 2. Output cut short by a closed pipe
(``labkit identify RUN --json | head -c 10``) ends quietly with status 141, as
for other programs stopped by SIGPIPE.
"""

from __future__ import annotations

import argparse
import codecs
import functools
import math
import numbers
import os
import sys
import warnings
from dataclasses import replace

from labkit import __version__
from labkit.errors import LabkitError, positive
from labkit.keys import FIT_METHODS, design_option_keys

EXIT_USAGE = 2
#: Exit status when stdout is closed early (128 + SIGPIPE, what a shell shows for a killed writer).
EXIT_BROKEN_PIPE = 141


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2) instead of usage dumps, and help text kept as written."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", argparse.RawDescriptionHelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:  # noqa: D102 - argparse hook
        raise LabkitError(f"{self.prog}: {message}")


#: The one-plant-source rule, as each command's --help states it.
_PLANT_RULE = """The plant comes from exactly one place: a step test to fit ({step}, with --fit
graphical or lsq), or --A and --B, or the lab file of --config (its step test, or its
A and B). Giving a step test and --A/--B together, or --fit with --A/--B, is refused.
--sample-time, --tau and --gear-ratio are needed without --config; with it, any option
given overrides the lab file's value."""

#: The exit status, as each command's --help states it.
_EXIT = """Exit status: 0 on success; 2 for a mistake (a malformed or missing file, a missing,
conflicting or impossible option), with one line on stderr naming it; 141 when the
output's reader closes it early."""

_DESIGN_HELP = f"""Fit the plant and design the controller, as the book's chapters 1 to 4 do.

Prints the plant A, B and Kv, Gp(s) and Gv(z), the speed loop's zp, b0, F(z) and Gc(z),
the difference equation, the position loop's G(z), its breakaway point and K, and the
five numbers to type into the rig (a1, a2, c0, c1 and K; the rig forms 2K itself),
with the book's decimals. --json prints one JSON object instead, every number in SI
units at full precision. With --config, each disagreement among the lab's inputs (the
design's arm against Part A's, a given A and B against the lab's step tests, a recorded
run against its Part) is also printed as one warning line on stderr.

{_PLANT_RULE.format(step="STEPFILE")}

{_EXIT}"""

_VERIFY_HELP = f"""Was this run made with this design? Prints "The run was made with this design" or "The
run was not made with this design", the reasons (the run's sample time against the
design's; a2, c0, c1 and 2K of the law identified from the run, each against the design's:
off when beyond three standard errors and the tolerance the test allows), the design the
rig ran (the plant and choices whose design that law is, and which of them differ from
this design's), and the share of samples whose logged PWM the design's law gives within
±1 unit. --json prints made_with_design, the reasons (each a code and its numbers),
ran_design (A, B, tau, sample_time, K and their stderr) and ran_design_differs. With
--config, the lab's own checks are printed as warning lines on stderr, as for design.
A run that was not made with the design still exits with status 0.

{_PLANT_RULE.format(step="--step-file")}

{_EXIT}"""

_IDENTIFY_HELP = f"""Estimate, from a logged run alone, the controller it was made with: prints the run's
sample time, the difference equation (a1, a2, c0, c1), 2K and K, how many samples that
law reproduces within ±1 PWM unit, and the design it is (the plant A, B and the choices
tau, T, K whose Ragazzini design the law is, with their standard errors). --json adds the
standard errors and ran_design (keys A, B, tau, sample_time, K and stderr). Needs no
plant and no lab file.

{_EXIT}"""


_CLASS_CHECK_HELP = f"""Check every student's lab in a class folder, as the book would, one row per student.

DIR holds one folder per student (the folder's name identifies the student), each with
its lab.toml and the files it names. Writes class-check.csv and class-check.html into
DIR (or --out): per student the lab file's status (ok, or error and a one-line message),
the design and the five numbers to type, and per Part its verdict (made, not made, not
recorded, file missing), the design the rig ran and what differs, the slips, the virtual
rig's replay RMS, and runs that are the same as another student's. Prints the class's
summary line; on a terminal, a progress bar too. A student's broken lab, a path outside
its folder or a lab slower than --timeout is that row's error, never a stop. --only NAME
checks one student again and rewrites that row of the existing outputs. The README's
section for instructors describes the columns.

Exit status: 0 when the batch finished, whatever the students' rows say; 2 for a mistake
of the command (no DIR, a bad option, --only without earlier outputs), with one line on
stderr naming it."""


def _positive(name: str):
    """An argparse type: a positive, finite number (else one LabkitError naming the option)."""
    return lambda text: positive(name, text)


def _whole(name: str):
    """An argparse type: a whole number >= 1 (else one LabkitError naming the option)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = 0
        if value < 1:
            raise LabkitError(f"{name} expects a whole number >= 1, got {text!r}")
        return value
    return parse


def _add_design_options(p: argparse.ArgumentParser) -> None:
    """The design's options, one per [design] key that has one (:data:`labkit.keys.DESIGN_KEYS`), then --config.

    Each option's value lands under the key's lab.toml name (``args.sample_time``).
    """
    for k in design_option_keys():
        if k.kind == "fit":
            p.add_argument(k.option, dest=k.key, choices=FIT_METHODS, help=k.help)
        else:
            p.add_argument(k.option, dest=k.key, type=_positive(k.option), metavar=k.metavar, help=k.help)
    p.add_argument("--config", metavar="FILE", help="take the design values from this lab.toml")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``labkit`` command.

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = _Parser(prog="labkit", description="Digital position-control lab: design, check and simulate.")
    parser.add_argument("--version", action="version", version=f"labkit {__version__}")
    # Not required here: main() names the commands when none is given.
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)

    p = sub.add_parser("design", help="fit a step test and design the controller", description=_DESIGN_HELP)
    p.add_argument("step_file", nargs="?", metavar="STEPFILE", help="step test to fit (ROT*.M or .csv)")
    _add_design_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object (SI units)")

    p = sub.add_parser("verify-run", help="check a logged run against a design", description=_VERIFY_HELP)
    p.add_argument("run_file", metavar="RUNFILE", help="the logged closed-loop run (A_*.M, B_*.M)")
    p.add_argument("--step-file", metavar="STEPFILE", help="step test the design is fitted to")
    _add_design_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object (SI units)")

    p = sub.add_parser("identify", help="estimate the controller a logged run was made with",
                       description=_IDENTIFY_HELP)
    p.add_argument("run_file", metavar="RUNFILE", help="the logged closed-loop run")
    p.add_argument("--json", action="store_true", help="print one JSON object (SI units)")

    p = sub.add_parser("class-check", help="check a whole class's labs, one row per student",
                       description=_CLASS_CHECK_HELP)
    p.add_argument("class_dir", metavar="DIR", help="the class folder: one folder per student, each with its lab.toml")
    p.add_argument("--out", metavar="DIR", help="where to write class-check.csv and class-check.html (default DIR)")
    p.add_argument("--jobs", type=_whole("--jobs"), metavar="N", help="worker processes (default: the cores)")
    p.add_argument("--timeout", type=_positive("--timeout"), default=60.0, metavar="S",
                   help="time limit of one lab, s (default 60)")
    p.add_argument("--only", metavar="NAME", help="check this student again and rewrite that row")

    rig = sub.add_parser("rig", help="the virtual rig")
    rsub = rig.add_subparsers(dest="rig_command", required=True, parser_class=_Parser)
    params_help = "rig parameters (default: the shipped data/rig_params.toml)"
    p = rsub.add_parser("make-data", help="write the shipped data files into a folder", description="""\
Write the virtual rig's data files into a folder: the step tests ROT225/335/445.M, the
runs A_VIRTUAL.M (445 mm arm) and B_VIRTUAL.M (335 mm), the set-point profile INPUT.TXT,
the rig parameters they were made with (rig_params.toml) and, only if the folder has none,
a lab.toml naming them. Prints each file it wrote. The same parameters give the same
files, byte for byte.

""" + _EXIT)
    p.add_argument("--out", metavar="DIR", required=True, help="folder to write (created if missing)")
    p.add_argument("--params", metavar="FILE", help=params_help)
    p = rsub.add_parser("replay", help="replay a logged run's set points on the virtual rig", description="""\
Runs a logged run's set points on the virtual rig with the given arm, and prints how far
its output position is from the run's (RMS, counts) and on how many samples its PWM is
within ±2 units of the logged one. The controller is the run's own, identified from it,
unless --controller gives one; no plant is needed.

""" + _EXIT)
    p.add_argument("run_file", metavar="RUNFILE")
    p.add_argument("--arm", type=_positive("--arm"), required=True, metavar="MM", help="arm length, mm")
    p.add_argument("--controller", metavar="a1,a2,c0,c1,2K", help="controller to run (default: identified)")
    p.add_argument("--params", metavar="FILE", help=params_help)
    p.add_argument("--json", action="store_true")
    p = rsub.add_parser("calibrate", help="refit the rig parameters against the course's measured files",
                        description="""\
Fit the virtual rig's parameters to the course's measured files (ROT225/335/445.M,
A_MORRIS.M, B_MORRIS.M in --data), or with --params keep a parameter file's values and
measure again what they reach there. Without --out, prints the parameter file and writes
nothing; with --out, writes it and prints each run's figures.

""" + _EXIT)
    p.add_argument("--data", metavar="DIR", default=None,
                   help="folder of the course's files (default $LABKIT_REAL_DATA)")
    p.add_argument("--out", metavar="FILE", default=None,
                   help="parameter file to write (default: print it on stdout, write nothing)")
    p.add_argument("--runs", default="A",
                   help="closed-loop runs to fit (with --params: that were fitted): A (default; B_MORRIS.M held out)"
                        " or A,B")
    p.add_argument("--params", metavar="FILE", default=None,
                   help="fit nothing: keep this file's parameters and measure their figures again")
    p.add_argument("--evolve", type=int, default=None, metavar="N", help="generations of the second stage (0: none)")
    p.add_argument("--quick", action="store_true", help="fewer iterations (a smoke test)")
    return parser


def _lab(args: argparse.Namespace, step_file: str | None, step_option: str):
    """The lab the options describe (a :class:`labkit.lab.Lab`), options over a ``--config`` file.

    The plant comes from one place: ``step_file`` (fitted), ``--A`` and ``--B``, or the lab file
    (:func:`labkit.config.check_plant_source`, with the options' names). A plant given twice or by
    half, and a value missing without a lab file, are refused by name.
    """
    from labkit.config import PlantKeys, check_plant_source
    from labkit.lab import Lab

    option = {k.key: k.option for k in design_option_keys()}
    options = PlantKeys(A=option["A"], B=option["B"], step_file=step_option, fit=option["fit"], assign=" ",
                        missing=f"no plant: give {step_option} or --config FILE")
    check_plant_source("", A=args.A, B=args.B, step_file=step_file, fit=args.fit, keys=options,
                       required=args.config is None, step_file_beside_plant=False)
    required = [k for k in design_option_keys() if "design" in k.required_in]  # T, tau, gear ratio
    given = {k.key: getattr(args, k.key) for k in required if getattr(args, k.key) is not None}
    if args.config is None:
        for k in required:
            if k.key not in given:
                raise LabkitError(f"missing {k.option} (give it, or --config FILE)")
        if args.A is not None:
            return Lab.from_values(A=args.A, B=args.B, **given)
        return Lab.from_step_test(step_file, fit=args.fit or "graphical", **given)
    lab = Lab.load(args.config)
    if lab.plant_given and args.fit is not None and step_file is None:
        raise LabkitError(
            f"--fit: the lab file {args.config} gives the plant as A and B, so there is no step test to fit;"
            f" give {step_option} too"
        )
    if lab.plant_given and step_file is not None:  # the step test replaces the lab file's A and B
        d = lab.config.design
        values = {**{k.key: getattr(d, k.field) for k in required}, **given}
        return Lab.from_step_test(step_file, fit=args.fit or d.fit, **values)
    changes = {**{k.key: getattr(args, k.key) for k in design_option_keys()}, "step_file": step_file}
    return lab.with_values(**{key: value for key, value in changes.items() if value is not None})


def design_summary(lab) -> dict[str, object]:
    """A lab's design as plain numbers in SI units (the ``--json`` object), at full precision.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    dict
    """
    plant, inner, outer = lab.plant, lab.inner, lab.outer
    out: dict[str, object] = {
        "A": plant.A_counts_per_s_per_V,
        "B": plant.B_s,
        "Kv": plant.Kv_rad_per_s_per_V,
        "T": plant.T_s,
        "tau": inner.tau_s,
        "gear_ratio": outer.gear_ratio,
        "a": plant.a,
        "z1": plant.z1,
        "gv": plant.gv,
        "zp": inner.zp,
        "b0": inner.b0,
        "gc_num": [inner.c0, inner.c1],
        "gc_den": [1.0, -inner.a1, -inner.a2],
        "a1": inner.a1,
        "a2": inner.a2,
        "c0": inner.c0,
        "c1": inner.c1,
        "k_outer": outer.k_outer,
        "K": outer.K_break,
        "two_K": 2.0 * outer.K_break,
        "z_break": outer.z_break,
        "closed_loop_tau": outer.closed_loop_tau_s,
    }
    if lab.fit is not None:
        out["fit"] = lab.fit.method
        out["A_stderr"] = lab.fit.A_stderr
        out["B_stderr"] = lab.fit.B_stderr
    return {k: _plain(v) for k, v in out.items()}


def _plain(value):
    """A JSON value: whole numbers kept, floats without a negative zero, null for NaN and infinities."""
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if value is None or isinstance(value, (str, bool)):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    x = float(value)
    return x + 0.0 if math.isfinite(x) else None


# The text output writes every number as the book does (labkit.display: one format per quantity).


def _term(n) -> str:
    """A display Number as the second term of a sum: ``+ 0.98153`` or ``- 0.98153``."""
    text = n.bare
    return f"- {text[1:]}" if text.startswith(("-", "\u2212")) else f"+ {text}"  # the book's minus sign is U+2212


def _law_text(a1: float, a2: float, c0: float, c1: float) -> str:
    """The rig's difference equation with its coefficients in the book's format."""
    from labkit.display import number

    a1, a2, c0, c1 = (number(x, kind) for x, kind in ((a1, "a1"), (a2, "a2"), (c0, "c0"), (c1, "c1")))
    return f"m(k) = {a1.bare} m(k-1) {_term(a2)} m(k-2) {_term(c0)} e(k) {_term(c1)} e(k-1)"


def _K_text(K: float) -> str:
    """The line that says which K to type into the rig, and the 2K the rig forms from it, in the book's format."""
    from labkit.display import number
    from labkit.display.numbers import twice

    typed = number(K, "K")
    return f"Type K = {typed.bare} into the rig (its software multiplies the position error by 2K = {twice(typed).bare})."


def _negative(n):
    """The display Number ``-n``, in ``n``'s format."""
    return replace(n, value=-n.value)


def _factor(n) -> str:
    """``(z - 0.94559)``: the factor of a root at the display Number ``n``."""
    return f"(z {_term(_negative(n))})"


def _print_design(lab) -> None:
    """The design of ``lab`` as text: the chain's transfer functions, then what to type into the rig."""
    from labkit.display import values

    v = values(lab)
    source = f" ({lab.fit.method} fit)" if lab.fit is not None else " (A and B given)"
    print(f"Plant{source}: A = {v.A}, B = {v.B}, Kv = {v.Kv}")
    print(f"  Gp(s) = {v.Kv.bare} / (s (1 + {v.B.bare} s))")
    print(f"  Gv(z) = {v.g.bare} (z {_term(v.z1)}) / (z {_factor(v.a)})    T = {v.T}")
    print(f"Inner loop (Ragazzini, tau = {v.tau}): zp = {v.zp.bare}, b0 = {v.b0.bare}")
    print(f"  F(z)  = {v.b0.bare} (z {_term(v.z1)}) / (z {_factor(v.zp)})")
    print(f"  Gc(z) = ({v.c0.bare} z^2 {_term(v.c1)} z) / (z^2 {_term(_negative(v.a1))} z {_term(_negative(v.a2))})")
    print("Difference equation to type into the rig:")
    print(f"  {_law_text(lab.inner.a1, lab.inner.a2, lab.inner.c0, lab.inner.c1)}")
    print(f"Outer loop (gear {v.gear}, rig gain 2K): G(z) = {v.k.bare} K (z {_term(v.z1)}) / ((z - 1){_factor(v.zp)})")
    print(f"  breakaway at z = {v.zb.bare}: K = {v.K.bare}, closed-loop time constant {v.cl_tau}")
    print(_K_text(lab.outer.K_break))


def _emit(args: argparse.Namespace, summary: dict[str, object], text) -> None:
    """Print ``summary`` as JSON with --json, else call ``text()``."""
    if args.json:
        import json  # here: the text output needs no json

        print(json.dumps(summary, indent=2))
    else:
        text()


def _cmd_design(args: argparse.Namespace) -> None:
    lab = _lab(args, args.step_file, "STEPFILE")
    if args.config is not None:
        lab.warn()  # the lab's inputs against each other, one warning line each
    _emit(args, design_summary(lab), lambda: _print_design(lab))


def _samples(share: float, n: int) -> str:
    """``1998 of 2000 samples``: a share of a run's samples, counted (exact, never rounded to all)."""
    return f"{round(share * n)} of {n} samples"


#: The law's numbers as the text output names them.
_LAW_NAMES = {"a2": "a2", "c0": "c0", "c1": "c1", "two_K": "2K"}
#: Why a run determines no law (labkit.identify.NotIdentifiable.cause), in words.
_NOT_IDENTIFIED = {
    "few_samples": "fewer than 20 of its samples have the drive and its two predecessors below the clip",
    "not_excited": "its error, speed and drive are too uniform (at rest, or nearly)",
    "disagree": "fewer than 20 of its samples agree with any law within rounding",
    "singular": "the samples that agree with a law within rounding do not determine it",
    "gain_not_positive": "the law it fits has a 2K that is not positive",
}
#: Why a law is the design of no plant (labkit.ran_design.NotADesign.cause), in words.
_NOT_A_DESIGN = {
    "not_identified": "the run determines no law",
    "not_integrating": "a1 + a2 = {value} is not 1",
    "zero_outside": "its zero -c1/c0 = {value} is not between 0 and 1",
    "a2_not_positive": "a2 = {value} is not positive",
    "pole_outside": "its speed-loop pole 1 - a2(1 + z1)/z1 = {value} is not between 0 and 1",
    "c0_not_positive": "c0 = {value} is not positive",
}
def _design_words() -> dict[str, tuple[str, str]]:
    """The ran design's numbers (:data:`labkit.ran_design.DESIGN_NUMBERS`): their names in the terminal's text
    (a lab file key's first alias or the key: ``T``, ``tau``) and their display formats (:mod:`labkit.keys`)."""
    from labkit.keys import DESIGN_KEYS
    from labkit.ran_design import DESIGN_NUMBERS

    keys = {k.key: ((*k.aliases, k.key)[0], k.format) for k in DESIGN_KEYS}
    return {key: keys.get(key, (key, key)) for key in DESIGN_NUMBERS}  # K, the design's gain, is no key


def _reason_text(r) -> str:
    """One reason of a verdict (labkit.verdict.Verdict.reasons), worded."""
    from labkit.display import number
    from labkit.display.numbers import twice

    if r.code == "sample_time":
        if r.same:
            return f"The run's sample time is the design's, {number(r.design_T_s, 'T')}."
        return f"The run's sample time is {number(r.run_T_s, 'T')}, the design's {number(r.design_T_s, 'T')}."
    if r.code == "not_identified":
        return f"The run determines no law: {_NOT_IDENTIFIED.get(r.cause, r.cause)}; it cannot tell one controller from another."
    if r.code == "moves_too_little":
        return (f"The run moves too little to tell: it leaves {_LAW_NAMES[r.name]} uncertain by"
                f" ±{number(100 * r.rel_stderr, 'percent')}; the test needs ±{number(100 * r.limit, 'percent')} or less.")
    if r.code == "coefficient":
        kind = "K" if r.name == "two_K" else r.name
        verdict = "off" if r.off else "not off"
        # the design's 2K as the book writes it: twice the K typed into the rig
        design = twice(number(r.design / 2, kind)) if r.name == "two_K" else number(r.design, kind)
        return (f"{_LAW_NAMES[r.name]}: the run's law has {number(r.identified, kind)} ± {number(r.stderr, kind)},"
                f" the design's {design} ({number(100 * r.rel_diff, 'change')}): {verdict}.")
    if r.code == "shape":
        same = "the design's within three standard errors" if r.matches else "not the design's"
        return (f"Its zero -c1/c0 is {number(r.zero_identified, 'a')} ± {number(r.zero_stderr, 'a')} (the design's"
                f" {number(r.zero_design, 'a')}) and a2 {number(r.a2_identified, 'a2')} (the design's"
                f" {number(r.a2_design, 'a2')}): {same}.")
    raise LabkitError(f"a verdict's reason of unknown kind {r.code!r}")  # pragma: no cover


def _reason_json(r) -> dict[str, object]:
    """One reason as a JSON object: its code and its numbers."""
    from dataclasses import asdict

    out = {"code": r.code, **{k: _plain(v) for k, v in asdict(r).items()}}
    for name in ("same", "matches"):
        if hasattr(r, name):
            out[name] = bool(getattr(r, name))
    return out


def _ran_design_json(ran) -> dict[str, object]:
    """``ran_design`` (keys A, B, tau, sample_time, K and stderr), or ``null`` and ``ran_design_cause``."""
    from labkit.ran_design import RanDesign

    if not isinstance(ran, RanDesign):
        return {"ran_design": None, "ran_design_cause": ran.cause}
    values = {k: _plain(v) for k, v in ran.values().items()}
    return {"ran_design": {**values, "stderr": {k: _plain(v) for k, v in ran.stderr.items()}}}


def _ran_design_text(ran, differs: tuple[str, ...] | None = None) -> str:
    """The design the rig ran, in one line (and, given the lab's, where it differs)."""
    from labkit.display import number
    from labkit.display.numbers import with_error  # here: not labkit.display.runs, which imports the equations and tables
    from labkit.ran_design import RanDesign

    if not isinstance(ran, RanDesign):
        value = "" if ran.value is None else number(ran.value, "a").bare
        return f"  Its law is the Ragazzini design of no plant: {_NOT_A_DESIGN[ran.cause].format(value=value)}."
    # each to the decimal of its error's first figure, as the book writes it (an exact T as it is)
    words = _design_words()
    parts = [f"{name} = {with_error(ran.value(key), ran.stderr[key], kind)}" for key, (name, kind) in words.items()]
    line = "  It is the design for " + ", ".join(parts)
    if differs is None:
        return line + "."
    names = [words[k][0] for k in differs]
    return line + ("; it differs from this design in " + ", ".join(names) + "." if names
                   else "; no number of it differs from this design's beyond its error.")


def _cmd_verify(args: argparse.Namespace) -> None:
    from labkit.display import number
    from labkit.identify import NotIdentifiable, identify_run
    from labkit.io import read_run
    from labkit.law import verify_run
    from labkit.ran_design import RanDesign, design_differences, ran_design
    from labkit.verdict import judge_law

    run = read_run(args.run_file)
    lab = _lab(args, args.step_file, "--step-file")
    if args.config is not None:
        lab.warn()
    v = verify_run(run, lab.controller)
    try:  # the test Part.verdict runs, on the law identified from the run
        ident = identify_run(run)
    except NotIdentifiable as exc:
        ident = exc
    verdict = judge_law(ident, lab.controller, sample_time_s=lab.T_s, run_T_s=float(run.sample_time_s))
    ran = ran_design(verdict.identification)
    differences = design_differences(ran, lab.design_numbers) if isinstance(ran, RanDesign) else ()
    differs = tuple(d.key for d in differences if d.differs)
    summary = {
        "made_with_design": verdict.made_with_design,
        "reasons": [_reason_json(r) for r in verdict.reasons],
        "T": v.T_s,
        "design_T": verdict.design_T_s,
        "tells": verdict.tells,
        "off": list(verdict.off),
        "tolerance": verdict.tolerance,
        "n_unsaturated": verdict.n_unsaturated,
        "n_used": verdict.n_used,
        "match_within_1_pwm": v.match_within_1_pwm,
        "max_abs_pwm_error": v.max_abs_pwm_error,
        "n_samples": v.n_samples,
        "K": lab.outer.K_break,
    }
    summary = {k: value if k == "reasons" else _plain(value) for k, value in summary.items()}
    summary.update(_ran_design_json(ran))
    summary["ran_design_differs"] = list(differs)

    def text():
        made = "was" if verdict.made_with_design else "was not"
        print(f"{args.run_file}: The run {made} made with this design.")
        for reason in verdict.reasons:
            print(f"  - {_reason_text(reason)}")
        print(_ran_design_text(ran, differs if differences else None))
        reproduced = _samples(v.match_within_1_pwm, v.n_samples)
        print(f"  (The design's law gives the logged PWM within ±1 unit on {reproduced},"
              f" the largest difference being {number(v.max_abs_pwm_error, 'pwm')}; on its own that share"
              " cannot tell near controllers apart.)")

    _emit(args, summary, text)


def _cmd_identify(args: argparse.Namespace) -> None:
    from labkit.display import number
    from labkit.identify import identify_run
    from labkit.io import read_run
    from labkit.ran_design import ran_design

    run = read_run(args.run_file)
    ident = identify_run(run)
    ran = ran_design(ident)
    summary = {
        "T": ident.T_s,
        "a1": ident.a1,
        "a2": ident.a2,
        "c0": ident.c0,
        "c1": ident.c1,
        "two_K": ident.two_K,
        "K": ident.K,
        "match_within_1_pwm": ident.match_within_1_pwm,
        "n_used": ident.n_used,
    }
    summary = {k: _plain(value) for k, value in summary.items()}
    summary["stderr"] = {k: _plain(value) for k, value in ident.stderr.items()}
    summary.update(_ran_design_json(ran))

    def text():
        print(f"{args.run_file}: T = {number(ident.T_s, 'T')}, from {ident.n_used} unsaturated samples")
        print(f"  {_law_text(ident.a1, ident.a2, ident.c0, ident.c1)}")
        print(f"  2K = {number(ident.two_K, 'K')} (K = {number(ident.K, 'K')}); gives the logged PWM within ±1 unit"
              f" on {_samples(ident.match_within_1_pwm, run.n_rows)}")
        print(_ran_design_text(ran))

    _emit(args, summary, text)


def _parse_controller(text: str):
    from labkit.law import RigController

    parts = text.split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != 5 or not all(math.isfinite(v) for v in values):
        raise LabkitError(f"--controller expects five numbers a1,a2,c0,c1,2K, got {text!r}")
    return RigController(*values)


def _cmd_rig(args: argparse.Namespace) -> None:
    if args.rig_command == "calibrate":
        _cmd_calibrate(args)
        return
    controller = _parse_controller(args.controller) if getattr(args, "controller", None) else None
    from labkit import rig

    if args.rig_command == "make-data":
        for path in rig.make_data(args.out, params=args.params):
            print(f"wrote {path}")
        return
    params = rig.load_params(args.params) if args.params else None
    from labkit.io import read_run

    run = read_run(args.run_file)  # a mistake in the file is found before the rig's model is imported
    result = rig.replay(run, args.arm, controller=controller, params=params)
    summary = {"rms_counts": float(result.rms_counts), "pwm_match_within_2": float(result.pwm_match_within_2)}

    def text():
        s = summary
        print(f"{args.run_file} on the virtual rig ({args.arm:g} mm arm): output RMS {s['rms_counts']:.2f} counts,"
              f" PWM within ±2 units on {100 * s['pwm_match_within_2']:.1f} % of samples")

    _emit(args, summary, text)


def _cmd_calibrate(args: argparse.Namespace) -> None:
    from labkit.io import atomic_write
    from labkit.rig import load_params
    from labkit.rig.calibrate import DE_ITERATIONS, calibrate
    from labkit.rig.fidelity import measure_fidelity, params_file_text

    runs = tuple(r.strip().upper() for r in args.runs.split(",") if r.strip())
    if not runs or not set(runs) <= {"A", "B"}:
        raise LabkitError(f"--runs expects A or A,B, got {args.runs!r}")
    if args.params is not None and (args.quick or args.evolve is not None):
        raise LabkitError("--params keeps the file's parameters and fits nothing: --quick and --evolve are for a fit")
    evolve = DE_ITERATIONS if args.evolve is None else args.evolve
    if evolve < 0:
        raise LabkitError(f"--evolve expects a whole number >= 0, got {evolve}")
    data = args.data or os.environ.get("LABKIT_REAL_DATA")
    if not data:
        raise LabkitError("--data: give the folder of the course's measured files (or set LABKIT_REAL_DATA)")
    if args.params is None:
        params, _ = calibrate(data, quick=args.quick, runs=runs, de_iterations=evolve, verbose=False)
    else:
        params = load_params(args.params)
    fid = measure_fidelity(params, data, runs)
    text = params_file_text(params, fid)
    if args.out is None:
        sys.stdout.write(text)
        return
    atomic_write(args.out, text.encode("utf-8"))
    for r in fid.runs.values():
        print(f"{r.file}: replay {r.replay_rms_counts:.2f} counts RMS, linear model {r.linear_rms_counts:.1f},"
              f" saturation alone closes {100 * r.share['saturation']:.1f} % of its gap"
              f" ({'fitted' if r.fitted else 'held out'})")
    print(f"wrote {args.out}")


def _cmd_class_check(args: argparse.Namespace) -> None:
    from labkit.classcheck import check_class

    bars = []

    def start(total: int) -> None:  # a progress bar on a terminal only: on a pipe, nothing but the summary
        if sys.stderr.isatty():
            import tqdm

            tqdm.tqdm.monitor_interval = 0  # no monitor thread: the workers are forked
            # every lab drawn (mininterval 0): a batch that ends within tqdm's default 0.1 s still shows its count
            bars.append(tqdm.tqdm(total=total, unit="lab", file=sys.stderr, leave=False, mininterval=0))

    try:
        result = check_class(args.class_dir, out_dir=args.out, jobs=args.jobs, timeout_s=args.timeout,
                             only=args.only, on_start=start, progress=lambda n: [b.update(n) for b in bars])
    finally:
        for bar in bars:
            bar.close()
    print(result.summary)


_COMMANDS = {"design": _cmd_design, "verify-run": _cmd_verify, "identify": _cmd_identify, "rig": _cmd_rig,
             "class-check": _cmd_class_check}


#: The commands whose numbers are a few small matrices: numpy's BLAS runs them on one thread (:func:`_one_blas_thread`).
_SMALL_COMMANDS = ("design", "verify-run", "identify")


def _one_blas_thread() -> None:
    """Have OpenBLAS, when numpy is first imported, start no threads of its own, unless the user said how many.

    The design, the replay and the identification of a run are products and least squares of a few thousand rows
    by at most eight columns, which OpenBLAS spreads over its threads: on the project's 2-core machine, with the
    other core busy, a least-squares solve of 2000 × 7 took 8 ms on two threads and 0.15 ms on one, and Python's
    start-up with numpy 0.24 s against 0.17 s, most of ``labkit identify``'s time beyond it. The results are the
    same to the last digit (the --json outputs of the shipped and the course's runs, byte for byte). Once numpy is
    imported (``main`` called in process, as the tests do) nothing changes.
    """
    if "numpy" not in sys.modules:
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"labkit: warning: {message}", file=sys.stderr)


#: ASCII spellings of the characters the text output uses (powers of ten: see _ascii_spelling).
_ASCII = {"×": "x", "±": "+/-", "→": "->", "–": "-", "−": "-", "τ": "tau", "≤": "<=", "≥": ">="}
_SUPERSCRIPT = "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"
_ENCODING_ERRORS = "labkit-ascii"


def _ascii_spelling(exc: UnicodeError) -> tuple[str, int]:
    """Codec error handler: write what the output's encoding lacks in ASCII (``10⁻¹⁵`` as ``10^-15``).

    A superscript the encoding lacks starts an exponent: the whole exponent is spelled out, its
    encodable digits too (cp1252 has ``¹`` but not ``⁻`` or ``⁵``). Other characters without a
    spelling are written as backslash escapes.
    """
    if not isinstance(exc, UnicodeEncodeError):
        raise exc
    text, i, out = exc.object, exc.start, []
    while i < exc.end:
        if text[i] in _SUPERSCRIPT:
            j = i
            while j < len(text) and text[j] in _SUPERSCRIPT:
                j += 1
            out.append("^" + text[i:j].translate(str.maketrans(_SUPERSCRIPT, "-0123456789")))
            i = j
        else:
            out.append(_ASCII.get(text[i]) or text[i].encode("ascii", "backslashreplace").decode("ascii"))
            i += 1
    return "".join(out), i


def _spell_out_unencodable() -> None:
    """Let stdout and stderr write in ASCII what their encoding cannot (an ASCII or cp1252 console).

    The text output uses the book's ``×``, superscript powers of ten and ``±``; without this, a
    terminal or file in such an encoding would stop the command with a UnicodeEncodeError.
    """
    codecs.register_error(_ENCODING_ERRORS, _ascii_spelling)
    for stream in (sys.stdout, sys.stderr):
        encoding = getattr(stream, "encoding", None)
        if not encoding or not hasattr(stream, "reconfigure"):
            continue
        try:
            (_SUPERSCRIPT + "".join(_ASCII)).encode(encoding)
        except UnicodeEncodeError:
            stream.reconfigure(errors=_ENCODING_ERRORS)
        except LookupError:  # an encoding Python does not know: leave the stream alone
            continue


def _quiet_stdout() -> None:
    """Point stdout at the null device, so that nothing more is written into a closed pipe."""
    try:
        fd = sys.stdout.fileno()
    except (OSError, ValueError):  # not a real file (e.g. captured in a test): nothing to redirect
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


@functools.cache
def _parser() -> argparse.ArgumentParser:
    """:func:`build_parser`, built once per process: parsing changes nothing in it (3.6 ms a build, which
    the tests that call :func:`main` in process paid a few hundred times)."""
    return build_parser()


def main(argv: list[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success (also for ``--help`` and ``--version``), 2 for a user's mistake,
        141 when stdout was closed before the output was written.
    """
    _spell_out_unencodable()
    try:
        try:
            args = _parser().parse_args(argv)
        except SystemExit as exc:  # --help, --version: argparse printed them (its errors raise LabkitError)
            return int(exc.code or 0)
        if args.command is None:
            raise LabkitError(f"no command; the commands are {', '.join(_COMMANDS)} (see labkit COMMAND --help)")
        if args.command in _SMALL_COMMANDS:
            _one_blas_thread()
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            warnings.showwarning = _one_line_warning
            _COMMANDS[args.command](args)
        sys.stdout.flush()
    except BrokenPipeError:  # e.g. `labkit identify RUN --json | head -c 10`: the reader has what it wanted
        _quiet_stdout()
        return EXIT_BROKEN_PIPE
    except LabkitError as exc:
        print(f"labkit: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:  # e.g. an unwritable --out folder: the OS names the file
        print(f"labkit: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
