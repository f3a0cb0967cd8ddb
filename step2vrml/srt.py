"""SubRip subtitle text in, a list of timed cues (start, end in seconds, text, span) out; malformed cues are StepErrors at their line.

The accepted form is the usual one: blocks separated by blank lines, each an
optional index line, a timing line `HH:MM:SS,mmm --> HH:MM:SS,mmm` (a dot is
accepted for the comma; hours may be omitted), and one or more text lines.
Basic markup (`<i>`, `{\\an8}`) is removed from the text. A cue that ends
before it starts, or starts before the previous cue, is an error.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from .diagnostics import SOURCES, Span, fail

_TIME = r"(?:(\d+):)?(\d{1,2}):(\d{1,2})[,.](\d{1,3})"
_TIMING = re.compile(rf"^\s*{_TIME}\s*-->\s*{_TIME}")
_MARKUP = re.compile(r"<[^>]*>|\{\\[^}]*\}")


@dataclass(frozen=True)
class Cue:
    """One subtitle: shown from `start` to `end` (seconds from the start of the video)."""

    index: int  # 1-based position in the file
    start: float  # seconds
    end: float  # seconds, > start
    text: str  # the cue's lines joined by a space, markup removed
    span: Span  # where the timing line is

    @property
    def window(self) -> float:
        return self.end - self.start


def _seconds(groups: tuple[str | None, ...]) -> float:
    hours, minutes, secs, millis = groups
    return int(hours or 0) * 3600 + int(minutes) * 60 + int(secs) + int(millis.ljust(3, "0")) / 1000


def parse_srt(text: str, filename: str = "<srt>") -> list[Cue]:
    """The cues of an SRT text, in order; a StepError at the first malformed block."""
    SOURCES.add(filename, text)
    lines = text.lstrip("\ufeff").splitlines()
    cues: list[Cue] = []
    i = 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        block_start = i
        if lines[i].strip().isdigit() and i + 1 < len(lines):
            i += 1
        line_no = i + 1
        match = _TIMING.match(lines[i])
        if match is None:
            span = Span(filename, line_no, 1, line_no, max(1, len(lines[i])))
            raise fail("expected a subtitle timing line 'HH:MM:SS,mmm --> HH:MM:SS,mmm'", span,
                       hint=f"in the subtitle block that starts on line {block_start + 1}")
        span = Span(filename, line_no, 1, line_no, len(lines[i]))
        if any(len(h or "") > 4 for h in match.groups()[::4]):  # hours: a float must hold the seconds
            raise fail("a subtitle time has more than 4 digits of hours", span)
        start, end = _seconds(match.groups()[:4]), _seconds(match.groups()[4:])
        if end <= start:
            raise fail(f"the cue ends ({end:.3f} s) before it starts ({start:.3f} s)", span)
        if cues and start < cues[-1].start:
            raise fail(f"the cue starts at {start:.3f} s, before the previous one ({cues[-1].start:.3f} s)", span)
        i += 1
        body: list[str] = []
        while i < len(lines) and lines[i].strip():
            body.append(_MARKUP.sub("", lines[i]).strip())
            i += 1
        cues.append(Cue(len(cues) + 1, start, end, " ".join(b for b in body if b), span))
    if not cues:
        raise fail("the subtitle file has no cues", Span(filename, 1, 1))
    return cues


def read_srt(path: str | Path) -> list[Cue]:
    """The cues of an SRT file (UTF-8); a StepError when it cannot be read."""
    from .inputs import read_text

    return parse_srt(read_text(path, "subtitle file"), str(path))
