"""Sphinx configuration of the documentation site (rosdoc2 builds doc/ the same way)."""

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, '_ext'))
sys.path.insert(0, os.path.dirname(HERE))  # the package, for the API pages

project = 'mobile_robot_kinematics'
author = 'the mobile_robot_kinematics authors'
copyright = '2026, ' + author  # noqa: A001 (the name Sphinx reads)
extensions = ['myst_parser', 'sphinx.ext.autodoc', 'results']
source_suffix = {'.md': 'markdown'}
exclude_patterns = ['_build']
myst_heading_anchors = 3
myst_enable_extensions = ['colon_fence']
suppress_warnings = ['myst.header']
html_theme = 'alabaster'
html_title = project
autodoc_member_order = 'bysource'
autodoc_mock_imports = []
