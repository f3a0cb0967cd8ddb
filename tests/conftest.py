"""Shared test fixtures: where the checkout, ../shared and the corpus are."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import settings

# Property tests draw the same examples on every run and machine: CI must not pass or fail by luck,
# and a failure found once is found again. No example database is written into the checkout.
settings.register_profile("step2vrml", derandomize=True, database=None)
settings.load_profile("step2vrml")

# Every test (and every command a test runs in a subprocess, which inherits the
# environment) caches into a private folder, never the user's ~/.cache (step2vrml/cache.py).
_CACHE = tempfile.mkdtemp(prefix="step2vrml-test-cache-")
os.environ["STEP2VRML_CACHE"] = _CACHE
atexit.register(shutil.rmtree, _CACHE, ignore_errors=True)

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
CORPUS = SHARED / "hanim-corpus"
SCHEMAS = SHARED / "x3d-schemas"
GSL = SHARED / "gsl"
MODELS = ROOT / "hanim_models"
GALLERY = ROOT / "gallery"

CORPUS_FILES = sorted(
    p for p in CORPUS.rglob("*") if p.suffix in (".wrl", ".x3d", ".x3dv")
) if CORPUS.is_dir() else []


@pytest.fixture(scope="session")
def corpus() -> Path:
    if not CORPUS.is_dir():
        pytest.fail(f"the H-Anim corpus is missing: expected {CORPUS}")
    return CORPUS


@pytest.fixture(scope="module")
def humanoid():
    """The shipped default avatar's humanoid (H-Anim 1.1, full hands and face)."""
    from step2vrml.avatar.loader import load_avatar

    return load_avatar(str(MODELS / "default.wrl"))[1][0]
