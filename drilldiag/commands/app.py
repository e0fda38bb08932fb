"""`drilldiag app`: serve the dashboard (review, tuning and schematic views) on a local port."""

from __future__ import annotations

import argparse
import threading
from pathlib import Path

from drilldiag.commands.extras import needs_extra


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=8050, help="port to listen on (default 8050)")
    parser.add_argument("--debug", action="store_true", help="Dash debug mode (reload, error overlay)")
    parser.add_argument(
        "--sample-dir",
        type=Path,
        default=None,
        help="folder of bundled logs with index.json (default: the repository's sample_data/)",
    )
    parser.add_argument(
        "--library",
        type=Path,
        default=None,
        help="folder (with sub-folders) of your own logs, served beside the bundled cases; each log's "
        "optional sidecars: NAME.well.toml (else the folder's well.toml), NAME.mapping.toml (else "
        "mapping.toml), NAME.truth.json",
    )
    parser.add_argument(
        "--no-warm",
        action="store_true",
        help="do not diagnose the bundled cases in the background at start (they are then diagnosed "
        "on first opening, which takes tens of seconds each)",
    )
    parser.add_argument(
        "--cache-dir",
        type=Path,
        default=None,
        help="folder for cached diagnoses (default: a drilldiag-dashboard folder in /tmp)",
    )


def load_dashboard():
    """``drilldiag_app.create_app``; without the `app` extra, a DrilldiagError that says what to install
    (the CLI prints it and exits 2)."""
    # Imported here, not at module level: the core and the other commands never need Dash.
    with needs_extra("app"):
        from drilldiag_app import create_app
    return create_app


def run(args: argparse.Namespace) -> int:
    create_app = load_dashboard()
    app = create_app(sample_dir=args.sample_dir, cache_dir=args.cache_dir, library=args.library)
    if not args.no_warm:
        # Cached per (log, interval, settings) on disk: after the first start, warming is instant.
        threading.Thread(target=app.engine.warm, name="warm-bundled-cases", daemon=True).start()
    print(f"drilldiag dashboard on http://{args.host}:{args.port}/", flush=True)
    app.run(host=args.host, port=args.port, debug=args.debug)
    return 0
