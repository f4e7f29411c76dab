"""Sphinx configuration for compressor_control (built in CI with -W: warnings are errors)."""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
sys.path.insert(0, str(Path(__file__).parent))  # for _gallery

# The rig-file page is generated from the schema, so the two cannot drift.
from compressor_control.config.schema import reference

(Path(__file__).parent / "rigfile.rst").write_text(reference(), encoding="utf-8")

project = "compressor_control"
author = "compressor_control developers"
copyright = "2026, compressor_control developers"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "numpydoc",
    "matplotlib.sphinxext.plot_directive",
    "sphinx_gallery.gen_gallery",
]


sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"\.py$",  # run every example, not only plot_*.py
    "reset_argv": "_gallery.example_argv",
    "download_all_examples": False,
    "remove_config_comments": True,
}

numpydoc_show_class_members = False
numpydoc_validation_checks = set()
autodoc_member_order = "bysource"
plot_include_source = False
plot_html_show_source_link = False
plot_html_show_formats = False
plot_formats = [("png", 110)]
html_theme = "alabaster"
exclude_patterns = ["_build", "auto_examples/*.ipynb", "auto_examples/*.py"]
intersphinx_mapping = {}
