"""`step2vrml author [-a AVATAR] [--port N] [--host H]`: options in; the authoring page served on 127.0.0.1 until Ctrl-C out (exit 0).

The page is the original platform's editor (thesis ch. 5) in a browser:
pick an avatar and a joint, turn the joint by axis and angle or by a named
direction, build a STEP script line by line, test it with the real compiler
(errors with line and column beside the script box) and download the
result. The server binds 127.0.0.1 unless --host names another address
explicitly; it serves the page to this machine only, by design. It reads
only the shipped avatars and files under `--allow-path DIR` folders (and the
folder of `-a FILE`).
"""

from __future__ import annotations

import argparse
import sys

from ..diagnostics import fail

LOOPBACK = ("127.0.0.1", "localhost", "::1")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-a", "--avatar", default="default", metavar="AVATAR",
                        help="the avatar the page starts with: default, second, loa1 or a file (default: default)")
    parser.add_argument("--port", type=int, default=8716, metavar="N",
                        help="the port to listen on (default 8716; 0 picks a free one)")
    parser.add_argument("--host", default=None, metavar="ADDRESS",
                        help="the address to listen on (default 127.0.0.1); any other must be given "
                             "explicitly, and the page then answers anyone who can reach it")
    parser.add_argument("--open-browser", action=argparse.BooleanOptionalAction, default=False,
                        help="open the page in the default web browser (default: no)")
    parser.add_argument("--allow-url", action="store_true",
                        help="let the page load an avatar from an http(s) URL (fetched by this server, "
                             "at most 2 MB, 10 s per read; default: off)")
    parser.add_argument("--x3dom", metavar="DIR", default=None,
                        help="the folder holding x3dom.js and x3dom.css (default: node_modules/x3dom)")


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    host = args.host or "127.0.0.1"
    if not 0 <= args.port <= 65535:
        raise fail(f"--port {args.port}: a port is a number from 0 to 65535")
    x3dom = Path(args.x3dom) if args.x3dom else None
    if x3dom is not None and not all((x3dom / n).is_file() for n in ("x3dom.js", "x3dom.css")):
        raise fail(f"--x3dom '{args.x3dom}': no x3dom.js and x3dom.css in that folder",
                   hint="give the folder of the x3dom npm package (node_modules/x3dom)")
    server = _bind(host, args.port, args.avatar, x3dom, getattr(args, "allow_path", None) or (),
                   getattr(args, "allow_url", False))
    try:
        server.avatars.get(args.avatar)  # a bad -a is a diagnostic and exit 2 now, not a broken page later
    except BaseException:
        server.server_close()
        raise
    if server.x3dom_dir is None:
        print("step2vrml author: warning: X3DOM not found (npm install x3dom, or --x3dom DIR); "
              "the page will not draw the avatar", file=sys.stderr)
    if host not in LOOPBACK:
        print(f"step2vrml author: warning: listening on {host}: other machines can use this page "
              "and read avatar files through it", file=sys.stderr)
    print(f"step2vrml author: serving {server.url} (Ctrl-C stops)", file=sys.stderr, flush=True)
    if args.open_browser:
        import webbrowser

        webbrowser.open(server.url)
    from ..httpserve import serve_until_interrupted

    serve_until_interrupted(server, "author")
    return 0


def _bind(host: str, port: int, avatar: str, x3dom, folders=(), allow_url: bool = False):
    from ..author.server import make_server

    try:
        return make_server(host, port, avatar, x3dom, folders=folders, allow_url=allow_url)
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise fail(f"cannot listen on {host}:{port}: {reason}",
                   hint="another program (or another `step2vrml author`) may be using the port; try --port 0")
