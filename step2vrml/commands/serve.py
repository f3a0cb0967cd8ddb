"""`step2vrml serve [--port N] [--host H] [--cpu-seconds S] [--max-steps N] [--spares N]`: options in; the resident compiler answering HTTP JSON compile requests on 127.0.0.1 until Ctrl-C out (exit 0).

POST /compile {"script", "avatar", "format"} or POST /sign {"text",
"avatar", "format"} answers with the same bytes `step2vrml compile` or
`step2vrml sign` would write, from a warm process (serve.py, resident.py):
a fifth of a cold command's CPU for one sign, its latency cut further by
children forked ahead of the requests (bench/resident.py).
"""

from __future__ import annotations

import argparse
import sys

from ..diagnostics import fail
from .limits import _positive_int

LOOPBACK = ("127.0.0.1", "localhost", "::1")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--port", type=int, default=8717, metavar="N",
                        help="the port to listen on (default 8717; 0 picks a free one)")
    parser.add_argument("--host", default="127.0.0.1", metavar="ADDRESS",
                        help="the address to listen on (default 127.0.0.1); any other must be given explicitly")
    parser.add_argument("--cpu-seconds", type=_positive_int, default=10, metavar="S",
                        help="CPU seconds each request may take before it is stopped (default 10)")
    parser.add_argument("--memory-mib", type=_positive_int, default=1536, metavar="MIB",
                        help="memory each request may add to the warm process (default 1536 MiB)")
    parser.add_argument("--max-steps", type=_positive_int, default=None, metavar="N",
                        help="inference steps plus actions one compile may take (default: the command line's)")
    parser.add_argument("--spares", type=_count, default=None, metavar="N",
                        help="children kept forked and pre-faulted for the next requests (default: one per core; "
                             "0 forks a child when each request comes)")


def _count(text: str) -> int:
    """0 or a positive integer, for --spares."""
    if text.strip() == "0":
        return 0
    try:
        return _positive_int(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"expected 0 or a positive integer, not '{text}'") from None


def run(args: argparse.Namespace) -> int:
    from ..author.worker import Budget
    from ..serve import make_server

    if not 0 <= args.port <= 65535:
        raise fail(f"--port {args.port}: a port is a number from 0 to 65535")
    budget = Budget(cpu_s=args.cpu_seconds, memory_bytes=args.memory_mib << 20)
    try:
        server = make_server(args.host, args.port, budget, args.max_steps, args.spares)
    except OSError as exc:
        raise fail(f"cannot listen on {args.host}:{args.port}: {exc.strerror or exc}",
                   hint="another program may be using the port; try --port 0") from None
    if args.host not in LOOPBACK:
        print(f"step2vrml serve: warning: listening on {args.host}: other machines can use this compiler",
              file=sys.stderr)
    print(f"step2vrml serve: serving {server.url} (POST /compile, /sign; Ctrl-C stops)", file=sys.stderr, flush=True)
    from ..httpserve import serve_until_interrupted

    serve_until_interrupted(server, "serve")
    return 0
