"""A file's bytes and its kind in; the length of its `gzip -9` (gzip.compress(data, 9, mtime=0)) out, reusing the compressor's state over the start it shares with the kind's file before.

The gallery prints each download's gzip size. Files of one kind (one avatar,
one format) begin alike: the avatar's part, then the clip's. gzip's length
is its 10-byte header and 8-byte trailer around the raw deflate stream, and
zlib's deflate output does not depend on how its input is cut into
`compress` calls (no flush between them), so the compressor state after the
shared start, saved at every CHECKPOINT bytes, continues into the new file
and gives the one-shot length (tests/test_avatar_text.py compares them).
"""

from __future__ import annotations

import zlib

CHECKPOINT = 32768  # bytes of input between saved compressor states (each ~256 KiB of zlib state)
GZIP_FRAME = 18  # gzip's header (10 bytes, no name) and trailer (CRC-32, size)
LEVEL = 9


class GzipSizes:
    """Per kind, the last file and the compressor state (and output so far) at each CHECKPOINT of it."""

    def __init__(self) -> None:
        self._last: dict[str, tuple[bytes, list[tuple[object, int]]]] = {}

    def size(self, kind: str, data: bytes) -> int:
        """len(gzip.compress(data, 9, mtime=0))."""
        saved: list[tuple[object, int]] = []
        compressor, written, start = zlib.compressobj(LEVEL, zlib.DEFLATED, -zlib.MAX_WBITS), 0, 0
        last = self._last.get(kind)
        if last is not None:
            shared = _shared_checkpoints(last[0], data, len(last[1]))
            if shared:
                saved = last[1][:shared]
                compressor, written = saved[-1][0].copy(), saved[-1][1]
                start = shared * CHECKPOINT
        for at in range(start, len(data) - len(data) % CHECKPOINT, CHECKPOINT):
            written += len(compressor.compress(data[at:at + CHECKPOINT]))
            saved.append((compressor.copy(), written))
        tail = max(len(data) - len(data) % CHECKPOINT, start)
        written += len(compressor.compress(data[tail:])) + len(compressor.flush())
        self._last[kind] = (data, saved)
        return written + GZIP_FRAME


def _shared_checkpoints(before: bytes, data: bytes, most: int) -> int:
    """How many whole CHECKPOINT blocks the two start with (at most `most`)."""
    n = 0
    while n < most and before[n * CHECKPOINT:(n + 1) * CHECKPOINT] == data[n * CHECKPOINT:(n + 1) * CHECKPOINT] \
            and (n + 1) * CHECKPOINT <= len(data):
        n += 1
    return n
