"""A folder of files in, a real headless browser playing them out: HTTP server, Chromium and X_ITE pages for tests.

    with x_ite_stage() as stage:
        page = stage.x_ite_page(stage.add(MODELS / "default.wrl"))
        page.field("hanim_l_elbow", "rotation")       # [0.0, 0.0, 1.0, 0.0]
        page.bind("hanim_Side_view")
        page.screenshot(Path("side.png"))
        assert not stage.errors

`serve(folder)` serves a folder on 127.0.0.1 (ephemeral port, threaded,
silent); `chromium()` launches Debian's Chromium through Playwright with a
fresh profile and collects console and page errors; `x_ite_stage()` does both
around a temporary folder holding the npm X_ITE player, and writes one HTML
page per model with an `<x3d-canvas src=...>`. Other tests (emitters,
gallery) use the same pieces.
"""

from __future__ import annotations

import shutil
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass, field
from html import escape
from pathlib import Path
from typing import Iterator

from step2vrml.httpserve import serve_folder

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = Path("/usr/bin/chromium")
X_ITE_DIST = ROOT / "node_modules" / "x_ite" / "dist"
X3DOM_DIST = ROOT / "node_modules" / "x3dom"
CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]
LOAD_TIMEOUT_MS = 90_000  # software WebGL on a shared 2-core machine is slow


def missing_requirements() -> str | None:
    """Why the browser tests cannot run here, or None when Chromium, Playwright and X_ITE are present."""
    if not CHROMIUM.exists():
        return f"{CHROMIUM} is not installed (apt-get install chromium)"
    if not (X_ITE_DIST / "x_ite.min.js").is_file():
        return "node_modules/x_ite is missing (npm ci)"
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "playwright for Python is not installed (pip install playwright)"
    return None


def serve(folder: Path):
    """Serve `folder` over HTTP on 127.0.0.1; yields the base URL ('http://127.0.0.1:PORT/')."""
    return serve_folder(folder)


@dataclass
class Browser:
    """A running Chromium (a Playwright persistent context) and the errors its pages reported."""

    context: object  # playwright.sync_api.BrowserContext
    errors: list[str] = field(default_factory=list)  # "console: ...", "pageerror: ..." and "http 404: url" lines

    def new_page(self):
        page = self.context.new_page()
        page.on("console", lambda msg: self.errors.append(f"console: {msg.text}") if msg.type == "error" else None)
        page.on("pageerror", lambda exc: self.errors.append(f"pageerror: {exc}"))
        page.on("response", lambda r: self.errors.append(f"http {r.status}: {r.url}") if r.status >= 400 else None)
        return page


@contextmanager
def chromium(width: int = 480, height: int = 640) -> Iterator[Browser]:
    """Debian's Chromium, headless, with a fresh throw-away profile and a width x height viewport."""
    from playwright.sync_api import sync_playwright

    profile = tempfile.mkdtemp(prefix="browserkit-profile-")
    try:
        with sync_playwright() as p:
            context = p.chromium.launch_persistent_context(
                profile, executable_path=str(CHROMIUM), headless=True, args=list(CHROMIUM_FLAGS),
                viewport={"width": width, "height": height}, device_scale_factor=1)
            try:
                yield Browser(context)
            finally:
                context.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)


PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<link rel="icon" href="data:,">
<script src="x_ite/x_ite.min.js"></script>
<style>html, body {{ margin: 0; padding: 0; overflow: hidden; background: #fff; }}
x3d-canvas {{ display: block; width: {width}px; height: {height}px; }}</style>
</head>
<body>
<x3d-canvas id="canvas" src="{src}" splashScreen="false" contextMenu="false" notifications="false"
  timings="false" antialiased="true"></x3d-canvas>
<script>
window.__x3d = {{ state: "loading" }};
const canvas = document.getElementById("canvas");
canvas.addEventListener("load", () => {{ window.__x3d.state = "loaded"; }});
canvas.addEventListener("error", () => {{ window.__x3d.state = "error"; }});
</script>
</body>
</html>
"""

# JavaScript helpers run in the page; `browser` is the canvas's X3DBrowser.
_JS_FIELD = """([name, field]) => {
  const node = document.getElementById("canvas").browser.currentScene.getNamedNode(name);
  const value = node[field];
  return value === null || value === undefined ? null : String(value);
}"""
_JS_BIND = """(name) => {
  const browser = document.getElementById("canvas").browser;
  const nav = browser.activeNavigationInfo;
  if (nav) nav.transitionType = new X3D.MFString("TELEPORT");
  let node = browser.currentScene.getNamedNode(name);
  // An HAnim 2.0 viewpoint is a Site holding the Viewpoint: bind the Viewpoint inside.
  if (node.getNodeTypeName() === "HAnimSite")
    node = Array.from(node.children).find(child => child.getNodeTypeName().endsWith("Viewpoint"));
  node.set_bind = true;
}"""
_JS_FRAMES = """(n) => new Promise(resolve => {
  let left = n;
  const tick = () => (--left <= 0 ? resolve(true) : requestAnimationFrame(tick));
  requestAnimationFrame(tick);
})"""


def _parse_field(text: str | None):
    """An X_ITE field's VRML text as numbers when it is numbers ('0 0 1 0' -> [0.0, 0.0, 1.0, 0.0])."""
    if text is None:
        return None
    try:
        return [float(w) for w in text.replace(",", " ").replace("[", " ").replace("]", " ").split()]
    except ValueError:
        return text


@dataclass
class XitePage:
    """One X_ITE page showing one model."""

    page: object  # playwright.sync_api.Page
    model_url: str
    errors: list[str]  # the browser's error list (shared by every page of the stage)

    def wait_loaded(self, timeout_ms: int = LOAD_TIMEOUT_MS) -> None:
        """Block until X_ITE reports the scene loaded (raise AssertionError if it failed to load)."""
        self.page.wait_for_function("window.__x3d && window.__x3d.state !== 'loading'", timeout=timeout_ms)
        state = self.page.evaluate("window.__x3d.state")
        if state != "loaded":
            raise AssertionError(f"X_ITE could not load {self.model_url}: {self.errors}")
        self.page.evaluate("""() => {
          const b = document.getElementById("canvas").browser;
          for (const [k, v] of [["Dashboard", false], ["Rubberband", false], ["PrimitiveQuality", "HIGH"]])
            b.setBrowserOption(k, v);
        }""")
        self.frames(3)

    def frames(self, n: int = 3) -> None:
        """Let the player draw `n` frames (after a change, before a screenshot)."""
        self.page.evaluate(_JS_FRAMES, n)

    def field_text(self, def_name: str, field_name: str) -> str | None:
        """The field of the node DEF'd `def_name`, as X_ITE writes it ('0 0 1 0')."""
        return self.page.evaluate(_JS_FIELD, [def_name, field_name])

    def field(self, def_name: str, field_name: str):
        """The field as a list of floats when numeric, else its text."""
        return _parse_field(self.field_text(def_name, field_name))

    def set_rotation(self, def_name: str, axis_angle: tuple[float, float, float, float]) -> None:
        """Set a node's `rotation` (a Joint's, say) and redraw."""
        self.page.evaluate("""([name, r]) => {
          const scene = document.getElementById("canvas").browser.currentScene;
          scene.getNamedNode(name).rotation = new X3D.SFRotation(r[0], r[1], r[2], r[3]);
        }""", [def_name, list(axis_angle)])
        self.frames(3)

    def bind(self, viewpoint_def: str) -> None:
        """Jump (no transition) to the viewpoint DEF'd `viewpoint_def` (or held by the HAnimSite DEF'd so)."""
        self.page.evaluate(_JS_BIND, viewpoint_def)
        self.frames(4)

    def look(self, position, orientation=(0.0, 0.0, 1.0, 0.0)) -> None:
        """Add a viewpoint at `position` with `orientation` (axis, radians) to the scene and jump to it."""
        self.page.evaluate("""([p, r]) => {
          const browser = document.getElementById("canvas").browser;
          const scene = browser.currentScene;
          const vp = scene.createNode("Viewpoint");
          vp.position = new X3D.SFVec3f(p[0], p[1], p[2]);
          vp.orientation = new X3D.SFRotation(r[0], r[1], r[2], r[3]);
          vp.description = "browserkit";
          scene.rootNodes.push(vp);
          const nav = browser.activeNavigationInfo;
          if (nav) nav.transitionType = new X3D.MFString("TELEPORT");
          vp.set_bind = true;
        }""", [list(position), list(orientation)])
        self.frames(4)

    def bound_viewpoint(self) -> str | None:
        """The description of the viewpoint the player is looking through."""
        return self.page.evaluate("""() => {
          const vp = document.getElementById("canvas").browser.activeViewpoint;
          return vp ? String(vp.description) : null;
        }""")

    def screenshot(self, path: Path | None = None) -> bytes:
        """PNG of the canvas (written to `path` too when given)."""
        data = self.page.locator("#canvas").screenshot(type="png")
        if path is not None:
            Path(path).write_bytes(data)
        return data


@dataclass
class Stage:
    """A temporary served folder with X_ITE in it, and a browser to open pages from it."""

    folder: Path
    base_url: str
    browser: Browser
    width: int
    height: int

    @property
    def errors(self) -> list[str]:
        return self.browser.errors

    def add(self, path: Path, name: str | None = None) -> str:
        """Make `path` available in the served folder (a symlink); returns its URL relative to the pages."""
        name = name or Path(path).name
        target = self.folder / name
        source = Path(path).resolve()
        if target.is_symlink():
            if target.resolve() != source:
                raise ValueError(f"{name!r} is already served from {target.resolve()}, not {source}")
            return name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.symlink_to(source)
        return name

    def open(self, url: str):
        """A new page (errors collected) showing `url`, relative to the served folder (a gallery page, say)."""
        page = self.browser.new_page()
        page.goto(self.base_url + url.lstrip("/"))
        return page

    def x_ite_page(self, model_url: str, *, wait: bool = True) -> XitePage:
        """Write an HTML page playing `model_url` with X_ITE, open it and (by default) wait until loaded."""
        stem = model_url.replace("/", "_").replace(".", "_")
        html = self.folder / f"x_ite-{stem}.html"
        quoted = escape(model_url, quote=True)
        html.write_text(PAGE.format(title=quoted, src=quoted, width=self.width, height=self.height),
                        encoding="utf-8")
        result = XitePage(self.open(html.name), model_url, self.browser.errors)
        if wait:
            result.wait_loaded()
        return result


@contextmanager
def x_ite_stage(width: int = 480, height: int = 640) -> Iterator[Stage]:
    """A served temporary folder with X_ITE (node_modules/x_ite/dist as x_ite/) and a headless Chromium."""
    folder = Path(tempfile.mkdtemp(prefix="browserkit-site-"))
    try:
        (folder / "x_ite").symlink_to(X_ITE_DIST)
        with serve(folder) as base_url, chromium(width, height) as browser:
            yield Stage(folder, base_url, browser, width, height)
    finally:
        shutil.rmtree(folder, ignore_errors=True)



def require_browser() -> None:
    """Fail (on CI) or skip (elsewhere) a browser test when Chromium, Playwright or the players are missing."""
    import os

    import pytest

    missing = missing_requirements()
    if missing:
        if os.environ.get("CI"):
            pytest.fail(f"browser tests cannot run: {missing}")
        pytest.skip(missing)


@contextmanager
def players_stage(width: int = 480, height: int = 640) -> Iterator[Stage]:
    """`x_ite_stage` with X3DOM's x3dom.js and x3dom.css beside the pages too (both players, one browser)."""
    with x_ite_stage(width, height) as stage:
        for name in ("x3dom.js", "x3dom.css"):
            stage.add(X3DOM_DIST / name)
        yield stage
