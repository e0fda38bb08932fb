"""The optional parts of drilldiag a subcommand needs (pyproject's extras), and the plain error when one is
missing: a core-only install runs every other command, and these say what to install."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

from drilldiag.errors import DrilldiagError

#: Top-level modules of each extra (the dashboard package itself counts to `app`).
EXTRA_MODULES: dict[str, tuple[str, ...]] = {
    "app": ("dash", "plotly", "diskcache", "multiprocess", "psutil", "waitress", "drilldiag_app"),
    "evaluate": ("matplotlib",),
}
#: Subcommands whose module imports an extra.
COMMAND_EXTRAS: dict[str, str] = {"app": "app", "evaluate": "evaluate", "report": "app"}


@contextmanager
def needs_extra(command: str) -> Iterator[None]:
    """Turn a missing module of ``command``'s extra into a DrilldiagError naming it and the install."""
    extra = COMMAND_EXTRAS.get(command)
    try:
        yield
    except ModuleNotFoundError as exc:
        if extra is None or (exc.name or "").split(".")[0] not in EXTRA_MODULES[extra]:
            raise
        raise DrilldiagError(
            f"drilldiag {command} needs packages that are not installed (no module named '{exc.name}'): "
            f"pip install 'drilldiag[{extra}]' (or make run, from the repository)"
        ) from None
