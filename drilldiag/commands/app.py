"""`drilldiag app`: serve the dashboard (review, tuning and schematic views) with waitress.

On 127.0.0.1 by default; any other address needs ``--auth-file`` (HTTP Basic authentication on every
route). ``--hash-password`` prints a password hash for that file. docs/dashboard.md, "Serving and
security", says what the server guards against and how.
"""

from __future__ import annotations

import argparse
import getpass
import os
import sys
import threading
from pathlib import Path

from drilldiag.commands.extras import needs_extra
from drilldiag.commands.review import add_db_argument
from drilldiag.errors import DrilldiagError

#: Files the server writes (cache, uploads, lock files) are the user's alone.
PRIVATE_UMASK = 0o077


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to listen on (default 127.0.0.1; any other address needs --auth-file)",
    )
    parser.add_argument("--port", type=int, default=8050, help="port to listen on (default 8050)")
    parser.add_argument(
        "--debug",
        action="store_true",
        help="Dash debug mode (error overlay, callback graph); refused off loopback",
    )
    parser.add_argument(
        "--auth-file",
        type=Path,
        default=None,
        help="file of 'user:password' or 'user:HASH' lines: HTTP Basic authentication on every route",
    )
    parser.add_argument(
        "--hash-password",
        action="store_true",
        help="read a password (prompted, or one line of standard input) and print its hash for "
        "--auth-file, then exit",
    )
    parser.add_argument(
        "--max-upload-mb",
        type=float,
        default=200,
        help="largest log file a browser may upload, in MB (default 200)",
    )
    parser.add_argument(
        "--max-diagnoses",
        type=int,
        default=2,
        help="diagnoses running at once on this server (default 2; one per user)",
    )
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
        help="owner-only folder for cached diagnoses and uploads (default: a dashboard folder in the "
        "user's cache directory, e.g. ~/.cache/drilldiag/dashboard)",
    )
    add_db_argument(parser, "the review log every diagnosis is recorded in (default: the user's data folder)")


def load_dashboard():
    """``drilldiag_app.create_app``; without the `app` extra, a DrilldiagError that says what to install
    (the CLI prints it and exits 2)."""
    # Imported here, not at module level: the core and the other commands never need Dash.
    with needs_extra("app"):
        from drilldiag_app import create_app
    return create_app


def print_password_hash() -> int:
    with needs_extra("app"):
        from drilldiag_app.server.auth import hash_password
    if sys.stdin.isatty():
        password = getpass.getpass("Password: ")
        if getpass.getpass("Again: ") != password:
            raise DrilldiagError("the two passwords differ")
    else:
        password = sys.stdin.readline().rstrip("\r\n")
    if not password:
        raise DrilldiagError("an empty password")
    print(hash_password(password))
    return 0


def run(args: argparse.Namespace) -> int:
    if args.hash_password:
        return print_password_hash()
    create_app = load_dashboard()
    from drilldiag_app.server import ServerLimits
    from drilldiag_app.server.auth import read_auth_file
    from drilldiag_app.server.serve import check_exposure, serve

    credentials = read_auth_file(args.auth_file) if args.auth_file else None
    check_exposure(args.host, credentials is not None, args.debug)
    limits = ServerLimits(max_upload_mb=args.max_upload_mb, diagnoses_per_server=args.max_diagnoses)
    os.umask(PRIVATE_UMASK)
    app = create_app(
        sample_dir=args.sample_dir,
        cache_dir=args.cache_dir,
        db_url=args.db,
        credentials=credentials,
        limits=limits,
        library=args.library,
    )
    if args.debug:
        print("warning: debug mode: tracebacks and the callback graph are shown in the page", file=sys.stderr)
        app.enable_dev_tools(debug=True, dev_tools_hot_reload=False)
    if not args.no_warm:
        # Cached per (log, interval, settings) on disk: after the first start, warming is instant.
        threading.Thread(target=app.engine.warm, name="warm-bundled-cases", daemon=True).start()
    users = f", {len(credentials.users)} user(s) from {args.auth_file}" if credentials else ""
    print(f"drilldiag dashboard on http://{args.host}:{args.port}/{users}", flush=True)
    serve(app.server, args.host, args.port, limits.max_body_bytes)
    return 0
