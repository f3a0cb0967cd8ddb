"""A compile request (a STEP script or a Greek text, an avatar, a format) in; the bytes the command line would write, or its located diagnostics, out, from a warm process that hands each request to a budgeted child of its own.

Decision (issue 12, the resident compiler): the warm process is a zygote.
`warm()` imports every stage, parses the standard library and holds the
shipped avatars (avatar/loader.py `hold_avatar`), then compiles one sign
and the walk so every lazy import and per-process cache is filled. Each
request then runs in a child of it, which inherits all of that for free
(copy-on-write), sets RLIMIT_CPU and RLIMIT_AS, runs the evaluator under
its step limit (`--max-steps`), and sends its result over a pipe; the
parent kills it at the wall-clock deadline. So a runaway request costs
only its own budget and cannot stall the others, and whatever a request
does to its objects (relocating an avatar's urls, filling caches) dies
with its child: every request starts from the same warm state.

The child is a spare (author/spares.py) when the caller passes a pool:
forked before the request came, it has already taken the copy-on-write
faults a request takes (the pages warm()'s trial children copied, learnt
from /proc/self/pagemap), so a one-sign request no longer pays for the
fork, ~4,600 page copies and the child's exit; it still answers exactly
one request. Without a pool the child is forked for the request
(author/worker.py `run`). bench/resident.py prints both, with the CPU the
spares spent before their requests.

The child runs the very command the CLI runs (`step2vrml compile - -a
AVATAR --format F ...` with the script on standard input, or `step2vrml
sign TEXT -a AVATAR ...`), through the same argument parser and `run`
functions, with its standard streams in memory: the output is
byte-identical to the command line's by construction. A fresh interpreter
per request would cost a cold start (~0.8 s); a warm child costs a few
milliseconds more than the compile. The author server (author/server.py)
warms itself with `warm()` too and compiles its script box through its own
spares, and `step2vrml serve` (serve.py) puts this engine behind a small
HTTP JSON API.
"""

from __future__ import annotations

import io
import sys
from dataclasses import dataclass, field

from .author.spares import Spares, learn
from .author.worker import Budget, run as run_in_child
from .diagnostics import Diagnostic, StepError, fail, format_diagnostic

KINDS = ("compile", "sign")  # compile: text is a STEP script; sign: text is Greek to sign
FORMATS = ("wrl", "x3d", "x3dv", "json", "bvh", "gltf")  # every emitter but html (which copies its player)
MAX_TEXT_CHARS = 200_000  # a script or a text to sign
DEFAULT_BUDGET = Budget(cpu_s=10)
WARM_SCRIPT = "walk.step"  # compiled once by warm() (gallery/body/walk.step), as is WARM_SIGN
WARM_SIGN = "Καλημέρα"
MEMO_FORMATS = ("wrl", "x3d", "x3dv")  # the FORMATS whose avatar part the emit memo keeps


@dataclass(frozen=True)
class Request:
    """One compile: what to compile, onto which avatar, into which format, with the CLI's options."""

    kind: str  # one of KINDS
    text: str  # the STEP script (kind compile) or the Greek text (kind sign)
    avatar: str = "default"  # a shipped avatar's short name
    format: str = "wrl"  # one of FORMATS
    loop: bool = True
    seed: int = 0  # compile: choice()'s seed
    entry: str | None = None  # compile: the action to compile instead of the top level
    speed: float = 1.0  # sign: the utterance's speed factor
    clocks: str | None = None  # --clocks: a motion.clockmodes.CLOCK_MODES value; None: the command's default


@dataclass
class Reply:
    """What the command printed: the output file's bytes and its stderr, or the diagnostics that stopped it."""

    ok: bool
    output: bytes = b""  # the compiled file, as `-o -` writes it
    report: str = ""  # stderr: warnings, the sign plan
    diagnostics: list[dict] = field(default_factory=list)  # diagnostic_json of each error (ok false)


def request_from_json(payload: dict, kind: str) -> Request:
    """A Request from a JSON object; a StepError saying which field is wrong."""
    text = payload.get("script" if kind == "compile" else "text")
    if not isinstance(text, str):
        raise fail(f"a {kind} request needs '{'script' if kind == 'compile' else 'text'}' (a string)")
    if len(text) > MAX_TEXT_CHARS:
        raise fail(f"the request's text is {len(text)} characters; at most {MAX_TEXT_CHARS} are taken")
    request = Request(kind, text, payload.get("avatar", "default"), payload.get("format", "wrl"),
                      payload.get("loop", True), payload.get("seed", 0), payload.get("entry"),
                      payload.get("speed", 1.0), payload.get("clocks"))
    check(request)
    return request


def check(request: Request) -> None:
    """A StepError unless every field has its type and an allowed value."""
    from .avatar.loader import shipped_avatars
    from .diagnostics import did_you_mean
    from .motion.clockmodes import check_clocks

    shipped = shipped_avatars()
    if request.kind not in KINDS:
        raise fail(f"unknown request kind '{request.kind}'{did_you_mean(str(request.kind), KINDS)}")
    if not isinstance(request.avatar, str) or request.avatar not in shipped:
        raise fail(f"no shipped avatar '{request.avatar}'{did_you_mean(str(request.avatar), shipped)}",
                   hint=f"this server compiles onto the shipped avatars: {', '.join(shipped)}")
    if request.format not in FORMATS:
        raise fail(f"unknown format '{request.format}'{did_you_mean(str(request.format), FORMATS)}",
                   hint=f"one of {', '.join(FORMATS)}")
    if not isinstance(request.loop, bool) or type(request.seed) is not int:
        raise fail("'loop' must be true or false and 'seed' an integer")
    if request.entry is not None and (not isinstance(request.entry, str) or request.kind != "compile"):
        raise fail("'entry' is an action name (a string) of a compile request")
    if isinstance(request.speed, bool) or not isinstance(request.speed, (int, float)) or not request.speed > 0:
        raise fail("'speed' must be a positive number")
    if request.clocks is not None:
        check_clocks(request.clocks)


def argv_of(request: Request, max_steps: int | None = None) -> list[str]:
    """The command line that compiles `request` to standard output (the script comes on standard input)."""
    # Values ride in `--option=value` and the text after `--`: a text or an entry that starts with
    # '-' is never taken for an option (a sign text '--script=FILE' must not write FILE).
    common = [f"--avatar={request.avatar}", f"--format={request.format}"] + ([] if request.loop else ["--no-loop"])
    common += [] if request.clocks is None else [f"--clocks={request.clocks}"]
    if request.kind == "sign":
        return ["sign", *common, f"--speed={float(request.speed)!r}", "--", request.text]
    argv = ["compile", *common, f"--seed={request.seed}"]
    if request.entry is not None:
        argv.append(f"--entry={request.entry}")
    return argv + ([] if max_steps is None else [f"--max-steps={max_steps}"]) + ["--", "-"]


def serve_request(request: Request, budget: Budget = DEFAULT_BUDGET, max_steps: int | None = None,
                  spares: Spares | None = None) -> Reply:
    """The request compiled in a budgeted child of this (warm) process (one of `spares`, else one forked for it);
    errors and overruns come back located."""
    try:
        check(request)
        run = spares.run if spares is not None else run_in_child
        return run(run_command, argv_of(request, max_steps), request.text, budget=budget)
    except StepError as err:  # a bad request, or the child stopped at its budget
        return Reply(False, diagnostics=[diagnostic_json(d) for d in err.diagnostics])


def run_command(argv: list[str], stdin_text: str) -> Reply:
    """`step2vrml ARGV` in this process with its standard streams in memory (the child's side of serve_request)."""
    out, err = io.BytesIO(), io.StringIO()
    saved = sys.stdin, sys.stdout, sys.stderr
    sys.stdin = io.TextIOWrapper(io.BytesIO(stdin_text.encode("utf-8")), encoding="utf-8")
    sys.stdout = io.TextIOWrapper(out, encoding="utf-8", newline="")
    sys.stderr = err
    try:
        args = _parser(argv[0]).parse_args(argv)
        args.run(args)
        sys.stdout.flush()
        return Reply(True, out.getvalue(), err.getvalue())
    except StepError as error:
        return Reply(False, report=err.getvalue(), diagnostics=[diagnostic_json(d) for d in error.diagnostics])
    except SystemExit:  # argparse refused an option value check() let through
        return Reply(False, report=err.getvalue(),
                     diagnostics=[diagnostic_json(fail(err.getvalue().strip().splitlines()[-1]).diagnostics[0])])
    finally:
        sys.stdin, sys.stdout, sys.stderr = saved


_PARSERS: dict[str, object] = {}  # command -> its argument parser, built once (in the zygote, by warm())


def _parser(command: str):
    if command not in _PARSERS:
        from .cli import build_parser

        _PARSERS[command] = build_parser([command])
    return _PARSERS[command]


def diagnostic_json(diag: Diagnostic) -> dict:
    """A diagnostic as JSON: its position fields and the compiler-style text (source line and caret)."""
    span = diag.span
    return {"severity": diag.severity, "message": diag.message, "hint": diag.hint,
            "file": span.file if span else None, "line": span.line if span else None,
            "column": span.column if span else None, "text": format_diagnostic(diag)}


_WARM = False
_PAGES: tuple[tuple[int, int], ...] = ()  # what warm() learnt: the pages a request's child copies


def spares(count: int | None = None) -> Spares:
    """A pool of pre-forked children of this warm process, each pre-faulting the pages warm() learnt."""
    warm()
    return Spares(count, _PAGES)


def warm() -> None:
    """Make this process the warm zygote: imports, the stdlib, the shipped avatars held, each compiled once.

    The warm-up compiles one sign on every shipped avatar (in each of
    MEMO_FORMATS) and the walk on the default one, which fills every lazy
    import and per-process cache (generated clause code, the writer's
    formatted avatar lists, the emit memo's avatar texts); then the
    avatars are held (loader.hold_avatar: each forked child is handed the
    parsed objects, which the warm-up never touched), every library clause
    the warm-up tried runs as generated code (clauses.generate_tried), and gc.freeze() moves
    everything into the permanent generation: the children's collections
    then never touch (and copy) the zygote's pages. Last, a trial child
    compiles the sign and another the walk, and the pages they copied are
    kept for the spares to pre-fault (author/spares.py `learn`).
    """
    global _WARM, _PAGES
    if _WARM:
        return
    import gc

    from .avatar.loader import hold_avatar, shipped_avatars
    from .emit import avatar_text
    from .resources import data_dir

    names = list(shipped_avatars())
    walk = data_dir("gallery") / "body" / WARM_SCRIPT
    # one sign per avatar and text format: the emit memo (emit/avatar_text.py) then holds each avatar's
    # written part, which every child reuses (a sign's entry; the walk's has a path view)
    warm_ups = [Request("sign", WARM_SIGN, name, fmt) for name in names for fmt in MEMO_FORMATS]
    warm_ups.append(Request("compile", walk.read_text(encoding="utf-8")))
    avatar_text.EAGER = True  # the warm-up's emits make the entries the children read
    try:
        for request in warm_ups:
            reply = run_command(argv_of(request), request.text)
            if not reply.ok:
                raise StepError([Diagnostic("error", d["message"]) for d in reply.diagnostics])
    finally:
        avatar_text.EAGER = False  # a child emits once: a key it misses is not worth an entry
    for name in names:
        hold_avatar(name)
    from .step.clauses import generate_tried
    from .step.library import stdlib_programs

    generate_tried(s.memo for program in stdlib_programs() for s in program.sentences)
    gc.collect()
    gc.freeze()
    _PAGES = learn([lambda request=request: run_command(argv_of(request), request.text)
                    for request in (Request("sign", WARM_SIGN), warm_ups[-1])])
    _WARM = True
