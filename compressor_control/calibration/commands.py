"""The ``calibrate`` and ``sweep`` commands of ``compressor-control`` (results as one set).

``compressor-control calibrate RIG.toml RECORD.csv --fit NAMES --speed N --throttle-opening Y
--out DIR`` writes ``REPORT.md``, ``calibration.png`` and the fitted rig ``fitted.toml``;
``compressor-control sweep RIG.toml SWEEP.toml --out DIR`` writes ``sweep.csv``. A sweep file
holds ``speed``, ``throttle_opening``, optionally ``t_final`` and ``t_start``, and either a
``[grid]`` of dotted names to lists of values or ``[[cases]]`` tables.
"""

import csv
import sys
from concurrent.futures import ThreadPoolExecutor

from .. import _atomic
from ..errors import ConfigError, ParameterError
from .calibrate import calibrate
from .parameters import get_parameter
from .records import read_record
from .sweep import FEATURES, grid, sweep

__all__ = ["calibrate_command", "fit_bounds", "sweep_command"]


def fit_bounds(system, spec: str, throttle_opening: float, width: float = 0.3) -> dict:
    """Bounds from ``--fit``: comma-separated dotted names, each ``name`` (its start ± ``width``
    of it) or ``name=low:high``.

    Parameters
    ----------
    system : CompressionSystem
        The rig (the starts).
    spec : str
        The option's value.
    throttle_opening : float
        The run's opening (the start of ``throttle_opening``).
    width : float, default 0.3
        The relative half-width of bounds not given.

    Examples
    --------
    >>> from compressor_control.rigs import van_helvoirt_2007
    >>> fit_bounds(van_helvoirt_2007(), "duct_length,throttle_opening=0.2:0.3", 0.25)
    {'duct_length': (7.42, 13.78), 'throttle_opening': (0.2, 0.3)}
    """
    bounds = {}
    for item in filter(None, (part.strip() for part in spec.split(","))):
        name, _, given = item.partition("=")
        if given:
            try:
                low, high = (float(v) for v in given.split(":"))
            except ValueError:
                raise ParameterError("--fit", f"{item!r}: bounds are written low:high") from None
        else:
            start = get_parameter(system, name, throttle_opening)
            low, high = sorted((start * (1 - width), start * (1 + width)))
        bounds[name] = (round(low, 12), round(high, 12))
    if not bounds:
        raise ParameterError("--fit", "name at least one parameter")
    return bounds


def calibrate_command(args) -> int:
    """``compressor-control calibrate`` (see the module); returns the exit status.

    Parameters
    ----------
    args : argparse.Namespace
        The command line's arguments.
    """
    import matplotlib
    import matplotlib.pyplot as plt

    from ..config import load_config, save_rig
    from ..config.load import RunSettings

    matplotlib.use("Agg")
    system, run = load_config(args.config)
    record = read_record(args.record)
    speed = args.speed if args.speed is not None else _constant(run.speed, "--speed")
    opening = (args.throttle_opening if args.throttle_opening is not None
               else _constant(run.throttle_opening, "--throttle-opening"))
    bounds = fit_bounds(system, args.fit, opening)
    print(f"calibrating {', '.join(bounds)} to {args.record.name} ...", flush=True)
    with ThreadPoolExecutor(2) as executor:
        fit = calibrate(system, record, speed=speed, throttle_opening=opening,
                        parameters=bounds, outputs=tuple(args.outputs.split(",")),
                        t_start=args.t_start, executor=executor,
                        progress=sys.stderr.isatty())
    with _atomic.file_set(args.out) as staging:
        (staging / "REPORT.md").write_text(fit.report(), encoding="utf-8")
        fig = fit.plot()
        fig.savefig(staging / "calibration.png", dpi=110)
        plt.close(fig)
        save_rig(staging / "fitted.toml", fit.system,
                 RunSettings(run.t_final, speed, fit.throttle_opening, dict(run.options)))
    print(f"{'converged' if fit.converged else 'DID NOT CONVERGE'}: "
          + ", ".join(f"{n} = {v:.6g} ± {fit.stderr[n]:.2g}" for n, v in fit.values.items()))
    print(f"wrote {args.out / 'REPORT.md'}, calibration.png and fitted.toml")
    return 0 if fit.converged else 1


def _sweep_file(text, tomllib):
    """The sweep file's table, its keys checked."""
    try:
        spec = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError("sweep", f"not TOML: {exc}") from None
    known = {"speed", "throttle_opening", "t_final", "t_start", "grid", "cases"}
    for key in spec:
        if key not in known:
            raise ConfigError(key, f"unknown key; expected one of {sorted(known)}")
    for key in ("speed", "throttle_opening", "t_final", "t_start"):
        value = spec.get(key)
        if (key in ("speed", "throttle_opening") or value is not None) and (
                not isinstance(value, int | float) or isinstance(value, bool)):
            raise ConfigError(key, f"{'missing or ' if value is None else ''}not a number"
                              + ("" if value is None else f": {value!r}"))
    if ("grid" in spec) == ("cases" in spec):
        raise ConfigError("grid", "give exactly one of [grid] and [[cases]]")
    return spec


def _constant(value, option):
    if isinstance(value, int | float):
        return float(value)
    raise ParameterError(option, "the rig file's run varies it: give a constant")


def sweep_command(args) -> int:
    """``compressor-control sweep`` (see the module); returns the exit status.

    Parameters
    ----------
    args : argparse.Namespace
        The command line's arguments.
    """
    from ..config import load_config
    from ..config.load import tomllib

    system, _ = load_config(args.config)
    try:
        spec = _sweep_file(args.sweep.read_text(encoding="utf-8"), tomllib)
    except ConfigError as exc:
        exc.source = args.sweep  # the CLI names the sweep file, not the rig file
        raise
    cases = grid(spec["grid"]) if "grid" in spec else spec["cases"]
    result = sweep(system, cases, speed=float(spec["speed"]),
                   throttle_opening=float(spec["throttle_opening"]),
                   t_final=float(spec.get("t_final", 128.0)),
                   t_start=float(spec.get("t_start", 20.0)), progress=sys.stderr.isatty())
    names = list(dict.fromkeys(name for case in result.cases for name in case))
    with _atomic.file_set(args.out) as staging, open(staging / "sweep.csv", "w", newline="",
                                                     encoding="utf-8") as handle:
        writer = csv.writer(handle)
        writer.writerow([f"{n} [{result.units[n]}]" for n in (*names, *FEATURES)]
                        + ["error"])
        for case, row in zip(result.cases, result.rows, strict=True):
            writer.writerow([case.get(n, "") for n in names]
                            + ["" if row[f] is None else repr(row[f]) for f in FEATURES]
                            + [row["error"] or ""])
    print(f"{len(result.rows)} cases in {result.seconds:.1f} s ({len(result.failed)} failed: "
          f"see the error column); wrote {args.out / 'sweep.csv'}")
    return 0
