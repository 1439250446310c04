"""Load the page assets (MathJax among them) on every page, not only on pages
where Sphinx itself found math: glued equations then always typeset."""


def setup(app):
    app.set_html_assets_policy("always")
    return {"parallel_read_safe": True, "parallel_write_safe": True}
