"""An avatar, its humanoid and evaluated clips in; one self-contained HTML page that plays them with X3DOM out.

The scene is written inline as `<x3d><Scene>...</Scene></x3d>` with explicit
end tags (`<Box></Box>`: X3DOM's HTML parser breaks on self-closing tags),
the humanoid as Transform/Group nodes with the avatar's DEF names
(`x3dom_tree.py`), only node types and fields X3DOM knows (`x3dom_safe.py`:
the page is HTML, where an unknown element or an `on*` attribute is script), and every DEF'd element also carries `id` = its DEF name
so page scripts (and the tests) find it with `document.getElementById`.
`x3dom_scene_fragment` gives just that `<Scene>` element, for the gallery's
own templates. The X3DOM script and style sheet are `x3dom.js`/`x3dom.css`
beside the page unless `options.x3dom` is a URL (then linked there); copying
them from a folder is the caller's job (the compile command does it).
"""

from __future__ import annotations

import json
from functools import lru_cache

import jinja2

from ..avatar.model import Humanoid
from ..avatar.scene import Scene
from ..avatar.x3d_writer import scene_element_watched, serialize, written
from ..diagnostics import Diagnostic
from ..motion.tracks import Animation
from ..resources import data_dir
from .avatar_text import emit_text
from .common import EmitOptions, clip_list
from .x3dom_safe import filter_element

SUFFIX = ".html"
TEMPLATE = "x3dom_page.html.j2"
_URL_PREFIXES = ("http://", "https://", "//")


def x3dom_scene_fragment(scene: Scene, humanoid: Humanoid, animations: Animation | list[Animation],
                         options: EmitOptions = EmitOptions(),
                         warnings: list[Diagnostic] | None = None) -> str:
    """The `<Scene>` element (avatar and animation) as X3DOM-ready XML text with end tags."""
    warnings = [] if warnings is None else warnings
    return emit_text(scene, humanoid, clip_list(animations), options, "x3dom", warnings, _write_fragment)


def _write_fragment(out: Scene, warnings: list[Diagnostic], watch: frozenset[int]) -> tuple[str, dict]:
    """The fragment's text, and the text of the watched nodes (avatar_text.py)."""
    element, found = scene_element_watched(out, watch=watch)
    filter_element(element, warnings)
    for el in element.iter():
        name = el.get("DEF")
        if name:
            el.set("id", name)
    return serialize(element, self_closing=False), {key: written(el, self_closing=False)
                                                    for key, el in found.items()}


def emit(scene: Scene, humanoid: Humanoid, animations: Animation | list[Animation],
         options: EmitOptions = EmitOptions(), warnings: list[Diagnostic] | None = None) -> str:
    """The whole HTML page."""
    clips = clip_list(animations)
    fragment = x3dom_scene_fragment(scene, humanoid, clips, options, warnings)
    js, css = player_urls(options.x3dom)
    title = options.title or " + ".join(a.name for a in clips)
    note = ("Click the avatar to play the animation." if options.start == "click"
            else "The animation plays when the page loads.")
    note += " Drag to turn the view; the mouse wheel zooms."
    captions = [{"start": round(c.start, 3), "end": round(c.end, 3), "text": c.text} for c in clips[0].captions]
    return _template().render(title=title, lang="en", x3dom_js=js, x3dom_css=css,
                              width=int(options.width), height=int(options.height),
                              scene_fragment=fragment, note=note,
                              captions_json=json.dumps(captions, ensure_ascii=False),
                              caption_lang=caption_language(c["text"] for c in captions))


def caption_language(texts) -> str:
    """'el' when the captions are written in Greek letters, else 'und' (not stated)."""
    joined = "".join(texts)
    greek = sum(1 for ch in joined if "\u0370" <= ch <= "\u03ff" or "\u1f00" <= ch <= "\u1fff")
    letters = sum(1 for ch in joined if ch.isalpha())
    return "el" if letters and greek * 2 >= letters else "und"


def player_urls(x3dom: str | None) -> tuple[str, str]:
    """Where the page loads X3DOM from: beside the page, or under a URL."""
    if is_url(x3dom):
        base = x3dom.rstrip("/")
        return f"{base}/x3dom.js", f"{base}/x3dom.css"
    return "x3dom.js", "x3dom.css"


def is_url(x3dom: str | None) -> bool:
    return bool(x3dom) and x3dom.startswith(_URL_PREFIXES)


@lru_cache(maxsize=1)
def _template() -> jinja2.Template:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(data_dir("templates"))),
                             autoescape=True, keep_trailing_newline=True,
                             undefined=jinja2.StrictUndefined)
    return env.get_template(TEMPLATE)
