"""drilldiag dashboard: ``create_app()`` builds the Dash app (review, tuning and schematic views).

Installed as ``drilldiag_app`` (the folder is app/ in the repository; the ``app`` extra holds its
dependencies: ``pip install 'drilldiag[app]'``)."""

from __future__ import annotations

from pathlib import Path

import dash

from drilldiag.reviews import ReviewStore

from .engine import Core, Engine
from .server import Credentials, ServerLimits, protect
from .server.cachedir import default_cache_dir, private_dir
from .server.jobs import WatchedDiskcacheManager
from .server.signed_disk import private_cache
from .views.page import build_layout, register_callbacks

REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SAMPLE_DIR = REPO_ROOT / "sample_data"
ASSETS_DIR = REPO_ROOT / "assets"


def create_app(
    sample_dir: str | Path | None = None,
    cache_dir: str | Path | None = None,
    *,
    core: Core | None = None,
    db_url: str | None = None,
    credentials: Credentials | None = None,
    limits: ServerLimits | None = None,
    library: str | Path | None = None,
) -> dash.Dash:
    """The dashboard over the bundled logs in ``sample_dir`` and the user's ``library`` folder (logs with
    their optional sidecars), caching results under ``cache_dir`` (default: the user's cache directory;
    owner-only either way) and recording every diagnosis in the review log at ``db_url`` (None: the
    user's default SQLite file).

    ``core`` replaces the drilldiag core (tests use a stand-in); by default the real one is used.
    ``credentials``: Basic authentication on every route; ``limits``: upload size and diagnoses at once.
    """
    limits = limits or ServerLimits()
    cache_dir = private_dir(Path(cache_dir) if cache_dir else default_cache_dir())
    engine = Engine(
        Path(sample_dir) if sample_dir else DEFAULT_SAMPLE_DIR,
        cache_dir,
        core=core,
        reviews=ReviewStore(db_url),
        limits=limits,
        library=library,
    )
    manager = WatchedDiskcacheManager(
        private_cache(cache_dir, "jobs"), limits.abandoned_after_s, cache_root=cache_dir, cache_name="jobs"
    )
    app = dash.Dash(
        __name__,
        title="drilldiag",
        assets_folder=str(ASSETS_DIR),
        suppress_callback_exceptions=False,
        background_callback_manager=manager,
    )
    app.layout = lambda: build_layout(engine)
    register_callbacks(app, engine, manager)
    protect(app, credentials, limits)
    app.engine = engine
    return app
