"""drilldiag dashboard: ``create_app()`` builds the Dash app (review, tuning and schematic views).

Installed as ``drilldiag_app`` (the folder is app/ in the repository; the ``app`` extra holds its
dependencies: ``pip install 'drilldiag[app]'``)."""

from __future__ import annotations

import tempfile
from pathlib import Path

import dash
import diskcache
from dash import DiskcacheManager

from .engine import Core, Engine
from .views.page import build_layout, register_callbacks

REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SAMPLE_DIR = REPO_ROOT / "sample_data"
ASSETS_DIR = REPO_ROOT / "assets"


def create_app(
    sample_dir: str | Path | None = None,
    cache_dir: str | Path | None = None,
    *,
    core: Core | None = None,
    library: str | Path | None = None,
) -> dash.Dash:
    """The dashboard over the bundled logs in ``sample_dir`` and the user's ``library`` folder (logs with
    their optional sidecars), caching results under ``cache_dir``.

    ``core`` replaces the drilldiag core (tests use a stand-in); by default the real one is used.
    """
    cache_dir = Path(cache_dir) if cache_dir else Path(tempfile.gettempdir()) / "drilldiag-dashboard"
    engine = Engine(
        Path(sample_dir) if sample_dir else DEFAULT_SAMPLE_DIR, cache_dir, core=core, library=library
    )
    manager = DiskcacheManager(diskcache.Cache(str(cache_dir / "jobs")))
    app = dash.Dash(
        __name__,
        title="drilldiag",
        assets_folder=str(ASSETS_DIR),
        suppress_callback_exceptions=False,
        background_callback_manager=manager,
    )
    app.layout = lambda: build_layout(engine)
    register_callbacks(app, engine, manager)
    app.engine = engine
    return app
