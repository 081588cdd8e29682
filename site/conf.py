"""Sphinx configuration of the course's offline site (``make site``; see site/build.py).

The notebooks are rendered as committed, never executed: their stored pictures, markdown outputs
(the verdict tables, rendered as MyST so they become tables) and widget state. Every script a page
needs is a local copy under ``_static/``, installed from the npm registry by ``package.json``
(RequireJS, the widget embed manager, ipympl's widget, MathJax 3): no page loads anything from
outside the site. tests/test_site.py checks that in Chromium and by a scan of every page.
"""

project = "rlbook"
author = "the rlbook authors"
copyright = "the rlbook authors"
html_title = "rlbook: tabular reinforcement learning"

extensions = ["myst_nb"]
root_doc = "index"
exclude_patterns = ["**.ipynb_checkpoints", "_*"]

# -- the notebooks: rendered from their stored outputs ---------------------------------------------
nb_execution_mode = "off"
nb_render_markdown_format = "myst"  # markdown outputs (the verdict tables) as tables, not raw text
myst_enable_extensions = ["dollarmath", "amsmath", "deflist"]
myst_heading_anchors = 3
# A widget output renders as its view only (myst-nb's priority); site/build.py puts the PNG stored
# beside it before the view, and the embed manager replaces that picture by the widget it draws.
nb_merge_streams = True
suppress_warnings = ["mystnb.unknown_mime_type", "myst.header"]

# -- local copies of the browser scripts (site/build.py copies them into _static/) -----------------
# RequireJS; then site/widgets-setup.js, which tells RequireJS where the copy of ipympl's widget
# (jupyter-matplotlib) is and forwards the embed manager's MathJax 2 call to MathJax 3; then the
# embed manager. Its CDN fallback is pointed at a folder of the site that does not exist, so a
# module missing from the copies fails locally instead of being fetched from a CDN.
nb_ipywidgets_js = {
    "widgets/require.js": {},
    "widgets/widgets-setup.js": {},
    "widgets/embed-amd.js": {"data-jupyter-widgets-cdn": "_static/widgets/no-cdn/"},
}
mathjax_path = "mathjax/tex-chtml.js"  # relative to _static/

# -- the theme, with nothing loaded from outside ---------------------------------------------------
html_theme = "sphinx_book_theme"
html_context = {"default_mode": "light"}  # a fixed mode: the theme's script then logs no error
html_static_path = ["_static"]
html_css_files = ["rlbook-site.css"]
html_last_updated_fmt = None
html_show_sourcelink = False
html_copy_source = False
html_theme_options = {
    "home_page_in_toc": True,
    "show_toc_level": 2,
    "use_download_button": False,
    "use_fullscreen_button": False,
    "use_repository_button": False,
    "use_source_button": False,
    "use_issues_button": False,
    "use_edit_page_button": False,
    "launch_buttons": {},
    # pydata-sphinx-theme: no analytics, no remote version switcher, no remote icon links
    "analytics": {},
    "icon_links": [],
    "announcement": (
        "The panels on these pages are static pictures of the stored notebooks: moving a slider "
        "needs JupyterLab: <code>make lab</code>, Binder or the student bundle (see the start page)."
    ),
}
