"""Reading a TOML input file (well, mapping, scenario, evaluation spec) with errors that name the file."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from drilldiag.errors import ConfigError


def read_toml(path: str | Path, what: str) -> dict[str, Any]:
    """The parsed TOML file at ``path``; a ConfigError naming the file and ``what`` it should be
    ("well file", "mapping file", ...) when it cannot be read or parsed."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read {what} ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a text file, so not a valid TOML {what} ({exc})") from None
    return parse_toml(text, str(path), what)


def parse_toml(text: str, source: str, what: str) -> dict[str, Any]:
    """:func:`read_toml` for text already read (a bundled file); ``source`` names it in errors."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: not valid TOML, so not a valid TOML {what} ({exc})") from None
