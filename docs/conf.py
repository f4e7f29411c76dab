"""Sphinx configuration for compressor_control (built in CI with -W: warnings are errors)."""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
sys.path.insert(0, str(Path(__file__).parent))  # for _gallery

# The rig-file page is generated from the schema, so the two cannot drift.
from compressor_control.config.schema import reference

(Path(__file__).parent / "rigfile.rst").write_text(reference(), encoding="utf-8")

from compressor_control import __version__  # noqa: E402

project = "compressor_control"
release = version = __version__
author = "compressor_control developers"
copyright = "2026, compressor_control developers"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # MathJax 3 copied into the site: equations render offline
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
numpydoc_validation_checks = {"GL08", "PR01", "PR02"}  # as tests/test_docs.py
# The kernel's NamedTuple records document their fields by comments (docs/architecture.rst).
numpydoc_validation_exclude = {r"\.simulation\.structures\."}
autodoc_member_order = "bysource"
plot_include_source = False
plot_html_show_source_link = False
plot_html_show_formats = False
plot_formats = [("png", 110)]
html_theme = "pydata_sphinx_theme"
html_title = "compressor_control"
html_static_path = ["_static"]
html_theme_options = {
    # Ready for a version switcher: docs/_static/switcher.json lists the published versions.
    "switcher": {"json_url": "_static/switcher.json",
                 "version_match": "dev" if "dev" in release else release},
    "check_switcher": False,  # the site must build and read without a network
    "navbar_end": ["version-switcher", "theme-switcher", "navbar-icon-links"],
    "navigation_with_keys": False,
    "header_links_before_dropdown": 5,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_sidebars = {"index": [], "getting_started": []}
exclude_patterns = ["_build", "auto_examples/*.ipynb", "auto_examples/*.py"]
intersphinx_mapping = {}
