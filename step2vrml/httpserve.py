"""A folder in, served over HTTP on 127.0.0.1 (an ephemeral port, quiet, threaded) out: for headless-browser stills and tests; and the bounded threaded server the author and serve commands share."""

from __future__ import annotations

import functools
import http.server
import sys
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator


LOCAL_HOSTS = ("127.0.0.1", "localhost", "[::1]", "::1")  # loopback names, as bound and as in a Host header


def host_name(header: str) -> str:
    """The host part of a Host header ('127.0.0.1:8000' -> '127.0.0.1', '[::1]:80' -> '[::1]')."""
    if header.startswith("["):
        return header.split("]")[0] + "]"
    return header.rsplit(":", 1)[0]


def host_allowed(bound: str, host_header: str | None) -> bool:
    """Whether a request may be answered: a server bound to loopback answers only requests addressed to a
    loopback name (a DNS-rebinding page names its own host); one bound with --host was opened on purpose."""
    return bound not in LOCAL_HOSTS or host_name(host_header or "") in LOCAL_HOSTS


def origin_allowed(origin: str | None, host_header: str | None) -> bool:
    """No Origin (a same-origin GET, curl), or the page's own: http://<Host header>."""
    return origin is None or origin == f"http://{host_header or ''}"


class BoundedThreadingServer(http.server.ThreadingHTTPServer):
    """One thread per connection, at most `max_threads` at once: the accept loop waits for a free slot,
    so a flood of connections queues in the listen backlog instead of starting threads without end."""

    daemon_threads = True
    max_threads = 8

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.slots = threading.BoundedSemaphore(self.max_threads)

    def process_request(self, request, client_address) -> None:
        self.slots.acquire()
        try:
            super().process_request(request, client_address)
        except BaseException:
            self.slots.release()
            raise

    def process_request_thread(self, request, client_address) -> None:
        try:
            super().process_request_thread(request, client_address)
        finally:
            self.slots.release()

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/"


class QuietHandler(http.server.SimpleHTTPRequestHandler):
    """Static files with the MIME types module scripts need, and no request log."""

    extensions_map = {**http.server.SimpleHTTPRequestHandler.extensions_map,
                      ".wrl": "model/vrml", ".x3d": "model/x3d+xml", ".x3dv": "model/x3d+vrml",
                      ".js": "text/javascript", ".mjs": "text/javascript"}

    def log_message(self, format: str, *args) -> None:  # noqa: A002 - the base class's name
        pass


@contextmanager
def in_background(server: http.server.HTTPServer, name: str) -> Iterator[http.server.HTTPServer]:
    """`server` answering in a daemon thread for the `with` block, then shut down and closed."""
    thread = threading.Thread(target=functools.partial(server.serve_forever, poll_interval=0.1), name=name,
                              daemon=True)
    thread.start()
    try:
        yield server
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)


def serve_until_interrupted(server: http.server.HTTPServer, command: str) -> None:
    """Answer requests until Ctrl-C (said on stderr as `step2vrml COMMAND: stopped`), then close the socket."""
    try:
        server.serve_forever(poll_interval=0.25)
    except KeyboardInterrupt:
        print(f"step2vrml {command}: stopped", file=sys.stderr)
    finally:
        server.server_close()


@contextmanager
def serve_folder(folder: Path) -> Iterator[str]:
    """Serve `folder` on 127.0.0.1 (never another address); yields the base URL ('http://127.0.0.1:PORT/')."""
    handler = functools.partial(QuietHandler, directory=str(folder))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    server.daemon_threads = True
    with in_background(server, "step2vrml-http"):
        yield f"http://127.0.0.1:{server.server_address[1]}/"
