"""HTTP Basic authentication for every route, from an auth file of ``user:password`` or
``user:HASH`` lines (HASH from ``drilldiag app --hash-password``: werkzeug.security's scrypt).

The authenticated name is what ``flask.request.authorization.username`` holds in a request, and what
:func:`session_name` gives a background callback (for the per-session diagnosis limit).
"""

from __future__ import annotations

import functools
import hashlib
import hmac
import secrets
from dataclasses import dataclass, field
from pathlib import Path

from flask import Flask, Response, request
from werkzeug.datastructures import Authorization
from werkzeug.security import check_password_hash, generate_password_hash

from drilldiag.errors import DrilldiagError

#: werkzeug.security's hash formats: "scrypt:N:r:p$salt$hash", "pbkdf2:sha256:N$salt$hash".
HASH_METHODS = ("scrypt:", "pbkdf2:")
REALM = "drilldiag"
#: A hash is slow on purpose (tens of ms); a page load makes dozens of requests and a running diagnosis
#: polls four times a second, so a verified (user, password) pair is remembered, as a keyed digest.
REMEMBERED_LOGINS = 64


def is_hash(secret: str) -> bool:
    return secret.startswith(HASH_METHODS) and secret.count("$") == 2


def hash_password(password: str) -> str:
    return generate_password_hash(password)


@functools.cache
def _unknown_user_hash() -> str:
    return generate_password_hash(secrets.token_hex(16))


@dataclass(frozen=True)
class Credentials:
    """Users and their password or password hash, from an auth file."""

    users: dict[str, str] = field(repr=False)
    source: str = ""
    _remembered: set[bytes] = field(default_factory=set, compare=False, repr=False)
    _pepper: bytes = field(default_factory=lambda: secrets.token_bytes(32), compare=False, repr=False)

    def check(self, user: str, password: str) -> bool:
        """Constant-time in the password; an unknown user costs the same as a wrong password."""
        login = hmac.new(self._pepper, f"{user}\0{password}".encode(), hashlib.sha256).digest()
        if login in self._remembered:
            return True
        secret = self.users.get(user)
        if secret is None:
            check_password_hash(_unknown_user_hash(), password)  # as slow as a wrong password
            return False
        if is_hash(secret):
            ok = check_password_hash(secret, password)
        else:
            ok = hmac.compare_digest(secret.encode(), password.encode())
        if ok and len(self._remembered) < REMEMBERED_LOGINS:
            self._remembered.add(login)
        return ok


def read_auth_file(path: Path) -> Credentials:
    """Credentials from ``path``: one ``user:password`` or ``user:HASH`` a line; blank lines and lines
    starting with # are skipped. A malformed line is a DrilldiagError naming the file and line."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise DrilldiagError(f"auth file {path}: cannot be read ({exc})") from None
    users: dict[str, str] = {}
    for number, line in enumerate(text.splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        user, colon, secret = line.partition(":")
        where = f"auth file {path}, line {number}"
        if not colon or not user or not secret:
            raise DrilldiagError(f"{where}: expected 'user:password' or 'user:HASH'")
        if any(c.isspace() for c in user):
            raise DrilldiagError(f"{where}: the user name {user!r} has a space in it")
        if secret.startswith(HASH_METHODS) and not is_hash(secret):
            raise DrilldiagError(f"{where}: a damaged password hash (make one with --hash-password)")
        if user in users:
            raise DrilldiagError(f"{where}: user {user!r} is listed twice")
        users[user] = secret
    if not users:
        raise DrilldiagError(f"auth file {path}: no 'user:password' line in it")
    return Credentials(users, str(path))


def _challenge() -> Response:
    return Response(
        "Authentication required.\n",
        401,
        {"WWW-Authenticate": f'Basic realm="{REALM}", charset="UTF-8"'},
        mimetype="text/plain",
    )


def require_basic_auth(server: Flask, credentials: Credentials) -> None:
    """Every request to ``server`` answers 401 unless it carries a valid Basic authorization."""

    # Registered first, so that it runs before any other check tells an outsider anything.
    def authenticate() -> Response | None:
        auth = request.authorization
        if auth is None or auth.type != "basic" or auth.username is None or auth.password is None:
            return _challenge()
        if not credentials.check(auth.username, auth.password):
            return _challenge()
        return None

    server.before_request_funcs.setdefault(None, []).insert(0, authenticate)


def session_name(headers: dict[str, str], remote: str) -> str:
    """Who a callback runs for: the Basic-auth user, else the client's address (Dash's ``ctx.headers``
    and ``ctx.remote``, which background callbacks receive too)."""
    lowered = {k.lower(): v for k, v in (headers or {}).items()}
    auth = Authorization.from_header(lowered.get("authorization"))
    if auth is not None and auth.username:
        return f"user:{auth.username}"
    return f"address:{remote or 'unknown'}"
