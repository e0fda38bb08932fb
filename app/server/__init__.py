"""Serving the dashboard safely: who may reach it (auth), what every response says (headers), how much
one request or one user may take (limits), where its files live and how they are read back (cache
folder, signed pickles), background jobs nobody watches any more, and the WSGI server itself (serve).

``protect(app, ...)`` puts the request-level rules on a Dash app's Flask server; ``serve`` runs it
under waitress. Each module has one job; docs/dashboard.md ("Serving and security") says why.
"""

from __future__ import annotations

from .auth import Credentials, require_basic_auth
from .headers import add_security_headers, hide_python_version
from .limits import ServerLimits, refuse_large_bodies


def protect(app, credentials: Credentials | None, limits: ServerLimits) -> None:
    """Basic authentication (when credentials are given), the body-size limit and the security headers
    on every route of ``app`` (page, assets, layout, callbacks, uploads, favicon), and no Python version
    in its page config."""
    if credentials is not None:
        require_basic_auth(app.server, credentials)
    refuse_large_bodies(app.server, limits.max_body_bytes)
    add_security_headers(app)
    hide_python_version(app)


__all__ = ["Credentials", "ServerLimits", "protect"]
