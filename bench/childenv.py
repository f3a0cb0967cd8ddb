"""A folder for compiled files in; the environment out in which a bench's child `python -m step2vrml` runs as an installed package does.

The machine sets PYTHONDONTWRITEBYTECODE, so a child would compile every module
from source each run; an installed package runs from .pyc files. A private
PYTHONPYCACHEPREFIX gives every child the same compiled files without writing
__pycache__ folders into the checkout, and this checkout comes first on the path.
"""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def installed_env(pyc: Path, **extra: str) -> dict[str, str]:
    """os.environ without PYTHONDONTWRITEBYTECODE, .pyc files under `pyc`, this checkout first, and `extra`."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    env["PYTHONPYCACHEPREFIX"] = str(pyc)
    env.update(extra)
    return env
