"""The ``compressor-control`` command's entry point, outside the package: Ctrl-C while the
package imports (numba, python-control, scipy: about a second) exits with status 130 and one
line, as it does later, instead of a KeyboardInterrupt traceback."""

import sys


def main() -> int:
    """Import the command line and run it; Ctrl-C during the import exits 130."""
    try:
        from compressor_control.cli import main as command_line
    except KeyboardInterrupt:
        print("compressor-control: interrupted; no results written", file=sys.stderr)
        return 130
    return command_line()
