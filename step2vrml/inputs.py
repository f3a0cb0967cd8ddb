"""Reading input files: a path and a byte bound in, the file's bytes (gunzipped) or UTF-8 text out, or a located StepError.

Every file the compiler reads (scripts, avatars, manifests, subtitles) comes
through here, so each is bounded before it is parsed: at most
`LIMITS.max_script_bytes` for text sources and `LIMITS.max_avatar_bytes` for
avatars, counted after decompression (a gzip bomb is cut off while it
streams, never expanded whole). `--max-input-bytes N` raises both. Text that
is not UTF-8 is an error at the line and column of its first bad byte.
"""

from __future__ import annotations

import errno
import zlib
from dataclasses import dataclass
from pathlib import Path

from .diagnostics import SOURCES, Span, fail

MIB = 1 << 20


@dataclass
class InputLimits:
    """Byte bounds on input files (after decompression); the CLI's --max-input-bytes sets both."""

    # A STEP script, manifest or subtitle file: real ones are a few KB; 1 MiB (about 20,000
    # actions) parses in a few seconds.
    max_script_bytes: int = 1 * MIB
    # An avatar: Humanoid4-class files are under 1 MB; the VRML reader takes minutes on 8 MiB
    # of small nodes on a loaded machine, so this is no higher.
    max_avatar_bytes: int = 8 * MIB


LIMITS = InputLimits()  # process-wide, like the CLI options that set it
_CHUNK = 1 << 16


def set_max_input_bytes(n: int | None) -> None:
    """Both bounds to n bytes, or back to the defaults for None (each command run sets them afresh)."""
    default = InputLimits()
    LIMITS.max_script_bytes = n or default.max_script_bytes
    LIMITS.max_avatar_bytes = n or default.max_avatar_bytes


def read_bytes(path: Path | str, what: str, limit: int) -> bytes:
    """At most `limit` bytes of a file, gunzipped when it is gzip; a StepError naming the file otherwise."""
    name = str(path)
    try:
        with open(path, "rb") as handle:
            data = handle.read(limit + 1)
    except FileNotFoundError:
        raise fail(f"cannot read {what} '{name}': no such file") from None
    except IsADirectoryError:
        raise fail(f"cannot read {what} '{name}': it is a folder") from None
    except OSError as exc:
        reason = "the file name is too long" if exc.errno == errno.ENAMETOOLONG else (exc.strerror or str(exc))
        raise fail(f"cannot read {what} '{name[:200]}': {reason}") from None
    if data[:2] == b"\x1f\x8b":
        return _gunzip(data, name, what, limit)
    if len(data) > limit:
        raise _too_big(name, what, limit, "")
    return data


def _gunzip(data: bytes, name: str, what: str, limit: int) -> bytes:
    """Decompress gzip members as they stream, stopping as soon as the output passes `limit`."""
    if len(data) > limit:
        raise _too_big(name, what, limit, " (compressed)")
    out = bytearray()
    rest = data
    try:
        while rest:
            inflater = zlib.decompressobj(zlib.MAX_WBITS | 16)
            while rest:
                out += inflater.decompress(rest[:_CHUNK], limit + 1 - len(out))
                if len(out) > limit:
                    raise _too_big(name, what, limit, " once decompressed")
                rest = inflater.unconsumed_tail + rest[_CHUNK:]
                if inflater.eof:
                    break
            if not inflater.eof:
                raise zlib.error("the compressed data ends early")
            rest = inflater.unused_data.lstrip(b"\0")  # the next member, if any (trailing zeros are padding)
            if rest and rest[:2] != b"\x1f\x8b":
                break
    except zlib.error as exc:
        SOURCES.add(name, "")  # compressed bytes: no source line to quote
        raise fail(f"'{name}' is a damaged gzip file: {exc}", Span(name, 1, 1)) from None
    return bytes(out)


def _too_big(name: str, what: str, limit: int, how: str) -> Exception:
    SOURCES.add(name, "")  # never read whole: no source line to quote
    return fail(f"{what} '{name}' is larger than {limit} bytes{how}", Span(name, 1, 1),
                hint="raise the limit with --max-input-bytes N")


def decode_utf8(data: bytes, name: str, what: str = "file") -> str:
    """The UTF-8 text of `data`; a StepError at the line and column of the first byte that is not UTF-8."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        start = exc.start
        line_start = data.rfind(b"\n", 0, start) + 1
        line = data.count(b"\n", 0, start) + 1
        column = len(data[line_start:start].decode("utf-8", errors="replace")) + 1
        raise fail(f"the {what} is not UTF-8 text: byte 0x{data[start]:02x} cannot start or continue a character",
                   Span(name, line, column), hint="save the file as UTF-8") from None


def read_text(path: Path | str, what: str = "file", limit: int | None = None) -> str:
    """A bounded UTF-8 text file (scripts, manifests, subtitles): its text, or a located StepError."""
    data = read_bytes(path, what, LIMITS.max_script_bytes if limit is None else limit)
    return decode_utf8(data, str(path), what)


def read_script(script: str) -> tuple[str, str]:
    """(text, file name) of a script path, or of standard input for '-' (bounded, UTF-8, located errors)."""
    import sys

    if script == "-":
        data = sys.stdin.buffer.read(LIMITS.max_script_bytes + 1)
        if len(data) > LIMITS.max_script_bytes:
            raise fail(f"the script on standard input is larger than {LIMITS.max_script_bytes} bytes",
                       hint="raise the limit with --max-input-bytes N")
        return decode_utf8(data, "<stdin>", "script"), "<stdin>"
    return read_text(script, "script"), str(Path(script))
