"""The ``compressor-control`` console command.

``compressor-control paper --out DIR`` runs the paper's surge study;
``compressor-control simulate CONFIG.toml --out DIR`` simulates a user's rig
and writes its CSV and NPZ results as one set (both or neither). Exit status 0 on success,
1 with a one-line reason on failure, 2 for usage errors (argparse's) and invalid rig files (a
line naming the key as written and the value given), 130 on Ctrl-C (within a second; no
results written).
"""

import argparse
import sys
import time
from pathlib import Path

from . import __version__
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
    return parser


def main(argv=None) -> int:
    """Run the command line; returns the exit status."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "paper":
            return _paper(args)
        if args.command == "check":
            return _check(args)
        return _simulate(args)
    except ConfigError as exc:  # a bad rig file: a usage error
        print(f"compressor-control: error: {args.config}: {exc}", file=sys.stderr)
        return 2
    except (ParameterError, ConvergenceError, OSError) as exc:
        print(f"compressor-control: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("compressor-control: interrupted; no results written", file=sys.stderr)
        return 130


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


def _check(args):
    from .config import load_config
    from .config.check import check_report

    system, run = load_config(args.config)
    print(f"{args.config}: valid")
    for line in check_report(system, run):
        print(f"  {line}")
    return 0


def _simulate(args):
    from .analysis.features import surge_frequency
    from .calibration import write_record
    from .config import load_config

    system, run = load_config(args.config)
    print(f"simulating {args.config.name}: {run.t_final:g} s", flush=True)
    res = system.simulate(run.t_final, run.speed, run.throttle_opening, progress=args.progress,
                          **run.options)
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
