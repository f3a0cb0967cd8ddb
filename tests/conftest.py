"""Shared test fixtures: where the checkout, ../shared and the corpus are."""

from __future__ import annotations

from pathlib import Path

import pytest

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
