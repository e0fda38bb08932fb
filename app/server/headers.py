"""Security headers on every response: no MIME sniffing, no framing, no referrer to other sites, and
a Content-Security-Policy that the app's own scripts satisfy and nothing else does.

Scripts: the page's own origin, plus the SHA-256 of each inline script Dash writes into the page (its
renderer start-up and the clientside callbacks: ``app.csp_hashes()``); no 'unsafe-inline', no
'unsafe-eval' (the figures use SVG traces, which Plotly draws without eval). Styles: 'unsafe-inline',
because Plotly and Dash's components set style attributes and inject <style> elements at run time.
"""

from __future__ import annotations

import functools

import dash

STATIC_HEADERS = {
    "X-Content-Type-Options": "nosniff",
    "X-Frame-Options": "DENY",  # for browsers that predate CSP's frame-ancestors
    "Referrer-Policy": "same-origin",
}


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
