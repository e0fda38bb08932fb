"""Security headers on every response: no MIME sniffing, no framing, no referrer to other sites, and
a Content-Security-Policy that the app's own scripts satisfy and nothing else does.

Scripts: the page's own origin, plus the SHA-256 of each inline script Dash writes into the page (its
renderer start-up and the clientside callbacks: ``app.csp_hashes()``); no 'unsafe-inline', no
'unsafe-eval' (the figures use SVG traces, which Plotly draws without eval). Styles: 'unsafe-inline',
because Plotly and Dash's components set style attributes and inject <style> elements at run time.

Waitress answers some requests itself, before the app sees them (a body over its limit: 413; a malformed
request: 400): those answers carry the same static headers and a policy that allows nothing
(:data:`ERROR_POLICY`; see serve.py). The page's ``_dash-config`` leaves out the Python version.
"""

from __future__ import annotations

import functools

import dash

STATIC_HEADERS = {
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",  # for browsers that predate CSP's frame-ancestors
    "Referrer-Policy": "same-origin",
}


#: The policy of the server's own plain-text error answers: nothing to run, nothing to frame.
ERROR_POLICY = "default-src 'none'; frame-ancestors 'none'"


def error_headers() -> list[tuple[str, str]]:
    """The headers of an answer the WSGI server writes without the app."""
    return [*STATIC_HEADERS.items(), ("Content-Security-Policy", ERROR_POLICY)]


def content_security_policy(script_hashes: list[str]) -> str:
    directives = {
        "default-src": ["'self'"],
        "script-src": ["'self'", *script_hashes],
        "style-src": ["'self'", "'unsafe-inline'"],
        "img-src": ["'self'", "data:", "blob:"],
        "font-src": ["'self'", "data:"],
        "connect-src": ["'self'"],
        "object-src": ["'none'"],
        "base-uri": ["'self'"],
        "form-action": ["'self'"],
        "frame-ancestors": ["'none'"],
    }
    return "; ".join(f"{name} {' '.join(values)}" for name, values in directives.items())


def add_security_headers(app: dash.Dash) -> None:
    """The headers above on every response of ``app``'s server (errors and 401s included)."""

    # Computed at the first response, when every clientside callback has been registered.
    @functools.cache
    def policy() -> str:
        return content_security_policy(list(app.csp_hashes()))

    @app.server.after_request
    def secure(response):
        for name, value in STATIC_HEADERS.items():
            response.headers.setdefault(name, value)
        response.headers.setdefault("Content-Security-Policy", policy())
        return response


def hide_python_version(app: dash.Dash) -> None:
    """Leave ``python_version`` out of the ``_dash-config`` every page carries (Dash writes sys.version
    there for its dev tools, which are off). Dash builds that config in its ``_config`` method; wrapping
    it on this one app is the only seam it offers."""
    config = app._config

    @functools.wraps(config)
    def without_python_version() -> dict:
        out = config()
        out.pop("python_version", None)
        return out

    app._config = without_python_version
