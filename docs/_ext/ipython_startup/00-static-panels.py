# Startup of the kernels that execute the notebooks for the book (docs/conf.py points IPYTHONDIR
# at a copy of this folder): a panel is an ipywidgets box whose figure is an Image widget, and a
# static page cannot run widgets. Here a box also offers its current figure as image/png — the
# figure at the defaults, which every notebook draws by calling its update function once — and
# the book prefers that PNG to the widget view. JupyterLab and nbmake never load this file.
try:
    import ipywidgets as _fl_widgets

    def _fl_panel_png(box):
        for child in reversed(box.children):
            if isinstance(child, _fl_widgets.Image) and child.value:
                return bytes(child.value)
            if isinstance(child, _fl_widgets.Box):
                inner = _fl_panel_png(child)
                if inner:
                    return inner
        return None

    get_ipython().display_formatter.formatters["image/png"].for_type(  # noqa: F821
        _fl_widgets.Box, _fl_panel_png)
except Exception:  # noqa: BLE001 - the book then shows no panel figure, nothing worse
    pass
