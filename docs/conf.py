"""Sphinx configuration for compressor_control (built in CI with -W: warnings are errors)."""

import matplotlib

matplotlib.use("Agg")

project = "compressor_control"
author = "compressor_control developers"
copyright = "2026, compressor_control developers"  # noqa: A001

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "numpydoc",
    "matplotlib.sphinxext.plot_directive",
]

numpydoc_show_class_members = False
numpydoc_validation_checks = set()
autodoc_member_order = "bysource"
plot_include_source = False
plot_html_show_source_link = False
plot_html_show_formats = False
plot_formats = [("png", 110)]
html_theme = "alabaster"
exclude_patterns = ["_build"]
intersphinx_mapping = {}
