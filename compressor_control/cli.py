"""The ``compressor-control`` console command.

``compressor-control paper --out DIR`` runs the paper's surge study;
``compressor-control simulate CONFIG.toml --out DIR`` simulates a user's rig
and writes its CSV and NPZ results as one set (both or neither);
``compressor-control calibrate`` and ``sweep`` fit a rig to a record and run many cases
(:mod:`compressor_control.calibration.commands`). Exit status 0 on success,
1 with a one-line reason on failure, 2 for usage errors (argparse's) and invalid rig files (a
line naming the key as written and the value given), 130 on Ctrl-C (a line saying which
complete result sets, if any, were written before it).
"""

import argparse
import contextlib
import sys
import time
from pathlib import Path

from . import __version__, _atomic
from .errors import ConfigError, ConvergenceError, ParameterError


def _parser():
    parser = argparse.ArgumentParser(
        prog="compressor-control",
        description="Centrifugal compressor surge with piping acoustics (van Helvoirt & de "
                    "Jager 2007) on python-control.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    paper = sub.add_parser("paper", help="reproduce the paper's surge study (figures and "
                                         "REPORT.md)")
    paper.add_argument("--out", type=Path, required=True, help="output folder")
    paper.add_argument("--record", type=float, default=128.0,
                       help="simulated seconds per run (default: 128, the paper's records)")
    simulate = sub.add_parser("simulate", help="simulate a rig described in a TOML file")
    simulate.add_argument("config", type=Path, help="rig file (see examples/*.toml)")
    simulate.add_argument("--out", type=Path, required=True, help="output folder")
    simulate.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                          help="progress bar (default: for long runs on a terminal)")
    check = sub.add_parser("check", help="check a rig file and print its derived quantities "
                                         "(no simulation)")
    check.add_argument("config", type=Path, help="rig file (see examples/*.toml)")
    fit = sub.add_parser("calibrate", help="fit a rig's parameters to a measured record "
                                           "(REPORT.md, calibration.png, fitted.toml)")
    fit.add_argument("config", type=Path, help="rig file (the starting values)")
    fit.add_argument("record", type=Path, help="record (CSV with units in the header, or NPZ)")
    fit.add_argument("--fit", required=True,
                     help="comma-separated dotted names, each NAME (start ± 30 %%) or "
                          "NAME=LOW:HIGH, e.g. duct_length,pipeline.length=14:17")
    fit.add_argument("--speed", type=float, help="rev/min (default: the rig file's run)")
    fit.add_argument("--throttle-opening", type=float,
                     help="the run's opening (default: the rig file's run)")
    fit.add_argument("--outputs", default="p_c", help="outputs compared (default: p_c)")
    fit.add_argument("--t-start", type=float, help="start of the record's window in s")
    fit.add_argument("--out", type=Path, required=True, help="output folder")
    sweep = sub.add_parser("sweep", help="simulate many cases of a rig (sweep.csv)")
    sweep.add_argument("config", type=Path, help="rig file")
    sweep.add_argument("sweep", type=Path, help="sweep file: speed, throttle_opening, "
                                                "[grid] or [[cases]]")
    sweep.add_argument("--out", type=Path, required=True, help="output folder")
    return parser


def main(argv=None) -> int:
    """Run the command line; returns the exit status."""
    args = _parser().parse_args(argv)
    with _atomic.recording() as written:
        try:
            return _command(args)
        except KeyboardInterrupt:
            if not written:
                print("compressor-control: interrupted; no results written", file=sys.stderr)
            else:
                folders = ", ".join(dict.fromkeys(str(f) for f in written))
                print(f"compressor-control: interrupted; the complete results in {folders} "
                      f"were written before it", file=sys.stderr)
            return 130


def _command(args) -> int:
    try:
        if args.command == "paper":
            return _paper(args)
        if args.command == "check":
            return _check(args)
        if args.command in ("calibrate", "sweep"):
            from .calibration import commands

            return getattr(commands, f"{args.command}_command")(args)
        return _simulate(args)
    except ConfigError as exc:  # a bad rig or sweep file: a usage error
        source = getattr(exc, "source", args.config)  # the sweep file sets its own
        where = exc.message if exc.name == str(source) else exc  # the file named once
        print(f"compressor-control: error: {source}: {where}", file=sys.stderr)
        return 2
    except (ParameterError, ConvergenceError, OSError) as exc:
        print(f"compressor-control: error: {exc}", file=sys.stderr)
        return 1


def _paper(args):
    import matplotlib

    matplotlib.use("Agg")  # the command writes PNG files; no window ever opens
    from .study import run_paper_study

    if args.record < 30.0:
        raise ParameterError("--record", f"must be at least 30 s, got {args.record:g}")
    start = time.perf_counter()
    run_paper_study(args.out, record=args.record, log=lambda msg: print(msg, flush=True))
    print(f"done in {time.perf_counter() - start:.1f} s")
    return 0


@contextlib.contextmanager
def _run_settings_errors():
    """A [run] value that simulate refuses is an error of the rig file, named as its key."""
    from .config.schema import SCHEMA

    try:
        yield
    except ParameterError as exc:
        keys = {key.name for section in SCHEMA if section.name == "run" for key in section.keys}
        if exc.name in keys:
            raise ConfigError(f"run.{exc.name}", exc.message) from None
        raise


def _check(args):
    from .config import load_config
    from .config.check import check_report

    system, run = load_config(args.config)
    with _run_settings_errors():  # everything simulate would refuse, without the run
        plan = system.simulate(run.t_final, run.speed, run.throttle_opening, dry_run=True,
                               **run.options)
    print(f"{args.config}: valid")
    for line in check_report(system, run):
        print(f"  {line}")
    print(f"  run: {plan.steps:,} steps of {plan.step:.4g} s, {plan.samples:,} output samples")
    return 0


def _simulate(args):
    from .analysis.features import surge_frequency
    from .calibration import write_record
    from .config import load_config

    system, run = load_config(args.config)
    print(f"simulating {args.config.name}: {run.t_final:g} s", flush=True)
    with _run_settings_errors():
        res = system.simulate(run.t_final, run.speed, run.throttle_opening,
                              progress=args.progress, **run.options)
    stem = args.config.stem
    write_record(res, args.out / stem)  # the CSV and the NPZ appear together
    print(f"wrote {args.out / (stem + '.csv')} and {args.out / (stem + '.npz')} "
          f"({res.time.size} samples at {run.options['output_rate']:g} Hz)")
    try:
        print(f"surge frequency {surge_frequency(res, t_start=0.25 * run.t_final):.3f} Hz")
    except ConvergenceError:
        print("no surge (fewer than two flow reversals)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
