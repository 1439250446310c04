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

``python -m labkit.rig ...`` is the same as ``labkit rig ...``.

The plant comes from one place: a step test to fit (STEPFILE, or ``--step-file``
for verify-run), or ``--A`` and ``--B``, or else the ``--config`` lab file (its
step test or its A and B). Options given on the command line override the lab
file's values.

A user's mistake (a bad file, a missing or impossible option, no command) prints
one line on stderr and exits with status 2. Output cut short by a closed pipe
(``labkit identify RUN --json | head -c 10``) ends quietly with status 141, as
for other programs stopped by SIGPIPE.
"""

from __future__ import annotations

import argparse
import json
import math
import numbers
import os
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

from labkit import __version__
from labkit.errors import LabkitError, positive

EXIT_USAGE = 2
#: Exit status when stdout is closed early (128 + SIGPIPE, what a shell shows for a killed writer).
EXIT_BROKEN_PIPE = 141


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
    p.add_argument("--A", type=_positive("--A"), metavar="A", help="plant gain, counts/s per volt (instead of a step test)")
    p.add_argument("--B", type=_positive("--B"), metavar="B", help="plant time constant, s (instead of a step test)")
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
    p.add_argument("--runs", default="A",
                   help="closed-loop runs to fit (with --params: that were fitted): A (default; B_MORRIS.M held out)"
                        " or A,B")
    p.add_argument("--params", metavar="FILE", default=None,
                   help="fit nothing: keep this file's parameters and measure their figures again")
    p.add_argument("--evolve", type=int, default=None, metavar="N", help="generations of the second stage (0: none)")
    p.add_argument("--quick", action="store_true", help="fewer iterations (a smoke test)")
    return parser


@dataclass(frozen=True)
class _DesignInputs:
    """What the design chain needs: the plant (a step test to fit, or A and B) and the assigned values."""

    step_file: Path | None
    A: float | None
    B: float | None
    T: float
    tau: float
    gear_ratio: float
    fit: str


def _design_inputs(args: argparse.Namespace, step_file: str | None, step_option: str) -> _DesignInputs:
    """Merge explicit options over a --config file; refuse a plant given twice; name what is missing."""
    from labkit.config import load_lab

    if (args.A is None) != (args.B is None):
        raise LabkitError("--A and --B go together: give both, or neither to fit a step test")
    if args.A is not None and step_file is not None:
        raise LabkitError(f"{step_option} and --A/--B both give the plant: give a step test to fit, or --A and --B")
    if args.A is not None and args.fit is not None:
        raise LabkitError("--fit with --A and --B: nothing is fitted when A and B are given; drop --fit")
    values: dict[str, object] = {"T": None, "tau": None, "gear_ratio": None, "fit": "graphical"}
    plant: tuple[Path | None, float | None, float | None] = (None, None, None)  # step test, A, B
    if args.config:
        lab = load_lab(args.config).design
        values.update(T=lab.sample_time_s, tau=lab.tau_s, gear_ratio=lab.gear_ratio, fit=lab.fit)
        if lab.A_counts_per_s_per_V is not None:
            plant = (None, lab.A_counts_per_s_per_V, lab.B_s)
        else:
            plant = (lab.step_file, None, None)
    explicit = {"T": args.sample_time, "tau": args.tau, "gear_ratio": args.gear_ratio, "fit": args.fit}
    values.update({k: v for k, v in explicit.items() if v is not None})
    if args.A is not None:
        plant = (None, args.A, args.B)
    elif step_file is not None:
        plant = (Path(step_file), None, None)
    elif args.fit is not None and plant[1] is not None:
        raise LabkitError(
            f"--fit: the lab file {args.config} gives the plant as A and B, so there is no step test to fit;"
            f" give {step_option} too"
        )
    for key, option in (("T", "--sample-time"), ("tau", "--tau"), ("gear_ratio", "--gear-ratio")):
        if values[key] is None:
            raise LabkitError(f"missing {option} (give it, or --config FILE)")
    if plant == (None, None, None):
        raise LabkitError(f"no plant: give {step_option}, --A and --B, or --config FILE")
    return _DesignInputs(
        step_file=plant[0],
        A=plant[1],
        B=plant[2],
        T=values["T"],
        tau=values["tau"],
        gear_ratio=values["gear_ratio"],
        fit=values["fit"],
    )


def _design(inputs: _DesignInputs):
    from labkit.design import design_chain

    fit = None
    A, B = inputs.A, inputs.B
    if A is None:
        from labkit.fit import fit_step
        from labkit.io import read_step_test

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
    """A JSON value: whole numbers kept, floats without a negative zero, null for NaN and infinities."""
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if value is None or isinstance(value, (str, bool)):
        return value
    if isinstance(value, numbers.Integral):
        return int(value)
    x = float(value)
    return x + 0.0 if math.isfinite(x) else None


def _sig(x: float, digits: int = 5) -> str:
    """``x`` to ``digits`` significant figures; zero without a sign."""
    return "0" if x == 0 else f"{x:.{digits}g}"


def _signed(x: float) -> str:
    return f"{'-' if x < 0 else '+'} {_sig(abs(x))}"


def _typed(gain: float) -> str:
    """A gain as a student types it: 2 decimals, or 3 significant figures below 1 (never a bare 0.00)."""
    return f"{gain:.2f}" if abs(gain) >= 1.0 else _sig(gain, 3)


def _print_design(s: dict[str, object]) -> None:
    fit = f" ({s['fit']} fit)" if "fit" in s else " (A and B given)"
    print(f"Plant{fit}: A = {_sig(s['A'])} counts/s/V, B = {_sig(s['B'])} s, Kv = {_sig(s['Kv'])} rad/s/V")
    print(f"  Gp(s) = {_sig(s['Kv'])} / (s (1 + {_sig(s['B'])} s))")
    print(f"  Gv(z) = {_sig(s['gv'])} (z {_signed(s['z1'])}) / (z (z {_signed(-s['a'])}))    T = {_sig(s['T'])} s")
    print(f"Inner loop (Ragazzini, tau = {_sig(s['tau'])} s): zp = {_sig(s['zp'])}, b0 = {_sig(s['b0'])}")
    print(f"  F(z)  = {_sig(s['b0'])} (z {_signed(s['z1'])}) / (z (z {_signed(-s['zp'])}))")
    c0, c1 = s["gc_num"]
    _, m1, m2 = s["gc_den"]
    print(f"  Gc(z) = ({_sig(c0)} z^2 {_signed(c1)} z) / (z^2 {_signed(m1)} z {_signed(m2)})")
    print("Difference equation to type into the rig:")
    print(f"  m(k) = {_sig(s['a1'])} m(k-1) {_signed(s['a2'])} m(k-2) {_signed(c0)} e(k) {_signed(c1)} e(k-1)")
    print(f"Outer loop (gear {_sig(s['gear_ratio'])}, rig gain 2K): G(z) = {_sig(s['k_outer'])} K"
          f" (z {_signed(s['z1'])}) / ((z - 1)(z {_signed(-s['zp'])}))")
    tau_cl = s["closed_loop_tau"]  # None: a closed-loop pole on the unit circle
    settles = f"{_sig(1000 * tau_cl, 3)} ms" if tau_cl is not None else "unbounded (a pole on the unit circle)"
    print(f"  breakaway at z = {_sig(s['z_break'])}: K = {_typed(s['K'])}, closed-loop time constant {settles}")
    print(f"Type K = {_typed(s['K'])} into the rig (its software multiplies the position error by"
          f" 2K = {_typed(s['two_K'])}).")


def _emit(args: argparse.Namespace, summary: dict[str, object], text) -> None:
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        text(summary)


def _cmd_design(args: argparse.Namespace) -> None:
    summary = design_summary(_design(_design_inputs(args, args.step_file, "STEPFILE")))
    _emit(args, summary, _print_design)


def _cmd_verify(args: argparse.Namespace) -> None:
    from labkit.io import read_run
    from labkit.law import verify_run
    from labkit.verdict import judge_run

    run = read_run(args.run_file)
    design = _design(_design_inputs(args, args.step_file, "--step-file"))
    controller = design.controller()
    v = verify_run(run, controller)
    verdict = judge_run(run, controller, sample_time_s=design.plant.T_s)
    summary = {
        "made_with_design": verdict.made_with_design,
        "reasons": list(verdict.reasons),
        "T": v.T_s,
        "design_T": verdict.design_T_s,
        "gain_error": verdict.gain_error,
        "two_K_error": verdict.two_K_error,
        "gain_error_stderr": verdict.gain_error_stderr,
        "two_K_error_stderr": verdict.two_K_error_stderr,
        "tolerance": verdict.tolerance,
        "n_unsaturated": verdict.n_unsaturated,
        "n_used": verdict.n_used,
        "match_within_1_pwm": v.match_within_1_pwm,
        "max_abs_pwm_error": v.max_abs_pwm_error,
        "n_samples": v.n_samples,
        "K": design.outer.K_break,
    }
    summary = {k: _plain(value) for k, value in summary.items()}

    def text(s):
        made = "was" if s["made_with_design"] else "was not"
        print(f"{args.run_file}: The run {made} made with this design.")
        for reason in s["reasons"]:
            print(f"  - {reason}")
        print(f"  (The design's law reproduces {_sig(100 * s['match_within_1_pwm'], 3)} % of the logged PWM within"
              f" ±1 unit, the largest difference being {_sig(s['max_abs_pwm_error'])} PWM; on its own that share"
              " cannot tell near controllers apart.)")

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
    }
    summary = {k: _plain(value) for k, value in summary.items()}
    summary["stderr"] = {k: _plain(value) for k, value in ident.stderr.items()}

    def text(s):
        print(f"{args.run_file}: T = {_sig(s['T'])} s, from {int(s['n_used'])} unsaturated samples")
        print(f"  m(k) = {_sig(s['a1'])} m(k-1) {_signed(s['a2'])} m(k-2) {_signed(s['c0'])} e(k)"
              f" {_signed(s['c1'])} e(k-1)")
        print(f"  2K = {_typed(s['two_K'])} (K = {_typed(s['K'])});"
              f" reproduces {_sig(100 * s['match_within_1_pwm'], 3)} % of the logged PWM within ±1 unit")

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


_COMMANDS = {"design": _cmd_design, "verify-run": _cmd_verify, "identify": _cmd_identify, "rig": _cmd_rig}


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"labkit: warning: {message}", file=sys.stderr)


def _quiet_stdout() -> None:
    """Point stdout at the null device, so that nothing more is written into a closed pipe."""
    try:
        fd = sys.stdout.fileno()
    except (OSError, ValueError):  # not a real file (e.g. captured in a test): nothing to redirect
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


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
    try:
        try:
            args = build_parser().parse_args(argv)
        except SystemExit as exc:  # --help, --version: argparse printed them (its errors raise LabkitError)
            return int(exc.code or 0)
        if args.command is None:
            raise LabkitError(f"no command; the commands are {', '.join(_COMMANDS)} (see labkit COMMAND --help)")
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
