"""A host, a port and a starting avatar in; a threaded local HTTP server for the authoring page (page, static files, X3DOM, JSON API) out.

Routes: GET / (the page), GET /static/<file> (templates/static), GET
/x3dom/x3dom.js|css (the npm player, as the gallery finds it), GET
/api/avatar?name=, GET /api/direction?avatar=&joint=&direction=&current=,
GET /api/examples, GET /api/example?path=, POST /api/compile, /api/upload,
/api/avatar-url (only with --allow-url) and /api/notation (JSON). The
server is for one user on their own machine, so it guards against other
web pages rather than against that user: while it listens on loopback,
requests whose Host header is not a loopback name are refused (DNS
rebinding); POST bodies must be JSON (a cross-site form cannot send that
without a CORS preflight, which is never granted) of at most MAX_BODY
bytes. A request whose Origin header names another site is refused (403),
so no other web page can drive the API from the user's browser. Avatars are
read only from the shipped ones and the folders given with --allow-path (and
the folder of `-a FILE`). Each avatar load and compile runs in a worker
process killed at its CPU/memory/time budget (`worker.py`), forked from
this server warmed as the resident compiler (`resident.warm`); compiles
and notation go to spares forked ahead of them (`spares.py`), which hold
the default avatar, loaded at start, and each avatar loaded since; at most
MAX_THREADS connections are served at once (more wait in the listen queue),
and a connection idle for IDLE_TIMEOUT_S seconds is closed. Requests are not
logged.
"""

from __future__ import annotations

import http.server
import json
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator
from urllib.parse import parse_qs, urlsplit

import jinja2

from ..diagnostics import StepError, fail
from ..httpserve import BoundedThreadingServer, host_allowed, in_background, origin_allowed
from ..resources import data_dir
from . import api, inputs
from .avatars import AvatarCache

MAX_BODY = 256 * 1024  # bytes of a POST body
MAX_UPLOAD_BODY = 3 * inputs.MAX_AVATAR_BYTES  # an upload's JSON body (the file's text, escaped)
STATIC_TYPES = {".js": "text/javascript; charset=utf-8", ".css": "text/css; charset=utf-8",
                ".html": "text/html; charset=utf-8", ".json": "application/json"}
MAX_THREADS = 16  # connections served at once
IDLE_TIMEOUT_S = 30.0  # a connection that sends nothing for this long is closed


class AuthorServer(BoundedThreadingServer):
    """The HTTP server plus what its requests share: the avatar cache, the page, the X3DOM folder."""

    max_threads = MAX_THREADS

    def __init__(self, address: tuple[str, int], default_avatar: str, x3dom_dir: Path | None,
                 folders: tuple[Path, ...] = (), budget=None, allow_url: bool = False) -> None:
        # uploaded and fetched avatars live here while the server runs (server_close removes it,
        # also when binding fails inside super().__init__)
        self.uploads = Path(tempfile.mkdtemp(prefix="step2vrml-author-")).resolve()
        super().__init__(address, Handler)
        self.allow_url = allow_url
        self.avatars = AvatarCache(folders=folders, budget=budget)
        self.avatars.allow(self.uploads)
        if Path(default_avatar).is_file():  # -a FILE: its folder is the user's to read
            self.avatars.allow(Path(default_avatar).resolve().parent)
        try:  # loaded (and its written part memoised) before the spares are forked, so they hold it
            api.warm(self.avatars.get(default_avatar))
        except StepError:  # a bad avatar is the page's to report
            pass
        from .. import resident

        self.avatars.use_spares(resident.spares())  # the compiles go to children forked ahead of them
        self.default_avatar = default_avatar
        self.x3dom_dir = x3dom_dir
        self.static_dir = data_dir("templates") / "static"
        self.page = _render_page(default_avatar, x3dom_dir is not None, allow_url)

    def server_close(self) -> None:
        super().server_close()
        shutil.rmtree(self.uploads, ignore_errors=True)
        if getattr(self, "avatars", None) is not None and self.avatars.spares is not None:
            self.avatars.spares.close()




def _render_page(default_avatar: str, have_x3dom: bool, allow_url: bool = False) -> bytes:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(data_dir("templates"))),
                             autoescape=True, undefined=jinja2.StrictUndefined)
    context = api.page_context(default_avatar)
    text = env.get_template("author.html.j2").render(have_x3dom=have_x3dom, allow_url=allow_url,
                                                      max_upload=inputs.MAX_AVATAR_BYTES, **context)
    return text.encode("utf-8")


def _query(url) -> dict[str, str]:
    return {k: v[-1] for k, v in parse_qs(url.query).items()}


class Handler(http.server.BaseHTTPRequestHandler):
    """Dispatches on (method, path) through the GET/POST route tables."""

    server: AuthorServer
    protocol_version = "HTTP/1.1"
    timeout = IDLE_TIMEOUT_S  # socket timeout: an idle keep-alive connection (or a stalled body) is dropped

    def log_message(self, format: str, *args) -> None:  # noqa: A002 - quiet: the page is the log
        pass

    # ------------------------------------------------------------ plumbing

    def _send(self, status: int, body: bytes, content_type: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _json(self, payload: dict | list, status: int = 200) -> None:
        body = json.dumps(payload, ensure_ascii=False).encode("utf-8")
        self._send(status, body, "application/json; charset=utf-8")

    def _error(self, status: int, message: str) -> None:
        self._json(api.failure(fail(message)), status)

    def _host_ok(self) -> bool:
        return host_allowed(self.server.server_address[0], self.headers.get("Host"))

    def _origin_ok(self) -> bool:
        return origin_allowed(self.headers.get("Origin"), self.headers.get("Host"))

    # ------------------------------------------------------------ methods

    def do_GET(self) -> None:  # noqa: N802 - http.server's name
        self._dispatch(GET_ROUTES)

    def do_HEAD(self) -> None:  # noqa: N802
        self._dispatch(GET_ROUTES)

    def do_POST(self) -> None:  # noqa: N802
        self._dispatch(POST_ROUTES)

    def _dispatch(self, routes: dict[str, Callable]) -> None:
        if not self._host_ok():
            self._error(403, "this server answers only requests addressed to its own host name")
            return
        if not self._origin_ok():
            self._error(403, "this server answers only its own page, not other sites")
            return
        url = urlsplit(self.path)
        handler = routes.get(url.path)
        if handler is None and routes is GET_ROUTES:
            prefix = url.path.split("/")[1] if url.path.count("/") >= 2 else ""
            handler = PREFIX_ROUTES.get(prefix)
        if handler is None:
            other = GET_ROUTES if routes is POST_ROUTES else POST_ROUTES
            if url.path in other:
                self._error(405, f"{url.path} does not take {self.command}")
            else:
                self._error(404, f"no such page: {url.path}")
            return
        handler(self, url)

    # ------------------------------------------------------------ routes

    def page(self, url) -> None:
        self._send(200, self.server.page, "text/html; charset=utf-8")

    def static(self, url) -> None:
        self._file(self.server.static_dir, url.path.removeprefix("/static/"))

    def x3dom(self, url) -> None:
        if self.server.x3dom_dir is None:
            self._error(404, "X3DOM is not installed (npm install x3dom), so the page cannot draw the avatar")
            return
        self._file(self.server.x3dom_dir, url.path.removeprefix("/x3dom/"))

    def _file(self, folder: Path, name: str) -> None:
        path = (folder / name).resolve()
        if "/" in name or "\\" in name or not path.is_file() or path.parent != folder.resolve():
            self._error(404, f"no such file: {name}")
            return
        self._send(200, path.read_bytes(), STATIC_TYPES.get(path.suffix, "application/octet-stream"))

    def avatar(self, url) -> None:
        name = _query(url).get("name") or self.server.default_avatar
        self._json(api.avatar_info(self.server.avatars, name))

    def direction(self, url) -> None:
        q = _query(url)
        self._json(api.direction_rotation(self.server.avatars, q.get("avatar") or self.server.default_avatar,
                                          q.get("joint", ""), q.get("direction", ""), q.get("current")))

    def examples(self, url) -> None:
        self._json({"ok": True, "examples": list(api.examples())})

    def example(self, url) -> None:
        self._json(api.example_text(_query(url).get("path", "")))

    def upload(self, url) -> None:
        payload = self._read_json(MAX_UPLOAD_BODY)
        if payload is not None:
            self._json(inputs.upload_avatar(self.server.avatars, self.server.uploads, payload))

    def avatar_url(self, url) -> None:
        payload = self._read_json()
        if payload is not None:
            self._json(inputs.url_avatar(self.server.avatars, self.server.uploads, payload, self.server.allow_url))

    def notation(self, url) -> None:
        payload = self._read_json()
        if payload is not None:
            self._json(inputs.notation_request(self.server.avatars, payload))

    def compile(self, url) -> None:
        payload = self._read_json()
        if payload is not None:
            self._json(api.compile_request(self.server.avatars, payload))

    def _read_json(self, limit: int = MAX_BODY) -> dict | None:
        """The POST body as a JSON object, or None after answering with the reason it is not one."""
        kind = (self.headers.get("Content-Type") or "").split(";")[0].strip().lower()
        try:
            length = int(self.headers.get("Content-Length") or "")
        except ValueError:
            length = -1
        if length < 0:
            self.close_connection = True  # where the body ends is unknown
            self._error(411, "a POST needs a Content-Length")
            return None
        if length > limit:
            self.close_connection = True  # the unread body would be taken for the next request
            self._error(413, f"the request is {length} bytes; the server takes at most {limit}")
            return None
        body = self.rfile.read(length)
        if kind != "application/json":
            self._error(415, "POST bodies must be JSON (Content-Type: application/json)")
            return None
        try:
            payload = json.loads(body.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            self._error(400, f"the request body is not JSON: {exc}")
            return None
        if not isinstance(payload, dict):
            self._error(400, "the request body must be a JSON object")
            return None
        return payload


GET_ROUTES: dict[str, Callable] = {
    "/": Handler.page, "/index.html": Handler.page, "/api/avatar": Handler.avatar,
    "/api/direction": Handler.direction, "/api/examples": Handler.examples, "/api/example": Handler.example,
}
POST_ROUTES: dict[str, Callable] = {"/api/compile": Handler.compile, "/api/upload": Handler.upload,
                                    "/api/avatar-url": Handler.avatar_url, "/api/notation": Handler.notation}
PREFIX_ROUTES: dict[str, Callable] = {"static": Handler.static, "x3dom": Handler.x3dom}  # GET /static/<file>, /x3dom/<file>


def make_server(host: str = "127.0.0.1", port: int = 0, avatar: str = "default",
                x3dom_dir: Path | None = None, folders=(), budget=None, allow_url: bool = False) -> AuthorServer:
    """A bound (not yet serving) server; port 0 picks a free one. X3DOM is found like the gallery's when not given.

    `folders`: where avatar files may be read besides the shipped ones; `budget`: each worker's (worker.Budget).
    """
    if x3dom_dir is None:
        from ..resources import default_x3dom_dir

        x3dom_dir = default_x3dom_dir()
    _preload()
    return AuthorServer((host, port), avatar, x3dom_dir, tuple(folders), budget, allow_url)


def _preload() -> None:
    """Warm the server as the resident compiler's zygote (resident.warm) before any thread starts.

    Every worker is a fork of this process: it inherits the imports, the
    parsed stdlib and the held shipped avatars, so a compile costs its own
    work only, and a forked child never waits on an import lock.
    """
    from .. import resident
    from ..check import check  # noqa: F401
    from ..emit.x3dom import x3dom_scene_fragment  # noqa: F401
    from ..motion.kinematics import local_rotation_for_direction  # noqa: F401
    from ..notation.hamnosys import read_hamnosys  # noqa: F401
    from ..notation.realise import realise  # noqa: F401
    from ..notation.sigml import read_sigml_text  # noqa: F401
    from .collide import body_passes  # noqa: F401

    import numpy.ma  # noqa: F401 - np.unique (body_passes) imports it on first use: ~65 ms in every worker
    resident.warm()


@contextmanager
def running(host: str = "127.0.0.1", port: int = 0, avatar: str = "default", folders=(),
            budget=None, allow_url: bool = False) -> Iterator[AuthorServer]:
    """A server answering in a background thread for the `with` block (tests, embedding)."""
    server = make_server(host, port, avatar, folders=folders, budget=budget, allow_url=allow_url)
    with in_background(server, "step2vrml-author"):
        yield server
