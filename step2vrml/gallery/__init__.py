"""The web gallery: gallery/*.toml manifests and their STEP scripts in; a static site that plays every animation with X3DOM out.

    from step2vrml.gallery import build_site
    report = build_site(Path("gallery"), Path("site"))   # BuildReport: built, skipped, failed, written

Modules: manifest.py (the TOML schema, checked entries), compiler.py (an
entry onto an avatar: downloads + X3DOM fragment), pages.py (jinja2 pages,
highlighted source), plots.py (SVG figures), thumbnails.py (stills in a
headless Chromium), build.py (the incremental build), rebuild.py (what says an entry must be rebuilt).
"""

from __future__ import annotations

from ..resources import package_version as version  # noqa: F401 - part of every page and of the rebuild key


def build_site(*args, **kwargs):
    """See build.build_site."""
    from .build import build_site as build

    return build(*args, **kwargs)


def load_manifests(*args, **kwargs):
    """See manifest.load_manifests."""
    from .manifest import load_manifests as load

    return load(*args, **kwargs)
