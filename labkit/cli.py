"""The ``labkit`` command line, for students who do not open notebooks.

Commands::

    labkit design [STEPFILE] [--sample-time T --tau TAU --gear-ratio N]
                  [--fit graphical|lsq] [--A A --B B] [--config FILE] [--json]
    labkit verify-run RUNFILE [--step-file STEPFILE] [design options] [--json]
    labkit identify RUNFILE [--json]
    labkit rig make-data --out DIR [--params FILE]
    labkit rig replay RUNFILE --arm MM [--controller a1,a2,c0,c1,2K] [--params FILE] [--json]
    labkit rig calibrate [--data DIR] [--out FILE] [--runs A|A,B] [--evolve N] [--quick]

``python -m labkit.rig ...`` is the same as ``labkit rig ...``.

A user's mistake (a bad file, a missing or impossible option) prints one line on
stderr and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

from labkit.errors import LabkitError, positive

EXIT_USAGE = 2


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit status 2) instead of usage dumps."""

    def error(self, message: str) -> None:  # noqa: D102 - argparse hook
        raise LabkitError(f"{self.prog}: {message}")


def _positive(name: str):
    """An argparse type: a positive, finite number (else one LabkitError naming the option)."""
    return lambda text: positive(name, text)


def _add_design_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--sample-time", type=_positive("--sample-time"), metavar="T", help="control period, s")
    p.add_argument("--tau", type=_positive("--tau"), metavar="TAU", help="inner-loop time constant, s")
    p.add_argument("--gear-ratio", type=_positive("--gear-ratio"), metavar="N", help="motor turns per output turn")
    p.add_argument("--fit", choices=("graphical", "lsq"), help="how to fit the step test (default graphical)")
    p.add_argument("--A", type=_positive("--A"), metavar="A", help="plant gain, counts/s per volt (skips the fit)")
    p.add_argument("--B", type=_positive("--B"), metavar="B", help="plant time constant, s (skips the fit)")
    p.add_argument("--config", metavar="FILE", help="take the design values from this lab.toml")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``labkit`` command.

    Returns
    -------
    argparse.ArgumentParser
    """
    parser = _Parser(prog="labkit", description="Digital position-control lab: design, check and simulate.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("design", help="fit a step test and design the controller")
    p.add_argument("step_file", nargs="?", metavar="STEPFILE", help="step test (ROT*.M or .csv)")
    _add_design_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object (SI units)")

    p = sub.add_parser("verify-run", help="check a logged run against a design")
    p.add_argument("run_file", metavar="RUNFILE")
    p.add_argument("--step-file", metavar="STEPFILE", help="step test the design is fitted to")
    _add_design_options(p)
    p.add_argument("--json", action="store_true")

    p = sub.add_parser("identify", help="estimate the controller a logged run was made with")
    p.add_argument("run_file", metavar="RUNFILE")
    p.add_argument("--json", action="store_true")

    rig = sub.add_parser("rig", help="the virtual rig")
    rsub = rig.add_subparsers(dest="rig_command", required=True, parser_class=_Parser)
    params_help = "rig parameters (default: the shipped data/rig_params.toml)"
    p = rsub.add_parser("make-data", help="write the shipped data files into a folder")
    p.add_argument("--out", metavar="DIR", required=True, help="folder to write (created if missing)")
    p.add_argument("--params", metavar="FILE", help=params_help)
    p = rsub.add_parser("replay", help="replay a logged run's set points on the virtual rig")
    p.add_argument("run_file", metavar="RUNFILE")
    p.add_argument("--arm", type=_positive("--arm"), required=True, metavar="MM", help="arm length, mm")
    p.add_argument("--controller", metavar="a1,a2,c0,c1,2K", help="controller to run (default: identified)")
    p.add_argument("--params", metavar="FILE", help=params_help)
    p.add_argument("--json", action="store_true")
    p = rsub.add_parser("calibrate", help="refit the rig parameters against the course's measured files")
    p.add_argument("--data", metavar="DIR", default=None,
                   help="folder of the course's files (default $LABKIT_REAL_DATA)")
    p.add_argument("--out", metavar="FILE", default=None,
                   help="parameter file to write (default: print it on stdout, write nothing)")
    p.add_argument("--runs", default="A", help="closed-loop runs to fit: A (default; B_MORRIS.M held out) or A,B")
    p.add_argument("--evolve", type=int, default=None, metavar="N", help="generations of the second stage (0: none)")
    p.add_argument("--quick", action="store_true", help="fewer iterations (a smoke test)")
    return parser


@dataclass(frozen=True)
class _DesignInputs:
    step_file: Path | None
    A: float | None
    B: float | None
    T: float
    tau: float
    gear_ratio: float
    fit: str


def _design_inputs(args: argparse.Namespace, step_file: str | None) -> _DesignInputs:
    """Merge explicit options over a --config file; name what is missing."""
    from labkit.config import load_lab

    values: dict[str, object] = {"step_file": None, "T": None, "tau": None, "gear_ratio": None, "fit": "graphical"}
    if args.config:
        lab = load_lab(args.config).design
        values.update(
            step_file=lab.step_file, T=lab.sample_time_s, tau=lab.tau_s, gear_ratio=lab.gear_ratio, fit=lab.fit
        )
    explicit = {"T": args.sample_time, "tau": args.tau, "gear_ratio": args.gear_ratio, "fit": args.fit}
    values.update({k: v for k, v in explicit.items() if v is not None})
    if step_file is not None:
        values["step_file"] = Path(step_file)
    if (args.A is None) != (args.B is None):
        raise LabkitError("--A and --B go together: give both, or neither to fit the step test")
    for key, option in (("T", "--sample-time"), ("tau", "--tau"), ("gear_ratio", "--gear-ratio")):
        if values[key] is None:
            raise LabkitError(f"missing {option} (give it, or --config FILE)")
    if args.A is None and values["step_file"] is None:
        raise LabkitError("no plant: give a step-test file, --A and --B, or --config FILE")
    return _DesignInputs(
        step_file=values["step_file"],
        A=args.A,
        B=args.B,
        T=values["T"],
        tau=values["tau"],
        gear_ratio=values["gear_ratio"],
        fit=values["fit"],
    )


def _design(inputs: _DesignInputs):
    from labkit.design import design_chain
    from labkit.fit import fit_step
    from labkit.io import read_step_test

    fit = None
    A, B = inputs.A, inputs.B
    if A is None:
        fit = fit_step(read_step_test(inputs.step_file), method=inputs.fit)
        A, B = fit.A_counts_per_s_per_V, fit.B_s
    return design_chain(A=A, B=B, T=inputs.T, tau=inputs.tau, gear_ratio=inputs.gear_ratio, fit=fit)


def design_summary(design) -> dict[str, object]:
    """The design as plain numbers in SI units (the ``--json`` object).

    Parameters
    ----------
    design : labkit.design.Design

    Returns
    -------
    dict
    """
    plant, inner, outer = design.plant, design.inner, design.outer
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
    if design.fit is not None:
        out["fit"] = design.fit.method
        out["A_stderr"] = design.fit.A_stderr
        out["B_stderr"] = design.fit.B_stderr
    return {k: _plain(v) for k, v in out.items()}


def _plain(value):
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if value is None or isinstance(value, str):
        return value
    return float(value)


def _signed(x: float, digits: int = 5) -> str:
    return f"{'-' if x < 0 else '+'} {abs(x):.{digits}f}"


def _print_design(s: dict[str, object]) -> None:
    fit = f" ({s['fit']} fit)" if "fit" in s else ""
    print(f"Plant{fit}: A = {s['A']:.5g} counts/s/V, B = {s['B']:.5g} s, Kv = {s['Kv']:.5g} rad/s/V")
    print(f"  Gp(s) = {s['Kv']:.5g} / (s (1 + {s['B']:.5g} s))")
    print(f"  Gv(z) = {s['gv']:.5f} (z {_signed(s['z1'])}) / (z (z {_signed(-s['a'])}))    T = {s['T']:g} s")
    print(f"Inner loop (Ragazzini, tau = {s['tau']:g} s): zp = {s['zp']:.5f}, b0 = {s['b0']:.5f}")
    print(f"  F(z)  = {s['b0']:.5f} (z {_signed(s['z1'])}) / (z (z {_signed(-s['zp'])}))")
    c0, c1 = s["gc_num"]
    _, m1, m2 = s["gc_den"]
    print(f"  Gc(z) = ({c0:.5f} z^2 {_signed(c1)} z) / (z^2 {_signed(m1)} z {_signed(m2)})")
    print("Difference equation to type into the rig:")
    print(f"  m(k) = {s['a1']:.5f} m(k-1) {_signed(s['a2'])} m(k-2) {_signed(c0)} e(k) {_signed(c1)} e(k-1)")
    print(f"Outer loop (gear {s['gear_ratio']:g}, rig gain 2K): G(z) = {s['k_outer']:.5g} K (z {_signed(s['z1'])})"
          f" / ((z - 1)(z {_signed(-s['zp'])}))")
    print(f"  breakaway at z = {s['z_break']:.5f}: K = {s['K']:.2f} (enter 2K = {s['two_K']:.2f}),"
          f" closed-loop time constant {1000 * s['closed_loop_tau']:.1f} ms")


def _emit(args: argparse.Namespace, summary: dict[str, object], text) -> None:
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        text(summary)


def _cmd_design(args: argparse.Namespace) -> None:
    summary = design_summary(_design(_design_inputs(args, args.step_file)))
    _emit(args, summary, _print_design)


def _cmd_verify(args: argparse.Namespace) -> None:
    from labkit.io import read_run
    from labkit.law import verify_run

    run = read_run(args.run_file)
    design = _design(_design_inputs(args, args.step_file))
    v = verify_run(run, design.controller())
    summary = {
        "T": float(v.T_s),
        "match_within_1_pwm": float(v.match_within_1_pwm),
        "max_abs_pwm_error": float(v.max_abs_pwm_error),
        "n_samples": int(v.n_samples),
        "K": float(design.outer.K_break),
    }

    def text(s):
        print(f"{args.run_file}: the design reproduces {100 * s['match_within_1_pwm']:.1f} % of the logged PWM"
              f" within ±1 unit (largest difference {s['max_abs_pwm_error']:g} units, {s['n_samples']} samples)")

    _emit(args, summary, text)


def _cmd_identify(args: argparse.Namespace) -> None:
    from labkit.identify import identify_run
    from labkit.io import read_run

    ident = identify_run(read_run(args.run_file))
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
        "stderr": {k: float(v) for k, v in ident.stderr.items()},
    }
    summary = {k: (v if isinstance(v, dict) else float(v)) for k, v in summary.items()}

    def text(s):
        print(f"{args.run_file}: T = {s['T']:g} s, from {int(s['n_used'])} unsaturated samples")
        print(f"  m(k) = {s['a1']:.5f} m(k-1) {_signed(s['a2'])} m(k-2) {_signed(s['c0'])} e(k)"
              f" {_signed(s['c1'])} e(k-1)")
        print(f"  2K = {s['two_K']:.2f} (K = {s['K']:.2f});"
              f" reproduces {100 * s['match_within_1_pwm']:.1f} % of the logged PWM within ±1 unit")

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

    params = rig.load_params(args.params) if args.params else None
    if args.rig_command == "make-data":
        for path in rig.make_data(args.out, params=params):
            print(f"wrote {path}")
        return
    from labkit.io import read_run

    result = rig.replay(read_run(args.run_file), args.arm, controller=controller, params=params)
    summary = {"rms_counts": float(result.rms_counts), "pwm_match_within_2": float(result.pwm_match_within_2)}

    def text(s):
        print(f"{args.run_file} on the virtual rig ({args.arm:g} mm arm): output RMS {s['rms_counts']:.2f} counts,"
              f" PWM within ±2 units on {100 * s['pwm_match_within_2']:.1f} % of samples")

    _emit(args, summary, text)


def _cmd_calibrate(args: argparse.Namespace) -> None:
    from labkit.io import atomic_write
    from labkit.rig.calibrate import DE_ITERATIONS, calibrate, params_file_text

    runs = tuple(r.strip().upper() for r in args.runs.split(",") if r.strip())
    if not runs or not set(runs) <= {"A", "B"}:
        raise LabkitError(f"--runs expects A or A,B, got {args.runs!r}")
    evolve = DE_ITERATIONS if args.evolve is None else args.evolve
    if evolve < 0:
        raise LabkitError(f"--evolve expects a whole number >= 0, got {evolve}")
    data = args.data or os.environ.get("LABKIT_REAL_DATA")
    if not data:
        raise LabkitError("--data: give the folder of the course's measured files (or set LABKIT_REAL_DATA)")
    params, summary = calibrate(data, quick=args.quick, runs=runs, de_iterations=evolve, verbose=False)
    text = params_file_text(params, summary, runs)
    if args.out is None:
        sys.stdout.write(text)
        return
    atomic_write(args.out, text.encode("utf-8"))
    for k, v in summary.items():
        print(f"{k} = {v:.4g}")
    print(f"wrote {args.out}")


_COMMANDS = {"design": _cmd_design, "verify-run": _cmd_verify, "identify": _cmd_identify, "rig": _cmd_rig}


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"labkit: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 on success, 2 for a user's mistake.
    """
    try:
        args = build_parser().parse_args(argv)
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            warnings.showwarning = _one_line_warning
            _COMMANDS[args.command](args)
    except LabkitError as exc:
        print(f"labkit: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as exc:  # e.g. an unwritable --out folder: the OS names the file
        print(f"labkit: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
