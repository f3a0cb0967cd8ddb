"""Where the data folders are: a checkout's top level, or inside an installed wheel.

The design card keeps `hanim_models/`, `templates/` and `gallery/` at the top
of the repository; a wheel carries them as `step2vrml/_data/<folder>` (see
pyproject.toml). Code asks `data_dir("hanim_models")` and never guesses paths.
"""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
STDLIB_DIR = PACKAGE_DIR / "stdlib"


def data_dir(name: str) -> Path:
    """The folder `name` (hanim_models, templates, gallery) wherever this install keeps it."""
    for candidate in (PACKAGE_DIR / "_data" / name, PACKAGE_DIR.parent / name):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError(f"step2vrml data folder {name!r} is missing from this installation")


X3DOM_FILES = ("x3dom.js", "x3dom.css")


def default_x3dom_dir() -> Path | None:
    """The pinned X3DOM player (node_modules/x3dom) under the working folder, else beside the checkout."""
    for base in (Path.cwd(), PACKAGE_DIR.parent):
        folder = base / "node_modules" / "x3dom"
        if all((folder / n).is_file() for n in X3DOM_FILES):
            return folder
    return None


def package_version() -> str:
    """step2vrml's installed version ("unknown" in a checkout that was never installed)."""
    from importlib.metadata import PackageNotFoundError  # noqa: PLC0415 - only the gallery asks
    from importlib.metadata import version as dist_version  # noqa: PLC0415

    try:
        return dist_version("step2vrml")
    except PackageNotFoundError:
        return "unknown"
