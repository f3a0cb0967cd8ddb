"""Compiled entries in; the HTML of the index and entry pages (jinja2, autoescaped) and the highlighted STEP source out.

Templates live in templates/ (gallery_base, gallery_index, gallery_entry
.html.j2) next to the emitters' x3dom_page.html.j2; the page's scene is the
emitter's own `x3dom_scene_fragment`, so the gallery and `--format html`
share one scene writer. Pages reach the site root through `root` ("" on the
index, "../../" on entry pages), so the site works from any folder of any
static host.
"""

from __future__ import annotations

from functools import lru_cache

import jinja2
from pygments import highlight
from pygments.formatters import HtmlFormatter
from pygments.lexers import PrologLexer

from ..resources import data_dir, package_version
from .i18n import catalogue, greek_caps
from .thumbnails import THUMB_SIZE  # noqa: F401 - CSS px of the thumbnail canvas (the entry page's ?still= view)

PLAYER_SIZE = (480, 540)  # CSS px of the canvas a thumbnail still is taken from (the page's ?size=)
_FORMATTER = HtmlFormatter(linenos="table", cssclass="highlight", wrapcode=True)


@lru_cache(maxsize=1)
def environment() -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(data_dir("templates"))),
                             autoescape=True, keep_trailing_newline=True,
                             undefined=jinja2.StrictUndefined)
    env.filters["greekcaps"] = greek_caps
    return env


def render(template: str, lang: str = "en", **context) -> str:
    """A template rendered in `lang`: its strings come from that catalogue (`t`, i18n.py)."""
    context["t"] = catalogue(lang)
    context.setdefault("version", package_version())
    return environment().get_template(template).render(**context)


def highlight_step(text: str) -> str:
    """STEP source as highlighted HTML with line numbers (pygments' Prolog lexer: STEP is Prolog syntax)."""
    return highlight(text, PrologLexer(), _FORMATTER)


def pygments_css() -> str:
    return _FORMATTER.get_style_defs(".highlight") + "\n"
