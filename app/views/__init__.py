"""The dashboard's views, one package each (the equinor/webviz-subsurface layout): ``ids`` (the component
ids, the only place they are spelled), ``layout`` (components) and ``callbacks`` (``register(app, engine)``
on the app passed in), plus the view's pure helpers. ``page`` puts them together.
"""
