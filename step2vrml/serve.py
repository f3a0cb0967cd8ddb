"""A host and port in; the resident compiler (resident.py) answering JSON compile requests over HTTP on 127.0.0.1 out.

Routes: POST /compile {"script", "avatar", "format", "loop", "seed",
"entry", "clocks"} and POST /sign {"text", "avatar", "format", "loop",
"speed", "clocks"} ("clocks": "none" or "shared", as `--clocks`; left out,
the command's default) answer 200 with the compiled file's bytes, exactly what `step2vrml compile
- -a AVATAR --format F` or `step2vrml sign TEXT -a AVATAR --format F`
write to stdout (the stderr report, warnings and the sign plan, in the
X-Step2vrml-Report header, percent-encoded UTF-8); with "reply": "json"
they answer {"ok": true, "output", "report"} instead. Bad input
(a script with errors, an unknown avatar, a request over its CPU, memory or
step budget) is 422 with {"ok": false, "diagnostics": [...]}, each with its
file, line, column and compiler-style text. GET /health answers
{"ok": true} once the engine is warm. Bodies are JSON of at most MAX_BODY
bytes; like the authoring server, it answers only requests addressed to a
loopback host name and refuses other sites' Origin. Each request runs in a
budgeted child of the warm process, one of the spares forked ahead of it
(author/spares.py), so one runaway request never stalls the others; at
most MAX_THREADS are served at once.
"""

from __future__ import annotations

import http.server
import json
import sys
from contextlib import contextmanager
from typing import Iterator
from urllib.parse import quote

from . import resident
from .author.worker import Budget
from .diagnostics import StepError, fail
from .httpserve import BoundedThreadingServer, host_allowed, in_background, origin_allowed

MAX_BODY = 512 * 1024  # bytes of a POST body (a 200,000-character script, escaped)
MAX_THREADS = 8  # requests served at once (each has its own child process)
IDLE_TIMEOUT_S = 30.0
CONTENT_TYPES = {"wrl": "model/vrml", "x3d": "model/x3d+xml", "x3dv": "model/x3d+vrml",
                 "json": "application/json", "bvh": "text/plain; charset=utf-8", "gltf": "model/gltf+json"}


class ResidentServer(BoundedThreadingServer):
    """The HTTP server plus each request's budget and the evaluator's step limit."""

    max_threads = MAX_THREADS

    def __init__(self, address: tuple[str, int], budget: Budget, max_steps: int | None,
                 spares: int | None = None) -> None:
        resident.warm()  # before the socket and any thread: a forked child never waits on an import lock
        super().__init__(address, Handler)
        self.budget = budget
        self.max_steps = max_steps
        # the children the requests go to, forked ahead (0: none, a child is forked for each request)
        self.spares = resident.spares(spares) if spares != 0 else None

    def server_close(self) -> None:
        super().server_close()
        if getattr(self, "spares", None) is not None:  # not when binding failed (socketserver closes then)
            self.spares.close()

    def handle_error(self, request, client_address) -> None:
        """A client that hangs up is no error; anything else is one line on stderr, never a traceback."""
        exc = sys.exc_info()[1]
        if not isinstance(exc, (ConnectionError, TimeoutError)):
            print(f"step2vrml serve: error: {type(exc).__name__}: {exc}", file=sys.stderr)


class Handler(http.server.BaseHTTPRequestHandler):
    server: ResidentServer
    protocol_version = "HTTP/1.1"
    timeout = IDLE_TIMEOUT_S

    def log_message(self, format: str, *args) -> None:  # noqa: A002 - http.server's name
        pass

    def _send(self, status: int, body: bytes, content_type: str, headers: dict | None = None) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        for name, value in (headers or {}).items():
            self.send_header(name, value)
        self.end_headers()
        self.wfile.write(body)

    def _json(self, payload: dict, status: int = 200) -> None:
        self._send(status, json.dumps(payload, ensure_ascii=False).encode("utf-8"), "application/json; charset=utf-8")

    def _refuse(self, status: int, err: StepError) -> None:
        self._json({"ok": False, "diagnostics": [resident.diagnostic_json(d) for d in err.diagnostics]}, status)

    def _allowed(self) -> bool:
        if not host_allowed(self.server.server_address[0], self.headers.get("Host")):
            self._refuse(403, fail("this server answers only requests addressed to its own host name"))
            return False
        if not origin_allowed(self.headers.get("Origin"), self.headers.get("Host")):
            self._refuse(403, fail("this server answers only its own host, not other sites"))
            return False
        return True

    def do_GET(self) -> None:  # noqa: N802 - http.server's name
        if not self._allowed():
            return
        if self.path == "/health":
            self._json({"ok": True, "kinds": list(resident.KINDS), "formats": list(resident.FORMATS)})
        else:
            self._refuse(404, fail(f"no such page: {self.path[:200]}", hint="POST /compile or /sign; GET /health"))

    def do_POST(self) -> None:  # noqa: N802
        if not self._allowed():
            return
        kind = self.path.strip("/")
        if kind not in resident.KINDS:
            self.close_connection = True
            self._refuse(404, fail(f"no such route: POST {self.path[:200]}", hint="POST /compile or /sign"))
            return
        payload = self._read_json()
        if payload is None:
            return
        try:
            request = resident.request_from_json(payload, kind)
        except StepError as err:
            self._refuse(422, err)
            return
        reply = resident.serve_request(request, self.server.budget, self.server.max_steps, self.server.spares)
        if not reply.ok:
            self._json({"ok": False, "diagnostics": reply.diagnostics, "report": reply.report}, 422)
        elif payload.get("reply") == "json":
            self._json({"ok": True, "output": reply.output.decode("utf-8"), "report": reply.report})
        else:
            self._send(200, reply.output, CONTENT_TYPES[request.format],
                       {"X-Step2vrml-Report": quote(reply.report, safe=" :;,()'/-_.")})

    def _read_json(self) -> dict | None:
        """The body as a JSON object, or None after answering why it is not one."""
        try:
            length = int(self.headers.get("Content-Length") or "")
        except ValueError:
            length = -1
        if not 0 <= length <= MAX_BODY:
            self.close_connection = True  # an unread body would be taken for the next request
            self._refuse(413 if length > MAX_BODY else 411,
                         fail(f"a POST needs a Content-Length of at most {MAX_BODY} bytes"))
            return None
        body = self.rfile.read(length)
        kind = (self.headers.get("Content-Type") or "").split(";")[0].strip().lower()
        if kind != "application/json":
            self._refuse(415, fail("POST bodies must be JSON (Content-Type: application/json)"))
            return None
        try:
            payload = json.loads(body.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            self._refuse(400, fail(f"the request body is not JSON: {exc}"))
            return None
        if not isinstance(payload, dict):
            self._refuse(400, fail("the request body must be a JSON object"))
            return None
        return payload


def make_server(host: str = "127.0.0.1", port: int = 0, budget: Budget = resident.DEFAULT_BUDGET,
                max_steps: int | None = None, spares: int | None = None) -> ResidentServer:
    """A warm, bound (not yet serving) server; port 0 picks a free one; `spares` children kept forked
    (None: one per core; 0: a child forked for each request)."""
    return ResidentServer((host, port), budget, max_steps, spares)


@contextmanager
def running(host: str = "127.0.0.1", port: int = 0, budget: Budget = resident.DEFAULT_BUDGET,
            max_steps: int | None = None, spares: int | None = None) -> Iterator[ResidentServer]:
    """A server answering in a background thread for the `with` block (tests, benches, embedding)."""
    server = make_server(host, port, budget, max_steps, spares)
    with in_background(server, "step2vrml-serve"):
        yield server
