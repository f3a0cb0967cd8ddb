"""Source positions, diagnostics and the one error type every stage raises.

A `Span` says where something came from (1-based line and column, like a
compiler); a `Diagnostic` is one message about a span; `StepError` carries one
or more diagnostics out of any stage, and `format_diagnostic` prints them as

    walk.step:3:14: error: unknown joint 'l_sholder'; did you mean 'l_shoulder'?
        turn(h, l_sholder, front, fast).
                ^~~~~~~~~

Only `StepError` may escape a stage: the CLI turns it into exit status 2.
"""

from __future__ import annotations

import difflib
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Literal

Severity = Literal["error", "warning", "note"]


@dataclass(frozen=True)
class Span:
    """A region of a source file; lines and columns are 1-based, end inclusive."""

    file: str
    line: int
    column: int
    end_line: int | None = None
    end_column: int | None = None

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}"


@dataclass(frozen=True)
class Diagnostic:
    """One message about one place: `file:line:col: severity: message`."""

    severity: Severity
    message: str
    span: Span | None = None
    hint: str | None = None  # printed after the caret as "note: ..."

    def format(self, sources: "SourceCache | None" = None) -> str:
        return format_diagnostic(self, sources)


class StepError(Exception):
    """Bad input (script, avatar, argument): one or more diagnostics, exit 2."""

    def __init__(self, diagnostics: Diagnostic | Iterable[Diagnostic]):
        if isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: list[Diagnostic] = list(diagnostics)
        super().__init__("\n".join(d.message for d in self.diagnostics))


def fail(message: str, span: Span | None = None, hint: str | None = None) -> "StepError":
    """Build (not raise) a one-diagnostic error, so raising sites stay one line."""
    return StepError(Diagnostic("error", message, span, hint))


def warning(message: str, span: Span | None = None, hint: str | None = None) -> Diagnostic:
    return Diagnostic("warning", message, span, hint)


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """'; did you mean 'x'?' for the closest candidate, or '' when none is close."""
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


@dataclass
class SourceCache:
    """Text of files already read, so a diagnostic can quote its source line.

    Bounded: at most `max_bytes` characters are kept, the least recently used
    file dropped first (a long-running server reads many files).
    """

    texts: OrderedDict[str, str] = field(default_factory=OrderedDict)
    max_bytes: int = 64 * 1024 * 1024
    _size: int = 0

    def add(self, filename: str, text: str) -> None:
        old = self.texts.pop(filename, None)
        self._size -= len(old) if old is not None else 0
        self.texts[filename] = text
        self._size += len(text)
        while self._size > self.max_bytes and len(self.texts) > 1:
            _, dropped = self.texts.popitem(last=False)
            self._size -= len(dropped)

    def line(self, filename: str, line: int) -> str | None:
        text = self.texts.get(filename)
        if text is None:
            try:
                text = Path(filename).read_text(encoding="utf-8", errors="replace")
            except OSError:
                return None
            self.add(filename, text)
        else:
            self.texts.move_to_end(filename)
        lines = text.splitlines()
        if 1 <= line <= len(lines):
            return lines[line - 1]
        return None


SOURCES = SourceCache()  # process-wide: the parsers register what they read


def format_diagnostic(diag: Diagnostic, sources: SourceCache | None = None) -> str:
    sources = sources or SOURCES
    head = f"{diag.severity}: {diag.message}"
    if diag.span is None:
        out = [f"step2vrml: {head}"]
    else:
        out = [f"{diag.span}: {head}"]
        src = sources.line(diag.span.file, diag.span.line)
        if src is not None and len(src) <= 400:
            src = src.replace("\t", " ")
            col = max(diag.span.column, 1)
            width = 1
            if diag.span.end_line == diag.span.line and diag.span.end_column:
                width = max(1, diag.span.end_column - col + 1)
            width = min(width, max(1, len(src) - col + 1))
            out.append("    " + src)
            out.append("    " + " " * (col - 1) + "^" + "~" * (width - 1))
    if diag.hint:
        out.append(f"note: {diag.hint}")
    return "\n".join(out)
