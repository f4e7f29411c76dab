"""Sphinx-gallery hooks, importable by name so the configuration stays picklable."""

import tempfile

#: Where the examples write their own PNG copies during the gallery build.
EXAMPLE_OUT = tempfile.mkdtemp(prefix="compressor-control-gallery-")


def example_argv(gallery_conf, script_vars):
    """Command-line arguments of each example during the gallery build."""
    return ["--out", EXAMPLE_OUT]
