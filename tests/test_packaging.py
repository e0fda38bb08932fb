"""The wheel's package list: every package and data folder of the tree, the dashboard as drilldiag_app, never
`app`; the core's dependencies without the dashboard's or the report's."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _packages_in(folder: Path, name: str) -> set[str]:
    """Dotted names of the folders holding code (__init__.py) or data (.toml) below ``folder``."""
    return {
        ".".join((name, *f.parent.relative_to(folder).parts))
        for f in [*folder.rglob("__init__.py"), *folder.rglob("*.toml")]
        if "__pycache__" not in f.parts
    }


def test_every_package_of_the_tree_is_listed_and_app_installs_as_drilldiag_app():
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert setuptools["package-dir"] == {"drilldiag_app": "app"}
    listed = set(setuptools["packages"])
    in_tree = _packages_in(ROOT / "drilldiag", "drilldiag") | _packages_in(ROOT / "app", "drilldiag_app")
    assert listed == in_tree
    assert not any(p == "app" or p.startswith("app.") for p in listed)


def test_the_core_installs_without_the_dashboard_or_plotting():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    core = " ".join(project["dependencies"])
    for name in ("dash", "plotly", "diskcache", "matplotlib"):
        assert name not in core
    extras = project["optional-dependencies"]
    assert {"dash", "plotly", "diskcache"} <= {d.split(">")[0].split("[")[0] for d in extras["app"]}
    assert [d.split(">")[0] for d in extras["evaluate"]] == ["matplotlib"]
