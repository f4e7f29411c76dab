"""The ``compressor-control`` command's entry point, outside the package: Ctrl-C while the
package imports (numba, python-control, scipy: about a second) exits with status 130 and one
line, as it does later, instead of a KeyboardInterrupt traceback."""

import sys


def _interrupted(error: BaseException) -> bool:
    """Whether ``error`` is Ctrl-C, or an error it caused: a C extension whose initialisation
    the signal interrupts reports ``ImportError: initialization failed`` from it."""
    while error is not None:
        if isinstance(error, KeyboardInterrupt):
            return True
        error = error.__cause__ or error.__context__
    return False


def main() -> int:
    """Import the command line and run it; Ctrl-C during the import exits 130."""
    try:
        from compressor_control.cli import main as command_line
    except (KeyboardInterrupt, ImportError) as error:
        if not _interrupted(error):
            raise
        print("compressor-control: interrupted; no results written", file=sys.stderr)
        return 130
    return command_line()
