"""A folder in, served over HTTP on 127.0.0.1 (an ephemeral port, quiet, threaded) out: for headless-browser stills and tests; and the bounded threaded server the author and serve commands share."""

from __future__ import annotations

import functools
import http.server
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator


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
def serve_folder(folder: Path) -> Iterator[str]:
    """Serve `folder` on 127.0.0.1 (never another address); yields the base URL ('http://127.0.0.1:PORT/')."""
    handler = functools.partial(QuietHandler, directory=str(folder))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    server.daemon_threads = True
    thread = threading.Thread(target=server.serve_forever, name="step2vrml-http", daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)
